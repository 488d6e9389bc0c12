/// @file formats.hpp
/// @brief Other tools' calibration formats: imu_tk's text calibration files
///        (read and write), imucal's (Python, mad-lab-fau) calibration JSON
///        (read and write), Magneto's printed output (read), and, written
///        only, xioTechnologies Fusion's misalignment/sensitivity/offset form
///        and a C header with the constants of every block for firmware.
///        The Kalibr imu.yaml of a calibration file's noise model is in
///        kalibr.hpp (it builds on the noise figures of allan.hpp).
///
/// Every block here means what a block of the imucal calibration file means
/// (calibration_io.hpp): `calibrated = S * (raw - b)` (the gyroscope minus its
/// g-sensitivity times the calibrated acceleration). Each reader returns a
/// CalibrationFile; every rejection of a file's content is an
/// ErrorCode::parse error whose message starts with `file:line:column:`.
/// The relation of each format to S and b is given with its functions and in
/// the documentation page "Calibration formats of other tools" (formats.md).
#pragma once

#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "imucal/calibration.hpp"
#include "imucal/calibration_io.hpp"
#include "imucal/result.hpp"

namespace imucal {

/// Which triad of a calibration file: the accelerometer, gyroscope or magnetometer block.
enum class CalibrationBlockKind { accelerometer, gyroscope, magnetometer };

/// "accelerometer", "gyroscope" or "magnetometer".
/// @param k the block
/// @return its name as a key of the calibration file
const char* to_string(CalibrationBlockKind k) noexcept;

/// The block named "accelerometer", "gyroscope" or "magnetometer" (also
/// "accel", "gyro", "mag").
/// @param name the name
/// @return the block, or ErrorCode::invalid_argument naming the accepted names
Result<CalibrationBlockKind> parse_block_kind(std::string_view name);

/// Text written for another tool, with what it could not hold.
struct ExportText {
  std::string text;                   ///< the file's contents
  std::vector<std::string> warnings;  ///< what the format cannot represent (and was left out)
};

/// A calibration read from another tool's file, with what was assumed.
struct ImportedCalibration {
  CalibrationFile file;               ///< the blocks read
  std::vector<std::string> warnings;  ///< what the file did not say and was assumed
};

// ------------------------------------------------------------------ imu_tk

/// imu_tk's form as its text calibration file holds it: the 3x3 misalignment
/// T, the 3x3 scale K (diagonal in imu_tk's own files) and the bias b, with
/// `calibrated = T * K * (raw - b)` (CalibratedTriad_::unbiasNormalize()).
struct ImuTkMatrices {
  Mat3 T = Mat3::Identity();  ///< misalignment (unit diagonal)
  Mat3 K = Mat3::Identity();  ///< scale (diagonal)
  Vec3 b = Vec3::Zero();      ///< bias, raw units
};

/// Parses an imu_tk calibration file as CalibratedTriad_::save() writes it
/// (Eigen's default matrix layout): the three rows of T, a blank line, the
/// three rows of K, a blank line, the bias as a column (three lines of one
/// number; one line of three is accepted too). Blank lines between the groups
/// may be missing; numbers are separated by blanks.
/// @param text the file's contents
/// @param source_name the name used in error messages (usually the path)
/// @return the matrices as written (bit for bit), or an ErrorCode::parse error
///         "source:line:column: reason" for a row of the wrong length, a
///         non-numeric or non-finite value, a missing row (truncated file)
///         or text after the bias.
Result<ImuTkMatrices> parse_imu_tk_matrices(std::string_view text, const std::string& source_name);

/// Formats the matrices as CalibratedTriad_::save() lays them out (each
/// matrix right-aligned to the width of its widest number, numbers separated
/// by a space, a blank line after each group), with every number as the
/// shortest text that reads back to the same double (save() itself writes 6
/// significant digits). parse_imu_tk_matrices() gives back the same bits.
/// @param m the matrices (finite)
/// @return the file's text
std::string format_imu_tk_matrices(const ImuTkMatrices& m);

/// The triad imu_tk applies: `S = T * K` computed as imu_tk computes it (the
/// dense 3x3 product in double), `b` unchanged.
/// @param m the matrices
/// @return the calibration
TriadCalibration imu_tk_calibration(const ImuTkMatrices& m);

/// The imu_tk matrices of a triad without changing its output frame: K =
/// diag(S), T = S * K^-1 with a unit diagonal (imu_tk's general misalignment;
/// upper triangular when S is). Each T(i,j) is chosen among the doubles
/// nearest S(i,j) / K(j,j) so that imu_tk's product T(i,j) * K(j,j) gives
/// S(i,j) exactly whenever a double does that, which is always the case for
/// an S read from an imu_tk file: such an S is written back with the same K
/// and b bit for bit and a T whose product with K is bit for bit the same.
/// @param cal the triad
/// @return the matrices, or ErrorCode::invalid_argument for a non-finite
///         calibration or a diagonal element of S that is zero or below
///         1e-6 of its column (an S that swaps axes, which imu_tk's unit
///         diagonal T cannot hold)
Result<ImuTkMatrices> imu_tk_matrices(const TriadCalibration& cal);

// ------------------------------------------------------------------ imucal (Python)

/// The `_format_version` imucal 2.x writes and the one written here.
inline constexpr const char* kImucalPythonFormatVersion = "2.0";

/// Parses an imucal (Python, mad-lab-fau) calibration JSON: FerrarisCalibrationInfo's
/// (or TurntableCalibrationInfo's) `K_a`, `R_a`, `b_a`, `K_g`, `R_g`, `K_ga`,
/// `b_g`, `acc_unit`, `gyr_unit`, `from_acc_unit`, `from_gyr_unit`,
/// `cal_type` and `_format_version` "2.0"; or a file of imucal before 2.0
/// (no `_format_version`, `gyro_unit` instead of `gyr_unit`; read as
/// imucal.legacy.load_v1_json() does). imucal calibrates
/// `acc = R_a^-1 K_a^-1 (raw_acc - b_a)` and
/// `gyr = R_g^-1 K_g^-1 (raw_gyr - K_ga acc - b_g)`, so the accelerometer block
/// gets S = R_a^-1 K_a^-1, b = b_a, the gyroscope block S = R_g^-1 K_g^-1,
/// b = b_g, g_sensitivity = K_ga (raw gyroscope units per calibrated
/// accelerometer unit, as imucal's). Units: acc_unit and gyr_unit become the
/// blocks' output units, from_acc_unit and from_gyr_unit their input units
/// (verbatim; null = not stated). The accelerometer's gravity is imucal's 9.81
/// for "m/s^2", 1 for "g" (a warning says so), unless `gravity` is given.
/// @param text the JSON text
/// @param source_name the name used in error messages (usually the path)
/// @param gravity the accelerometer block's reference magnitude, when known
/// @return the two blocks and the assumptions made, or an ErrorCode::parse
///         error "source:line:column: key: reason" for a syntax error, a
///         missing key, a matrix that is not 3x3 numbers, a vector that is not
///         3 numbers, a non-finite or singular value, or an unknown cal_type;
///         ErrorCode::unsupported for a newer _format_version.
Result<ImportedCalibration> parse_imucal_python_json(std::string_view text,
                                                     const std::string& source_name,
                                                     std::optional<double> gravity = {});

/// Formats the accelerometer and gyroscope blocks as the calibration JSON of
/// imucal 2.x (FerrarisCalibrationInfo.to_json(): the same keys in the same
/// order, 4-space indentation, `_format_version` "2.0", cal_type "Ferraris",
/// or "Turntable" for a block method "ferraris-turntable"), which
/// imucal.CalibrationInfo.from_json_file() reads. K and R come from
/// to_ferraris() (S^-1 = K R, the rows of R of unit length), K_ga is the
/// gyroscope's g-sensitivity (zero when it has none), units as read (null
/// when not stated).
/// @param file the calibration; needs the accelerometer and gyroscope blocks
///        (imucal calibrates both together)
/// @return the JSON text (and a warning for each block left out), or
///         ErrorCode::invalid_argument naming the missing block or a singular
///         or non-finite matrix
Result<ExportText> format_imucal_python_json(const CalibrationFile& file);

// ------------------------------------------------------------------ Magneto

/// What Magneto printed.
struct MagnetoOutput {
  TriadCalibration cal;  ///< S = Ainv, b = B (`Hcalc = Ainv * (H - B)`)
  double hm = 0.0;       ///< the field norm Hm the correction matrix was scaled to
};

/// Parses the output Magneto (1.2 to 1.4) prints and saves as a .lis file:
/// the three numbers after the line "Combined bias vector B:" and the three
/// rows after "Correction matrix Ainv, using Hm= X:". Everything else is
/// ignored.
/// @param text the file's contents
/// @param source_name the name used in error messages (usually the path)
/// @return B, Ainv and Hm as printed, or an ErrorCode::parse error
///         "source:line:column: reason" for a missing section, a row of the
///         wrong length, a non-numeric value or a singular matrix.
Result<MagnetoOutput> parse_magneto_output(std::string_view text, const std::string& source_name);

// ------------------------------------------------------------------ Fusion

/// xioTechnologies Fusion's inertial calibration:
/// FusionCalibrationInertial() computes
/// `calibrated = misalignment * ((uncalibrated - offset) * sensitivity)`
/// (`*` of two vectors element-wise), i.e. S = misalignment * diag(sensitivity)
/// and b = offset. Its magnetometer calibration FusionCalibrationMagnetic() is
/// `softIronMatrix * (uncalibrated - hardIronOffset)`: S and b themselves.
struct FusionForm {
  Mat3 misalignment = Mat3::Identity();  ///< unit diagonal
  Vec3 sensitivity = Vec3::Ones();       ///< diag(S): calibrated units per raw unit
  Vec3 offset = Vec3::Zero();            ///< b, raw units
};

/// The Fusion form of a triad: sensitivity = diag(S), misalignment =
/// S * diag(sensitivity)^-1 (unit diagonal), offset = b.
/// @param cal the triad
/// @return the form, or ErrorCode::invalid_argument as imu_tk_matrices()
Result<FusionForm> fusion_form(const TriadCalibration& cal);

/// C source in Fusion's style (its README's `const FusionMatrix
/// gyroscopeMisalignment = ...`, `gyroscopeSensitivity`, `gyroscopeOffset`,
/// the same for the accelerometer, `softIronMatrix` and `hardIronOffset` for
/// the magnetometer) for every block of the file, float literals, units in
/// comments. Fusion's AHRS takes the gyroscope in deg/s and the accelerometer
/// in g: a warning says when a block's output unit is known to be another.
/// Fusion has no g-sensitivity: a gyroscope g-sensitivity is left out with a
/// warning.
/// @param file the calibration
/// @return the C text and warnings, or ErrorCode::invalid_argument as
///         fusion_form(), or for a value too large for a float
Result<ExportText> format_fusion(const CalibrationFile& file);

// ------------------------------------------------------------------ C header

/// Options of format_c_header().
struct CHeaderOptions {
  std::string source_name;  ///< named in the header's first comment (the calibration file)
  std::string guard = "IMUCAL_CALIBRATION_H";  ///< the include guard macro
};

/// A C99 header with the constants of every block for firmware:
/// `static const float IMUCAL_ACCEL_S[3][3]`, `IMUCAL_ACCEL_B[3]`,
/// `IMUCAL_ACCEL_GRAVITY` (and IMUCAL_GYRO_..., IMUCAL_MAG_...,
/// `IMUCAL_GYRO_G_SENSITIVITY[3][3]` when the gyroscope has one), a macro
/// IMUCAL_HAVE_ACCEL etc. per block present, the units in comments and as
/// string macros, and static inline functions `imucal_accel_apply(raw, out)`,
/// `imucal_gyro_apply(raw, accel_calibrated, out)`, `imucal_mag_apply(raw,
/// out)`. Values are the nearest floats (9 significant digits). Compiles
/// cleanly as C99 with -std=c99 -Wall -Wextra -pedantic.
/// @param file the calibration (at least one block)
/// @param options the header's options
/// @return the header text, or ErrorCode::invalid_argument for an empty
///         calibration, a non-finite value, a value too large for a float or
///         a guard that is not a C identifier
Result<std::string> format_c_header(const CalibrationFile& file,
                                    const CHeaderOptions& options = {});

// ------------------------------------------------------------------ one entry point

/// The formats import_calibration() reads.
enum class ImportFormat {
  imu_tk,       ///< imu_tk's text calibration file (one triad; the block must be given)
  imucal_json,  ///< imucal's (Python) calibration JSON (accelerometer and gyroscope)
  magneto,      ///< Magneto's printed output (one triad; magnetometer unless told)
};

/// Options of import_calibration().
struct ImportOptions {
  /// The block a one-triad format (imu_tk, Magneto) fills, or the only block
  /// kept from imucal's JSON. imu_tk needs it; Magneto defaults to the magnetometer.
  std::optional<CalibrationBlockKind> block;
  /// The accelerometer's (or the block's) reference magnitude, when known;
  /// otherwise: imu_tk 9.81 (its MultiPosCalibration default), imucal 9.81
  /// for m/s^2, Magneto its Hm.
  std::optional<double> gravity;
};

/// Reads another tool's calibration into calibration-file blocks.
/// @param text the file's contents
/// @param source_name the name used in error messages (usually the path)
/// @param format the tool's format
/// @param options the block and gravity
/// @return the blocks and the assumptions made, or the reader's errors, or
///         ErrorCode::invalid_argument for a missing block choice
Result<ImportedCalibration> import_calibration(std::string_view text,
                                               const std::string& source_name, ImportFormat format,
                                               const ImportOptions& options = {});

/// As import_calibration() on the contents of a file.
/// @param path the file
/// @param format the tool's format
/// @param options the block and gravity
/// @return as import_calibration(), or an ErrorCode::io error when the file
///         cannot be read
Result<ImportedCalibration> import_calibration_file(const std::string& path, ImportFormat format,
                                                    const ImportOptions& options = {});

/// The formats export_calibration() writes (the Kalibr imu.yaml is
/// kalibr_imu_yaml() of kalibr.hpp).
enum class ExportFormat {
  imu_tk,       ///< one triad as imu_tk's text calibration file
  imucal_json,  ///< imucal's (Python) calibration JSON
  fusion,       ///< Fusion's misalignment, sensitivity and offset, as C
  c_header,     ///< a C99 header with every block's constants
  json,         ///< the imucal calibration file itself, normalised (to_json())
};

/// Options of export_calibration().
struct ExportOptions {
  /// imu_tk: the triad to write; by default the only accelerometer or
  /// gyroscope block of the file.
  std::optional<CalibrationBlockKind> block;
  CHeaderOptions c_header;  ///< c_header: its options
};

/// Writes a calibration file's blocks in another tool's format.
/// @param file the calibration
/// @param format the tool's format
/// @param options the block and header options
/// @return the text and warnings, or the errors of the format's writer
Result<ExportText> export_calibration(const CalibrationFile& file, ExportFormat format,
                                      const ExportOptions& options = {});

}  // namespace imucal
