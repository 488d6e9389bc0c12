/**
 * @file imucal.h
 * @brief The stable C API of libimucal (library `imucal_c`, CMake target `imucal::capi`).
 *
 * Rules that hold for every function here:
 *  - Every fallible function returns an ::imucal_status; results are written through
 *    out-pointers, which are left untouched on failure.
 *  - The detailed message of the last failure on the calling thread is
 *    imucal_last_error_message(); imucal_status_string() names a status.
 *  - Handles are opaque; each `_create`/`_load` has a `_destroy` that accepts NULL.
 *  - Options and result structs start with `size_t struct_size`; set it to
 *    `sizeof(the struct)` (the `_init` functions do) so the library reads and writes only
 *    the fields your version of this header knows. Fields are only ever appended.
 *    The struct_size rule: a struct_size smaller than the first published version of the
 *    struct (today: its size in this header) is IMUCAL_ERR_STRUCT_SIZE. A larger one (a
 *    caller built against a newer header) is accepted: for an input struct the bytes the
 *    library does not know must be zero (else IMUCAL_ERR_STRUCT_SIZE naming the offset),
 *    for an output struct the library writes the fields it knows and zeroes the rest.
 *  - Array arguments are caller-owned and only read (or written) during the call; n == 0
 *    is IMUCAL_ERR_INVALID_ARGUMENT unless stated otherwise. Analysis functions reject
 *    non-finite data (IMUCAL_ERR_INVALID_ARGUMENT or IMUCAL_ERR_DEGENERATE, naming the
 *    sample index); the apply functions do not check (NaN in, NaN out).
 *  - No exception crosses this boundary; no C++ type appears in this header.
 *  - Vectors are `double[3]` (x, y, z); 3x3 matrices are `double[9]`, row-major.
 *  - Angles are radians.
 *
 * Ownership: a handle returned through an out-pointer belongs to the caller, who releases it
 * with the matching `_destroy`. Strings returned as `const char*` are owned by the library:
 * static ones (imucal_status_string(), imucal_version_string()) live forever;
 * imucal_last_error_message() is valid until the next failing call on the same thread.
 */
#ifndef IMUCAL_H
#define IMUCAL_H

#include <stddef.h>
#include <stdint.h>

#include "imucal/version.h"
#include "imucal_c_export.h"

#ifdef __cplusplus
extern "C" {
#endif

/** @name Version
 * IMUCAL_VERSION_MAJOR/MINOR/PATCH/NUMBER (imucal/version.h) give the version this header
 * belongs to; the functions below the version of the library loaded at run time. The ABI
 * version is IMUCAL_C_ABI_VERSION, the SOVERSION of libimucal_c. */
/**@{*/
/** ABI version of libimucal_c (its SOVERSION); changes only on an incompatible change. */
#define IMUCAL_C_ABI_VERSION 1
/** Version of the library loaded at run time, as IMUCAL_VERSION_NUMBER. */
IMUCAL_C_API unsigned imucal_version_number(void);
/** Version of the library loaded at run time, "major.minor.patch" (static string). */
IMUCAL_C_API const char* imucal_version_string(void);
/**@}*/

/** Status of every fallible call. Numbered explicitly; values are only ever appended. */
typedef enum imucal_status {
  IMUCAL_OK = 0,                   /**< success */
  IMUCAL_ERR_INVALID_ARGUMENT = 1, /**< an argument is out of its domain (NaN, zero length, ...) */
  IMUCAL_ERR_IO = 2,               /**< a file could not be read or written */
  IMUCAL_ERR_PARSE = 3,            /**< a file is malformed (file:line:column in the message) */
  IMUCAL_ERR_DEGENERATE = 4,       /**< the data do not determine the result */
  IMUCAL_ERR_NOT_CONVERGED = 5,    /**< an iterative solver did not converge */
  IMUCAL_ERR_OUT_OF_RANGE = 6,     /**< an index or identifier is unknown */
  IMUCAL_ERR_UNSUPPORTED = 7,      /**< valid but not supported by this version */
  IMUCAL_ERR_NULL_POINTER = 8,     /**< a required pointer argument is NULL */
  IMUCAL_ERR_STRUCT_SIZE = 9,      /**< struct_size is 0 or smaller than the first version */
  IMUCAL_ERR_OUT_OF_MEMORY = 10,   /**< an allocation failed */
  IMUCAL_ERR_INTERNAL = 11         /**< a bug in libimucal: please report the message */
} imucal_status;

/** Static, human-readable name of a status ("invalid argument", ...). Never NULL. */
IMUCAL_C_API const char* imucal_status_string(imucal_status status);
/** Detail of the last failure on this thread ("" when none). Owned by the library;
 *  valid until the next failing call on this thread. Never NULL. */
IMUCAL_C_API const char* imucal_last_error_message(void);

/* ------------------------------------------------------------------ calibration */

/** A triad calibration: calibrated = S * (raw - b). Opaque. */
typedef struct imucal_calibration imucal_calibration;

/** Which block of a calibration file to load. */
typedef enum imucal_triad {
  IMUCAL_TRIAD_ACCELEROMETER = 0,
  IMUCAL_TRIAD_GYROSCOPE = 1,
  IMUCAL_TRIAD_MAGNETOMETER = 2
} imucal_triad;

/** Creates the identity calibration. *out receives a new handle (caller owns it). */
IMUCAL_C_API imucal_status imucal_calibration_create_identity(imucal_calibration** out);
/** Creates a calibration from S (row-major 3x3) and b. Fails on non-finite values. */
IMUCAL_C_API imucal_status imucal_calibration_create(const double S[9], const double b[3],
                                                     imucal_calibration** out);
/** Releases a calibration; NULL is accepted and ignored. */
IMUCAL_C_API void imucal_calibration_destroy(imucal_calibration* cal);
/** Copies S (row-major) and b out of a calibration; either pointer may be NULL. */
IMUCAL_C_API imucal_status imucal_calibration_get(const imucal_calibration* cal, double S[9],
                                                  double b[3]);
/** Loads one triad of a calibration file: JSON (imucal-calibration) or the reference CSV
 *  (which holds one accelerometer triad). Errors name the file, line and column. */
IMUCAL_C_API imucal_status imucal_calibration_load(const char* path, imucal_triad triad,
                                                   imucal_calibration** out);
/** Saves as JSON (a file with one accelerometer block, or gyroscope/magnetometer per
 *  `triad`), atomically. gravity: magnitude of the calibrated output at rest (> 0);
 *  method: free text such as "gram-schmidt" (NULL = ""). */
IMUCAL_C_API imucal_status imucal_calibration_save_json(const imucal_calibration* cal,
                                                        const char* path, imucal_triad triad,
                                                        double gravity, const char* method);
/** Saves as the reference tool's CSV (3 matrix rows then the bias row), atomically. */
IMUCAL_C_API imucal_status imucal_calibration_save_csv(const imucal_calibration* cal,
                                                       const char* path);
/** Saves in the format the file's name asks for, atomically (as save_calibration() of
 *  calibration_io.hpp; imucal_calibration_load() reads back what it writes): ".json" (any
 *  case) the imucal JSON with the block `triad`; ".csv" (any case) the reference CSV, which
 *  holds an accelerometer calibration only (other triads, or a gravity other than 1, are
 *  refused: save them as .json); no extension: JSON when path is "-" or a character device
 *  or FIFO (/dev/stdout); any other name is refused. Refusals are
 *  IMUCAL_ERR_INVALID_ARGUMENT with a message naming the path and the accepted extensions.
 *  gravity: magnitude of the calibrated output at rest (> 0); method: free text such as
 *  "gram-schmidt" (NULL = ""). */
IMUCAL_C_API imucal_status imucal_calibration_save(const imucal_calibration* cal, const char* path,
                                                   imucal_triad triad, double gravity,
                                                   const char* method);
/** Applies to one sample: out = S (in - b). in and out may alias. */
IMUCAL_C_API imucal_status imucal_calibration_apply(const imucal_calibration* cal,
                                                    const double in[3], double out[3]);
/** Applies to n interleaved samples (x0 y0 z0 x1 ...). in == out (in place) is allowed;
 *  other overlap is not. n == 0 is an error (IMUCAL_ERR_INVALID_ARGUMENT). */
IMUCAL_C_API imucal_status imucal_calibration_apply_aos_f64(const imucal_calibration* cal,
                                                            const double* in, double* out,
                                                            size_t n);
/** As imucal_calibration_apply_aos_f64() for float samples (computed in double). */
IMUCAL_C_API imucal_status imucal_calibration_apply_aos_f32(const imucal_calibration* cal,
                                                            const float* in, float* out, size_t n);
/** Applies to n samples held as separate x[], y[], z[] arrays; each output may equal its
 *  input array. */
IMUCAL_C_API imucal_status imucal_calibration_apply_soa_f64(const imucal_calibration* cal,
                                                            const double* x, const double* y,
                                                            const double* z, double* out_x,
                                                            double* out_y, double* out_z, size_t n);
/** As imucal_calibration_apply_soa_f64() for float samples. */
IMUCAL_C_API imucal_status imucal_calibration_apply_soa_f32(const imucal_calibration* cal,
                                                            const float* x, const float* y,
                                                            const float* z, float* out_x,
                                                            float* out_y, float* out_z, size_t n);
/** The inverse model (raw = S^-1 calibrated + b) as a new calibration. Fails when S is singular. */
IMUCAL_C_API imucal_status imucal_calibration_inverse(const imucal_calibration* cal,
                                                      imucal_calibration** out);
/** imu_tk form: S = Q T K with T upper triangular (unit diagonal), K = diag(k); Q (the
 *  output-frame rotation, identity when S is upper triangular) is written to
 *  frame_rotation when not NULL. */
IMUCAL_C_API imucal_status imucal_calibration_to_imu_tk(const imucal_calibration* cal, double T[9],
                                                        double k[3], double b[3],
                                                        double frame_rotation[9]);
/** Ferraris form: calibrated = R^-1 K^-1 (raw - b), rows of R of unit length. */
IMUCAL_C_API imucal_status imucal_calibration_to_ferraris(const imucal_calibration* cal,
                                                          double R[9], double k[3], double b[3]);
/** A calibration from the Ferraris form. */
IMUCAL_C_API imucal_status imucal_calibration_from_ferraris(const double R[9], const double k[3],
                                                            const double b[3],
                                                            imucal_calibration** out);

/* ------------------------------------------------------------------- statistics */

/** Per-axis statistics of a block of samples. */
typedef struct imucal_block_stats {
  size_t struct_size; /**< sizeof(imucal_block_stats), set by the caller */
  size_t count;       /**< number of samples */
  double mean[3];     /**< mean */
  double min[3];      /**< smallest value */
  double max[3];      /**< largest value */
  double std[3];      /**< sample standard deviation (n - 1) */
  double u_a[3]; /**< type-A uncertainty of the mean, std / sqrt(n); 2u_A and 3u_A are multiples */
} imucal_block_stats;

/** Statistics of n interleaved samples (x0 y0 z0 x1 ...). Fails on n == 0 or a
 *  non-finite sample (the message names its index). out->struct_size must be set. */
IMUCAL_C_API imucal_status imucal_block_stats_compute(const double* xyz, size_t n,
                                                      imucal_block_stats* out);

/* ------------------------------------------------------------------------- bias */

/** 3-pose rule: pose_means holds the means of +X, +Y, +Z up (9 doubles, pose after pose);
 *  each axis's bias is the mean of its readings in the two poses where it is horizontal. */
IMUCAL_C_API imucal_status imucal_bias_three_pose(const double pose_means[9], double bias[3]);
/** Six opposite poses +X, -X, +Y, -Y, +Z, -Z up (18 doubles): b = (m+ + m-) / 2 per axis. */
IMUCAL_C_API imucal_status imucal_bias_six_position(const double pose_means[18], double bias[3]);

/* ----------------------------------------------------------- gram-schmidt method */

/** Options of the Gram-Schmidt 3-pose method. Initialise with imucal_gram_schmidt_options_init().
 */
typedef struct imucal_gram_schmidt_options {
  size_t struct_size;             /**< sizeof(imucal_gram_schmidt_options) */
  double gravity;                 /**< magnitude of calibrated output at rest (default 1 = g) */
  double input_gravity;           /**< gravity in raw units; 0 = same as gravity (default 0) */
  double magnitude_tolerance;     /**< allowed relative |reading| error (default 0.25) */
  double max_pose_error_deg;      /**< allowed angle of a pose from its axis (default 30) */
  double min_pose_separation_deg; /**< smallest angle between two poses (default 45) */
} imucal_gram_schmidt_options;

/** Fills the defaults and struct_size. */
IMUCAL_C_API void imucal_gram_schmidt_options_init(imucal_gram_schmidt_options* options);

/** Figures of a Gram-Schmidt calibration. */
typedef struct imucal_gram_schmidt_info {
  size_t struct_size;               /**< sizeof(imucal_gram_schmidt_info), set by the caller */
  double bias[3];                   /**< the bias used */
  double mounting_rotation[9];      /**< Q, row-major */
  double mounting_rpy_rad[3];       /**< Q as roll, pitch, yaw (Z-Y-X) */
  double mounting_angle_rad;        /**< rotation angle of Q */
  double axis_angles_before_rad[3]; /**< angles (x,y), (x,z), (y,z) of the raw axes */
  double axis_angles_after_rad[3];  /**< the same after calibration */
  double pose_error_before_rad[3];  /**< angle of each raw pose reading from its axis */
} imucal_gram_schmidt_info;

/** Gram-Schmidt 3-pose calibration from the pose means of +X, +Y, +Z up (9 doubles).
 *  bias: 3 doubles, or NULL for the 3-pose rule. options: NULL for the defaults.
 *  info: NULL, or a struct with struct_size set, to receive the figures. */
IMUCAL_C_API imucal_status imucal_gram_schmidt_calibrate(const double pose_means[9],
                                                         const double bias[3],
                                                         const imucal_gram_schmidt_options* options,
                                                         imucal_calibration** out,
                                                         imucal_gram_schmidt_info* info);

/* ------------------------------------------------------------------------- tilt */

/** Tilt of a still sensor from its accelerometer reading (any units). */
typedef struct imucal_tilt {
  size_t struct_size;             /**< sizeof(imucal_tilt), set by the caller */
  double up[3];                   /**< unit vector pointing up, sensor frame */
  double magnitude;               /**< |reading| */
  double axis_to_vertical_rad[3]; /**< angle of +x, +y, +z to the upward vertical */
  double roll_rad;                /**< atan2(a_y, a_z) */
  double pitch_rad;               /**< atan2(-a_x, sqrt(a_y^2 + a_z^2)) */
} imucal_tilt;

/** Tilt from one reading. Fails on a zero or non-finite reading. */
IMUCAL_C_API imucal_status imucal_tilt_from_accel(const double accel[3], imucal_tilt* out);
/** Angle between the gravity directions of two sensors (relative inclination), radians. */
IMUCAL_C_API imucal_status imucal_inclination_between(const double accel_a[3],
                                                      const double accel_b[3], double* out_rad);

/* ----------------------------------------------------------------- recordings */

/** A recording held in caller-owned arrays (nothing is copied until a function is called
 *  with it; nothing is kept after the call returns). Initialise with
 *  imucal_recording_view_init(), then set the pointers. */
typedef struct imucal_recording_view {
  size_t struct_size;  /**< sizeof(imucal_recording_view) */
  size_t count;        /**< number of samples */
  const double* t_s;   /**< count timestamps, seconds, strictly increasing */
  const double* accel; /**< 3 * count accelerometer values, interleaved x0 y0 z0 x1 ... */
  const double* gyro;  /**< NULL (no gyroscope), or 3 * count gyroscope values */
  const double* mag;   /**< NULL (no magnetometer), or 3 * count magnetometer values */
} imucal_recording_view;

/** Sets struct_size and every other field to zero / NULL.
 *  @param view the view to initialise (NULL is ignored) */
IMUCAL_C_API void imucal_recording_view_init(imucal_recording_view* view);

/* Warnings and other strings of the result handles below are owned by the handle and valid
 * until it is destroyed. */

/* ------------------------------------------------------------ still detection */

/** Options of still-interval detection (imucal::StillOptions; see still.hpp for the method).
 *  Initialise with imucal_still_options_init(). */
typedef struct imucal_still_options {
  size_t struct_size;     /**< sizeof(imucal_still_options) */
  double window_s;        /**< sliding variance window, seconds (default 0.5) */
  double min_duration_s;  /**< shortest interval kept, seconds (default 1) */
  double accel_threshold; /**< accelerometer window variance threshold; 0 = automatic */
  double gyro_threshold;  /**< gyroscope window variance threshold; 0 = automatic */
  int use_gyro;        /**< non-zero: the gyroscope (when present) must be still too (default 1) */
  double init_still_s; /**< > 0: the first seconds are still and set the thresholds (default 0) */
  double threshold_factor; /**< factor k of the threshold rules; 0 = default */
  double full_scale;       /**< raw |accel| counted as saturated; 0 = off */
  double spike_sigma;      /**< reject intervals with a sample this many sigma off; 0 = off */
} imucal_still_options;

/** Fills the defaults and struct_size.
 *  @param options the struct to fill (NULL is ignored) */
IMUCAL_C_API void imucal_still_options_init(imucal_still_options* options);

/** The result of a still detection. Opaque; release with imucal_still_detection_destroy(). */
typedef struct imucal_still_detection imucal_still_detection;

/** Figures of a still detection. */
typedef struct imucal_still_summary {
  size_t struct_size;           /**< sizeof(imucal_still_summary), set by the caller */
  double sample_rate_hz;        /**< sample rate estimated from the timestamps */
  size_t window_samples;        /**< window length used, samples */
  double accel_threshold;       /**< accelerometer threshold used */
  double gyro_threshold;        /**< gyroscope threshold used (0 when not used) */
  size_t interval_count;        /**< accepted intervals */
  size_t rejected_count;        /**< rejected intervals (saturation, spikes) */
  const char* threshold_source; /**< where the thresholds came from; owned by the handle */
} imucal_still_summary;

/** One accepted still interval [begin, end). */
typedef struct imucal_still_interval {
  size_t struct_size;   /**< sizeof(imucal_still_interval), set by the caller */
  size_t begin;         /**< first sample */
  size_t end;           /**< one past the last sample */
  double t_begin_s;     /**< timestamp of the first sample */
  double t_end_s;       /**< timestamp of the last sample */
  double accel_mean[3]; /**< accelerometer mean */
  double accel_std[3];  /**< accelerometer standard deviation (n - 1) */
  int has_gyro;         /**< non-zero when gyro_mean/gyro_std are filled */
  double gyro_mean[3];  /**< gyroscope mean (zero without gyroscope) */
  double gyro_std[3];   /**< gyroscope standard deviation */
} imucal_still_interval;

/** Finds the still intervals of a recording.
 *  @param recording the samples (at least one window; finite values)
 *  @param options NULL for the defaults
 *  @param out receives a new handle (caller owns it)
 *  @return IMUCAL_OK, IMUCAL_ERR_INVALID_ARGUMENT (bad option, too short, non-finite value
 *          naming channel and sample) or another status */
IMUCAL_C_API imucal_status imucal_still_detect(const imucal_recording_view* recording,
                                               const imucal_still_options* options,
                                               imucal_still_detection** out);
/** Releases a detection; NULL is accepted. @param detection the handle */
IMUCAL_C_API void imucal_still_detection_destroy(imucal_still_detection* detection);
/** Figures of a detection.
 *  @param detection the handle
 *  @param out struct_size set by the caller; its threshold_source is valid until destroy
 *  @return IMUCAL_OK or an error status */
IMUCAL_C_API imucal_status imucal_still_detection_summary(const imucal_still_detection* detection,
                                                          imucal_still_summary* out);
/** Accepted interval `index` (0 .. interval_count - 1, in time order).
 *  @param detection the handle
 *  @param index the interval
 *  @param out struct_size set by the caller
 *  @return IMUCAL_OK, IMUCAL_ERR_OUT_OF_RANGE for a bad index, or another status */
IMUCAL_C_API imucal_status imucal_still_detection_interval(const imucal_still_detection* detection,
                                                           size_t index,
                                                           imucal_still_interval* out);
/** Rejected interval `index` (0 .. rejected_count - 1).
 *  @param detection the handle
 *  @param index the rejected interval
 *  @param begin receives its first sample (may be NULL)
 *  @param end receives one past its last sample (may be NULL)
 *  @param reason receives why, naming the sample (owned by the handle; may be NULL)
 *  @return IMUCAL_OK, IMUCAL_ERR_OUT_OF_RANGE, or another status */
IMUCAL_C_API imucal_status imucal_still_detection_rejected(const imucal_still_detection* detection,
                                                           size_t index, size_t* begin, size_t* end,
                                                           const char** reason);

/* -------------------------------------------------------- six-position method */

/** Which bias the closed-form six-position calibration returns. */
typedef enum imucal_six_position_bias_rule {
  IMUCAL_SIX_POSITION_BIAS_PER_AXIS = 0,   /**< (m_i+(i) + m_i-(i)) / 2, Ferraris / imucal */
  IMUCAL_SIX_POSITION_BIAS_MEAN_OF_SIX = 1 /**< mean of the six pose means (least squares) */
} imucal_six_position_bias_rule;

/** Options of the six-position method (imucal::SixPositionOptions; six_position.hpp).
 *  Initialise with imucal_six_position_options_init(). */
typedef struct imucal_six_position_options {
  size_t struct_size;          /**< sizeof(imucal_six_position_options) */
  double gravity;              /**< magnitude of calibrated output at rest (default 1) */
  double input_gravity;        /**< gravity in raw units; 0 = unknown (default) */
  double magnitude_tolerance;  /**< with input_gravity: allowed relative |reading| error (0.25) */
  double max_pose_error_deg;   /**< largest angle of a pose from its axis (30) */
  double max_pair_error_deg;   /**< largest deviation of an up/down pair from opposite (30) */
  double warn_pose_error_deg;  /**< warning above this pose angle (10) */
  double warn_midpoint_spread; /**< warning above this relative midpoint spread (0.03) */
  double warn_residual;        /**< warning above this relative residual (0.01) */
  int bias_rule;               /**< an ::imucal_six_position_bias_rule (default per axis) */
  /* procedure on a recording only: */
  double min_pose_s; /**< a shorter pose gets a warning, seconds (5) */
} imucal_six_position_options;

/** Fills the defaults and struct_size. @param options the struct (NULL is ignored) */
IMUCAL_C_API void imucal_six_position_options_init(imucal_six_position_options* options);

/** A six-position result: the closed form and the least-squares fit. Opaque. */
typedef struct imucal_six_position imucal_six_position;

/** Figures of a six-position result. */
typedef struct imucal_six_position_info {
  size_t struct_size;              /**< sizeof(imucal_six_position_info), set by the caller */
  double forward[9];               /**< S_f = U_d / (2 g), row-major (m = S_f t + b) */
  double bias_per_axis[3];         /**< per-axis bias (imucal's b_a) */
  double bias_mean_of_six[3];      /**< mean of the six pose means */
  double midpoint_spread;          /**< largest distance of two pair midpoints, raw units */
  double ferraris_R[9];            /**< Ferraris R (rows of unit length) */
  double ferraris_k[3];            /**< Ferraris k */
  int has_uncertainty;             /**< non-zero when the u_ fields are filled (from a recording) */
  double u_bias[3];                /**< standard uncertainty of the bias, raw units */
  double u_S[9];                   /**< standard uncertainty of S */
  double rms_before;               /**< RMS of |m_j| - raw target, raw units */
  double rms_after;                /**< RMS of |S (m_j - b)| - g, calibrated units */
  double max_abs_after;            /**< largest |residual| after */
  double pose_error_before_rad[6]; /**< angle of each bias-free mean from its axis */
  double pose_error_after_rad[6];  /**< the same after calibration */
  double pair_error_rad[3];        /**< per axis, deviation of the pair from opposite */
  double ls_forward[9];            /**< least squares: S_f */
  double ls_bias[3];               /**< least squares: b */
  double ls_rms_residual[3];       /**< least squares: per-axis RMS residual, raw units */
  int from_recording;              /**< non-zero: segments and intervals_per_pose are filled */
  size_t segments[12];          /**< from a recording: [begin, end) of each pose, pose after pose */
  size_t intervals_per_pose[6]; /**< from a recording: still intervals seen per pose */
} imucal_six_position_info;

/** Closed-form (Ferraris et al. 1995) and least-squares six-position calibration from the
 *  pose means, order +X, -X, +Y, -Y, +Z, -Z up.
 *  @param pose_means 18 doubles, raw units, pose after pose
 *  @param options NULL for the defaults (min_pose_s is not used)
 *  @param out receives a new result handle
 *  @return IMUCAL_OK, IMUCAL_ERR_DEGENERATE naming the pose, IMUCAL_ERR_INVALID_ARGUMENT ... */
IMUCAL_C_API imucal_status imucal_six_position_calibrate(const double pose_means[18],
                                                         const imucal_six_position_options* options,
                                                         imucal_six_position** out);
/** The six-position procedure on a recording: detects the still intervals, assigns each to
 *  the nearest canonical pose (any order), calibrates from the pose statistics (with
 *  uncertainties).
 *  @param recording the samples
 *  @param options NULL for the defaults
 *  @param still NULL for the default still detection
 *  @param out receives a new result handle
 *  @return IMUCAL_OK, IMUCAL_ERR_DEGENERATE naming the poses found and missing, ... */
IMUCAL_C_API imucal_status imucal_six_position_run(const imucal_recording_view* recording,
                                                   const imucal_six_position_options* options,
                                                   const imucal_still_options* still,
                                                   imucal_six_position** out);
/** Releases a result; NULL is accepted. @param result the handle */
IMUCAL_C_API void imucal_six_position_destroy(imucal_six_position* result);
/** The calibration (new handle, caller owns it).
 *  @param result the handle
 *  @param least_squares 0: the closed form; non-zero: the least-squares fit
 *  @param out receives the calibration
 *  @return IMUCAL_OK or an error status */
IMUCAL_C_API imucal_status imucal_six_position_calibration(const imucal_six_position* result,
                                                           int least_squares,
                                                           imucal_calibration** out);
/** Figures of the result. @param result the handle @param out struct_size set by the caller
 *  @return IMUCAL_OK or an error status */
IMUCAL_C_API imucal_status imucal_six_position_get_info(const imucal_six_position* result,
                                                        imucal_six_position_info* out);
/** Number of warnings (procedure warnings, then the calibration's).
 *  @param result the handle @param count receives the number @return IMUCAL_OK or an error */
IMUCAL_C_API imucal_status imucal_six_position_warning_count(const imucal_six_position* result,
                                                             size_t* count);
/** Warning `index`, owned by the handle.
 *  @param result the handle @param index 0 .. count - 1 @param text receives the string
 *  @return IMUCAL_OK, IMUCAL_ERR_OUT_OF_RANGE, or an error status */
IMUCAL_C_API imucal_status imucal_six_position_warning(const imucal_six_position* result,
                                                       size_t index, const char** text);

/* ------------------------------------------------------ multi-position method */

/** Residual weighting of the multi-position fit. */
typedef enum imucal_multi_position_weighting {
  IMUCAL_MULTI_POSITION_UNIFORM = 0,  /**< the plain imu_tk cost */
  IMUCAL_MULTI_POSITION_EFFICIENT = 1 /**< the weights that attain the Cramer-Rao bound (default) */
} imucal_multi_position_weighting;

/** Options of the multi-position method (imucal::MultiPositionOptions; multi_position.hpp).
 *  Initialise with imucal_multi_position_options_init(). */
typedef struct imucal_multi_position_options {
  size_t struct_size;           /**< sizeof(imucal_multi_position_options) */
  double gravity;               /**< magnitude of calibrated output at rest (default 1) */
  double input_gravity;         /**< gravity in raw units; 0 = same as gravity */
  int weighting;                /**< an ::imucal_multi_position_weighting */
  double min_distinct_deg;      /**< poses closer than this are one direction (5) */
  double min_coverage;          /**< warning below this coverage (0.3) */
  int max_function_evaluations; /**< per Levenberg-Marquardt run (1000) */
  double tolerance;             /**< relative solver tolerance (1e-12) */
} imucal_multi_position_options;

/** Fills the defaults and struct_size. @param options the struct (NULL is ignored) */
IMUCAL_C_API void imucal_multi_position_options_init(imucal_multi_position_options* options);

/** A multi-position result. Opaque. */
typedef struct imucal_multi_position imucal_multi_position;

/** Figures of a multi-position result. Strings are owned by the handle. */
typedef struct imucal_multi_position_info {
  size_t struct_size;              /**< sizeof(imucal_multi_position_info), set by the caller */
  double parameters[9];            /**< (b_x, b_y, b_z, k_x, k_y, k_z, t_xy, t_xz, t_yz) */
  double covariance[81];           /**< 9 x 9 covariance, row-major (NaN when unavailable) */
  double std_dev[9];               /**< sqrt of its diagonal */
  double bias_sigma[3];            /**< 1-sigma bias, raw units */
  double bias_sigma_calibrated[3]; /**< 1-sigma bias, calibrated units */
  double scale_sigma_ppm[3];       /**< 1-sigma scale, ppm */
  double nonorthogonality_sigma_deg[3]; /**< 1-sigma non-orthogonality, degrees */
  double nonorthogonality_deg[3]; /**< 90 deg - angle between sensor axes (x,y), (x,z), (y,z) */
  double imu_tk_T[9];             /**< imu_tk T (unit upper triangular) */
  double imu_tk_k[3];             /**< imu_tk k */
  int noise_known;                /**< the pose noise was known (statistics) */
  double reduced_chi2;            /**< with known noise and N > 9; NaN otherwise */
  int iterations;                 /**< Levenberg-Marquardt iterations */
  int function_evaluations;       /**< residual evaluations */
  int solver_runs;                /**< 1 (uniform) or 2 (efficient) */
  double final_cost;              /**< minimised cost */
  double initial_cost;            /**< cost at the algebraic start */
  size_t pose_count;              /**< poses used */
  size_t distinct_directions;     /**< distinct raw directions */
  double coverage;                /**< 3 lambda_min of the direction scatter (1 = even) */
  int octants_covered;            /**< 0 .. 8 */
  double rms_before;              /**< RMS |m_i| - raw target, raw units */
  double rms_after;               /**< RMS |S (m_i - b)| - g */
  double max_abs_after;           /**< largest |residual| after */
  const char* covariance_source;  /**< how the covariance was scaled */
  const char* solver_status;      /**< how the solver stopped */
  const char* initialisation;     /**< "ellipsoid" or "sphere" */
  size_t still_intervals;         /**< from a recording: accepted still intervals; else 0 */
} imucal_multi_position_info;

/** Multi-position calibration from at least 9 still pose means.
 *  @param means 3 * n doubles, raw units, pose after pose
 *  @param u_a NULL (pose noise unknown), or 3 * n type-A uncertainties of the means (known noise)
 *  @param counts NULL (equal counts), or n sample counts (> 0): without u_a the pose noise is
 *         s^2 / n_i with s common; with u_a they are used only for poses whose u_a is zero
 *  @param n number of poses
 *  @param options NULL for the defaults
 *  @param out receives a new result handle
 *  @return IMUCAL_OK, IMUCAL_ERR_DEGENERATE (too few poses or directions),
 * IMUCAL_ERR_NOT_CONVERGED, ... */
IMUCAL_C_API imucal_status imucal_multi_position_calibrate(
    const double* means, const double* u_a, const size_t* counts, size_t n,
    const imucal_multi_position_options* options, imucal_multi_position** out);
/** Multi-position calibration of a recording from every still interval it holds.
 *  @param recording the samples
 *  @param options NULL for the defaults
 *  @param still NULL for the default still detection
 *  @param out receives a new result handle
 *  @return IMUCAL_OK or the error of the detection or the fit */
IMUCAL_C_API imucal_status imucal_multi_position_run(const imucal_recording_view* recording,
                                                     const imucal_multi_position_options* options,
                                                     const imucal_still_options* still,
                                                     imucal_multi_position** out);
/** Releases a result; NULL is accepted. @param result the handle */
IMUCAL_C_API void imucal_multi_position_destroy(imucal_multi_position* result);
/** The calibration (new handle). @param result the handle @param out receives it
 *  @return IMUCAL_OK or an error status */
IMUCAL_C_API imucal_status imucal_multi_position_calibration(const imucal_multi_position* result,
                                                             imucal_calibration** out);
/** Figures of the result. @param result the handle @param out struct_size set by the caller
 *  @return IMUCAL_OK or an error status */
IMUCAL_C_API imucal_status imucal_multi_position_get_info(const imucal_multi_position* result,
                                                          imucal_multi_position_info* out);
/** Number of warnings. @param result the handle @param count receives it
 *  @return IMUCAL_OK or an error status */
IMUCAL_C_API imucal_status imucal_multi_position_warning_count(const imucal_multi_position* result,
                                                               size_t* count);
/** Warning `index`, owned by the handle.
 *  @param result the handle @param index 0 .. count - 1 @param text receives the string
 *  @return IMUCAL_OK, IMUCAL_ERR_OUT_OF_RANGE, or an error status */
IMUCAL_C_API imucal_status imucal_multi_position_warning(const imucal_multi_position* result,
                                                         size_t index, const char** text);

/* ------------------------------------------------------------ ellipsoid method */

/** Options of the ellipsoid fit (imucal::EllipsoidFitOptions; ellipsoid.hpp). Initialise
 *  with imucal_ellipsoid_options_init(), imucal_ellipsoid_options_magneto() or
 *  imucal_ellipsoid_options_calibrate3(). */
typedef struct imucal_ellipsoid_options {
  size_t struct_size;        /**< sizeof(imucal_ellipsoid_options) */
  double target;             /**< calibrated magnitude; 0 = mean |h| of all points (Magneto) */
  double reject_sigma;       /**< outlier rejection k (Magneto); 0 = off */
  double coplanar_tolerance; /**< nearly coplanar points are degenerate (1e-3) */
  double min_cell_fraction;  /**< coverage warning below this (0.3) */
  double min_scatter_ratio;  /**< coverage warning below this (0.25) */
  double min_determinacy;    /**< warning below this (0.01) */
  double not_ellipsoid_rms;  /**< see EllipsoidFitOptions (0.1) */
} imucal_ellipsoid_options;

/** Fills the defaults (target = mean |h|, no rejection) and struct_size.
 *  @param options the struct (NULL is ignored) */
IMUCAL_C_API void imucal_ellipsoid_options_init(imucal_ellipsoid_options* options);
/** Magneto 1.4's settings: target = mean |h|, rejection at reject_sigma.
 *  @param options the struct (NULL is ignored) @param reject_sigma Magneto's k (2 suggested) */
IMUCAL_C_API void imucal_ellipsoid_options_magneto(imucal_ellipsoid_options* options,
                                                   double reject_sigma);
/** calibrate3.py's settings: target = field, no rejection.
 *  @param options the struct (NULL is ignored) @param field the normalisation (1000) */
IMUCAL_C_API void imucal_ellipsoid_options_calibrate3(imucal_ellipsoid_options* options,
                                                      double field);

/** Coverage of a set of directions (imucal::SphereCoverage). */
typedef struct imucal_sphere_coverage {
  size_t struct_size;            /**< sizeof(imucal_sphere_coverage), set by the caller */
  size_t directions;             /**< non-zero finite vectors counted */
  size_t cells_hit;              /**< cells of the equal-area grid visited */
  size_t cells_total;            /**< cells of the grid */
  double cell_fraction;          /**< cells_hit / cells_total */
  double scatter_eigenvalues[3]; /**< eigenvalues of the direction scatter, ascending */
  double scatter_ratio;          /**< smallest / largest eigenvalue */
} imucal_sphere_coverage;

/** Coverage of the directions of n vectors (zero and non-finite ones are skipped).
 *  @param xyz 3 * n doubles @param n number of vectors (0 gives all-zero figures)
 *  @param out struct_size set by the caller @return IMUCAL_OK or an error status */
IMUCAL_C_API imucal_status imucal_sphere_coverage_compute(const double* xyz, size_t n,
                                                          imucal_sphere_coverage* out);

/** An ellipsoid fit result. Opaque. */
typedef struct imucal_ellipsoid imucal_ellipsoid;

/** Figures of an ellipsoid fit. */
typedef struct imucal_ellipsoid_info {
  size_t struct_size;       /**< sizeof(imucal_ellipsoid_info), set by the caller */
  double coefficients[10];  /**< quadric (a, b, c, f, g, h, p, q, r, d), normalised */
  double center[3];         /**< centre b (hard iron / bias; Magneto's B) */
  double shape[9];          /**< shape matrix, row-major */
  double a_inv[9];          /**< A^-1 (soft iron; Magneto's Ainv), row-major */
  double radii[3];          /**< semi-axes, ascending */
  double axes[9];           /**< unit axis directions as columns, row-major */
  double constraint_margin; /**< (4J - I^2) / I^2 */
  double determinacy;       /**< how well the points determine the quadric */
  double target;            /**< calibrated magnitude */
  double mean_magnitude;    /**< mean |h| of all points */
  double sigma_magnitude;   /**< population std of |h| */
  size_t used;              /**< points used */
  size_t rejected_count;    /**< points rejected as outliers */
  double rms_before;        /**< RMS |h| - mean |h| */
  double rms_after;         /**< RMS |A^-1 (h - b)| - target */
  double max_abs_after;     /**< largest |residual| after */
  imucal_sphere_coverage
      coverage;      /**< coverage of the calibrated directions (its struct_size is set) */
  int poor_coverage; /**< a coverage figure is below its threshold */
} imucal_ellipsoid_info;

/** Ellipsoid fit (Li & Griffiths 2004) of n readings that should share one magnitude: an
 *  accelerometer turned slowly, or a magnetometer waved around (save the result with
 *  IMUCAL_TRIAD_MAGNETOMETER).
 *  @param points 3 * n doubles, raw units @param n number of points (>= 10)
 *  @param options NULL for the defaults
 *  @param out receives a new result handle
 *  @return IMUCAL_OK, IMUCAL_ERR_INVALID_ARGUMENT (non-finite point, bad option),
 *          IMUCAL_ERR_DEGENERATE (too few, coplanar, not an ellipsoid) */
IMUCAL_C_API imucal_status imucal_ellipsoid_fit(const double* points, size_t n,
                                                const imucal_ellipsoid_options* options,
                                                imucal_ellipsoid** out);
/** Releases a result; NULL is accepted. @param result the handle */
IMUCAL_C_API void imucal_ellipsoid_destroy(imucal_ellipsoid* result);
/** The calibration calibrated = A^-1 (h - b) (new handle).
 *  @param result the handle @param out receives it @return IMUCAL_OK or an error status */
IMUCAL_C_API imucal_status imucal_ellipsoid_calibration(const imucal_ellipsoid* result,
                                                        imucal_calibration** out);
/** Figures of the fit. @param result the handle @param out struct_size set by the caller
 *  @return IMUCAL_OK or an error status */
IMUCAL_C_API imucal_status imucal_ellipsoid_get_info(const imucal_ellipsoid* result,
                                                     imucal_ellipsoid_info* out);
/** Input index of rejected point `index` (ascending).
 *  @param result the handle @param index 0 .. rejected_count - 1 @param point receives it
 *  @return IMUCAL_OK, IMUCAL_ERR_OUT_OF_RANGE, or an error status */
IMUCAL_C_API imucal_status imucal_ellipsoid_rejected(const imucal_ellipsoid* result, size_t index,
                                                     size_t* point);
/** Number of warnings. @param result the handle @param count receives it
 *  @return IMUCAL_OK or an error status */
IMUCAL_C_API imucal_status imucal_ellipsoid_warning_count(const imucal_ellipsoid* result,
                                                          size_t* count);
/** Warning `index`, owned by the handle.
 *  @param result the handle @param index 0 .. count - 1 @param text receives the string
 *  @return IMUCAL_OK, IMUCAL_ERR_OUT_OF_RANGE, or an error status */
IMUCAL_C_API imucal_status imucal_ellipsoid_warning(const imucal_ellipsoid* result, size_t index,
                                                    const char** text);

/* -------------------------------------------------- canonical poses, correction */

/** The six poses with a sensor axis straight up (values of imucal::CanonicalPose). */
typedef enum imucal_canonical_pose {
  IMUCAL_POSE_POS_X = 0, /**< +X up */
  IMUCAL_POSE_NEG_X = 1, /**< -X up */
  IMUCAL_POSE_POS_Y = 2, /**< +Y up */
  IMUCAL_POSE_NEG_Y = 3, /**< -Y up */
  IMUCAL_POSE_POS_Z = 4, /**< +Z up (flat, face up) */
  IMUCAL_POSE_NEG_Z = 5  /**< -Z up (flat, face down) */
} imucal_canonical_pose;

/** Static name of a pose ("+X up", ...; "?" for a value outside the enumeration).
 *  @param pose the pose @return a static string, never NULL */
IMUCAL_C_API const char* imucal_canonical_pose_name(imucal_canonical_pose pose);
/** Unit up direction of a canonical pose.
 *  @param pose the pose @param up receives the vector
 *  @return IMUCAL_OK, IMUCAL_ERR_OUT_OF_RANGE for an unknown pose, IMUCAL_ERR_NULL_POINTER */
IMUCAL_C_API imucal_status imucal_canonical_up(imucal_canonical_pose pose, double up[3]);

/** The rotation bringing a measured up direction onto a required one (imucal::PoseCorrection:
 *  turning the up *vector* by angle_rad about axis, right-handed, moves it onto the required
 *  direction; turn the sensor body about body_axis = -axis). */
typedef struct imucal_pose_correction {
  size_t struct_size;     /**< sizeof(imucal_pose_correction), set by the caller */
  double angle_rad;       /**< angle between the directions, [0, pi] */
  double axis[3];         /**< unit rotation axis, sensor frame (zero when aligned) */
  double body_axis[3];    /**< -axis: the sensor axis to turn about, right-handed */
  int dominant_axis;      /**< 0 = x, 1 = y, 2 = z of the largest |axis| component; -1 aligned */
  int dominant_sign;      /**< +1 / -1; 0 aligned */
  const char* axis_words; /**< "tilt about -y", ...; static string */
  const char* body_words; /**< "turn the sensor about its +y axis (right-hand rule)"; static */
} imucal_pose_correction;

/** The correction from a measured to a required up direction.
 *  @param measured_up e.g. a still accelerometer mean, any length
 *  @param required_up the required direction, any length
 *  @param out struct_size set by the caller
 *  @return IMUCAL_OK or IMUCAL_ERR_INVALID_ARGUMENT for a zero or non-finite vector */
IMUCAL_C_API imucal_status imucal_pose_correction_compute(const double measured_up[3],
                                                          const double required_up[3],
                                                          imucal_pose_correction* out);

/* ---------------------------------------------------------------- pose monitor */

/** Options of a pose monitor (imucal::PoseMonitorOptions; pose_monitor.hpp). Initialise
 *  with imucal_pose_monitor_options_init(). */
typedef struct imucal_pose_monitor_options {
  size_t struct_size;          /**< sizeof(imucal_pose_monitor_options) */
  double window_s;             /**< sliding window, seconds (1) */
  double sample_rate_hz;       /**< > 0: fixed rate, timestamps ignored; 0: from timestamps (0) */
  double max_sample_rate_hz;   /**< timestamp mode: sizes the ring buffer (1000) */
  double still_accel_variance; /**< still threshold, summed accelerometer variance (3e-4 g^2) */
  double still_gyro_variance;  /**< still threshold, summed gyroscope variance (3 dps^2) */
  double still_max_gyro_rate;  /**< largest |mean gyro| that is still; 0 = off */
  int use_gyro;                /**< non-zero: the gyroscope must be still too (1) */
  double required_up[3];       /**< required up direction, sensor frame (0, 0, 1) */
  double tolerance_rad;        /**< largest accepted angle to required_up (5 deg) */
  const imucal_calibration* accel_calibration; /**< NULL or applied to raw accelerometer (copied) */
  const imucal_calibration* gyro_calibration;  /**< NULL or applied to raw gyroscope (copied) */
  double expected_magnitude;                   /**< still magnitude after calibration (1) */
  double spike_sigma;                          /**< spike test in window sigmas; 0 = off (6) */
  double accel_full_scale;                     /**< raw |accel| counted as saturated; 0 = off */
  double gyro_full_scale;                      /**< raw |gyro| counted as saturated; 0 = off */
} imucal_pose_monitor_options;

/** Fills the defaults and struct_size. @param options the struct (NULL is ignored) */
IMUCAL_C_API void imucal_pose_monitor_options_init(imucal_pose_monitor_options* options);
/** Scales the unit-dependent defaults (still thresholds, expected magnitude) to other units.
 *  @param options an initialised struct
 *  @param accel_units_per_g accelerometer units per g (9.80665 for m/s^2)
 *  @param gyro_units_per_dps gyroscope units per deg/s (pi/180 for rad/s)
 *  @return IMUCAL_OK or IMUCAL_ERR_INVALID_ARGUMENT for a factor not finite and > 0 */
IMUCAL_C_API imucal_status imucal_pose_monitor_options_set_units(
    imucal_pose_monitor_options* options, double accel_units_per_g, double gyro_units_per_dps);

/** A sliding-window pose monitor of one sensor. Opaque; one thread at a time. */
typedef struct imucal_pose_monitor imucal_pose_monitor;

/** The state of a pose monitor after a push (imucal::PoseFeedback with its derived values).
 *  Derived geometry is NaN when `valid` is 0. */
typedef struct imucal_pose_feedback {
  size_t struct_size;        /**< sizeof(imucal_pose_feedback), set by the caller */
  double t_s;                /**< timestamp of the newest sample */
  size_t window_samples;     /**< samples in the window */
  int window_full;           /**< the window spans window_s */
  double sample_rate_hz;     /**< fixed or estimated rate (0 while unknown) */
  int still;                 /**< full window below the still thresholds */
  double still_duration_s;   /**< how long still, seconds */
  double accel_mean[3];      /**< window mean of the accelerometer (points up when still) */
  double accel_variance;     /**< summed per-axis variance */
  int has_gyro;              /**< gyroscope figures are filled */
  double gyro_mean[3];       /**< window mean of the gyroscope */
  double gyro_variance;      /**< summed per-axis variance of the gyroscope */
  size_t spikes;             /**< spike samples in the window */
  size_t saturated;          /**< saturated samples in the window */
  uint64_t rejected_samples; /**< non-finite samples rejected since creation or reset */
  int last_rejected;         /**< the last push was rejected */
  double required_up[3];     /**< the required up direction (unit) */
  double tolerance_rad;      /**< the tolerance */
  int valid;                 /**< there is a direction: window not empty, mean finite, non-zero */
  double up[3];              /**< unit up direction (normalised window mean) */
  double magnitude;          /**< |accel_mean| */
  double magnitude_error;    /**< |accel_mean| - expected magnitude */
  int nearest_pose;          /**< ::imucal_canonical_pose nearest to up */
  double nearest_pose_angle_rad;     /**< angle from up to that pose */
  double angle_rad;                  /**< angle between up and required_up */
  int within_tolerance;              /**< angle_rad <= tolerance_rad */
  int abnormal;                      /**< spikes or saturated samples in the window */
  int placed_ok;                     /**< still, not abnormal, within tolerance */
  double axis_to_vertical_rad[3];    /**< angle of +x, +y, +z to the upward vertical */
  imucal_pose_correction correction; /**< the rotation onto required_up (its struct_size is set) */
} imucal_pose_feedback;

/** Creates a pose monitor (allocates its ring buffer once; pushes never allocate).
 *  @param options NULL for the defaults
 *  @param out receives a new handle
 *  @return IMUCAL_OK or IMUCAL_ERR_INVALID_ARGUMENT naming the option */
IMUCAL_C_API imucal_status imucal_pose_monitor_create(const imucal_pose_monitor_options* options,
                                                      imucal_pose_monitor** out);
/** Releases a monitor; NULL is accepted. @param monitor the handle */
IMUCAL_C_API void imucal_pose_monitor_destroy(imucal_pose_monitor* monitor);
/** Adds one sample (raw units; the calibrations are applied here). O(1).
 *  @param monitor the handle
 *  @param t_s timestamp, seconds (ignored in fixed-rate mode)
 *  @param accel raw accelerometer reading
 *  @param gyro NULL, or raw gyroscope reading
 *  @param feedback NULL, or receives the feedback after this sample
 *  @return IMUCAL_OK; IMUCAL_ERR_INVALID_ARGUMENT for a non-finite sample, which the monitor
 *          rejects and counts (rejected_samples) while the window stays as it was */
IMUCAL_C_API imucal_status imucal_pose_monitor_push(imucal_pose_monitor* monitor, double t_s,
                                                    const double accel[3], const double gyro[3],
                                                    imucal_pose_feedback* feedback);
/** Adds n samples (as n pushes; non-finite samples are rejected and counted, without error).
 *  @param monitor the handle
 *  @param t_s n timestamps (may be NULL in fixed-rate mode)
 *  @param accel 3 * n values
 *  @param gyro NULL, or 3 * n values
 *  @param n number of samples
 *  @param feedback NULL, or receives the feedback after the last sample
 *  @return IMUCAL_OK or an error status */
IMUCAL_C_API imucal_status imucal_pose_monitor_push_batch(imucal_pose_monitor* monitor,
                                                          const double* t_s, const double* accel,
                                                          const double* gyro, size_t n,
                                                          imucal_pose_feedback* feedback);
/** The feedback after the last push.
 *  @param monitor the handle @param feedback struct_size set by the caller
 *  @return IMUCAL_OK or an error status */
IMUCAL_C_API imucal_status imucal_pose_monitor_feedback(const imucal_pose_monitor* monitor,
                                                        imucal_pose_feedback* feedback);
/** Empties the window and the counters. @param monitor the handle
 *  @return IMUCAL_OK or IMUCAL_ERR_NULL_POINTER */
IMUCAL_C_API imucal_status imucal_pose_monitor_reset(imucal_pose_monitor* monitor);
/** Capacity of the ring buffer. @param monitor the handle @param capacity receives it
 *  @return IMUCAL_OK or IMUCAL_ERR_NULL_POINTER */
IMUCAL_C_API imucal_status imucal_pose_monitor_capacity(const imucal_pose_monitor* monitor,
                                                        size_t* capacity);

/* ------------------------------------------------------------- placement check */

/** A placement model with its check and the last report. Opaque. Strings it returns are
 *  owned by it: model strings until destroy, report strings until the next
 *  imucal_placement_check() or destroy. */
typedef struct imucal_placement imucal_placement;

/** Options of a placement check. Initialise with imucal_placement_options_init(). */
typedef struct imucal_placement_options {
  size_t struct_size;        /**< sizeof(imucal_placement_options) */
  int allow_unknown_sensors; /**< non-zero: a reading of an unknown sensor does not fail (0) */
} imucal_placement_options;

/** Fills the defaults and struct_size. @param options the struct (NULL is ignored) */
IMUCAL_C_API void imucal_placement_options_init(imucal_placement_options* options);
/** Loads a placement model file (imucal-placement JSON, see placement.hpp).
 *  @param path the file @param options NULL for the defaults @param out receives a new handle
 *  @return IMUCAL_OK, IMUCAL_ERR_IO, IMUCAL_ERR_PARSE ("file:line:column: json.path: reason"),
 *          IMUCAL_ERR_UNSUPPORTED (newer version) */
IMUCAL_C_API imucal_status imucal_placement_load(const char* path,
                                                 const imucal_placement_options* options,
                                                 imucal_placement** out);
/** Parses a placement model from text.
 *  @param json the JSON text (NUL-terminated)
 *  @param source_name name used in error messages (NULL = "<string>")
 *  @param options NULL for the defaults @param out receives a new handle
 *  @return as imucal_placement_load() */
IMUCAL_C_API imucal_status imucal_placement_parse(const char* json, const char* source_name,
                                                  const imucal_placement_options* options,
                                                  imucal_placement** out);
/** Releases a placement handle; NULL is accepted. @param placement the handle */
IMUCAL_C_API void imucal_placement_destroy(imucal_placement* placement);
/** Number of sensors and joints of the model.
 *  @param placement the handle @param sensors receives the sensor count (may be NULL)
 *  @param joints receives the joint count (may be NULL) @return IMUCAL_OK or an error */
IMUCAL_C_API imucal_status imucal_placement_model_size(const imucal_placement* placement,
                                                       size_t* sensors, size_t* joints);
/** Name of model sensor `index` (model order; owned by the handle, valid until destroy).
 *  @param placement the handle @param index 0 .. sensors - 1 @param name receives it
 *  @return IMUCAL_OK, IMUCAL_ERR_OUT_OF_RANGE, or an error status */
IMUCAL_C_API imucal_status imucal_placement_sensor_name(const imucal_placement* placement,
                                                        size_t index, const char** name);
/** Name of model joint `index` (owned by the handle, valid until destroy).
 *  @param placement the handle @param index 0 .. joints - 1 @param name receives it
 *  @return IMUCAL_OK, IMUCAL_ERR_OUT_OF_RANGE, or an error status */
IMUCAL_C_API imucal_status imucal_placement_joint_name(const imucal_placement* placement,
                                                       size_t index, const char** name);
/** Sets (or replaces) the reading of a sensor by name; unknown names are kept and reported.
 *  @param placement the handle @param sensor the sensor name (copied)
 *  @param accel_mean still accelerometer mean, sensor frame, any units
 *  @param still non-zero when the sensor is still
 *  @return IMUCAL_OK or an error status (non-finite readings are reported by the check) */
IMUCAL_C_API imucal_status imucal_placement_set_reading(imucal_placement* placement,
                                                        const char* sensor,
                                                        const double accel_mean[3], int still);
/** Sets the reading of a sensor from its pose monitor's current feedback (its window mean,
 *  still when still and no abnormal sample).
 *  @param placement the handle @param sensor the sensor name @param monitor the monitor
 *  @return IMUCAL_OK or an error status */
IMUCAL_C_API imucal_status imucal_placement_set_monitor(imucal_placement* placement,
                                                        const char* sensor,
                                                        const imucal_pose_monitor* monitor);
/** Forgets all readings. @param placement the handle @return IMUCAL_OK or an error status */
IMUCAL_C_API imucal_status imucal_placement_clear_readings(imucal_placement* placement);

/** Which list of sensor names of a report. */
typedef enum imucal_placement_list {
  IMUCAL_PLACEMENT_UNKNOWN = 0, /**< readings whose name is not in the model (sorted) */
  IMUCAL_PLACEMENT_MISSING = 1, /**< model sensors without a reading */
  IMUCAL_PLACEMENT_MOVING = 2,  /**< model sensors that are not still */
  IMUCAL_PLACEMENT_INVALID = 3  /**< model sensors with a zero or non-finite reading */
} imucal_placement_list;

/** Sensor verdicts (values of imucal::SensorPlacementStatus). */
typedef enum imucal_sensor_status {
  IMUCAL_SENSOR_OK = 0,               /**< still and within tolerance */
  IMUCAL_SENSOR_OUT_OF_TOLERANCE = 1, /**< still but too far from the required up */
  IMUCAL_SENSOR_MOVING = 2,           /**< not still */
  IMUCAL_SENSOR_MISSING = 3,          /**< no reading */
  IMUCAL_SENSOR_INVALID_READING = 4   /**< zero or non-finite reading */
} imucal_sensor_status;

/** Joint verdicts (values of imucal::JointPlacementStatus). */
typedef enum imucal_joint_status {
  IMUCAL_JOINT_OK = 0,               /**< within tolerance */
  IMUCAL_JOINT_OUT_OF_TOLERANCE = 1, /**< inclination off by more than the tolerance */
  IMUCAL_JOINT_NOT_CHECKED = 2       /**< a sensor is missing, moving or invalid */
} imucal_joint_status;

/** Overall figures of the last report. */
typedef struct imucal_placement_summary {
  size_t struct_size;   /**< sizeof(imucal_placement_summary), set by the caller */
  int pass;             /**< every sensor and joint ok, no unknown sensor (unless allowed) */
  size_t sensor_count;  /**< sensor results */
  size_t joint_count;   /**< joint results */
  size_t list_count[4]; /**< lengths of the lists, indexed by ::imucal_placement_list */
  const char* text;     /**< multi-line summary (PASS/FAIL, one line per sensor and joint) */
} imucal_placement_summary;

/** The result for one sensor. Strings valid until the next check or destroy. */
typedef struct imucal_sensor_placement {
  size_t struct_size;                /**< sizeof(imucal_sensor_placement), set by the caller */
  const char* name;                  /**< the sensor */
  int status;                        /**< an ::imucal_sensor_status */
  int pass;                          /**< status == IMUCAL_SENSOR_OK */
  double measured_up[3];             /**< measured unit up; NaN when missing or invalid */
  double required_up[3];             /**< from the model */
  double error_rad;                  /**< angle to required up; NaN when missing or invalid */
  double tolerance_rad;              /**< from the model */
  int nearest_pose;                  /**< ::imucal_canonical_pose nearest to measured_up */
  imucal_pose_correction correction; /**< rotation onto required_up (its struct_size is set) */
  const char* message;               /**< one line for display */
} imucal_sensor_placement;

/** The result for one joint. Strings valid until the next check or destroy. */
typedef struct imucal_joint_placement {
  size_t struct_size;     /**< sizeof(imucal_joint_placement), set by the caller */
  const char* name;       /**< the joint */
  const char* sensor_a;   /**< its first sensor */
  const char* sensor_b;   /**< its second sensor */
  int status;             /**< an ::imucal_joint_status */
  int pass;               /**< status == IMUCAL_JOINT_OK */
  double inclination_rad; /**< measured relative inclination; NaN when not measured */
  double expected_rad;    /**< from the model */
  double error_rad;       /**< measured - expected; NaN when not measured */
  double tolerance_rad;   /**< from the model */
  const char* message;    /**< one line for display */
} imucal_joint_placement;

/** Checks the current readings against the model and keeps the report in the handle.
 *  @param placement the handle @param pass receives the verdict (may be NULL)
 *  @return IMUCAL_OK or an error status (a failing check is not an error) */
IMUCAL_C_API imucal_status imucal_placement_check(imucal_placement* placement, int* pass);
/** Overall figures of the last report (IMUCAL_ERR_OUT_OF_RANGE before the first check).
 *  @param placement the handle @param out struct_size set by the caller
 *  @return IMUCAL_OK or an error status */
IMUCAL_C_API imucal_status imucal_placement_report_summary(const imucal_placement* placement,
                                                           imucal_placement_summary* out);
/** Sensor result `index` (model order) of the last report.
 *  @param placement the handle @param index 0 .. sensor_count - 1
 *  @param out struct_size set by the caller @return IMUCAL_OK, IMUCAL_ERR_OUT_OF_RANGE, ... */
IMUCAL_C_API imucal_status imucal_placement_report_sensor(const imucal_placement* placement,
                                                          size_t index,
                                                          imucal_sensor_placement* out);
/** Joint result `index` (model order) of the last report.
 *  @param placement the handle @param index 0 .. joint_count - 1
 *  @param out struct_size set by the caller @return IMUCAL_OK, IMUCAL_ERR_OUT_OF_RANGE, ... */
IMUCAL_C_API imucal_status imucal_placement_report_joint(const imucal_placement* placement,
                                                         size_t index, imucal_joint_placement* out);
/** Entry `index` of a name list of the last report.
 *  @param placement the handle @param list an ::imucal_placement_list
 *  @param index 0 .. list_count[list] - 1 @param name receives the name (owned by the handle)
 *  @return IMUCAL_OK, IMUCAL_ERR_OUT_OF_RANGE, or an error status */
IMUCAL_C_API imucal_status imucal_placement_report_list(const imucal_placement* placement,
                                                        imucal_placement_list list, size_t index,
                                                        const char** name);

/* -------------------------------------------------------- calibration session */

/** The procedure of a guided calibration session (values of imucal::SessionMethod). */
typedef enum imucal_session_method {
  IMUCAL_SESSION_GRAM_SCHMIDT = 0,   /**< +x, +y, +Z up on a levelled table (3 poses) */
  IMUCAL_SESSION_SIX_POSITION = 1,   /**< +x, -x, +y, -y, +z, -Z up (6 poses) */
  IMUCAL_SESSION_MULTI_POSITION = 2, /**< N >= 9 distinct still directions */
  IMUCAL_SESSION_FERRARIS = 3        /**< the six poses, then a turn about each axis (needs gyro) */
} imucal_session_method;

/** Options of a calibration session (imucal::SessionOptions; session.hpp). Initialise with
 *  imucal_session_options_init(). */
typedef struct imucal_session_options {
  size_t struct_size;  /**< sizeof(imucal_session_options) */
  int method;          /**< an ::imucal_session_method (six-position) */
  double still_time_s; /**< time a pose must be held still to be captured (5) */
  double
      tolerance_rad; /**< gram-schmidt / six-position: largest angle to the pose's axis (10 deg) */
  double min_separation_rad; /**< multi-position: smallest angle to every captured direction (30
                                deg) */
  size_t poses;              /**< multi-position: poses to capture (12) */
  int any_order;   /**< non-zero: capture any missing pose, else only the announced one (1) */
  double settle_s; /**< still this long before a pose is rejected (2) */
  double repeat_rejection_s; /**< repeat a persisting rejection at most this often; 0 = once (5) */
  double max_drift_rad;      /**< largest drift of the up direction during a capture (3 deg) */
  size_t event_capacity;     /**< capacity of the event queue, >= 16 (256) */
  const imucal_pose_monitor_options* monitor; /**< NULL, or the still detection (copied; its
                                                   required_up and tolerance are not used) */
  double gravity;              /**< magnitude of calibrated output at rest, every method (1) */
  double input_gravity;        /**< gravity in raw units, every method; 0 = same as gravity */
  int has_gram_schmidt_bias;   /**< non-zero: gram_schmidt_bias is used, else the 3-pose rule */
  double gram_schmidt_bias[3]; /**< gram-schmidt: the bias, raw units */
} imucal_session_options;

/** Fills the defaults and struct_size. @param options the struct (NULL is ignored) */
IMUCAL_C_API void imucal_session_options_init(imucal_session_options* options);

/** A guided calibration session of one sensor. Opaque; one thread at a time. */
typedef struct imucal_session imucal_session;

/** One event of a session (imucal::SessionEvent), read with imucal_session_poll(). Plain
 *  data: it owns its message. */
typedef struct imucal_session_event {
  size_t struct_size; /**< sizeof(imucal_session_event), set by the caller */
  int kind;   /**< 0 state changed, 1 pose wanted, 2 progress, 3 captured, 4 rejected, 5 done, 6
                 failed */
  double t_s; /**< time of the sample that caused it */
  int state;  /**< state after the event: 0 waiting, 1 capturing, 2 done, 3 failed, 4 cancelled */
  int pose;   /**< pose index (method order) the event is about; -1 none */
  int has_wanted;      /**< `wanted` holds a canonical pose */
  int wanted;          /**< ::imucal_canonical_pose wanted */
  int has_actual;      /**< `actual` holds a canonical pose */
  int actual;          /**< ::imucal_canonical_pose the sensor is in */
  double up[3];        /**< measured unit up direction; zero when unknown */
  double angle_rad;    /**< the angle the event reports (see session.hpp) */
  double progress_pct; /**< progress of the current capture, percent */
  double overall_pct;  /**< progress of the session, percent */
  int captured_count;  /**< poses captured */
  int required_count;  /**< poses the method needs */
  int reason; /**< rejected: 1 moved, 2 wrong pose, 3 already captured, 4 too far, 5 not still,
                   6 turn rejected (ferraris) */
  double residual_rms; /**< done: RMS residual of the pose means, calibrated units */
  double residual_max; /**< done: largest |residual| */
  char message[200];   /**< a sentence for display, zero-terminated */
} imucal_session_event;

/** The state of a session. */
typedef struct imucal_session_status {
  size_t struct_size;      /**< sizeof(imucal_session_status), set by the caller */
  int state;               /**< 0 waiting, 1 capturing, 2 done, 3 failed, 4 cancelled */
  int required_count;      /**< poses the method needs */
  int captured_count;      /**< poses captured */
  int has_wanted;          /**< `wanted` holds the canonical pose wanted next */
  int wanted;              /**< ::imucal_canonical_pose wanted next */
  size_t pending_events;   /**< events waiting in the queue */
  uint64_t dropped_events; /**< events dropped because the queue was full */
  const char* missing;     /**< the missing poses in words; owned by the handle, valid until
                                the next call on it */
  const char* error;       /**< state failed: why; owned by the handle, as `missing` */
} imucal_session_status;

/** Creates a session (allocates its monitor, queue and captures).
 *  @param options NULL for the defaults @param out receives a new handle
 *  @return IMUCAL_OK or IMUCAL_ERR_INVALID_ARGUMENT naming the option */
IMUCAL_C_API imucal_status imucal_session_create(const imucal_session_options* options,
                                                 imucal_session** out);

/** The turns of a Ferraris session (IMUCAL_SESSION_FERRARIS). Initialise with
 *  imucal_session_turn_options_init(). (A separate struct: imucal_session_options is filled by
 *  its init function, so it cannot grow without overrunning a caller's older, smaller struct.) */
typedef struct imucal_session_turn_options {
  size_t struct_size;          /**< sizeof(imucal_session_turn_options) */
  double rotation_angle_rad;   /**< signed angle of each turn, right-handed (2 pi) */
  double gyro_units_per_dps;   /**< nominal raw gyroscope units per deg/s for the live angle
                                    checks; 0 = unknown: the turns are then compared with each
                                    other at the end (0) */
  int gyro_output_unit;        /**< an ::imucal_gyro_unit, rad/s or deg/s (rad/s) */
  int allow_reversed_rotation; /**< non-zero accepts a turn made the other way (0) */
} imucal_session_turn_options;

/** Fills the defaults and struct_size. @param options the struct (NULL is ignored) */
IMUCAL_C_API void imucal_session_turn_options_init(imucal_session_turn_options* options);

/** As imucal_session_create(), with the turn options of a Ferraris session.
 *  @param options NULL for the defaults @param turns NULL for the defaults
 *  @param out receives the session
 *  @return IMUCAL_OK, IMUCAL_ERR_INVALID_ARGUMENT naming the option, ... */
IMUCAL_C_API imucal_status
imucal_session_create_with_turns(const imucal_session_options* options,
                                 const imucal_session_turn_options* turns, imucal_session** out);
/** Releases a session; NULL is accepted. @param session the handle */
IMUCAL_C_API void imucal_session_destroy(imucal_session* session);
/** Feeds one sample (raw units).
 *  @param session the handle @param t_s time, seconds @param accel raw accelerometer
 *  @param gyro NULL or raw gyroscope @param state NULL, or receives the state after the sample
 *  @return IMUCAL_OK; IMUCAL_ERR_INVALID_ARGUMENT for a non-finite sample (ignored) */
IMUCAL_C_API imucal_status imucal_session_push(imucal_session* session, double t_s,
                                               const double accel[3], const double gyro[3],
                                               int* state);
/** Takes the next event from the queue.
 *  @param session the handle @param event struct_size set by the caller; written when there is one
 *  @param has_event receives 1 when an event was written, 0 when the queue is empty
 *  @return IMUCAL_OK or an error status */
IMUCAL_C_API imucal_status imucal_session_poll(imucal_session* session, imucal_session_event* event,
                                               int* has_event);
/** Captures the pose the sensor is still in now (see CalibrationSession::capture_now()).
 *  @param session the handle
 *  @return IMUCAL_OK, IMUCAL_ERR_DEGENERATE with the reason, IMUCAL_ERR_INVALID_ARGUMENT after done
 */
IMUCAL_C_API imucal_status imucal_session_capture_now(imucal_session* session);
/** Discards pose k so that it is captured again (reopens a done or failed session).
 *  @param session the handle @param pose the pose index
 *  @return IMUCAL_OK, IMUCAL_ERR_OUT_OF_RANGE, IMUCAL_ERR_INVALID_ARGUMENT after cancel */
IMUCAL_C_API imucal_status imucal_session_redo(imucal_session* session, int pose);
/** Ends the session (state cancelled). @param session the handle @return IMUCAL_OK or an error */
IMUCAL_C_API imucal_status imucal_session_cancel(imucal_session* session);
/** The state of the session. @param session the handle @param out struct_size set by the caller
 *  @return IMUCAL_OK or an error status */
IMUCAL_C_API imucal_status imucal_session_get_status(imucal_session* session,
                                                     imucal_session_status* out);
/** The session monitor's feedback after the last sample (for a live display).
 *  @param session the handle @param feedback struct_size set by the caller
 *  @return IMUCAL_OK or an error status */
IMUCAL_C_API imucal_status imucal_session_feedback(const imucal_session* session,
                                                   imucal_pose_feedback* feedback);
/** The calibration of a done session (new handle).
 *  @param session the handle @param out receives it
 *  @return IMUCAL_OK, or IMUCAL_ERR_OUT_OF_RANGE when the session is not done */
IMUCAL_C_API imucal_status imucal_session_calibration(const imucal_session* session,
                                                      imucal_calibration** out);
/** ferraris: the gyroscope's calibration of a done session (new handle: S and b) and its
 *  g-sensitivity; omega = S (raw - b - K_ga a), a the calibrated accelerometer.
 *  @param session the handle @param out receives the calibration
 *  @param g_sensitivity NULL, or receives K_ga (9 doubles, row-major, raw units per calibrated
 *         accelerometer unit)
 *  @return IMUCAL_OK, IMUCAL_ERR_OUT_OF_RANGE when the session is not a done Ferraris one */
IMUCAL_C_API imucal_status imucal_session_gyro_calibration(const imucal_session* session,
                                                           imucal_calibration** out,
                                                           double g_sensitivity[9]);

/* ------------------------------------------------------------- stream applier */

/* The calibrations of many sensors applied to live or recorded streams
 * (imucal::StreamApplier; stream_applier.hpp). A sensor's triads are named by ::imucal_triad.
 *
 * Formula and accuracy: for each (sensor, triad) the applier keeps S and c = S b (rounded
 * once) and computes y = S x - c; each component satisfies
 * |y_r - (S_T x - c_T)_r| <= IMUCAL_STREAM_KAPPA * u * M_r with u the unit roundoff of the
 * type (2^-53 for the _f64 functions, 2^-24 for _f32), S_T, c_T the coefficients in that type
 * and M_r = |S_r0 x0| + |S_r1 x1| + |S_r2 x2| + |c_r|. Against S (x - b) in exact arithmetic
 * add u |c_r| (f64) or u (sum_k |S_rk x_k| + |c_r|) (f32, from rounding S and c to float).
 * Every kernel (portable, AVX2), layout (one sample, AoS, SoA, strided, frames) and batch size
 * gives the same value for a sample (equal as numbers): every operation is rounded, no FMA.
 *
 * Threads: the apply functions may run on any number of threads at once, also while one
 * thread calls imucal_stream_applier_set_calibration() (each apply call uses the old or the new
 * calibration whole; every call that starts after set_calibration() returned uses the new one).
 * Destroy is not thread-safe.
 *
 * The apply functions: in == out (in place) is allowed, other overlap is not; n == 0 is
 * IMUCAL_ERR_INVALID_ARGUMENT; a sensor index >= the sensor count, or a triad the sensor has
 * no calibration for, is IMUCAL_ERR_OUT_OF_RANGE naming the index and leaves the output
 * untouched. They do not reject NaN or infinite data: a sample whose calibrated value is not
 * finite is counted (imucal_stream_applier_non_finite_count()) and, by the policy, kept or
 * replaced. On success they neither allocate nor take a lock. */

/** The accuracy factor kappa of the bound above (imucal::kStreamKappa). */
#define IMUCAL_STREAM_KAPPA 4.0

/** What the apply functions do with a sample whose calibrated value is not finite (values of
 *  imucal::NonFinitePolicy). */
typedef enum imucal_non_finite_policy {
  IMUCAL_NON_FINITE_PROPAGATE = 0, /**< keep the computed NaN / Inf; count the sample */
  IMUCAL_NON_FINITE_REPLACE = 1    /**< write `replacement` to all three components; count it */
} imucal_non_finite_policy;

/** The kernels a stream applier can use (values of imucal::SimdLevel). */
typedef enum imucal_simd_level {
  IMUCAL_SIMD_AUTOMATIC = 0, /**< the best this CPU supports (chosen at create) */
  IMUCAL_SIMD_PORTABLE = 1,  /**< plain loops; runs everywhere */
  IMUCAL_SIMD_AVX2 = 2,      /**< x86-64 AVX2 intrinsics */
  IMUCAL_SIMD_AVX512 = 3 /**< x86-64 AVX-512F for AoS, SoA and frames batches, AVX2 for the rest */
} imucal_simd_level;

/** Static name of a SIMD level ("automatic", "portable", "avx2", "avx512"; "?" for a value outside
 * the enumeration). @param level the level @return a static string, never NULL */
IMUCAL_C_API const char* imucal_simd_level_name(imucal_simd_level level);
/** Whether this build and CPU can run a level (automatic and portable always can).
 *  @param level the level @return 1 when imucal_stream_applier_create() accepts it, else 0 */
IMUCAL_C_API int imucal_simd_level_supported(imucal_simd_level level);
/** The level IMUCAL_SIMD_AUTOMATIC resolves to on this CPU.
 *  @return IMUCAL_SIMD_AVX512, else IMUCAL_SIMD_AVX2 when the CPU and build have it, else
 *          IMUCAL_SIMD_PORTABLE */
IMUCAL_C_API imucal_simd_level imucal_simd_level_best(void);

/** Options of a stream applier (imucal::StreamApplierOptions). Initialise with
 *  imucal_stream_applier_options_init(). */
typedef struct imucal_stream_applier_options {
  size_t struct_size;           /**< sizeof(imucal_stream_applier_options) */
  int non_finite;               /**< an ::imucal_non_finite_policy (propagate) */
  double replacement;           /**< written under IMUCAL_NON_FINITE_REPLACE, finite (0); rounded
                                     to float by the _f32 functions */
  int simd;                     /**< an ::imucal_simd_level (automatic) */
  size_t streaming_store_bytes; /**< out-of-place AoS, SoA and frames batches with at least this
                                     many output bytes use non-temporal stores; 0 = never;
                                     IMUCAL_STREAMING_STORES_AUTOMATIC (the default): chosen at
                                     create, a quarter of the L3 kept within 8-32 MiB with the
                                     AVX-512 kernels, never with the others
                                     (imucal::StreamApplierOptions) */
} imucal_stream_applier_options;

/** imucal_stream_applier_options::streaming_store_bytes: chosen at create (the default). */
#define IMUCAL_STREAMING_STORES_AUTOMATIC ((size_t)-1)

/** Fills the defaults and struct_size. @param options the struct (NULL is ignored) */
IMUCAL_C_API void imucal_stream_applier_options_init(imucal_stream_applier_options* options);

/** A stream applier: up to one calibration per triad for each of its sensors. Opaque. */
typedef struct imucal_stream_applier imucal_stream_applier;

/** Creates an applier with no calibrations (allocates once; nothing allocates afterwards).
 *  @param sensor_count number of sensors, > 0
 *  @param options NULL for the defaults
 *  @param out receives a new handle (caller owns it)
 *  @return IMUCAL_OK; IMUCAL_ERR_INVALID_ARGUMENT naming the option or sensor_count;
 *          IMUCAL_ERR_UNSUPPORTED when the kernel asked for cannot run here */
IMUCAL_C_API imucal_status imucal_stream_applier_create(
    size_t sensor_count, const imucal_stream_applier_options* options, imucal_stream_applier** out);
/** Releases an applier; NULL is accepted. @param applier the handle */
IMUCAL_C_API void imucal_stream_applier_destroy(imucal_stream_applier* applier);
/** Number of sensors. @param applier the handle @param count receives it
 *  @return IMUCAL_OK or IMUCAL_ERR_NULL_POINTER */
IMUCAL_C_API imucal_status imucal_stream_applier_sensor_count(const imucal_stream_applier* applier,
                                                              size_t* count);
/** The kernel in use (never IMUCAL_SIMD_AUTOMATIC).
 *  @param applier the handle @param level receives it
 *  @return IMUCAL_OK or IMUCAL_ERR_NULL_POINTER */
IMUCAL_C_API imucal_status imucal_stream_applier_simd_level(const imucal_stream_applier* applier,
                                                            imucal_simd_level* level);
/** The options the applier was made with, `simd` resolved to the kernel in use and
 *  `streaming_store_bytes` to the threshold chosen.
 *  @param applier the handle @param out struct_size set by the caller
 *  @return IMUCAL_OK or an error status */
IMUCAL_C_API imucal_status imucal_stream_applier_get_options(const imucal_stream_applier* applier,
                                                             imucal_stream_applier_options* out);
/** Sets or replaces the calibration of one triad of one sensor (copied). Safe while other
 *  threads apply.
 *  @param applier the handle @param sensor sensor index @param triad the triad
 *  @param cal the calibration
 *  @return IMUCAL_OK, IMUCAL_ERR_OUT_OF_RANGE (sensor index, triad), IMUCAL_ERR_NULL_POINTER,
 *          IMUCAL_ERR_INVALID_ARGUMENT for a non-finite calibration */
IMUCAL_C_API imucal_status imucal_stream_applier_set_calibration(imucal_stream_applier* applier,
                                                                 size_t sensor, imucal_triad triad,
                                                                 const imucal_calibration* cal);
/** Removes the calibration of one triad (later apply calls of it fail).
 *  @param applier the handle @param sensor sensor index @param triad the triad
 *  @return IMUCAL_OK, IMUCAL_ERR_OUT_OF_RANGE, IMUCAL_ERR_NULL_POINTER */
IMUCAL_C_API imucal_status imucal_stream_applier_clear_calibration(imucal_stream_applier* applier,
                                                                   size_t sensor,
                                                                   imucal_triad triad);
/** The calibration of one triad as last set, as a new handle.
 *  @param applier the handle @param sensor sensor index @param triad the triad
 *  @param out receives a new calibration (caller destroys it)
 *  @return IMUCAL_OK, IMUCAL_ERR_OUT_OF_RANGE (bad index, or no calibration set), ... */
IMUCAL_C_API imucal_status
imucal_stream_applier_get_calibration(const imucal_stream_applier* applier, size_t sensor,
                                      imucal_triad triad, imucal_calibration** out);

/** Calibrates one sample. @param applier the handle @param sensor sensor index
 *  @param triad the triad @param in three raw values @param out receives three calibrated
 *  values (may equal in) @return IMUCAL_OK or an error status (see the section comment) */
IMUCAL_C_API imucal_status imucal_stream_applier_apply_f64(const imucal_stream_applier* applier,
                                                           size_t sensor, imucal_triad triad,
                                                           const double in[3], double out[3]);
/** Float version of imucal_stream_applier_apply_f64() (computed in float).
 *  @param applier the handle @param sensor sensor index @param triad the triad
 *  @param in three raw values @param out receives three calibrated values (may equal in)
 *  @return IMUCAL_OK or an error status */
IMUCAL_C_API imucal_status imucal_stream_applier_apply_f32(const imucal_stream_applier* applier,
                                                           size_t sensor, imucal_triad triad,
                                                           const float in[3], float out[3]);
/** Calibrates n interleaved samples x0 y0 z0 x1 ... (AoS).
 *  @param applier the handle @param sensor sensor index @param triad the triad
 *  @param in 3 n raw values @param out receives 3 n calibrated values (may equal in)
 *  @param n number of samples, > 0 @return IMUCAL_OK or an error status */
IMUCAL_C_API imucal_status imucal_stream_applier_apply_aos_f64(const imucal_stream_applier* applier,
                                                               size_t sensor, imucal_triad triad,
                                                               const double* in, double* out,
                                                               size_t n);
/** Float version of imucal_stream_applier_apply_aos_f64().
 *  @param applier the handle @param sensor sensor index @param triad the triad
 *  @param in 3 n raw values @param out receives 3 n calibrated values (may equal in)
 *  @param n number of samples, > 0 @return IMUCAL_OK or an error status */
IMUCAL_C_API imucal_status imucal_stream_applier_apply_aos_f32(const imucal_stream_applier* applier,
                                                               size_t sensor, imucal_triad triad,
                                                               const float* in, float* out,
                                                               size_t n);
/** Calibrates n samples held as separate x[], y[], z[] arrays (SoA); each output array may
 *  be its input array.
 *  @param applier the handle @param sensor sensor index @param triad the triad
 *  @param x raw x values @param y raw y values @param z raw z values
 *  @param out_x calibrated x @param out_y calibrated y @param out_z calibrated z
 *  @param n number of samples, > 0 @return IMUCAL_OK or an error status */
IMUCAL_C_API imucal_status imucal_stream_applier_apply_soa_f64(
    const imucal_stream_applier* applier, size_t sensor, imucal_triad triad, const double* x,
    const double* y, const double* z, double* out_x, double* out_y, double* out_z, size_t n);
/** Float version of imucal_stream_applier_apply_soa_f64().
 *  @param applier the handle @param sensor sensor index @param triad the triad
 *  @param x raw x values @param y raw y values @param z raw z values
 *  @param out_x calibrated x @param out_y calibrated y @param out_z calibrated z
 *  @param n number of samples, > 0 @return IMUCAL_OK or an error status */
IMUCAL_C_API imucal_status imucal_stream_applier_apply_soa_f32(
    const imucal_stream_applier* applier, size_t sensor, imucal_triad triad, const float* x,
    const float* y, const float* z, float* out_x, float* out_y, float* out_z, size_t n);
/** Calibrates n records that carry other fields: record i's x, y, z are the three consecutive
 *  values at byte offset i * in_stride_bytes from `in`; only those three values of each output
 *  record are written.
 *  @param applier the handle @param sensor sensor index @param triad the triad
 *  @param in x of the first input record
 *  @param in_stride_bytes distance between input records: a multiple of sizeof(double), at
 *         least 3 * sizeof(double) (else IMUCAL_ERR_INVALID_ARGUMENT)
 *  @param out x of the first output record (may equal in, with the same stride)
 *  @param out_stride_bytes as in_stride_bytes, for the output
 *  @param n number of records, > 0 @return IMUCAL_OK or an error status */
IMUCAL_C_API imucal_status imucal_stream_applier_apply_strided_f64(
    const imucal_stream_applier* applier, size_t sensor, imucal_triad triad, const double* in,
    size_t in_stride_bytes, double* out, size_t out_stride_bytes, size_t n);
/** Float version of imucal_stream_applier_apply_strided_f64() (strides in bytes, multiples of
 *  sizeof(float), at least 3 * sizeof(float)).
 *  @param applier the handle @param sensor sensor index @param triad the triad
 *  @param in x of the first input record @param in_stride_bytes distance between input records
 *  @param out x of the first output record @param out_stride_bytes distance between output records
 *  @param n number of records, > 0 @return IMUCAL_OK or an error status */
IMUCAL_C_API imucal_status imucal_stream_applier_apply_strided_f32(
    const imucal_stream_applier* applier, size_t sensor, imucal_triad triad, const float* in,
    size_t in_stride_bytes, float* out, size_t out_stride_bytes, size_t n);
/** Calibrates frames of interleaved sensors: frame f holds one AoS sample of every sensor in
 *  index order (sample j of frame f at in + 3 (f * sensor_count + j)), each calibrated with
 *  its sensor's calibration of `triad`; every sensor needs one (else IMUCAL_ERR_OUT_OF_RANGE
 *  naming the first sensor without, output untouched).
 *  @param applier the handle @param triad the triad
 *  @param in 3 * sensor_count * frames raw values
 *  @param out receives as many calibrated values (may equal in)
 *  @param frames number of frames, > 0 @return IMUCAL_OK or an error status */
IMUCAL_C_API imucal_status
imucal_stream_applier_apply_frames_f64(const imucal_stream_applier* applier, imucal_triad triad,
                                       const double* in, double* out, size_t frames);
/** Float version of imucal_stream_applier_apply_frames_f64().
 *  @param applier the handle @param triad the triad
 *  @param in 3 * sensor_count * frames raw values
 *  @param out receives as many calibrated values (may equal in)
 *  @param frames number of frames, > 0 @return IMUCAL_OK or an error status */
IMUCAL_C_API imucal_status
imucal_stream_applier_apply_frames_f32(const imucal_stream_applier* applier, imucal_triad triad,
                                       const float* in, float* out, size_t frames);

/** Non-finite samples seen for one triad of one sensor since create or the last reset.
 *  @param applier the handle @param sensor sensor index @param triad the triad
 *  @param count receives the count
 *  @return IMUCAL_OK, IMUCAL_ERR_OUT_OF_RANGE (sensor index, triad), IMUCAL_ERR_NULL_POINTER */
IMUCAL_C_API imucal_status imucal_stream_applier_non_finite_count(
    const imucal_stream_applier* applier, size_t sensor, imucal_triad triad, uint64_t* count);
/** Non-finite samples seen for all triads of one sensor.
 *  @param applier the handle @param sensor sensor index @param count receives the sum
 *  @return IMUCAL_OK, IMUCAL_ERR_OUT_OF_RANGE, IMUCAL_ERR_NULL_POINTER */
IMUCAL_C_API imucal_status imucal_stream_applier_non_finite_count_sensor(
    const imucal_stream_applier* applier, size_t sensor, uint64_t* count);
/** Sets every non-finite count to zero. @param applier the handle
 *  @return IMUCAL_OK or IMUCAL_ERR_NULL_POINTER */
IMUCAL_C_API imucal_status
imucal_stream_applier_reset_non_finite_counts(imucal_stream_applier* applier);

/* ------------------------------------------------------ Ferraris (accelerometer + gyroscope) */

/** Unit of gyroscope data (a calibrated gyroscope is in rad/s or deg/s). */
typedef enum imucal_gyro_unit {
  IMUCAL_GYRO_RAD_PER_S = 0, /**< radians per second (the default) */
  IMUCAL_GYRO_DEG_PER_S = 1, /**< degrees per second (imucal's output) */
  IMUCAL_GYRO_COUNTS = 2     /**< raw counts (noise data: gyro_counts_per_rad_s gives the scale) */
} imucal_gyro_unit;

/** Options of the Ferraris calibration (imucal::FerrarisOptions; ferraris.hpp).
 *  Initialise with imucal_ferraris_options_init(). */
typedef struct imucal_ferraris_options {
  size_t struct_size;              /**< sizeof(imucal_ferraris_options) */
  double gravity;                  /**< magnitude of the calibrated accelerometer at rest (1) */
  double rotation_angle_rad;       /**< signed expected angle of each turn, right-handed (2 pi) */
  int gyro_output_unit;            /**< an ::imucal_gyro_unit (rad/s) */
  double rate_hz;                  /**< > 0: integrate as sum / rate (imucal); 0: timestamps (0) */
  int allow_reversed_rotation;     /**< non-zero: a turn made the other way is a warning (0) */
  double nominal_gyro_sensitivity; /**< raw units per rad/s; 0 = unknown (0) */
  double angle_tolerance;          /**< allowed relative angle error (0.1) */
  double max_off_axis_deg;         /**< largest angle of a turn from its axis, degrees (20) */
  double gyro_full_scale;          /**< raw |value| that means saturated; 0 = off (0) */
  double min_pose_s;               /**< a shorter still section gets a warning, seconds (2) */
} imucal_ferraris_options;

/** Fills the defaults and struct_size. @param options the struct (NULL is ignored) */
IMUCAL_C_API void imucal_ferraris_options_init(imucal_ferraris_options* options);

/** A Ferraris result. Opaque. */
typedef struct imucal_ferraris imucal_ferraris;

/** Figures of a Ferraris result. Row-major matrices. */
typedef struct imucal_ferraris_info {
  size_t struct_size;        /**< sizeof(imucal_ferraris_info), set by the caller */
  double gyro_S[9];          /**< omega = S (raw - b - K_ga a) */
  double gyro_bias[3];       /**< b_g, raw units */
  double g_sensitivity[9];   /**< K_ga, raw units per calibrated accelerometer unit */
  double gyro_ferraris_R[9]; /**< imucal's R_g (rows of unit length) */
  double gyro_ferraris_k[3]; /**< imucal's K_g diagonal */
  double u_gyro_S[9];        /**< 1-sigma of gyro_S (noise only) */
  double u_gyro_bias[3];     /**< 1-sigma of gyro_bias */
  double u_g_sensitivity[9]; /**< 1-sigma of g_sensitivity */
  int gyro_output_unit;      /**< an ::imucal_gyro_unit */
  int sections_detected;     /**< non-zero when the sections were found */
  size_t sections[18]; /**< [begin, end) of x_p, x_a, y_p, y_a, z_p, z_a, x_rot, y_rot, z_rot */
  double rotation_integral_raw[9];      /**< per turn (x, y, z), the integral, raw units * s */
  double rotation_off_axis_deg[3];      /**< per turn, angle from its axis */
  double rotation_duration_s[3];        /**< per turn, duration */
  int has_nominal_angle;                /**< non-zero with a nominal sensitivity */
  double rotation_nominal_angle_deg[3]; /**< per turn, the angle with the nominal sensitivity */
} imucal_ferraris_info;

/** The Ferraris calibration of a recording (accelerometer and gyroscope).
 *  @param recording the samples, with gyro
 *  @param sections NULL: find them; else 18 sample indices, [begin, end) per section in the
 *         order x_p, x_a, y_p, y_a, z_p, z_a, x_rot, y_rot, z_rot
 *  @param options NULL for the defaults
 *  @param still NULL for the default still detection (used without sections)
 *  @param out receives a new result handle
 *  @return IMUCAL_OK, IMUCAL_ERR_DEGENERATE naming the section and what is wrong (missing,
 *          reversed, short or off-axis turn, gap, saturation), IMUCAL_ERR_INVALID_ARGUMENT ... */
IMUCAL_C_API imucal_status imucal_ferraris_calibrate(const imucal_recording_view* recording,
                                                     const size_t* sections,
                                                     const imucal_ferraris_options* options,
                                                     const imucal_still_options* still,
                                                     imucal_ferraris** out);
/** Releases a result; NULL is accepted. @param result the handle */
IMUCAL_C_API void imucal_ferraris_destroy(imucal_ferraris* result);
/** The accelerometer calibration (new handle, caller owns it).
 *  @param result the handle @param out receives the calibration @return IMUCAL_OK or an error */
IMUCAL_C_API imucal_status imucal_ferraris_accel_calibration(const imucal_ferraris* result,
                                                             imucal_calibration** out);
/** The gyroscope's S and b as a calibration (new handle; the g-sensitivity is in the info and
 *  applied by imucal_ferraris_apply_gyro()).
 *  @param result the handle @param out receives the calibration @return IMUCAL_OK or an error */
IMUCAL_C_API imucal_status imucal_ferraris_gyro_calibration(const imucal_ferraris* result,
                                                            imucal_calibration** out);
/** Figures of the result. @param result the handle @param out struct_size set by the caller
 *  @return IMUCAL_OK or an error status */
IMUCAL_C_API imucal_status imucal_ferraris_get_info(const imucal_ferraris* result,
                                                    imucal_ferraris_info* out);
/** Calibrates one gyroscope reading: S (raw - b - K_ga a).
 *  @param result the handle @param raw_gyro 3 raw values
 *  @param accel_calibrated the accelerometer reading of the same instant, calibrated
 *  @param out receives 3 values in the output unit @return IMUCAL_OK or an error status */
IMUCAL_C_API imucal_status imucal_ferraris_apply_gyro(const imucal_ferraris* result,
                                                      const double raw_gyro[3],
                                                      const double accel_calibrated[3],
                                                      double out[3]);
/** Number of warnings (the gyroscope's, then the accelerometer's).
 *  @param result the handle @param count receives the number @return IMUCAL_OK or an error */
IMUCAL_C_API imucal_status imucal_ferraris_warning_count(const imucal_ferraris* result,
                                                         size_t* count);
/** Warning `index`, owned by the handle.
 *  @param result the handle @param index 0 .. count - 1 @param text receives the string
 *  @return IMUCAL_OK, IMUCAL_ERR_OUT_OF_RANGE, or an error status */
IMUCAL_C_API imucal_status imucal_ferraris_warning(const imucal_ferraris* result, size_t index,
                                                   const char** text);
/** Reads an imucal section list (JSON: x_p .. z_rot with "start" and "end").
 *  @param path the file @param sections receives 18 indices, [begin, end) per section
 *  @return IMUCAL_OK, IMUCAL_ERR_IO, IMUCAL_ERR_PARSE (file:line:column), ... */
IMUCAL_C_API imucal_status imucal_ferraris_load_sections(const char* path, size_t sections[18]);
/* ======================================================================================== */
/* Allan deviation and noise model (imucal/allan.hpp). Added with issue 15.                */
/* ======================================================================================== */

/** Cluster sizes of an Allan deviation. */
typedef enum imucal_allan_taus {
  IMUCAL_ALLAN_OCTAVE = 0, /**< m = 1, 2, 4, ... (the default) */
  IMUCAL_ALLAN_ALL = 1,    /**< every m (O(N^2): short records only) */
  IMUCAL_ALLAN_DECADE = 2  /**< m = 1, 10, 100, ... */
} imucal_allan_taus;

/** Number of points imucal_allan_deviation() writes for these arguments.
 *  @param n samples (>= 3 overlapping, >= 2 non-overlapping)
 *  @param taus the cluster sizes @param overlapping nonzero: overlapping estimate
 *  @param count receives the number of points
 *  @return IMUCAL_OK, IMUCAL_ERR_NULL_POINTER, IMUCAL_ERR_INVALID_ARGUMENT (too few samples),
 *          IMUCAL_ERR_OUT_OF_RANGE (unknown taus) */
IMUCAL_C_API imucal_status imucal_allan_point_count(size_t n, imucal_allan_taus taus,
                                                    int overlapping, size_t* count);

/** Allan deviation of one channel of equally spaced rate samples data[i * stride],
 *  i = 0 .. n-1: overlapping (nonzero `overlapping`) or non-overlapping (NBS Monograph 140).
 *  Point j: tau_s[j] = m tau0_s, adev[j] in the unit of the data, rel_error[j] =
 *  1/sqrt(2 (n/m - 1)) (its relative 1-sigma error), terms[j] the number of squared
 *  differences averaged.
 *  @param data first sample @param stride distance between samples in doubles, >= 1
 *  @param n samples @param tau0_s sample spacing, seconds, > 0 @param taus cluster sizes
 *  @param overlapping nonzero for the overlapping estimate
 *  @param tau_s receives the taus @param adev receives the deviations
 *  @param rel_error receives the error bars (may be NULL) @param terms receives the term counts
 *         (may be NULL) @param capacity length of each output array
 *  @param count receives the number of points written
 *  @return IMUCAL_OK; IMUCAL_ERR_NULL_POINTER; IMUCAL_ERR_INVALID_ARGUMENT (too few samples,
 *          bad tau0_s or stride, a non-finite sample: its index); IMUCAL_ERR_OUT_OF_RANGE
 *          (unknown taus, or capacity below the point count, which the message gives) */
IMUCAL_C_API imucal_status imucal_allan_deviation(const double* data, size_t stride, size_t n,
                                                  double tau0_s, imucal_allan_taus taus,
                                                  int overlapping, double* tau_s, double* adev,
                                                  double* rel_error, uint64_t* terms,
                                                  size_t capacity, size_t* count);

/** Whether a noise figure was read. */
typedef enum imucal_noise_status {
  IMUCAL_NOISE_OK = 0,         /**< value holds the figure */
  IMUCAL_NOISE_NOT_REACHED = 1 /**< the slope region is not in the data: value is 0, not a figure */
} imucal_noise_status;

/** One noise figure (see NoiseFigure in imucal/allan.hpp). Embedded in imucal_noise_axis:
 *  this struct never grows. */
typedef struct imucal_noise_figure {
  imucal_noise_status status; /**< ok or not reached */
  double value;               /**< the figure when ok; 0 (no figure) when not reached */
  double rel_error;           /**< relative 1-sigma error when ok */
  double tau_s;               /**< tau read at: 1 s (N), the minimum's (B), 3 s (K) */
  double region_begin_s;      /**< shortest tau of the region used (0 when not reached) */
  double region_end_s;        /**< longest tau of the region used (0 when not reached) */
  double needed_duration_s;   /**< when not reached: record longer than this, seconds (0: a
                                   longer record would not help) */
} imucal_noise_figure;

/** The noise figures of one axis, in the unit u of its data. */
typedef struct imucal_noise_axis {
  size_t struct_size;                   /**< sizeof(imucal_noise_axis), set by the caller */
  imucal_noise_figure white_noise;      /**< N, u/sqrt(Hz), the -1/2 line at tau = 1 s */
  imucal_noise_figure bias_instability; /**< B, u, minimum / 0.664 */
  imucal_noise_figure rate_random_walk; /**< K, u/s/sqrt(Hz), the +1/2 line at tau = 3 s */
  double rate_random_walk_bound;        /**< upper bound of K from the longest usable tau */
} imucal_noise_axis;

/** The noise model of one channel (octave overlapping Allan deviation, default options of
 *  estimate_noise()). @param data first sample @param stride distance between samples in
 *  doubles, >= 1 @param n samples (>= 256) @param tau0_s sample spacing, seconds
 *  @param out struct_size set by the caller; receives the figures
 *  @return IMUCAL_OK; IMUCAL_ERR_NULL_POINTER; IMUCAL_ERR_STRUCT_SIZE;
 *          IMUCAL_ERR_INVALID_ARGUMENT (bad arguments, non-finite sample);
 *          IMUCAL_ERR_DEGENERATE (too short: the message says how long it must be, or constant) */
IMUCAL_C_API imucal_status imucal_noise_estimate(const double* data, size_t stride, size_t n,
                                                 double tau0_s, imucal_noise_axis* out);

/* Unit of gyroscope data: imucal_gyro_unit (with the Ferraris calibration above). */

/** Unit of accelerometer data. */
typedef enum imucal_accel_unit {
  IMUCAL_ACCEL_MPS2 = 0,  /**< m/s^2 */
  IMUCAL_ACCEL_G = 1,     /**< standard gravity */
  IMUCAL_ACCEL_COUNTS = 2 /**< counts; accel_counts_per_mps2 gives the scale */
} imucal_accel_unit;

/** Options of imucal_kalibr_imu_yaml(). Initialise with imucal_kalibr_options_init(). */
typedef struct imucal_kalibr_options {
  size_t struct_size;           /**< sizeof(imucal_kalibr_options) */
  imucal_gyro_unit gyro_unit;   /**< unit of the gyro data (rad/s) */
  double gyro_counts_per_rad_s; /**< scale of counts (0) */
  imucal_accel_unit accel_unit; /**< unit of the accel data (m/s^2) */
  double accel_counts_per_mps2; /**< scale of counts (0) */
  int random_walk_upper_bound;  /**< nonzero: write the upper bound of a random walk
                                     that was not reached, marked; 0: refuse (0) */
} imucal_kalibr_options;

/** Fills the defaults and struct_size. @param options the struct (NULL: nothing) */
IMUCAL_C_API void imucal_kalibr_options_init(imucal_kalibr_options* options);

/** The text of a Kalibr imu.yaml (SI units, the largest axis, rostopic /imu0) from n
 *  equally spaced gyro and accel samples (x, y, z records, 3 doubles each).
 *  @param gyro 3 n gyro values @param accel 3 n accel values @param n samples
 *  @param tau0_s sample spacing, seconds @param options NULL for the defaults
 *  @param out receives the NUL-terminated text (may be NULL with capacity 0 to ask the length)
 *  @param capacity bytes of out @param length receives strlen of the text
 *  @return IMUCAL_OK; IMUCAL_ERR_NULL_POINTER; IMUCAL_ERR_STRUCT_SIZE;
 *          IMUCAL_ERR_INVALID_ARGUMENT; IMUCAL_ERR_DEGENERATE (too short, or a random walk
 *          not reached, named); IMUCAL_ERR_OUT_OF_RANGE (capacity <= length: length is still
 *          written so that the caller can retry) */
IMUCAL_C_API imucal_status imucal_kalibr_imu_yaml(const double* gyro, const double* accel, size_t n,
                                                  double tau0_s,
                                                  const imucal_kalibr_options* options, char* out,
                                                  size_t capacity, size_t* length);

/* ==================== end of Allan deviation and noise model (issue 15) ================== */
/* =========================================================================================
 * Gyroscope multi-position calibration (capi/src/gyro_c.cpp; gyro_multi_position.hpp):
 * the accelerometer multi-position fit, then the gyroscope's scale, misalignment and bias in
 * the accelerometer's frame from the rotations between the still poses of one recording.
 * ========================================================================================= */

/** Source of the gyro's starting (and, when held, final) bias. */
typedef enum imucal_gyro_bias_source {
  IMUCAL_GYRO_BIAS_ALL_STILLS = 0,   /**< mean of every still interval (default) */
  IMUCAL_GYRO_BIAS_FIRST_STILL = 1,  /**< the first still interval (imu_tk) */
  IMUCAL_GYRO_BIAS_LONGEST_STILL = 2 /**< the longest still interval */
} imucal_gyro_bias_source;

/** Whether the gyro bias is refined with the scale. */
typedef enum imucal_gyro_bias_refinement {
  IMUCAL_GYRO_BIAS_AUTOMATIC = 0, /**< when the data determine it (default) */
  IMUCAL_GYRO_BIAS_FIXED = 1,     /**< held at the still estimate (9 parameters) */
  IMUCAL_GYRO_BIAS_JOINT = 2      /**< always refined (12 parameters) */
} imucal_gyro_bias_refinement;

/** Options of the gyroscope fit (imucal::GyroMultiPositionOptions). Initialise with
 *  imucal_gyro_multi_position_options_init(). */
typedef struct imucal_gyro_multi_position_options {
  size_t struct_size;      /**< sizeof(imucal_gyro_multi_position_options) */
  double output_per_rad_s; /**< output units per rad/s: 1 = rad/s (default), 57.29578 = deg/s */
  int bias_source;         /**< an ::imucal_gyro_bias_source */
  int bias_refinement;     /**< an ::imucal_gyro_bias_refinement */
  double max_gap_factor;   /**< a step above this multiple of the median is a gap (3) */
  double min_rotation_deg; /**< rotations below this count as small (20) */
  int max_function_evaluations; /**< per Levenberg-Marquardt run (400) */
  double tolerance;             /**< relative solver tolerance (1e-10) */
  int estimate_g_sensitivity;   /**< non-zero: estimate K_ga from the still means first (1) */
} imucal_gyro_multi_position_options;

/** Fills the defaults and struct_size. @param options the struct (NULL is ignored) */
IMUCAL_C_API void imucal_gyro_multi_position_options_init(
    imucal_gyro_multi_position_options* options);

/** A joint accelerometer + gyroscope multi-position result. Opaque. */
typedef struct imucal_imu_multi_position imucal_imu_multi_position;

/** Figures of the gyroscope fit. Strings are owned by the handle. */
typedef struct imucal_gyro_multi_position_info {
  size_t struct_size;     /**< sizeof(imucal_gyro_multi_position_info), set by the caller */
  double parameters[12];  /**< S row by row (output units per raw unit), then b (raw) */
  double covariance[144]; /**< 12 x 12 covariance, row-major */
  double S_sigma[9];      /**< 1-sigma of each element of S, row-major */
  double bias_sigma[3];   /**< 1-sigma bias, raw units (0 when held) */
  double bias_sigma_calibrated[3]; /**< 1-sigma bias, output units */
  double scale_sigma_ppm[3];       /**< 1-sigma scale of each axis, ppm */
  double axis_sigma_deg[3];        /**< 1-sigma direction of each axis, degrees */
  double still_bias[3];            /**< the still estimate of the bias, raw units */
  double still_noise_raw[3];       /**< per-sample gyro noise in the stills, raw units */
  int bias_refined;                /**< 1 when the bias was refined */
  int noise_known;                 /**< 1 when the still noise was known */
  double reduced_chi2;             /**< weighted residuals' chi-square per degree of freedom */
  double expected_reduced_chi2;    /**< its expected value (1 + the accelerometer's share) */
  double rms_residual_deg;         /**< RMS transition residual, degrees */
  double initial_rms_residual_deg; /**< the same at the start */
  double rotation_axis_spread[3];  /**< eigenvalues of the rotation-axis scatter, ascending */
  size_t transition_count;         /**< transitions, used or not */
  size_t transitions_used;         /**< transitions used by the fit */
  size_t still_intervals;          /**< still intervals detected */
  int iterations;                  /**< Levenberg-Marquardt iterations */
  int function_evaluations;        /**< residual evaluations */
  const char* bias_source;         /**< where the bias came from */
  const char* initialisation;      /**< how the start was found */
  const char* solver_status;       /**< how the solver stopped */
  int has_g_sensitivity;           /**< 1 when K_ga was estimated: omega = S (raw - b - K_ga a) */
  double g_sensitivity[9]; /**< K_ga, raw units per calibrated accelerometer unit, row-major */
  double g_sensitivity_sigma[9]; /**< its 1-sigma */
} imucal_gyro_multi_position_info;

/** One rotation between consecutive still intervals. */
typedef struct imucal_gyro_transition {
  size_t struct_size;          /**< sizeof(imucal_gyro_transition), set by the caller */
  size_t from_interval;        /**< still interval it starts from */
  size_t begin;                /**< first sample integrated */
  size_t end;                  /**< last sample integrated */
  double duration_s;           /**< length of the integration window, seconds */
  double gravity_angle_deg;    /**< angle between the two measured gravity directions */
  double rotation_deg;         /**< angle of the integrated rotation */
  double axis[3];              /**< its axis */
  double residual_deg;         /**< carried vs measured gravity direction, final calibration */
  double initial_residual_deg; /**< the same at the start */
  int used;                    /**< 0 when left out (a time gap; see note) */
  const char* note;            /**< why it was left out, else "" (owned by the handle) */
} imucal_gyro_transition;

/** Still detection, the accelerometer multi-position fit and the gyroscope fit on one
 *  recording (imucal::calibrate_imu_multi_position); needs the gyro channel. Raw counts with
 *  any zero offset work without guesses.
 *  @param recording the samples (accel and gyro)
 *  @param accel NULL for the default accelerometer options
 *  @param gyro NULL for the default gyroscope options
 *  @param still NULL for the default still detection
 *  @param out receives a new result handle
 *  @return IMUCAL_OK, IMUCAL_ERR_INVALID_ARGUMENT (no gyro, bad timestamps in a rotation,
 *          naming the sample), IMUCAL_ERR_DEGENERATE (too few poses or rotations), ... */
IMUCAL_C_API imucal_status imucal_imu_multi_position_run(
    const imucal_recording_view* recording, const imucal_multi_position_options* accel,
    const imucal_gyro_multi_position_options* gyro, const imucal_still_options* still,
    imucal_imu_multi_position** out);
/** Releases a result; NULL is accepted. @param result the handle */
IMUCAL_C_API void imucal_imu_multi_position_destroy(imucal_imu_multi_position* result);
/** The accelerometer or the gyroscope calibration (new handle).
 *  @param result the handle @param triad IMUCAL_TRIAD_ACCELEROMETER or IMUCAL_TRIAD_GYROSCOPE
 *  @param out receives it @return IMUCAL_OK, IMUCAL_ERR_OUT_OF_RANGE (another triad), ... */
IMUCAL_C_API imucal_status imucal_imu_multi_position_calibration(
    const imucal_imu_multi_position* result, imucal_triad triad, imucal_calibration** out);
/** Figures of the gyroscope fit. @param result the handle
 *  @param out struct_size set by the caller @return IMUCAL_OK or an error status */
IMUCAL_C_API imucal_status imucal_imu_multi_position_gyro_info(
    const imucal_imu_multi_position* result, imucal_gyro_multi_position_info* out);
/** Transition `index` (0 .. transition_count - 1).
 *  @param result the handle @param index the transition @param out struct_size set by the caller
 *  @return IMUCAL_OK, IMUCAL_ERR_OUT_OF_RANGE, or an error status */
IMUCAL_C_API imucal_status imucal_imu_multi_position_transition(
    const imucal_imu_multi_position* result, size_t index, imucal_gyro_transition* out);
/** Number of warnings (the accelerometer's, then the gyroscope's).
 *  @param result the handle @param count receives it @return IMUCAL_OK or an error status */
IMUCAL_C_API imucal_status
imucal_imu_multi_position_warning_count(const imucal_imu_multi_position* result, size_t* count);
/** Warning `index`, owned by the handle ("accelerometer: ..." or "gyroscope: ...").
 *  @param result the handle @param index 0 .. count - 1 @param text receives the string
 *  @return IMUCAL_OK, IMUCAL_ERR_OUT_OF_RANGE, or an error status */
IMUCAL_C_API imucal_status imucal_imu_multi_position_warning(
    const imucal_imu_multi_position* result, size_t index, const char** text);
/* ============================================ end of the gyroscope multi-position section */

#ifdef __cplusplus
}
#endif

#endif /* IMUCAL_H */
