"""imucal: Python binding of libimucal (IMU calibration), over its C API (libimucal_c) by ctypes.

    import numpy as np
    import imucal

    rec = imucal.read_csv("six_poses.csv")                  # t, ax, ay, az[, gx, ...]
    fit = imucal.SixPosition.from_recording(rec.view())
    cal = fit.calibration()
    calibrated = cal.apply(rec.accel)                       # (n, 3) float64 in, (n, 3) out
    imucal.save_calibration_file("cal.json", accelerometer=imucal.CalibrationBlock(
        cal, method="six-position", input_unit="counts", output_unit="g"))

Arrays are numpy arrays, (n, 3) float64 for samples (float32 where a function says so); see
imucal._core's documentation for when an input is copied. Every failure of the library raises a
subclass of imucal.ImucalError, one per status of the C API (imucal.IoError is also an OSError,
imucal.InvalidArgumentError a ValueError). Angles are radians.

The shared library is found through IMUCAL_C_LIBRARY, else the copy bundled into the package
when it was built (IMUCAL_C_LIBRARY_BUNDLE), else the system's dynamic loader; see imucal._lib.
"""
from ._lib import library_path  # (importing _lib loads the library first)
from .errors import (STATUS_NAMES, DegenerateError, ImucalError, InternalError,
                     InvalidArgumentError, IoError, NotConvergedError, NullPointerError,
                     OutOfMemoryError, OutOfRangeError, ParseError, StructSizeError,
                     UnsupportedError, error_for_status)
from ._core import (ACCEL_COUNTS, ACCEL_G, ACCEL_MPS2, ALLAN_ALL, ALLAN_DECADE, ALLAN_OCTAVE,
                    FERRARIS_SECTIONS, GYRO_COUNTS, GYRO_DEG_PER_S, GYRO_RAD_PER_S, JOINT_STATUS,
                    NON_FINITE_PROPAGATE, NON_FINITE_REPLACE, POSE_NAMES, SENSOR_STATUS,
                    SESSION_EVENTS, SESSION_METHODS, SESSION_STATES, SIMD_AUTOMATIC, SIMD_AVX2,
                    SIMD_AVX512, SIMD_PORTABLE, STREAM_KAPPA, TRIAD_ACCELEROMETER, TRIAD_GYROSCOPE,
                    TRIAD_MAGNETOMETER, Calibration, Ellipsoid, Ferraris, ImuMultiPosition,
                    MultiPosition, Placement, PoseMonitor, RecordingView, Session, SixPosition,
                    StillDetection, StreamApplier, allan_deviation, bias_six_position,
                    bias_three_pose, block_stats, canonical_up, gram_schmidt, inclination_between,
                    kalibr_imu_yaml, load_ferraris_sections, noise_model, pose_correction,
                    simd_level_best, simd_level_name, simd_level_supported, tilt, version)
from .recording import Recording, canonical_column, column_unit, read_csv
from .calibration_file import (BLOCK_NAMES, CalibrationBlock, load_calibration_file,
                               save_calibration_file)

#: The version of this package (the libimucal version it was released with).
__version__ = "0.1.0"

__all__ = [
    # errors
    "ImucalError", "InvalidArgumentError", "IoError", "ParseError", "DegenerateError",
    "NotConvergedError", "OutOfRangeError", "UnsupportedError", "NullPointerError",
    "StructSizeError", "OutOfMemoryError", "InternalError", "STATUS_NAMES", "error_for_status",
    # library
    "version", "library_path",
    # calibrations and files
    "Calibration", "CalibrationBlock", "save_calibration_file", "load_calibration_file",
    "BLOCK_NAMES", "TRIAD_ACCELEROMETER", "TRIAD_GYROSCOPE", "TRIAD_MAGNETOMETER",
    # recordings
    "Recording", "read_csv", "canonical_column", "column_unit", "RecordingView", "StillDetection",
    # methods
    "SixPosition", "MultiPosition", "ImuMultiPosition", "Ferraris", "FERRARIS_SECTIONS",
    "load_ferraris_sections", "Ellipsoid", "gram_schmidt", "bias_three_pose",
    "bias_six_position", "block_stats", "tilt", "inclination_between",
    # poses, live
    "POSE_NAMES", "canonical_up", "pose_correction", "PoseMonitor", "Placement", "SENSOR_STATUS",
    "JOINT_STATUS", "Session", "SESSION_METHODS", "SESSION_STATES", "SESSION_EVENTS",
    # stream applier
    "StreamApplier", "NON_FINITE_PROPAGATE", "NON_FINITE_REPLACE", "SIMD_AUTOMATIC",
    "SIMD_PORTABLE", "SIMD_AVX2", "SIMD_AVX512", "STREAM_KAPPA", "simd_level_name",
    "simd_level_supported", "simd_level_best",
    # noise
    "allan_deviation", "noise_model", "kalibr_imu_yaml", "ALLAN_OCTAVE", "ALLAN_ALL",
    "ALLAN_DECADE", "GYRO_RAD_PER_S", "GYRO_DEG_PER_S", "GYRO_COUNTS", "ACCEL_MPS2", "ACCEL_G",
    "ACCEL_COUNTS",
]
