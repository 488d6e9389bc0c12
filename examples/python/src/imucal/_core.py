"""The classes and functions of the imucal package over the C API (imucal.h), by ctypes.

The library is located by imucal._lib (IMUCAL_C_LIBRARY, the bundled copy, the system loader).

Input arrays: a C-contiguous, aligned numpy array of dtype float64 (or float32 where named) is
passed to the library without copying. Any other array of numbers -- raw int16/int32 counts,
float16, another byte order, a strided view such as a[:, ::2] or a column of a wider array,
a list -- is converted first to a C-contiguous float64 copy: that costs O(n) time and one more
array of n float64 in memory for the call, so convert once (np.ascontiguousarray(a, np.float64))
when calling many times on the same data. Arrays that are not numbers (bool, complex, object,
strings) or of the wrong shape raise imucal.InvalidArgumentError (a ValueError) naming
the argument.

Output arrays (`out=`) receive the results in place and are never converted: they must be
writeable (a read-only array, e.g. a np.memmap opened with mode="r", raises InvalidArgumentError naming
`out`), C-contiguous, and of the shape and dtype of the results (float32 results for float32
input, float64 otherwise). Every failure of the library raises ImucalError with its status and
the detailed message of the C API. Angles are radians, as in the C API.

    import numpy as np, imucal
    cal = imucal.Calibration.load("cal.json")
    calibrated = cal.apply(raw)                  # raw: (n, 3) float64 or float32
    cal.apply(raw, out=raw)                      # in place
"""
from __future__ import annotations

import ctypes
import ctypes.util
import os
from typing import Any, Dict, List, Mapping, Optional, Tuple, Union

import numpy as np
import numpy.typing as npt

from ._lib import lib as _lib
from .errors import InvalidArgumentError, error_for_status

#: Anything numpy converts to an array of numbers (an ndarray, a list of lists, ...).
ArrayLike = npt.ArrayLike
#: A path as str, bytes or os.PathLike.
PathLike = Union[str, bytes, "os.PathLike[str]", "os.PathLike[bytes]"]
#: An array of float64 numbers.
F64 = npt.NDArray[np.float64]

_d = ctypes.c_double
_sz = ctypes.c_size_t
_int = ctypes.c_int
_vp = ctypes.c_void_p
_pd = ctypes.POINTER(ctypes.c_double)
_pf = ctypes.POINTER(ctypes.c_float)
_psz = ctypes.POINTER(ctypes.c_size_t)
_pcc = ctypes.POINTER(ctypes.c_char_p)

TRIAD_ACCELEROMETER, TRIAD_GYROSCOPE, TRIAD_MAGNETOMETER = 0, 1, 2
POSE_NAMES = ["+X up", "-X up", "+Y up", "-Y up", "+Z up", "-Z up"]


def _fn(name, argtypes, restype=_int):
    f = getattr(_lib, name)
    f.argtypes = argtypes
    f.restype = restype
    return f


_lib.imucal_last_error_message.restype = ctypes.c_char_p
_lib.imucal_last_error_message.argtypes = []


def _check(status: int) -> None:
    """Raises the ImucalError subclass of a failed status with the C API's message."""
    if status != 0:
        raise error_for_status(status, _lib.imucal_last_error_message().decode("utf-8", "replace"))


class _ArgumentError(InvalidArgumentError):
    """A bad argument found by the binding itself (shape, dtype, ...): an InvalidArgumentError,
    which is also a ValueError, like the library's own IMUCAL_ERR_INVALID_ARGUMENT. Its text is
    the message alone (as the ValueError these were before the package), without "STATUS: "."""

    def __init__(self, message: str) -> None:
        InvalidArgumentError.__init__(self, 1, message)

    def __str__(self) -> str:
        return self.message


def _str(p):
    return p.decode("utf-8", "replace") if p else ""


# --------------------------------------------------------------------------- structs


class _Struct(ctypes.Structure):
    """A C struct starting with struct_size (set on construction)."""

    def __init__(self, **kw):
        super().__init__(**kw)
        self.struct_size = ctypes.sizeof(self)

    def to_dict(self):
        out = {}
        for name, ctype in self._fields_:
            if name == "struct_size":
                continue
            v = getattr(self, name)
            if isinstance(v, ctypes.Array):
                v = np.array(v[:])
            elif isinstance(v, bytes):
                v = v.decode("utf-8", "replace")
            elif isinstance(v, _Struct):
                v = v.to_dict()
            out[name] = v
        return out


def _S(name, fields):
    return type(name, (_Struct,), {"_fields_": [("struct_size", _sz)] + fields})


_BlockStats = _S("_BlockStats", [("count", _sz), ("mean", _d * 3), ("min", _d * 3), ("max", _d * 3),
                                 ("std", _d * 3), ("u_a", _d * 3)])
_GsOptions = _S("_GsOptions", [("gravity", _d), ("input_gravity", _d), ("magnitude_tolerance", _d),
                               ("max_pose_error_deg", _d), ("min_pose_separation_deg", _d)])
_GsInfo = _S("_GsInfo", [("bias", _d * 3), ("mounting_rotation", _d * 9), ("mounting_rpy_rad", _d * 3),
                         ("mounting_angle_rad", _d), ("axis_angles_before_rad", _d * 3),
                         ("axis_angles_after_rad", _d * 3), ("pose_error_before_rad", _d * 3)])
_Tilt = _S("_Tilt", [("up", _d * 3), ("magnitude", _d), ("axis_to_vertical_rad", _d * 3),
                     ("roll_rad", _d), ("pitch_rad", _d)])
_RecordingView = _S("_RecordingView", [("count", _sz), ("t_s", _pd), ("accel", _pd), ("gyro", _pd),
                                       ("mag", _pd)])
_StillOptions = _S("_StillOptions", [("window_s", _d), ("min_duration_s", _d), ("accel_threshold", _d),
                                     ("gyro_threshold", _d), ("use_gyro", _int), ("init_still_s", _d),
                                     ("threshold_factor", _d), ("full_scale", _d), ("spike_sigma", _d)])
_StillSummary = _S("_StillSummary", [("sample_rate_hz", _d), ("window_samples", _sz),
                                     ("accel_threshold", _d), ("gyro_threshold", _d),
                                     ("interval_count", _sz), ("rejected_count", _sz),
                                     ("threshold_source", ctypes.c_char_p)])
_StillInterval = _S("_StillInterval", [("begin", _sz), ("end", _sz), ("t_begin_s", _d), ("t_end_s", _d),
                                       ("accel_mean", _d * 3), ("accel_std", _d * 3), ("has_gyro", _int),
                                       ("gyro_mean", _d * 3), ("gyro_std", _d * 3)])
_SixOptions = _S("_SixOptions", [("gravity", _d), ("input_gravity", _d), ("magnitude_tolerance", _d),
                                 ("max_pose_error_deg", _d), ("max_pair_error_deg", _d),
                                 ("warn_pose_error_deg", _d), ("warn_midpoint_spread", _d),
                                 ("warn_residual", _d), ("bias_rule", _int), ("min_pose_s", _d)])
_SixInfo = _S("_SixInfo", [("forward", _d * 9), ("bias_per_axis", _d * 3), ("bias_mean_of_six", _d * 3),
                           ("midpoint_spread", _d), ("ferraris_R", _d * 9), ("ferraris_k", _d * 3),
                           ("has_uncertainty", _int), ("u_bias", _d * 3), ("u_S", _d * 9),
                           ("rms_before", _d), ("rms_after", _d), ("max_abs_after", _d),
                           ("pose_error_before_rad", _d * 6), ("pose_error_after_rad", _d * 6),
                           ("pair_error_rad", _d * 3), ("ls_forward", _d * 9), ("ls_bias", _d * 3),
                           ("ls_rms_residual", _d * 3), ("from_recording", _int), ("segments", _sz * 12),
                           ("intervals_per_pose", _sz * 6)])
_FerrarisOptions = _S("_FerrarisOptions", [("gravity", _d), ("rotation_angle_rad", _d), ("gyro_output_unit", _int),
                                           ("rate_hz", _d), ("allow_reversed_rotation", _int),
                                           ("nominal_gyro_sensitivity", _d), ("angle_tolerance", _d),
                                           ("max_off_axis_deg", _d), ("gyro_full_scale", _d), ("min_pose_s", _d)])
_FerrarisInfo = _S("_FerrarisInfo", [("gyro_S", _d * 9), ("gyro_bias", _d * 3), ("g_sensitivity", _d * 9),
                                     ("gyro_ferraris_R", _d * 9), ("gyro_ferraris_k", _d * 3), ("u_gyro_S", _d * 9),
                                     ("u_gyro_bias", _d * 3), ("u_g_sensitivity", _d * 9), ("gyro_output_unit", _int),
                                     ("sections_detected", _int), ("sections", _sz * 18),
                                     ("rotation_integral_raw", _d * 9), ("rotation_off_axis_deg", _d * 3),
                                     ("rotation_duration_s", _d * 3), ("has_nominal_angle", _int),
                                     ("rotation_nominal_angle_deg", _d * 3)])
_GyroMPOptions = _S("_GyroMPOptions", [("output_per_rad_s", _d), ("bias_source", _int), ("bias_refinement", _int),
                                       ("max_gap_factor", _d), ("min_rotation_deg", _d),
                                       ("max_function_evaluations", _int), ("tolerance", _d),
                                       ("estimate_g_sensitivity", _int)])
_GyroMPInfo = _S("_GyroMPInfo", [("parameters", _d * 12), ("covariance", _d * 144), ("S_sigma", _d * 9),
                                 ("bias_sigma", _d * 3), ("bias_sigma_calibrated", _d * 3),
                                 ("scale_sigma_ppm", _d * 3), ("axis_sigma_deg", _d * 3), ("still_bias", _d * 3),
                                 ("still_noise_raw", _d * 3), ("bias_refined", _int), ("noise_known", _int),
                                 ("reduced_chi2", _d), ("expected_reduced_chi2", _d), ("rms_residual_deg", _d),
                                 ("initial_rms_residual_deg", _d), ("rotation_axis_spread", _d * 3),
                                 ("transition_count", _sz), ("transitions_used", _sz), ("still_intervals", _sz),
                                 ("iterations", _int), ("function_evaluations", _int),
                                 ("bias_source", ctypes.c_char_p), ("initialisation", ctypes.c_char_p),
                                 ("solver_status", ctypes.c_char_p), ("has_g_sensitivity", _int),
                                 ("g_sensitivity", _d * 9), ("g_sensitivity_sigma", _d * 9)])
_GyroTransition = _S("_GyroTransition", [("from_interval", _sz), ("begin", _sz), ("end", _sz), ("duration_s", _d),
                                         ("gravity_angle_deg", _d), ("rotation_deg", _d), ("axis", _d * 3),
                                         ("residual_deg", _d), ("initial_residual_deg", _d), ("used", _int),
                                         ("note", ctypes.c_char_p)])
_MultiOptions = _S("_MultiOptions", [("gravity", _d), ("input_gravity", _d), ("weighting", _int),
                                     ("min_distinct_deg", _d), ("min_coverage", _d),
                                     ("max_function_evaluations", _int), ("tolerance", _d)])
_MultiInfo = _S("_MultiInfo", [("parameters", _d * 9), ("covariance", _d * 81), ("std_dev", _d * 9),
                               ("bias_sigma", _d * 3), ("bias_sigma_calibrated", _d * 3),
                               ("scale_sigma_ppm", _d * 3), ("nonorthogonality_sigma_deg", _d * 3),
                               ("nonorthogonality_deg", _d * 3), ("imu_tk_T", _d * 9), ("imu_tk_k", _d * 3),
                               ("noise_known", _int), ("reduced_chi2", _d), ("iterations", _int),
                               ("function_evaluations", _int), ("solver_runs", _int), ("final_cost", _d),
                               ("initial_cost", _d), ("pose_count", _sz), ("distinct_directions", _sz),
                               ("coverage", _d), ("octants_covered", _int), ("rms_before", _d),
                               ("rms_after", _d), ("max_abs_after", _d),
                               ("covariance_source", ctypes.c_char_p), ("solver_status", ctypes.c_char_p),
                               ("initialisation", ctypes.c_char_p), ("still_intervals", _sz)])
_EllOptions = _S("_EllOptions", [("target", _d), ("reject_sigma", _d), ("coplanar_tolerance", _d),
                                 ("min_cell_fraction", _d), ("min_scatter_ratio", _d),
                                 ("min_determinacy", _d), ("not_ellipsoid_rms", _d)])
_Coverage = _S("_Coverage", [("directions", _sz), ("cells_hit", _sz), ("cells_total", _sz),
                             ("cell_fraction", _d), ("scatter_eigenvalues", _d * 3), ("scatter_ratio", _d)])
_EllInfo = _S("_EllInfo", [("coefficients", _d * 10), ("center", _d * 3), ("shape", _d * 9),
                           ("a_inv", _d * 9), ("radii", _d * 3), ("axes", _d * 9),
                           ("constraint_margin", _d), ("determinacy", _d), ("target", _d),
                           ("mean_magnitude", _d), ("sigma_magnitude", _d), ("used", _sz),
                           ("rejected_count", _sz), ("rms_before", _d), ("rms_after", _d),
                           ("max_abs_after", _d), ("coverage", _Coverage), ("poor_coverage", _int)])
_Correction = _S("_Correction", [("angle_rad", _d), ("axis", _d * 3), ("body_axis", _d * 3),
                                 ("dominant_axis", _int), ("dominant_sign", _int),
                                 ("axis_words", ctypes.c_char_p), ("body_words", ctypes.c_char_p)])
_MonitorOptions = _S("_MonitorOptions", [("window_s", _d), ("sample_rate_hz", _d), ("max_sample_rate_hz", _d),
                                         ("still_accel_variance", _d), ("still_gyro_variance", _d),
                                         ("still_max_gyro_rate", _d), ("use_gyro", _int),
                                         ("required_up", _d * 3), ("tolerance_rad", _d),
                                         ("accel_calibration", _vp), ("gyro_calibration", _vp),
                                         ("expected_magnitude", _d), ("spike_sigma", _d),
                                         ("accel_full_scale", _d), ("gyro_full_scale", _d)])
_Feedback = _S("_Feedback", [("t_s", _d), ("window_samples", _sz), ("window_full", _int),
                             ("sample_rate_hz", _d), ("still", _int), ("still_duration_s", _d),
                             ("accel_mean", _d * 3), ("accel_variance", _d), ("has_gyro", _int),
                             ("gyro_mean", _d * 3), ("gyro_variance", _d), ("spikes", _sz),
                             ("saturated", _sz), ("rejected_samples", ctypes.c_uint64),
                             ("last_rejected", _int), ("required_up", _d * 3), ("tolerance_rad", _d),
                             ("valid", _int), ("up", _d * 3), ("magnitude", _d), ("magnitude_error", _d),
                             ("nearest_pose", _int), ("nearest_pose_angle_rad", _d), ("angle_rad", _d),
                             ("within_tolerance", _int), ("abnormal", _int), ("placed_ok", _int),
                             ("axis_to_vertical_rad", _d * 3), ("correction", _Correction)])
_PlacementOptions = _S("_PlacementOptions", [("allow_unknown_sensors", _int)])
_PlacementSummary = _S("_PlacementSummary", [("pass_", _int), ("sensor_count", _sz), ("joint_count", _sz),
                                             ("list_count", _sz * 4), ("text", ctypes.c_char_p)])
_SensorPlacement = _S("_SensorPlacement", [("name", ctypes.c_char_p), ("status", _int), ("pass_", _int),
                                           ("measured_up", _d * 3), ("required_up", _d * 3),
                                           ("error_rad", _d), ("tolerance_rad", _d), ("nearest_pose", _int),
                                           ("correction", _Correction), ("message", ctypes.c_char_p)])
_JointPlacement = _S("_JointPlacement", [("name", ctypes.c_char_p), ("sensor_a", ctypes.c_char_p),
                                         ("sensor_b", ctypes.c_char_p), ("status", _int), ("pass_", _int),
                                         ("inclination_rad", _d), ("expected_rad", _d), ("error_rad", _d),
                                         ("tolerance_rad", _d), ("message", ctypes.c_char_p)])

_SessionOptions = _S("_SessionOptions", [("method", _int), ("still_time_s", _d), ("tolerance_rad", _d),
                                         ("min_separation_rad", _d), ("poses", _sz), ("any_order", _int),
                                         ("settle_s", _d), ("repeat_rejection_s", _d), ("max_drift_rad", _d),
                                         ("event_capacity", _sz), ("monitor", _vp), ("gravity", _d),
                                         ("input_gravity", _d), ("has_gram_schmidt_bias", _int),
                                         ("gram_schmidt_bias", _d * 3)])
_SessionEvent = _S("_SessionEvent", [("kind", _int), ("t_s", _d), ("state", _int), ("pose", _int),
                                     ("has_wanted", _int), ("wanted", _int), ("has_actual", _int),
                                     ("actual", _int), ("up", _d * 3), ("angle_rad", _d), ("progress_pct", _d),
                                     ("overall_pct", _d), ("captured_count", _int), ("required_count", _int),
                                     ("reason", _int), ("residual_rms", _d), ("residual_max", _d),
                                     ("message", ctypes.c_char * 200)])
_SessionStatus = _S("_SessionStatus", [("state", _int), ("required_count", _int), ("captured_count", _int),
                                       ("has_wanted", _int), ("wanted", _int), ("pending_events", _sz),
                                       ("dropped_events", ctypes.c_uint64), ("missing", ctypes.c_char_p),
                                       ("error", ctypes.c_char_p)])

P = ctypes.POINTER
_VP = P(_vp)
_fn("imucal_version_number", [], ctypes.c_uint)
_fn("imucal_version_string", [], ctypes.c_char_p)
_fn("imucal_status_string", [_int], ctypes.c_char_p)
_fn("imucal_calibration_create_identity", [_VP])
_fn("imucal_calibration_create", [_pd, _pd, _VP])
_fn("imucal_calibration_destroy", [_vp], None)
_fn("imucal_calibration_get", [_vp, _pd, _pd])
_fn("imucal_calibration_load", [ctypes.c_char_p, _int, _VP])
_fn("imucal_calibration_save_json", [_vp, ctypes.c_char_p, _int, _d, ctypes.c_char_p])
_fn("imucal_calibration_save_csv", [_vp, ctypes.c_char_p])
_fn("imucal_calibration_save", [_vp, ctypes.c_char_p, _int, _d, ctypes.c_char_p])
_fn("imucal_calibration_apply", [_vp, _pd, _pd])
_fn("imucal_calibration_apply_aos_f64", [_vp, _pd, _pd, _sz])
_fn("imucal_calibration_apply_aos_f32", [_vp, _pf, _pf, _sz])
_fn("imucal_calibration_apply_soa_f64", [_vp, _pd, _pd, _pd, _pd, _pd, _pd, _sz])
_fn("imucal_calibration_apply_soa_f32", [_vp, _pf, _pf, _pf, _pf, _pf, _pf, _sz])
_fn("imucal_calibration_inverse", [_vp, _VP])
_fn("imucal_calibration_to_imu_tk", [_vp, _pd, _pd, _pd, _pd])
_fn("imucal_calibration_to_ferraris", [_vp, _pd, _pd, _pd])
_fn("imucal_calibration_from_ferraris", [_pd, _pd, _pd, _VP])
_fn("imucal_block_stats_compute", [_pd, _sz, P(_BlockStats)])
_fn("imucal_bias_three_pose", [_pd, _pd])
_fn("imucal_bias_six_position", [_pd, _pd])
_fn("imucal_gram_schmidt_options_init", [P(_GsOptions)], None)
_fn("imucal_gram_schmidt_calibrate", [_pd, _pd, P(_GsOptions), _VP, P(_GsInfo)])
_fn("imucal_tilt_from_accel", [_pd, P(_Tilt)])
_fn("imucal_inclination_between", [_pd, _pd, _pd])
_fn("imucal_still_options_init", [P(_StillOptions)], None)
_fn("imucal_still_detect", [P(_RecordingView), P(_StillOptions), _VP])
_fn("imucal_still_detection_destroy", [_vp], None)
_fn("imucal_still_detection_summary", [_vp, P(_StillSummary)])
_fn("imucal_still_detection_interval", [_vp, _sz, P(_StillInterval)])
_fn("imucal_still_detection_rejected", [_vp, _sz, _psz, _psz, _pcc])
_fn("imucal_six_position_options_init", [P(_SixOptions)], None)
_fn("imucal_six_position_calibrate", [_pd, P(_SixOptions), _VP])
_fn("imucal_six_position_run", [P(_RecordingView), P(_SixOptions), P(_StillOptions), _VP])
_fn("imucal_six_position_destroy", [_vp], None)
_fn("imucal_six_position_calibration", [_vp, _int, _VP])
_fn("imucal_six_position_get_info", [_vp, P(_SixInfo)])
_fn("imucal_six_position_warning_count", [_vp, _psz])
_fn("imucal_six_position_warning", [_vp, _sz, _pcc])
_fn("imucal_ferraris_options_init", [P(_FerrarisOptions)], None)
_fn("imucal_ferraris_calibrate", [P(_RecordingView), _psz, P(_FerrarisOptions), P(_StillOptions), _VP])
_fn("imucal_ferraris_destroy", [_vp], None)
_fn("imucal_ferraris_accel_calibration", [_vp, _VP])
_fn("imucal_ferraris_gyro_calibration", [_vp, _VP])
_fn("imucal_ferraris_get_info", [_vp, P(_FerrarisInfo)])
_fn("imucal_ferraris_apply_gyro", [_vp, _pd, _pd, _pd])
_fn("imucal_ferraris_warning_count", [_vp, _psz])
_fn("imucal_ferraris_warning", [_vp, _sz, _pcc])
_fn("imucal_ferraris_load_sections", [ctypes.c_char_p, _psz])
_fn("imucal_gyro_multi_position_options_init", [P(_GyroMPOptions)], None)
_fn("imucal_imu_multi_position_run", [P(_RecordingView), P(_MultiOptions), P(_GyroMPOptions), P(_StillOptions), _VP])
_fn("imucal_imu_multi_position_destroy", [_vp], None)
_fn("imucal_imu_multi_position_calibration", [_vp, _int, _VP])
_fn("imucal_imu_multi_position_gyro_info", [_vp, P(_GyroMPInfo)])
_fn("imucal_imu_multi_position_transition", [_vp, _sz, P(_GyroTransition)])
_fn("imucal_imu_multi_position_warning_count", [_vp, _psz])
_fn("imucal_imu_multi_position_warning", [_vp, _sz, _pcc])
_fn("imucal_multi_position_options_init", [P(_MultiOptions)], None)
_fn("imucal_multi_position_calibrate", [_pd, _pd, _psz, _sz, P(_MultiOptions), _VP])
_fn("imucal_multi_position_run", [P(_RecordingView), P(_MultiOptions), P(_StillOptions), _VP])
_fn("imucal_multi_position_destroy", [_vp], None)
_fn("imucal_multi_position_calibration", [_vp, _VP])
_fn("imucal_multi_position_get_info", [_vp, P(_MultiInfo)])
_fn("imucal_multi_position_warning_count", [_vp, _psz])
_fn("imucal_multi_position_warning", [_vp, _sz, _pcc])
_fn("imucal_ellipsoid_options_init", [P(_EllOptions)], None)
_fn("imucal_ellipsoid_options_magneto", [P(_EllOptions), _d], None)
_fn("imucal_ellipsoid_options_calibrate3", [P(_EllOptions), _d], None)
_fn("imucal_sphere_coverage_compute", [_pd, _sz, P(_Coverage)])
_fn("imucal_ellipsoid_fit", [_pd, _sz, P(_EllOptions), _VP])
_fn("imucal_ellipsoid_destroy", [_vp], None)
_fn("imucal_ellipsoid_calibration", [_vp, _VP])
_fn("imucal_ellipsoid_get_info", [_vp, P(_EllInfo)])
_fn("imucal_ellipsoid_rejected", [_vp, _sz, _psz])
_fn("imucal_ellipsoid_warning_count", [_vp, _psz])
_fn("imucal_ellipsoid_warning", [_vp, _sz, _pcc])
_fn("imucal_canonical_pose_name", [_int], ctypes.c_char_p)
_fn("imucal_canonical_up", [_int, _pd])
_fn("imucal_pose_correction_compute", [_pd, _pd, P(_Correction)])
_fn("imucal_pose_monitor_options_init", [P(_MonitorOptions)], None)
_fn("imucal_pose_monitor_options_set_units", [P(_MonitorOptions), _d, _d])
_fn("imucal_pose_monitor_create", [P(_MonitorOptions), _VP])
_fn("imucal_pose_monitor_destroy", [_vp], None)
_fn("imucal_pose_monitor_push", [_vp, _d, _pd, _pd, P(_Feedback)])
_fn("imucal_pose_monitor_push_batch", [_vp, _pd, _pd, _pd, _sz, P(_Feedback)])
_fn("imucal_pose_monitor_feedback", [_vp, P(_Feedback)])
_fn("imucal_pose_monitor_reset", [_vp])
_fn("imucal_pose_monitor_capacity", [_vp, _psz])
_fn("imucal_placement_options_init", [P(_PlacementOptions)], None)
_fn("imucal_placement_load", [ctypes.c_char_p, P(_PlacementOptions), _VP])
_fn("imucal_placement_parse", [ctypes.c_char_p, ctypes.c_char_p, P(_PlacementOptions), _VP])
_fn("imucal_placement_destroy", [_vp], None)
_fn("imucal_placement_model_size", [_vp, _psz, _psz])
_fn("imucal_placement_sensor_name", [_vp, _sz, _pcc])
_fn("imucal_placement_joint_name", [_vp, _sz, _pcc])
_fn("imucal_placement_set_reading", [_vp, ctypes.c_char_p, _pd, _int])
_fn("imucal_placement_set_monitor", [_vp, ctypes.c_char_p, _vp])
_fn("imucal_placement_clear_readings", [_vp])
_fn("imucal_placement_check", [_vp, P(_int)])
_fn("imucal_placement_report_summary", [_vp, P(_PlacementSummary)])
_fn("imucal_placement_report_sensor", [_vp, _sz, P(_SensorPlacement)])
_fn("imucal_placement_report_joint", [_vp, _sz, P(_JointPlacement)])
_fn("imucal_placement_report_list", [_vp, _int, _sz, _pcc])
_fn("imucal_session_options_init", [P(_SessionOptions)], None)
_fn("imucal_session_create", [P(_SessionOptions), _VP])
_fn("imucal_session_destroy", [_vp], None)
_fn("imucal_session_push", [_vp, _d, _pd, _pd, P(_int)])
_fn("imucal_session_poll", [_vp, P(_SessionEvent), P(_int)])
_fn("imucal_session_capture_now", [_vp])
_fn("imucal_session_redo", [_vp, _int])
_fn("imucal_session_cancel", [_vp])
_fn("imucal_session_get_status", [_vp, P(_SessionStatus)])
_fn("imucal_session_feedback", [_vp, P(_Feedback)])
_fn("imucal_session_calibration", [_vp, _VP])

# --------------------------------------------------------------------------- helpers


def version() -> str:
    """The loaded library's version string, e.g. "0.1.0"."""
    return _str(_lib.imucal_version_string())


def _numbers(name, a):
    """`a` as a numpy array of numbers (integer or floating dtype); ValueError naming `name` for
    anything else (bool, complex, object, strings, ragged lists)."""
    if not isinstance(a, np.ndarray):
        try:
            a = np.asarray(a)
        except (ValueError, TypeError) as e:
            raise _ArgumentError("%s is not an array of numbers (%s)" % (name, e)) from None
    if a.dtype.kind not in "iuf":
        raise _ArgumentError("%s has dtype %s; expected numbers (an integer or floating-point dtype)"
                         % (name, a.dtype))
    return a


def _as_input(name, a, floats=(np.float64,)):
    """An input array for the C API: `a` itself when it is a C-contiguous, aligned array of a
    dtype in `floats` (native byte order); else a C-contiguous copy (a cost of O(n) time and
    memory, see the module's documentation) of the same dtype when it is one of `floats`
    (a strided float32 view stays float32), of float64 otherwise."""
    a = _numbers(name, a)
    native = a.dtype in [np.dtype(t) for t in floats]
    if native and a.flags["C_CONTIGUOUS"] and a.flags["ALIGNED"]:
        return a
    return np.array(a, dtype=a.dtype if native else np.float64, order="C")  # always a copy


def _shape_check(name, a, shape_text, ok):
    if not ok:
        raise _ArgumentError("%s must have shape %s, not %s" % (name, shape_text, a.shape))


def _samples(name, a, cols=3, allow=(np.float64,)):
    """An input array of shape (n, cols) ((n,) when cols is None), of a dtype in `allow` as it
    is, any other numbers converted to float64 (a copy)."""
    a = _numbers(name, a)
    if cols is None:
        _shape_check(name, a, "(n,)", a.ndim == 1)
    else:
        _shape_check(name, a, "(n, %d)" % cols, a.ndim == 2 and a.shape[1] == cols)
    return _as_input(name, a, allow)


def _writeable_out(out, a, name="out", what="samples", source=None):
    """Checks an output array for the results of input `a` (already converted): a numpy array
    of a's shape and dtype, writeable, C-contiguous and aligned (never converted: the results
    go into the caller's memory), and either `a` itself (in place) or not overlapping it.
    `source` is the caller's input before conversion (for the message)."""
    if not isinstance(out, np.ndarray):
        raise _ArgumentError("%s must be a numpy array, not %s" % (name, type(out).__name__))
    if not out.flags["WRITEABLE"]:
        raise _ArgumentError("%s is read-only (its writeable flag is False, e.g. a np.memmap opened with "
                         "mode='r' or a broadcast view): pass a writeable array, or out=None for a "
                         "new one" % name)
    if out.dtype != a.dtype:
        conv = ""
        if source is not None and getattr(source, "dtype", a.dtype) != a.dtype:
            conv = " (converted from %s)" % source.dtype
        raise _ArgumentError("%s has dtype %s; %s have %s%s" % (name, out.dtype, what, a.dtype, conv))
    if out.shape != a.shape:
        raise _ArgumentError("%s has shape %s, %s %s" % (name, out.shape, what, a.shape))
    if not out.flags["C_CONTIGUOUS"] or not out.flags["ALIGNED"]:
        raise _ArgumentError("%s must be a C-contiguous array (results are written in place, not "
                         "through a copy; use out=None for a new array)" % name)
    if out.ctypes.data != a.ctypes.data and np.may_share_memory(out, a):
        raise _ArgumentError("%s overlaps %s without being the same array (only exact in-place is "
                         "allowed)" % (name, what))
    return out


def _ptr(a):
    return a.ctypes.data_as(_pf if a.dtype == np.float32 else _pd)


def _vec(name, v, n=3):
    a = np.ascontiguousarray(_numbers(name, v), dtype=np.float64).reshape(-1)
    if a.size != n:
        raise _ArgumentError("%s must hold %d numbers, not %d" % (name, n, a.size))
    return a


def _bytes(s):
    return os.fsencode(s) if not isinstance(s, bytes) else s


def _set_fields(struct, kw, what):
    for k, v in kw.items():
        if k == "struct_size" or k not in dict(struct._fields_):
            raise TypeError("unknown %s option %r" % (what, k))
        f = getattr(struct, k)
        if isinstance(f, ctypes.Array):
            f[:] = list(_vec(k, v, len(f)))
        else:
            setattr(struct, k, v)
    return struct


class _Handle:
    """The owner of one C handle, released by close(), by `with` or when collected."""

    _destroy: Any = None

    def __init__(self, handle: Any) -> None:
        self._h = handle

    def close(self) -> None:
        """Releases the C handle now (otherwise when the object is collected)."""
        if getattr(self, "_h", None):
            type(self)._destroy(self._h)
            self._h = None

    def __del__(self) -> None:
        self.close()

    def __enter__(self: Any) -> Any:
        """Returns self; the handle is released when the `with` block ends."""
        return self

    def __exit__(self, *exc: Any) -> None:
        """Releases the handle."""
        self.close()

    def _warnings(self, count_fn, get_fn):
        n = _sz()
        _check(count_fn(self._h, ctypes.byref(n)))
        out = []
        for i in range(n.value):
            p = ctypes.c_char_p()
            _check(get_fn(self._h, i, ctypes.byref(p)))
            out.append(_str(p.value))
        return out


def _new(create, *args):
    h = _vp()
    _check(create(*args, ctypes.byref(h)))
    return h


# --------------------------------------------------------------------------- calibration


class Calibration(_Handle):
    """A triad calibration: calibrated = S (raw - b)."""

    _destroy = _lib.imucal_calibration_destroy

    def __init__(self, S: Optional[ArrayLike] = None, b: Optional[ArrayLike] = None,
                 _handle: Optional[ctypes.c_void_p] = None) -> None:
        """S: the 3x3 matrix (9 numbers, row-major), b: the bias (3 numbers; default 0); neither:
        the identity. Non-finite values raise InvalidArgumentError."""
        if _handle is not None:
            super().__init__(_handle)
        elif S is None and b is None:
            super().__init__(_new(_lib.imucal_calibration_create_identity))
        else:
            S = _vec("S", S, 9)
            b = _vec("b", np.zeros(3) if b is None else b, 3)
            super().__init__(_new(_lib.imucal_calibration_create, _ptr(S), _ptr(b)))

    @classmethod
    def load(cls, path: PathLike, triad: int = TRIAD_ACCELEROMETER) -> "Calibration":
        """Loads one triad of a JSON calibration file or the reference CSV."""
        return cls(_handle=_new(_lib.imucal_calibration_load, _bytes(path), triad))

    @classmethod
    def from_ferraris(cls, R: ArrayLike, k: ArrayLike, b: ArrayLike) -> "Calibration":
        """A calibration from the Ferraris form calibrated = R^-1 K^-1 (raw - b)."""
        R, k, b = _vec("R", R, 9), _vec("k", k), _vec("b", b)
        return cls(_handle=_new(_lib.imucal_calibration_from_ferraris, _ptr(R), _ptr(k), _ptr(b)))

    @property
    def S(self) -> F64:
        """The 3x3 matrix S of calibrated = S (raw - b) (a new array)."""
        S = np.zeros(9)
        _check(_lib.imucal_calibration_get(self._h, _ptr(S), None))
        return S.reshape(3, 3)

    @property
    def b(self) -> F64:
        """The bias b (3,) of calibrated = S (raw - b) (a new array)."""
        b = np.zeros(3)
        _check(_lib.imucal_calibration_get(self._h, None, _ptr(b)))
        return b

    def save_json(self, path: PathLike, triad: int = TRIAD_ACCELEROMETER, gravity: float = 1.0,
                  method: str = "") -> None:
        """Saves as an imucal JSON file holding one block (`triad`), atomically. gravity: the
        magnitude of the calibrated output at rest; method: free text. To save several blocks
        in one file use imucal.save_calibration_file()."""
        _check(_lib.imucal_calibration_save_json(self._h, _bytes(path), triad, gravity, method.encode()))

    def save_csv(self, path: PathLike) -> None:
        """Saves as the reference tool's CSV (3 rows of S, then b), atomically."""
        _check(_lib.imucal_calibration_save_csv(self._h, _bytes(path)))

    def save(self, path: PathLike, triad: int = TRIAD_ACCELEROMETER, gravity: float = 1.0,
             method: str = "") -> None:
        """Saves in the format the name asks for: .json (any triad) or .csv (the reference
        CSV: accelerometer with gravity 1 only); other names are refused. load() reads it back."""
        _check(_lib.imucal_calibration_save(self._h, _bytes(path), triad, gravity, method.encode()))

    def apply(self, samples: ArrayLike, out: Optional[np.ndarray] = None) -> np.ndarray:
        """Applies to samples of shape (n, 3) (also a single 3-vector). float64 and float32 are
        computed in their type without a copy; other numbers (e.g. int16 counts) and
        non-contiguous views are converted to a float64 copy first. out: None (a new array) or
        a writeable C-contiguous array of the shape and dtype of the results, which may be
        `samples` itself (in place). Returns out."""
        source = samples
        samples = _numbers("samples", samples)
        if samples.ndim == 1 and samples.shape == (3,) and out is None:
            return self.apply(samples.reshape(1, 3).astype(np.float64, copy=True))[0]
        samples = _samples("samples", samples, allow=(np.float64, np.float32))
        if out is None:
            out = np.empty_like(samples)
        _writeable_out(out, samples, source=source)
        f = _lib.imucal_calibration_apply_aos_f32 if samples.dtype == np.float32 else _lib.imucal_calibration_apply_aos_f64
        _check(f(self._h, _ptr(samples), _ptr(out), samples.shape[0]))
        return out

    def apply_soa(self, x: ArrayLike, y: ArrayLike, z: ArrayLike,
                  out: Optional[Tuple[np.ndarray, np.ndarray, np.ndarray]] = None
                  ) -> Tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Applies to separate x, y, z arrays (1-D, same length and dtype; float64 or float32
        without a copy, other numbers or strided views converted to float64 copies).
        out: None or a tuple of three writeable arrays (each may be its input). Returns (x', y', z')."""
        x, y, z = _soa_inputs(x, y, z)
        out = _soa_out(out, (x, y, z))
        f = _lib.imucal_calibration_apply_soa_f32 if x.dtype == np.float32 else _lib.imucal_calibration_apply_soa_f64
        _check(f(self._h, _ptr(x), _ptr(y), _ptr(z), _ptr(out[0]), _ptr(out[1]), _ptr(out[2]), x.shape[0]))
        return out

    def inverse(self) -> "Calibration":
        """The inverse mapping raw = S^-1 calibrated + b, as a Calibration."""
        return Calibration(_handle=_new(_lib.imucal_calibration_inverse, self._h))

    def to_imu_tk(self) -> Tuple[F64, F64, F64, F64]:
        """(T, k, b, frame_rotation) with S = Q T K."""
        T, k, b, Q = np.zeros(9), np.zeros(3), np.zeros(3), np.zeros(9)
        _check(_lib.imucal_calibration_to_imu_tk(self._h, _ptr(T), _ptr(k), _ptr(b), _ptr(Q)))
        return T.reshape(3, 3), k, b, Q.reshape(3, 3)

    def to_ferraris(self) -> Tuple[F64, F64, F64]:
        """(R, k, b) with calibrated = R^-1 K^-1 (raw - b)."""
        R, k, b = np.zeros(9), np.zeros(3), np.zeros(3)
        _check(_lib.imucal_calibration_to_ferraris(self._h, _ptr(R), _ptr(k), _ptr(b)))
        return R.reshape(3, 3), k, b


def _soa_inputs(x, y, z):
    """x, y, z as input arrays of one shape (n,) and one dtype (converted alike)."""
    src = [_numbers(name, a) for name, a in (("x", x), ("y", y), ("z", z))]
    for name, a in zip(("x", "y", "z"), src):
        _shape_check(name, a, "(n,)", a.ndim == 1)
        if a.shape != src[0].shape or a.dtype != src[0].dtype:
            raise _ArgumentError("%s must have the shape and dtype of x (%s %s)" % (name, src[0].shape, src[0].dtype))
    conv = [_as_input(name, a, (np.float64, np.float32)) for name, a in zip(("x", "y", "z"), src)]
    if len({a.dtype for a in conv}) != 1:  # one converted (e.g. strided), another not
        conv = [np.ascontiguousarray(a, dtype=np.float64) for a in conv]
    return tuple(conv)


def _soa_out(out, xyz):
    """out: None (three new arrays) or three writeable arrays for the results of x, y, z."""
    if out is None:
        return tuple(np.empty_like(a) for a in xyz)
    if len(out) != 3:
        raise _ArgumentError("out must be a tuple of three arrays")
    return tuple(_writeable_out(o, a, "out[%d]" % i, n) for i, (o, a, n) in enumerate(zip(out, xyz, "xyz")))


def _calibration_from(getter, h, *args):
    return Calibration(_handle=_new(getter, h, *args))


def block_stats(samples: ArrayLike) -> Dict[str, Any]:
    """Per-axis statistics (dict: count, mean, min, max, std, u_a) of (n, 3) samples (float64;
    other numbers are converted to a float64 copy)."""
    samples = _samples("samples", samples)
    st = _BlockStats()
    _check(_lib.imucal_block_stats_compute(_ptr(samples), samples.shape[0], ctypes.byref(st)))
    return st.to_dict()


def bias_three_pose(pose_means: ArrayLike) -> F64:
    """The bias from the means (3 x 3) of the +X, +Y, +Z up poses (imucal_bias_three_pose)."""
    m = _vec("pose_means", pose_means, 9)
    b = np.zeros(3)
    _check(_lib.imucal_bias_three_pose(_ptr(m), _ptr(b)))
    return b


def bias_six_position(pose_means: ArrayLike) -> F64:
    """The bias from the means (6 x 3) of the six poses +X, -X, +Y, -Y, +Z, -Z up: the midpoint
    of each axis' up and down readings (imucal_bias_six_position)."""
    m = _vec("pose_means", pose_means, 18)
    b = np.zeros(3)
    _check(_lib.imucal_bias_six_position(_ptr(m), _ptr(b)))
    return b


def gram_schmidt(pose_means: ArrayLike, bias: Optional[ArrayLike] = None,
                 **options: float) -> Tuple["Calibration", Dict[str, Any]]:
    """Gram-Schmidt 3-pose calibration from the +X, +Y, +Z up means (3 x 3). Returns
    (Calibration, info dict). options: gravity, input_gravity, magnitude_tolerance, ..."""
    m = _vec("pose_means", pose_means, 9)
    o = _GsOptions()
    _lib.imucal_gram_schmidt_options_init(ctypes.byref(o))
    _set_fields(o, options, "gram-schmidt")
    info = _GsInfo()
    b = None if bias is None else _vec("bias", bias)
    h = _vp()
    _check(_lib.imucal_gram_schmidt_calibrate(_ptr(m), None if b is None else _ptr(b), ctypes.byref(o),
                                              ctypes.byref(h), ctypes.byref(info)))
    return Calibration(_handle=h), info.to_dict()


def tilt(accel: ArrayLike) -> Dict[str, Any]:
    """Tilt of a still sensor (dict: up, magnitude, axis_to_vertical_rad, roll_rad, pitch_rad)."""
    a = _vec("accel", accel)
    t = _Tilt()
    _check(_lib.imucal_tilt_from_accel(_ptr(a), ctypes.byref(t)))
    return t.to_dict()


def inclination_between(accel_a: ArrayLike, accel_b: ArrayLike) -> float:
    """The angle (radians) between the up directions of two still accelerometer readings."""
    a, b = _vec("accel_a", accel_a), _vec("accel_b", accel_b)
    r = _d()
    _check(_lib.imucal_inclination_between(_ptr(a), _ptr(b), ctypes.byref(r)))
    return r.value


# --------------------------------------------------------------------------- recordings


class RecordingView:
    """A recording over numpy arrays (C-contiguous float64 ones are not copied by Python; other
    numbers, e.g. int16 counts, are converted to float64 copies held by the view; the library
    copies during a call). t_s: (n,); accel, gyro, mag: (n, 3) (gyro and mag optional)."""

    def __init__(self, t_s: ArrayLike, accel: ArrayLike, gyro: Optional[ArrayLike] = None,
                 mag: Optional[ArrayLike] = None) -> None:
        """t_s: (n,) seconds, strictly increasing; accel, gyro, mag: (n, 3) each (gyro and mag
        optional). ValueError names an argument of the wrong shape or length."""
        t_s = _samples("t_s", t_s, cols=None)
        accel = _samples("accel", accel)
        n = t_s.shape[0]
        if accel.shape[0] != n:
            raise _ArgumentError("accel has %d samples, t_s %d" % (accel.shape[0], n))
        if gyro is not None:
            gyro = _samples("gyro", gyro)
        if mag is not None:
            mag = _samples("mag", mag)
        for name, a in (("gyro", gyro), ("mag", mag)):
            if a is not None and a.shape[0] != n:
                raise _ArgumentError("%s has %d samples, t_s %d" % (name, a.shape[0], n))
        self._keep = (t_s, accel, gyro, mag)
        self.view = _RecordingView(count=n, t_s=_ptr(t_s), accel=_ptr(accel),
                                   gyro=_ptr(gyro) if gyro is not None else None,
                                   mag=_ptr(mag) if mag is not None else None)


def _still_options(still):
    o = _StillOptions()
    _lib.imucal_still_options_init(ctypes.byref(o))
    return _set_fields(o, still or {}, "still")


class StillDetection(_Handle):
    """Still intervals of a recording: .summary (dict), .intervals (list of dicts), .rejected."""

    _destroy = _lib.imucal_still_detection_destroy

    def __init__(self, recording: RecordingView, **options: Any) -> None:
        """Detects the still intervals of `recording`; options: the fields of
        imucal_still_options (window_s, min_duration_s, accel_threshold, ...)."""
        o = _still_options(options)
        super().__init__(_new(_lib.imucal_still_detect, ctypes.byref(recording.view), ctypes.byref(o)))
        s = _StillSummary()
        _check(_lib.imucal_still_detection_summary(self._h, ctypes.byref(s)))
        self.summary = s.to_dict()
        self.intervals = []
        for i in range(s.interval_count):
            iv = _StillInterval()
            _check(_lib.imucal_still_detection_interval(self._h, i, ctypes.byref(iv)))
            self.intervals.append(iv.to_dict())
        self.rejected = []
        for i in range(s.rejected_count):
            b, e, r = _sz(), _sz(), ctypes.c_char_p()
            _check(_lib.imucal_still_detection_rejected(self._h, i, ctypes.byref(b), ctypes.byref(e), ctypes.byref(r)))
            self.rejected.append({"begin": b.value, "end": e.value, "reason": _str(r.value)})


# --------------------------------------------------------------------------- methods


class SixPosition(_Handle):
    """Six-position calibration (closed form and least squares). Build with from_means() or
    from_recording(); .calibration(least_squares=False), .info (dict), .warnings."""

    _destroy = _lib.imucal_six_position_destroy

    @staticmethod
    def _options(options):
        o = _SixOptions()
        _lib.imucal_six_position_options_init(ctypes.byref(o))
        return _set_fields(o, options, "six-position")

    @classmethod
    def from_means(cls, pose_means: ArrayLike, **options: Any) -> "SixPosition":
        """pose_means: (6, 3), order +X, -X, +Y, -Y, +Z, -Z up."""
        m = _vec("pose_means", pose_means, 18)
        o = cls._options(options)
        return cls(_new(_lib.imucal_six_position_calibrate, _ptr(m), ctypes.byref(o)))

    @classmethod
    def from_recording(cls, recording: RecordingView, still: Optional[Mapping[str, Any]] = None,
                       **options: Any) -> "SixPosition":
        """Finds the six poses in a recording (still detection with the `still` options) and
        calibrates; options: the fields of imucal_six_position_options."""
        o, so = cls._options(options), _still_options(still)
        return cls(_new(_lib.imucal_six_position_run, ctypes.byref(recording.view), ctypes.byref(o), ctypes.byref(so)))

    def calibration(self, least_squares: bool = False) -> Calibration:
        """The closed-form calibration, or the least-squares one with least_squares=True."""
        return _calibration_from(_lib.imucal_six_position_calibration, self._h, 1 if least_squares else 0)

    @property
    def info(self) -> Dict[str, Any]:
        """The figures of imucal_six_position_info (residuals, pose errors, uncertainty, ...)."""
        i = _SixInfo()
        _check(_lib.imucal_six_position_get_info(self._h, ctypes.byref(i)))
        return i.to_dict()

    @property
    def warnings(self) -> List[str]:
        """The warnings of the fit, as sentences."""
        return self._warnings(_lib.imucal_six_position_warning_count, _lib.imucal_six_position_warning)


FERRARIS_SECTIONS = ("x_p", "x_a", "y_p", "y_a", "z_p", "z_a", "x_rot", "y_rot", "z_rot")


def load_ferraris_sections(path: PathLike) -> Dict[str, Tuple[int, int]]:
    """imucal's section list (JSON) as {name: (begin, end)}."""
    a = (_sz * 18)()
    _check(_lib.imucal_ferraris_load_sections(_bytes(path), a))
    return {n: (a[2 * i], a[2 * i + 1]) for i, n in enumerate(FERRARIS_SECTIONS)}


class Ferraris(_Handle):
    """Ferraris calibration of accelerometer and gyroscope from six still poses and a turn
    about each axis. Ferraris(recording, sections=None, still=None, **options): sections is
    None (found in the recording) or {name: (begin, end)} for the nine FERRARIS_SECTIONS;
    options are the fields of imucal_ferraris_options (gravity, rotation_angle_rad,
    gyro_output_unit 0 = rad/s / 1 = deg/s, nominal_gyro_sensitivity, ...).
    .accel_calibration(), .gyro_calibration() (S_g, b_g), .info (dict with g_sensitivity and
    1-sigma figures), .apply_gyro(raw_gyro, accel_calibrated), .warnings."""

    _destroy = _lib.imucal_ferraris_destroy

    def __init__(self, recording: RecordingView, sections: Optional[Mapping[str, Tuple[int, int]]] = None,
                 still: Optional[Mapping[str, Any]] = None, **options: Any) -> None:
        """Runs the Ferraris calibration (see the class documentation)."""
        o = _FerrarisOptions()
        _lib.imucal_ferraris_options_init(ctypes.byref(o))
        _set_fields(o, options, "ferraris")
        so = _still_options(still)
        sec = None
        if sections is not None:
            unknown = set(sections) - set(FERRARIS_SECTIONS)
            missing = [n for n in FERRARIS_SECTIONS if n not in sections]
            if unknown or missing:
                raise _ArgumentError("sections: unknown %s, missing %s" % (sorted(unknown), missing))
            sec = (_sz * 18)()
            for i, n in enumerate(FERRARIS_SECTIONS):
                b, e = sections[n]
                if int(b) < 0 or int(e) < 0:
                    raise _ArgumentError("sections: %s has a negative sample index" % n)
                sec[2 * i], sec[2 * i + 1] = int(b), int(e)
        super().__init__(_new(_lib.imucal_ferraris_calibrate, ctypes.byref(recording.view), sec,
                              ctypes.byref(o), ctypes.byref(so)))

    def accel_calibration(self) -> Calibration:
        """The accelerometer calibration."""
        return _calibration_from(_lib.imucal_ferraris_accel_calibration, self._h)

    def gyro_calibration(self) -> Calibration:
        """The gyroscope calibration (S_g, b_g; the g-sensitivity is in .info)."""
        return _calibration_from(_lib.imucal_ferraris_gyro_calibration, self._h)

    def apply_gyro(self, raw_gyro: ArrayLike, accel_calibrated: ArrayLike) -> F64:
        """S_g (raw - b_g - K_ga a) for one reading."""
        g, a = _vec("raw_gyro", raw_gyro), _vec("accel_calibrated", accel_calibrated)
        out = np.zeros(3)
        _check(_lib.imucal_ferraris_apply_gyro(self._h, _ptr(g), _ptr(a), _ptr(out)))
        return out

    @property
    def info(self) -> Dict[str, Any]:
        """The figures of imucal_ferraris_info, with the sections as {name: (begin, end)}."""
        i = _FerrarisInfo()
        _check(_lib.imucal_ferraris_get_info(self._h, ctypes.byref(i)))
        d = i.to_dict()
        d["sections"] = {n: (i.sections[2 * k], i.sections[2 * k + 1]) for k, n in enumerate(FERRARIS_SECTIONS)}
        return d

    @property
    def warnings(self) -> List[str]:
        """The warnings of the calibration, as sentences."""
        return self._warnings(_lib.imucal_ferraris_warning_count, _lib.imucal_ferraris_warning)


class MultiPosition(_Handle):
    """Multi-position calibration; from_means() or from_recording(); .calibration(), .info, .warnings."""

    _destroy = _lib.imucal_multi_position_destroy

    @staticmethod
    def _options(options):
        o = _MultiOptions()
        _lib.imucal_multi_position_options_init(ctypes.byref(o))
        if "weighting" in options and isinstance(options["weighting"], str):
            options = dict(options, weighting={"uniform": 0, "efficient": 1}[options["weighting"]])
        return _set_fields(o, options, "multi-position")

    @classmethod
    def from_means(cls, means: ArrayLike, u_a: Optional[ArrayLike] = None,
                   counts: Optional[ArrayLike] = None, **options: Any) -> "MultiPosition":
        """means: (n, 3) pose means; u_a: None or (n, 3) their uncertainties (float64; other
        numbers converted); counts: None or n whole numbers >= 0 (samples per pose)."""
        means = _samples("means", means)
        n = means.shape[0]
        if u_a is not None:
            u_a = _samples("u_a", u_a)
            if u_a.shape[0] != n:
                raise _ArgumentError("u_a has %d rows, means %d" % (u_a.shape[0], n))
        c = None
        if counts is not None:
            c = _numbers("counts", counts)
            if c.shape != (n,):
                raise _ArgumentError("counts must hold %d counts, not shape %s" % (n, c.shape))
            if not np.all(np.isfinite(c)) or np.any(c != np.floor(c)) or np.any(c < 0):
                raise _ArgumentError("counts must be whole numbers >= 0 (samples per pose), not %s" % (c,))
            c = np.ascontiguousarray(c, dtype=np.uintp)
        o = cls._options(options)
        return cls(_new(_lib.imucal_multi_position_calibrate, _ptr(means), None if u_a is None else _ptr(u_a),
                        None if c is None else c.ctypes.data_as(_psz), n, ctypes.byref(o)))

    @classmethod
    def from_recording(cls, recording: RecordingView, still: Optional[Mapping[str, Any]] = None,
                       **options: Any) -> "MultiPosition":
        """Finds the still poses of a recording (still detection with the `still` options) and
        fits; options: the fields of imucal_multi_position_options."""
        o, so = cls._options(options), _still_options(still)
        return cls(_new(_lib.imucal_multi_position_run, ctypes.byref(recording.view), ctypes.byref(o), ctypes.byref(so)))

    def calibration(self) -> Calibration:
        """The fitted calibration."""
        return _calibration_from(_lib.imucal_multi_position_calibration, self._h)

    @property
    def info(self) -> Dict[str, Any]:
        """The figures of imucal_multi_position_info (covariance as 9 x 9, ...)."""
        i = _MultiInfo()
        _check(_lib.imucal_multi_position_get_info(self._h, ctypes.byref(i)))
        d = i.to_dict()
        d["covariance"] = d["covariance"].reshape(9, 9)
        return d

    @property
    def warnings(self) -> List[str]:
        """The warnings of the fit, as sentences."""
        return self._warnings(_lib.imucal_multi_position_warning_count, _lib.imucal_multi_position_warning)


class ImuMultiPosition(_Handle):
    """Joint accelerometer + gyroscope multi-position calibration of a recording (no table, no
    turntable; raw counts with any zero offset work). ImuMultiPosition(recording, accel=None,
    gyro=None, still=None): dicts of the accelerometer (imucal_multi_position_options), gyroscope
    (imucal_gyro_multi_position_options: output_per_rad_s, bias_source, bias_refinement,
    estimate_g_sensitivity, ...) and still-detection fields. .accel_calibration(),
    .gyro_calibration() (the gyroscope in the accelerometer's frame), .info (gyro figures),
    .transitions (list of dicts), .warnings."""

    _destroy = _lib.imucal_imu_multi_position_destroy

    def __init__(self, recording: RecordingView, accel: Optional[Mapping[str, Any]] = None,
                 gyro: Optional[Mapping[str, Any]] = None,
                 still: Optional[Mapping[str, Any]] = None) -> None:
        """Runs the joint calibration (see the class documentation)."""
        ao = MultiPosition._options(accel or {})
        go = _GyroMPOptions()
        _lib.imucal_gyro_multi_position_options_init(ctypes.byref(go))
        _set_fields(go, gyro or {}, "gyro multi-position")
        so = _still_options(still)
        super().__init__(_new(_lib.imucal_imu_multi_position_run, ctypes.byref(recording.view),
                              ctypes.byref(ao), ctypes.byref(go), ctypes.byref(so)))

    def accel_calibration(self) -> Calibration:
        """The accelerometer calibration."""
        return _calibration_from(_lib.imucal_imu_multi_position_calibration, self._h, TRIAD_ACCELEROMETER)

    def gyro_calibration(self) -> Calibration:
        """The gyroscope calibration, in the accelerometer's frame."""
        return _calibration_from(_lib.imucal_imu_multi_position_calibration, self._h, TRIAD_GYROSCOPE)

    @property
    def info(self) -> Dict[str, Any]:
        """The gyroscope figures of imucal_gyro_multi_position_info (matrices reshaped)."""
        i = _GyroMPInfo()
        _check(_lib.imucal_imu_multi_position_gyro_info(self._h, ctypes.byref(i)))
        d = i.to_dict()
        d["covariance"] = d["covariance"].reshape(12, 12)
        d["S_sigma"] = d["S_sigma"].reshape(3, 3)
        d["g_sensitivity"] = d["g_sensitivity"].reshape(3, 3) if i.has_g_sensitivity else None
        d["g_sensitivity_sigma"] = d["g_sensitivity_sigma"].reshape(3, 3) if i.has_g_sensitivity else None
        return d

    @property
    def transitions(self) -> List[Dict[str, Any]]:
        """The rotations between still poses the gyroscope fit used or left out, as dicts."""
        out = []
        for k in range(self.info["transition_count"]):
            t = _GyroTransition()
            _check(_lib.imucal_imu_multi_position_transition(self._h, k, ctypes.byref(t)))
            out.append(t.to_dict())
        return out

    @property
    def warnings(self) -> List[str]:
        """The warnings of the calibration, as sentences."""
        return self._warnings(_lib.imucal_imu_multi_position_warning_count, _lib.imucal_imu_multi_position_warning)


class Ellipsoid(_Handle):
    """Ellipsoid fit (accelerometer turned slowly, magnetometer waved around).
    preset: None, "magneto" (with reject_sigma) or "calibrate3" (with target)."""

    _destroy = _lib.imucal_ellipsoid_destroy

    def __init__(self, points: ArrayLike, preset: Optional[str] = None, **options: Any) -> None:
        """Fits an ellipsoid to points (n, 3); options: the fields of imucal_ellipsoid_options."""
        points = _samples("points", points)
        o = _EllOptions()
        if preset == "magneto":
            _lib.imucal_ellipsoid_options_magneto(ctypes.byref(o), options.pop("reject_sigma", 2.0))
        elif preset == "calibrate3":
            _lib.imucal_ellipsoid_options_calibrate3(ctypes.byref(o), options.pop("target", 1000.0))
        elif preset is None:
            _lib.imucal_ellipsoid_options_init(ctypes.byref(o))
        else:
            raise _ArgumentError("preset must be None, 'magneto' or 'calibrate3', not %r" % (preset,))
        _set_fields(o, options, "ellipsoid")
        super().__init__(_new(_lib.imucal_ellipsoid_fit, _ptr(points), points.shape[0], ctypes.byref(o)))

    def calibration(self) -> Calibration:
        """The calibration mapping the ellipsoid onto the sphere of radius target."""
        return _calibration_from(_lib.imucal_ellipsoid_calibration, self._h)

    @property
    def info(self) -> Dict[str, Any]:
        """The figures of imucal_ellipsoid_info (center, radii, coverage, ...)."""
        i = _EllInfo()
        _check(_lib.imucal_ellipsoid_get_info(self._h, ctypes.byref(i)))
        return i.to_dict()

    @property
    def rejected(self) -> List[int]:
        """The indices of the points left out as outliers."""
        out = []
        for i in range(self.info["rejected_count"]):
            p = _sz()
            _check(_lib.imucal_ellipsoid_rejected(self._h, i, ctypes.byref(p)))
            out.append(p.value)
        return out

    @property
    def warnings(self) -> List[str]:
        """The warnings of the fit, as sentences."""
        return self._warnings(_lib.imucal_ellipsoid_warning_count, _lib.imucal_ellipsoid_warning)


# --------------------------------------------------------------------------- poses, monitor


def canonical_up(pose: int) -> F64:
    """The up direction (3,) of canonical pose 0..5 (+X, -X, +Y, -Y, +Z, -Z up)."""
    up = np.zeros(3)
    _check(_lib.imucal_canonical_up(pose, _ptr(up)))
    return up


def pose_correction(measured_up: ArrayLike, required_up: ArrayLike) -> Dict[str, Any]:
    """The rotation bringing measured_up onto required_up (dict: angle_rad, axis, body_axis, ...)."""
    m, r = _vec("measured_up", measured_up), _vec("required_up", required_up)
    c = _Correction()
    _check(_lib.imucal_pose_correction_compute(_ptr(m), _ptr(r), ctypes.byref(c)))
    return c.to_dict()


class PoseMonitor(_Handle):
    """Sliding-window pose monitor. Options as in imucal_pose_monitor_options (window_s,
    sample_rate_hz, required_up, tolerance_rad, ...); accel_calibration/gyro_calibration take
    Calibration objects; units=(accel_units_per_g, gyro_units_per_dps) scales the defaults."""

    _destroy = _lib.imucal_pose_monitor_destroy

    def __init__(self, accel_calibration: Optional[Calibration] = None,
                 gyro_calibration: Optional[Calibration] = None,
                 units: Optional[Tuple[float, float]] = None, **options: Any) -> None:
        """A monitor (see the class documentation)."""
        o = _MonitorOptions()
        _lib.imucal_pose_monitor_options_init(ctypes.byref(o))
        if units is not None:
            _check(_lib.imucal_pose_monitor_options_set_units(ctypes.byref(o), units[0], units[1]))
        _set_fields(o, options, "pose monitor")
        if accel_calibration is not None:
            o.accel_calibration = accel_calibration._h
        if gyro_calibration is not None:
            o.gyro_calibration = gyro_calibration._h
        super().__init__(_new(_lib.imucal_pose_monitor_create, ctypes.byref(o)))

    def push(self, t_s: float, accel: ArrayLike, gyro: Optional[ArrayLike] = None) -> Dict[str, Any]:
        """One sample; returns the feedback dict. A non-finite sample raises ImucalError
        (INVALID_ARGUMENT) and is counted in rejected_samples."""
        a = _vec("accel", accel)
        g = None if gyro is None else _vec("gyro", gyro)
        fb = _Feedback()
        _check(_lib.imucal_pose_monitor_push(self._h, t_s, _ptr(a), None if g is None else _ptr(g), ctypes.byref(fb)))
        return fb.to_dict()

    def push_batch(self, t_s: Optional[ArrayLike], accel: ArrayLike,
                   gyro: Optional[ArrayLike] = None) -> Dict[str, Any]:
        """n samples from arrays (t_s (n,) or None in fixed-rate mode; accel, gyro (n, 3);
        float64, other numbers converted to a float64 copy); returns the feedback after the last."""
        accel = _samples("accel", accel)
        n = accel.shape[0]
        if t_s is not None:
            t_s = _samples("t_s", t_s, cols=None)
            if t_s.shape[0] != n:
                raise _ArgumentError("t_s has %d samples, accel %d" % (t_s.shape[0], n))
        if gyro is not None:
            gyro = _samples("gyro", gyro)
            if gyro.shape[0] != n:
                raise _ArgumentError("gyro has %d samples, accel %d" % (gyro.shape[0], n))
        fb = _Feedback()
        _check(_lib.imucal_pose_monitor_push_batch(self._h, None if t_s is None else _ptr(t_s), _ptr(accel),
                                                   None if gyro is None else _ptr(gyro), n, ctypes.byref(fb)))
        return fb.to_dict()

    @property
    def feedback(self) -> Dict[str, Any]:
        """The feedback after the last sample (imucal_pose_feedback as a dict)."""
        fb = _Feedback()
        _check(_lib.imucal_pose_monitor_feedback(self._h, ctypes.byref(fb)))
        return fb.to_dict()

    def reset(self) -> None:
        """Empties the window (as after creation)."""
        _check(_lib.imucal_pose_monitor_reset(self._h))

    @property
    def capacity(self) -> int:
        """The number of samples the window holds."""
        c = _sz()
        _check(_lib.imucal_pose_monitor_capacity(self._h, ctypes.byref(c)))
        return c.value


# --------------------------------------------------------------------------- placement

SENSOR_STATUS = ["ok", "out of tolerance", "moving", "missing", "invalid reading"]
JOINT_STATUS = ["ok", "out of tolerance", "not checked"]
_LISTS = ["unknown", "missing", "moving", "invalid"]


class Placement(_Handle):
    """A placement model and its check. Placement.load(path) or Placement.parse(text)."""

    _destroy = _lib.imucal_placement_destroy

    @staticmethod
    def _options(allow_unknown_sensors):
        o = _PlacementOptions()
        _lib.imucal_placement_options_init(ctypes.byref(o))
        o.allow_unknown_sensors = 1 if allow_unknown_sensors else 0
        return o

    @classmethod
    def load(cls, path: PathLike, allow_unknown_sensors: bool = False) -> "Placement":
        """Loads a placement model file (errors name file:line:column)."""
        o = cls._options(allow_unknown_sensors)
        return cls(_new(_lib.imucal_placement_load, _bytes(path), ctypes.byref(o)))

    @classmethod
    def parse(cls, text: str, source_name: str = "<string>",
              allow_unknown_sensors: bool = False) -> "Placement":
        """Parses a placement model from text; errors name source_name:line:column."""
        o = cls._options(allow_unknown_sensors)
        return cls(_new(_lib.imucal_placement_parse, text.encode(), source_name.encode(), ctypes.byref(o)))

    def _names(self, fn, count):
        out = []
        for i in range(count):
            p = ctypes.c_char_p()
            _check(fn(self._h, i, ctypes.byref(p)))
            out.append(_str(p.value))
        return out

    @property
    def sensors(self) -> List[str]:
        """The sensor names of the model."""
        n = _sz()
        _check(_lib.imucal_placement_model_size(self._h, ctypes.byref(n), None))
        return self._names(_lib.imucal_placement_sensor_name, n.value)

    @property
    def joints(self) -> List[str]:
        """The joint names of the model."""
        n = _sz()
        _check(_lib.imucal_placement_model_size(self._h, None, ctypes.byref(n)))
        return self._names(_lib.imucal_placement_joint_name, n.value)

    def set_reading(self, sensor: str, accel_mean: ArrayLike, still: bool = True) -> None:
        """Sets the mean accelerometer reading of a sensor for the next check()."""
        a = _vec("accel_mean", accel_mean)
        _check(_lib.imucal_placement_set_reading(self._h, sensor.encode(), _ptr(a), 1 if still else 0))

    def set_monitor(self, sensor: str, monitor: PoseMonitor) -> None:
        """Takes a sensor's reading from a pose monitor at each check()."""
        _check(_lib.imucal_placement_set_monitor(self._h, sensor.encode(), monitor._h))

    def clear_readings(self) -> None:
        """Forgets every reading and monitor."""
        _check(_lib.imucal_placement_clear_readings(self._h))

    def check(self) -> Dict[str, Any]:
        """Runs the check; returns a report dict: pass, text, sensors, joints, unknown,
        missing, moving, invalid (the strings are copied)."""
        p = _int()
        _check(_lib.imucal_placement_check(self._h, ctypes.byref(p)))
        s = _PlacementSummary()
        _check(_lib.imucal_placement_report_summary(self._h, ctypes.byref(s)))
        rep = {"pass": bool(s.pass_), "text": _str(s.text), "sensors": [], "joints": []}
        for i in range(s.sensor_count):
            r = _SensorPlacement()
            _check(_lib.imucal_placement_report_sensor(self._h, i, ctypes.byref(r)))
            d = r.to_dict()
            d["pass"] = bool(d.pop("pass_"))
            d["status_name"] = SENSOR_STATUS[d["status"]]
            rep["sensors"].append(d)
        for i in range(s.joint_count):
            r = _JointPlacement()
            _check(_lib.imucal_placement_report_joint(self._h, i, ctypes.byref(r)))
            d = r.to_dict()
            d["pass"] = bool(d.pop("pass_"))
            d["status_name"] = JOINT_STATUS[d["status"]]
            rep["joints"].append(d)
        for li, name in enumerate(_LISTS):
            out = []
            for i in range(s.list_count[li]):
                q = ctypes.c_char_p()
                _check(_lib.imucal_placement_report_list(self._h, li, i, ctypes.byref(q)))
                out.append(_str(q.value))
            rep[name] = out
        return rep


# --------------------------------------------------------------------------- session

SESSION_METHODS = {"gram-schmidt": 0, "six-position": 1, "multi-position": 2}
SESSION_STATES = ["waiting", "capturing", "done", "failed", "cancelled"]
SESSION_EVENTS = ["state", "wanted", "progress", "captured", "rejected", "done", "failed"]


class Session(_Handle):
    """A guided calibration session. method: "gram-schmidt", "six-position" (default) or
    "multi-position"; other options as imucal_session_options (still_time_s, tolerance_rad,
    poses, gravity, input_gravity, ...); monitor: a dict of pose monitor options for the still
    detection. push() feeds samples; poll()/events() return the events as dicts."""

    _destroy = _lib.imucal_session_destroy

    def __init__(self, method: str = "six-position", monitor: Optional[Mapping[str, Any]] = None,
                 gram_schmidt_bias: Optional[ArrayLike] = None, **options: Any) -> None:
        """A session (see the class documentation)."""
        o = _SessionOptions()
        _lib.imucal_session_options_init(ctypes.byref(o))
        if method not in SESSION_METHODS:
            raise _ArgumentError("method must be one of %s, not %r" % (", ".join(SESSION_METHODS), method))
        o.method = SESSION_METHODS[method]
        _set_fields(o, options, "session")
        mo = None
        if monitor is not None:
            mo = _MonitorOptions()
            _lib.imucal_pose_monitor_options_init(ctypes.byref(mo))
            _set_fields(mo, monitor, "pose monitor")
            o.monitor = ctypes.cast(ctypes.pointer(mo), _vp)
        if gram_schmidt_bias is not None:
            o.has_gram_schmidt_bias = 1
            o.gram_schmidt_bias[:] = list(_vec("gram_schmidt_bias", gram_schmidt_bias))
        super().__init__(_new(_lib.imucal_session_create, ctypes.byref(o)))

    def push(self, t_s: float, accel: ArrayLike, gyro: Optional[ArrayLike] = None) -> str:
        """One raw sample; returns the state name after it."""
        a = _vec("accel", accel)
        g = None if gyro is None else _vec("gyro", gyro)
        st = _int()
        _check(_lib.imucal_session_push(self._h, t_s, _ptr(a), None if g is None else _ptr(g), ctypes.byref(st)))
        return SESSION_STATES[st.value]

    def poll(self) -> Optional[Dict[str, Any]]:
        """The next event as a dict (kind named in "kind_name"), or None when the queue is empty."""
        ev, has = _SessionEvent(), _int()
        _check(_lib.imucal_session_poll(self._h, ctypes.byref(ev), ctypes.byref(has)))
        if not has.value:
            return None
        d = ev.to_dict()
        d["kind_name"] = SESSION_EVENTS[d["kind"]]
        d["state_name"] = SESSION_STATES[d["state"]]
        return d

    def events(self) -> List[Dict[str, Any]]:
        """Every queued event, oldest first."""
        out = []
        while True:
            e = self.poll()
            if e is None:
                return out
            out.append(e)

    def capture_now(self) -> None:
        """Captures the current pose now (when still), without waiting for the still time."""
        _check(_lib.imucal_session_capture_now(self._h))

    def redo(self, pose: int) -> None:
        """Forgets a captured pose (0-based) so that it is captured again."""
        _check(_lib.imucal_session_redo(self._h, pose))

    def cancel(self) -> None:
        """Cancels the session (state "cancelled")."""
        _check(_lib.imucal_session_cancel(self._h))

    @property
    def status(self) -> Dict[str, Any]:
        """The session's status (imucal_session_status as a dict, with state_name)."""
        s = _SessionStatus()
        _check(_lib.imucal_session_get_status(self._h, ctypes.byref(s)))
        d = s.to_dict()
        d["state_name"] = SESSION_STATES[d["state"]]
        return d

    @property
    def feedback(self) -> Dict[str, Any]:
        """The pose monitor's feedback after the last sample."""
        fb = _Feedback()
        _check(_lib.imucal_session_feedback(self._h, ctypes.byref(fb)))
        return fb.to_dict()

    def calibration(self) -> Calibration:
        """The calibration of a done session (ImucalError OUT_OF_RANGE before)."""
        return _calibration_from(_lib.imucal_session_calibration, self._h)


# --------------------------------------------------------------------------- stream applier

NON_FINITE_PROPAGATE, NON_FINITE_REPLACE = 0, 1
SIMD_AUTOMATIC, SIMD_PORTABLE, SIMD_AVX2, SIMD_AVX512 = 0, 1, 2, 3
STREAM_KAPPA = 4.0  # IMUCAL_STREAM_KAPPA: |y - (S x - c)| <= kappa u M (imucal.h)

_StreamOptions = _S("_StreamOptions", [("non_finite", _int), ("replacement", _d), ("simd", _int),
                                       ("streaming_store_bytes", _sz)])
_SA = _vp
_pu64 = P(ctypes.c_uint64)
_fn("imucal_simd_level_name", [_int], ctypes.c_char_p)
_fn("imucal_simd_level_supported", [_int], _int)
_fn("imucal_simd_level_best", [], _int)
_fn("imucal_stream_applier_options_init", [P(_StreamOptions)], None)
_fn("imucal_stream_applier_create", [_sz, P(_StreamOptions), _VP])
_fn("imucal_stream_applier_destroy", [_vp], None)
_fn("imucal_stream_applier_sensor_count", [_SA, _psz])
_fn("imucal_stream_applier_simd_level", [_SA, P(_int)])
_fn("imucal_stream_applier_get_options", [_SA, P(_StreamOptions)])
_fn("imucal_stream_applier_set_calibration", [_SA, _sz, _int, _vp])
_fn("imucal_stream_applier_clear_calibration", [_SA, _sz, _int])
_fn("imucal_stream_applier_get_calibration", [_SA, _sz, _int, _VP])
_fn("imucal_stream_applier_apply_f64", [_SA, _sz, _int, _pd, _pd])
_fn("imucal_stream_applier_apply_f32", [_SA, _sz, _int, _pf, _pf])
_fn("imucal_stream_applier_apply_aos_f64", [_SA, _sz, _int, _pd, _pd, _sz])
_fn("imucal_stream_applier_apply_aos_f32", [_SA, _sz, _int, _pf, _pf, _sz])
_fn("imucal_stream_applier_apply_soa_f64", [_SA, _sz, _int, _pd, _pd, _pd, _pd, _pd, _pd, _sz])
_fn("imucal_stream_applier_apply_soa_f32", [_SA, _sz, _int, _pf, _pf, _pf, _pf, _pf, _pf, _sz])
_fn("imucal_stream_applier_apply_strided_f64", [_SA, _sz, _int, _pd, _sz, _pd, _sz, _sz])
_fn("imucal_stream_applier_apply_strided_f32", [_SA, _sz, _int, _pf, _sz, _pf, _sz, _sz])
_fn("imucal_stream_applier_apply_frames_f64", [_SA, _int, _pd, _pd, _sz])
_fn("imucal_stream_applier_apply_frames_f32", [_SA, _int, _pf, _pf, _sz])
_fn("imucal_stream_applier_non_finite_count", [_SA, _sz, _int, _pu64])
_fn("imucal_stream_applier_non_finite_count_sensor", [_SA, _sz, _pu64])
_fn("imucal_stream_applier_reset_non_finite_counts", [_SA])


def simd_level_name(level: int) -> str:
    """"automatic", "portable", "avx2" ("?" for another value)."""
    return _str(_lib.imucal_simd_level_name(level))


def simd_level_supported(level: int) -> bool:
    """Whether this build and CPU run a SIMD level."""
    return bool(_lib.imucal_simd_level_supported(level))


def simd_level_best() -> int:
    """The level SIMD_AUTOMATIC resolves to here (SIMD_AVX512, SIMD_AVX2 or SIMD_PORTABLE)."""
    return int(_lib.imucal_simd_level_best())


def _float_array(name, a, shape_text, ndim):
    """An input of `ndim` dimensions: float64/float32 as it is when C-contiguous, any other
    numbers or layout converted to a float64 copy."""
    a = _numbers(name, a)
    _shape_check(name, a, shape_text, a.ndim == ndim)
    return _as_input(name, a, (np.float64, np.float32))


def _out_like(out, a, what="samples", source=None):
    """out: None (a new array like a) or a writeable C-contiguous array of a's shape and dtype."""
    if out is None:
        return np.empty_like(a)
    return _writeable_out(out, a, "out", what, source)


class StreamApplier(_Handle):
    """Applies the calibrations of many sensors to streams (imucal_stream_applier_*): one
    calibration per sensor and triad; apply on numpy arrays without copying, float64 or float32
    (computed in that type), in place when `out` is the input.

        sa = imucal.StreamApplier(17, non_finite=imucal.NON_FINITE_REPLACE)
        sa.set_calibration(3, imucal.TRIAD_ACCELEROMETER, cal)
        sa.apply(3, imucal.TRIAD_ACCELEROMETER, raw, out=raw)    # raw: (n, 3)
        sa.apply_frames(imucal.TRIAD_ACCELEROMETER, frames)      # frames: (n_frames, 17, 3)
    """

    _destroy = _lib.imucal_stream_applier_destroy

    def __init__(self, sensor_count: int, non_finite: int = NON_FINITE_PROPAGATE,
                 replacement: float = 0.0, simd: int = SIMD_AUTOMATIC,
                 streaming_store_bytes: Optional[int] = None) -> None:
        """An applier for sensor_count sensors (no calibration set: samples pass unchanged).
        non_finite: NON_FINITE_PROPAGATE or NON_FINITE_REPLACE (by `replacement`); simd:
        SIMD_AUTOMATIC or a level; streaming_store_bytes: None for the library's default."""
        o = _StreamOptions()
        _lib.imucal_stream_applier_options_init(ctypes.byref(o))
        o.non_finite = non_finite
        o.replacement = replacement
        o.simd = simd
        if streaming_store_bytes is not None:
            o.streaming_store_bytes = streaming_store_bytes
        super().__init__(_new(_lib.imucal_stream_applier_create, sensor_count, ctypes.byref(o)))

    @property
    def sensor_count(self) -> int:
        """The number of sensors."""
        n = _sz()
        _check(_lib.imucal_stream_applier_sensor_count(self._h, ctypes.byref(n)))
        return n.value

    @property
    def simd_level(self) -> int:
        """The kernel in use (SIMD_PORTABLE, SIMD_AVX2 or SIMD_AVX512)."""
        v = _int()
        _check(_lib.imucal_stream_applier_simd_level(self._h, ctypes.byref(v)))
        return v.value

    @property
    def simd_name(self) -> str:
        """The name of the kernel in use ("portable", "avx2", "avx512")."""
        return simd_level_name(self.simd_level)

    @property
    def options(self) -> Dict[str, Any]:
        """dict: non_finite, replacement, simd (resolved), streaming_store_bytes."""
        o = _StreamOptions()
        _check(_lib.imucal_stream_applier_get_options(self._h, ctypes.byref(o)))
        return o.to_dict()

    def set_calibration(self, sensor: int, triad: int, calibration: Calibration) -> None:
        """Sets or replaces a calibration (copied; safe while other threads apply)."""
        if not isinstance(calibration, Calibration):
            raise _ArgumentError("calibration must be an imucal.Calibration, not %s" % type(calibration).__name__)
        _check(_lib.imucal_stream_applier_set_calibration(self._h, sensor, triad, calibration._h))

    def clear_calibration(self, sensor: int, triad: int) -> None:
        """Removes a calibration (samples then pass through unchanged)."""
        _check(_lib.imucal_stream_applier_clear_calibration(self._h, sensor, triad))

    def calibration(self, sensor: int, triad: int) -> Calibration:
        """The calibration as last set (a new Calibration; ImucalError OUT_OF_RANGE when none)."""
        return _calibration_from(_lib.imucal_stream_applier_get_calibration, self._h, sensor, triad)

    def apply(self, sensor: int, triad: int, samples: ArrayLike,
              out: Optional[np.ndarray] = None) -> np.ndarray:
        """Calibrates samples of shape (n, 3), or one sample of shape (3,). out: None (a new
        array) or an array of the same shape and dtype, which may be `samples` (in place).
        Returns out."""
        source = samples = _numbers("samples", samples)
        if samples.ndim == 1:
            samples = _float_array("samples", samples, "(3,) or (n, 3)", 1)
            if samples.shape != (3,):
                raise _ArgumentError("samples must have shape (3,) or (n, 3), not %s" % (samples.shape,))
            out = _out_like(out, samples, source=source)
            f = (_lib.imucal_stream_applier_apply_f32 if samples.dtype == np.float32
                 else _lib.imucal_stream_applier_apply_f64)
            _check(f(self._h, sensor, triad, _ptr(samples), _ptr(out)))
            return out
        samples = _float_array("samples", samples, "(n, 3)", 2)
        if samples.shape[1] != 3:
            raise _ArgumentError("samples must have shape (n, 3), not %s" % (samples.shape,))
        out = _out_like(out, samples, source=source)
        f = (_lib.imucal_stream_applier_apply_aos_f32 if samples.dtype == np.float32
             else _lib.imucal_stream_applier_apply_aos_f64)
        _check(f(self._h, sensor, triad, _ptr(samples), _ptr(out), samples.shape[0]))
        return out

    def apply_soa(self, sensor: int, triad: int, x: ArrayLike, y: ArrayLike, z: ArrayLike,
                  out: Optional[Tuple[np.ndarray, np.ndarray, np.ndarray]] = None
                  ) -> Tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Calibrates separate x, y, z arrays (1-D, same length and dtype). out: None or a tuple
        of three arrays (each may be its input). Returns (x', y', z')."""
        x, y, z = _soa_inputs(x, y, z)
        out = _soa_out(out, (x, y, z))
        f = (_lib.imucal_stream_applier_apply_soa_f32 if x.dtype == np.float32
             else _lib.imucal_stream_applier_apply_soa_f64)
        _check(f(self._h, sensor, triad, _ptr(x), _ptr(y), _ptr(z), _ptr(out[0]), _ptr(out[1]),
                 _ptr(out[2]), x.shape[0]))
        return out

    def apply_records(self, sensor: int, triad: int, records: ArrayLike, column: int = 0,
                      out: Optional[np.ndarray] = None) -> np.ndarray:
        """Calibrates the three columns column..column+2 of records of shape (n, m) (other
        columns such as time or temperature are left as they are: in place, or copied into a
        new out). out: None, or an array of the shape and dtype of records (may be records).
        Returns out."""
        source = records
        records = _float_array("records", records, "(n, m)", 2)
        if not 0 <= column <= records.shape[1] - 3:
            raise _ArgumentError("column %d: records of shape %s have no columns %d..%d"
                             % (column, records.shape, column, column + 2))
        if out is None:
            out = records.copy()
        out = _out_like(out, records, "records", source)
        stride = records.strides[0]
        f = (_lib.imucal_stream_applier_apply_strided_f32 if records.dtype == np.float32
             else _lib.imucal_stream_applier_apply_strided_f64)
        el = _pf if records.dtype == np.float32 else _pd
        off = column * records.itemsize
        _check(f(self._h, sensor, triad, ctypes.cast(records.ctypes.data + off, el), stride,
                 ctypes.cast(out.ctypes.data + off, el), stride, records.shape[0]))
        return out

    def apply_frames(self, triad: int, frames: ArrayLike,
                     out: Optional[np.ndarray] = None) -> np.ndarray:
        """Calibrates frames of shape (n_frames, sensor_count, 3): sample j of each frame with
        sensor j's calibration. out: None or an array of the same shape and dtype (may be
        frames). Returns out."""
        source = frames
        frames = _float_array("frames", frames, "(n_frames, sensor_count, 3)", 3)
        n = self.sensor_count
        if frames.shape[1:] != (n, 3):
            raise _ArgumentError("frames must have shape (n_frames, %d, 3), not %s" % (n, frames.shape))
        out = _out_like(out, frames, "frames", source)
        f = (_lib.imucal_stream_applier_apply_frames_f32 if frames.dtype == np.float32
             else _lib.imucal_stream_applier_apply_frames_f64)
        _check(f(self._h, triad, _ptr(frames), _ptr(out), frames.shape[0]))
        return out

    def non_finite_count(self, sensor: int, triad: Optional[int] = None) -> int:
        """Non-finite samples seen for one triad of a sensor, or for all its triads."""
        c = ctypes.c_uint64()
        if triad is None:
            _check(_lib.imucal_stream_applier_non_finite_count_sensor(self._h, sensor, ctypes.byref(c)))
        else:
            _check(_lib.imucal_stream_applier_non_finite_count(self._h, sensor, triad, ctypes.byref(c)))
        return c.value

    def reset_non_finite_counts(self) -> None:
        """Sets every non-finite count to 0."""
        _check(_lib.imucal_stream_applier_reset_non_finite_counts(self._h))


# --------------------------------------------------------------------------- Allan deviation
# (imucal.h section "Allan deviation and noise model"; added with issue 15)

ALLAN_OCTAVE, ALLAN_ALL, ALLAN_DECADE = 0, 1, 2
GYRO_RAD_PER_S, GYRO_DEG_PER_S, GYRO_COUNTS = 0, 1, 2
ACCEL_MPS2, ACCEL_G, ACCEL_COUNTS = 0, 1, 2
_TAUS = {"octave": ALLAN_OCTAVE, "all": ALLAN_ALL, "decade": ALLAN_DECADE}


class _NoiseFigure(ctypes.Structure):
    _fields_ = [("status", _int), ("value", _d), ("rel_error", _d), ("tau_s", _d),
                ("region_begin_s", _d), ("region_end_s", _d), ("needed_duration_s", _d)]

    def to_dict(self):
        """The figure: value None (never 0) when the slope region was not reached."""
        ok = self.status == 0
        return {"reached": ok, "value": self.value if ok else None, "rel_error": self.rel_error,
                "tau_s": self.tau_s, "region_s": (self.region_begin_s, self.region_end_s),
                "needed_duration_s": self.needed_duration_s}


_NoiseAxis = _S("_NoiseAxis", [("white_noise", _NoiseFigure), ("bias_instability", _NoiseFigure),
                               ("rate_random_walk", _NoiseFigure), ("rate_random_walk_bound", _d)])
_KalibrOptions = _S("_KalibrOptions", [("gyro_unit", _int), ("gyro_counts_per_rad_s", _d),
                                       ("accel_unit", _int), ("accel_counts_per_mps2", _d),
                                       ("random_walk_upper_bound", _int)])

_fn("imucal_allan_point_count", [_sz, _int, _int, ctypes.POINTER(_sz)])
_fn("imucal_allan_deviation", [_pd, _sz, _sz, _d, _int, _int, _pd, _pd, _pd,
                               ctypes.POINTER(ctypes.c_uint64), _sz, ctypes.POINTER(_sz)])
_fn("imucal_noise_estimate", [_pd, _sz, _sz, _d, ctypes.POINTER(_NoiseAxis)])
_fn("imucal_kalibr_options_init", [ctypes.POINTER(_KalibrOptions)], None)
_fn("imucal_kalibr_imu_yaml", [_pd, _pd, _sz, _d, ctypes.POINTER(_KalibrOptions), ctypes.c_char_p,
                               _sz, ctypes.POINTER(_sz)])


def _rate_samples(name, data):
    return _samples(name, data, cols=None)


def allan_deviation(data: ArrayLike, tau0_s: float, taus: str = "octave",
                    overlapping: bool = True) -> Dict[str, np.ndarray]:
    """Allan deviation of 1-D rate samples spaced tau0_s seconds: overlapping (default) or
    non-overlapping (NBS Monograph 140). taus: "octave", "all" or "decade". Returns a dict of
    arrays tau_s, adev (unit of the data), rel_error (1/sqrt(2 (N/m - 1))) and terms."""
    y = _rate_samples("data", data)
    if taus not in _TAUS:
        raise _ArgumentError("taus must be one of %s, not %r" % (sorted(_TAUS), taus))
    cnt = _sz()
    _check(_lib.imucal_allan_point_count(y.shape[0], _TAUS[taus], int(bool(overlapping)),
                                         ctypes.byref(cnt)))
    k = max(cnt.value, 1)
    tau, adev, rel = np.zeros(k), np.zeros(k), np.zeros(k)
    terms = np.zeros(k, dtype=np.uint64)
    _check(_lib.imucal_allan_deviation(
        _ptr(y), 1, y.shape[0], float(tau0_s), _TAUS[taus], int(bool(overlapping)), _ptr(tau),
        _ptr(adev), _ptr(rel), terms.ctypes.data_as(ctypes.POINTER(ctypes.c_uint64)), k,
        ctypes.byref(cnt)))
    n = cnt.value
    return {"tau_s": tau[:n], "adev": adev[:n], "rel_error": rel[:n], "terms": terms[:n]}


def noise_model(data: ArrayLike, tau0_s: float) -> Dict[str, Any]:
    """Noise figures of 1-D rate samples (unit u): white_noise N (u/sqrt(Hz)),
    bias_instability B (u), rate_random_walk K (u/s/sqrt(Hz)), each a dict whose value is
    None when the curve does not reach its slope region; and rate_random_walk_bound."""
    y = _rate_samples("data", data)
    out = _NoiseAxis()
    _check(_lib.imucal_noise_estimate(_ptr(y), 1, y.shape[0], float(tau0_s), ctypes.byref(out)))
    return {"white_noise": out.white_noise.to_dict(),
            "bias_instability": out.bias_instability.to_dict(),
            "rate_random_walk": out.rate_random_walk.to_dict(),
            "rate_random_walk_bound": out.rate_random_walk_bound}


def kalibr_imu_yaml(gyro: ArrayLike, accel: ArrayLike, tau0_s: float, gyro_unit: int = GYRO_RAD_PER_S,
                    gyro_counts_per_rad_s: float = 0.0, accel_unit: int = ACCEL_MPS2,
                    accel_counts_per_mps2: float = 0.0, random_walk_upper_bound: bool = False) -> str:
    """The text of a Kalibr imu.yaml (SI units, largest axis) from gyro and accel samples of
    shape (n, 3) in the given units. A random walk that is not reached raises ImucalError
    unless random_walk_upper_bound writes its (marked) upper bound."""
    g = _samples("gyro", gyro)
    a = _samples("accel", accel)
    if g.shape != a.shape:
        raise _ArgumentError("gyro and accel must have the same shape, not %s and %s"
                         % (g.shape, a.shape))
    o = _KalibrOptions()
    _lib.imucal_kalibr_options_init(ctypes.byref(o))
    o.gyro_unit, o.gyro_counts_per_rad_s = int(gyro_unit), float(gyro_counts_per_rad_s)
    o.accel_unit, o.accel_counts_per_mps2 = int(accel_unit), float(accel_counts_per_mps2)
    o.random_walk_upper_bound = int(bool(random_walk_upper_bound))
    length = _sz()
    buf = ctypes.create_string_buffer(4096)
    _check(_lib.imucal_kalibr_imu_yaml(_ptr(g), _ptr(a), g.shape[0], float(tau0_s),
                                       ctypes.byref(o), buf, len(buf), ctypes.byref(length)))
    return buf.value.decode("utf-8")
