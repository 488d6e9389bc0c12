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
  IMUCAL_OK = 0,                    /**< success */
  IMUCAL_ERR_INVALID_ARGUMENT = 1,  /**< an argument is out of its domain (NaN, zero length, ...) */
  IMUCAL_ERR_IO = 2,                /**< a file could not be read or written */
  IMUCAL_ERR_PARSE = 3,             /**< a file is malformed (file:line:column in the message) */
  IMUCAL_ERR_DEGENERATE = 4,        /**< the data do not determine the result */
  IMUCAL_ERR_NOT_CONVERGED = 5,     /**< an iterative solver did not converge */
  IMUCAL_ERR_OUT_OF_RANGE = 6,      /**< an index or identifier is unknown */
  IMUCAL_ERR_UNSUPPORTED = 7,       /**< valid but not supported by this version */
  IMUCAL_ERR_NULL_POINTER = 8,      /**< a required pointer argument is NULL */
  IMUCAL_ERR_STRUCT_SIZE = 9,       /**< struct_size is 0 or smaller than the first version */
  IMUCAL_ERR_OUT_OF_MEMORY = 10,    /**< an allocation failed */
  IMUCAL_ERR_INTERNAL = 11          /**< a bug in libimucal: please report the message */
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
                                                            double* out_y, double* out_z,
                                                            size_t n);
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
IMUCAL_C_API imucal_status imucal_calibration_to_imu_tk(const imucal_calibration* cal,
                                                        double T[9], double k[3], double b[3],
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
  double u_a[3];      /**< type-A uncertainty of the mean, std / sqrt(n); 2u_A and 3u_A are multiples */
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

/** Options of the Gram-Schmidt 3-pose method. Initialise with imucal_gram_schmidt_options_init(). */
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
  size_t struct_size;                /**< sizeof(imucal_gram_schmidt_info), set by the caller */
  double bias[3];                    /**< the bias used */
  double mounting_rotation[9];       /**< Q, row-major */
  double mounting_rpy_rad[3];        /**< Q as roll, pitch, yaw (Z-Y-X) */
  double mounting_angle_rad;         /**< rotation angle of Q */
  double axis_angles_before_rad[3];  /**< angles (x,y), (x,z), (y,z) of the raw axes */
  double axis_angles_after_rad[3];   /**< the same after calibration */
  double pose_error_before_rad[3];   /**< angle of each raw pose reading from its axis */
} imucal_gram_schmidt_info;

/** Gram-Schmidt 3-pose calibration from the pose means of +X, +Y, +Z up (9 doubles).
 *  bias: 3 doubles, or NULL for the 3-pose rule. options: NULL for the defaults.
 *  info: NULL, or a struct with struct_size set, to receive the figures. */
IMUCAL_C_API imucal_status imucal_gram_schmidt_calibrate(
    const double pose_means[9], const double bias[3], const imucal_gram_schmidt_options* options,
    imucal_calibration** out, imucal_gram_schmidt_info* info);

/* ------------------------------------------------------------------------- tilt */

/** Tilt of a still sensor from its accelerometer reading (any units). */
typedef struct imucal_tilt {
  size_t struct_size;              /**< sizeof(imucal_tilt), set by the caller */
  double up[3];                    /**< unit vector pointing up, sensor frame */
  double magnitude;                /**< |reading| */
  double axis_to_vertical_rad[3];  /**< angle of +x, +y, +z to the upward vertical */
  double roll_rad;                 /**< atan2(a_y, a_z) */
  double pitch_rad;                /**< atan2(-a_x, sqrt(a_y^2 + a_z^2)) */
} imucal_tilt;

/** Tilt from one reading. Fails on a zero or non-finite reading. */
IMUCAL_C_API imucal_status imucal_tilt_from_accel(const double accel[3], imucal_tilt* out);
/** Angle between the gravity directions of two sensors (relative inclination), radians. */
IMUCAL_C_API imucal_status imucal_inclination_between(const double accel_a[3],
                                                      const double accel_b[3], double* out_rad);

#ifdef __cplusplus
}
#endif

#endif /* IMUCAL_H */
