/// @file session.hpp
/// @brief The guided calibration session: a state machine that is fed a live
///        stream of samples, announces the pose it wants next, captures each
///        pose automatically once the sensor has been still in it long
///        enough, rejects wrong, repeated, tilted and disturbed poses with a
///        reason, and computes the calibration when all poses are in.
///
/// Procedures gram-schmidt (3 poses), six-position (6), multi-position (N >= 9)
/// and ferraris (6 poses and 3 turns); push() allocates only when it completes the last pose.
/// @see @ref session (the procedures, the turns, how a pose is judged, the
///      pose indices, the events and the real-time rules).
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>
#include <type_traits>
#include <vector>

#include "imucal/calibration.hpp"
#include "imucal/ferraris.hpp"
#include "imucal/gram_schmidt.hpp"
#include "imucal/multi_position.hpp"
#include "imucal/pose_monitor.hpp"
#include "imucal/quality.hpp"
#include "imucal/result.hpp"
#include "imucal/six_position.hpp"
#include "imucal/statistics.hpp"
#include "imucal/types.hpp"

namespace imucal {

/// The calibration procedure a session guides. Numbered explicitly, only ever
/// appended to (the C API mirrors these numbers).
enum class SessionMethod : int {
  gram_schmidt = 0,    ///< +x, +y, +Z up on a levelled table (3 poses)
  six_position = 1,    ///< +x, -x, +y, -y, +z, -Z up (6 poses)
  multi_position = 2,  ///< N >= 9 distinct still directions
  ferraris = 3,        ///< the six poses, then a turn about each axis (accelerometer and gyroscope)
};

/// The method's name: "gram-schmidt", "six-position", "multi-position".
/// @param method the method
/// @return a static string ("?" outside the enumeration)
const char* to_string(SessionMethod method) noexcept;

/// Parses a method name as to_string() writes it.
/// @param name "gram-schmidt", "six-position" or "multi-position"
/// @return the method, or ErrorCode::invalid_argument naming the known ones
Result<SessionMethod> parse_session_method(const std::string& name);

/// The state of a session.
enum class SessionState : int {
  waiting = 0,    ///< waiting for the sensor to be still in an acceptable pose
  capturing = 1,  ///< still in an acceptable pose: accumulating its samples
  done = 2,       ///< every pose captured and the calibration computed
  failed = 3,     ///< every pose captured but the calibration failed (redo() reopens)
  cancelled = 4,  ///< cancel() was called; the session ignores further samples
};

/// The state's name: "waiting", "capturing", "done", "failed", "cancelled".
/// @param state the state
/// @return a static string ("?" outside the enumeration)
const char* to_string(SessionState state) noexcept;

/// What a SessionEvent reports.
enum class SessionEventKind : int {
  state_changed = 0,  ///< the state changed (SessionEvent::state is the new one)
  pose_wanted = 1,    ///< the session announces the pose it wants next
  progress = 2,       ///< capture progress, every 10 % of still_time_s
  captured = 3,       ///< a pose was captured (SessionEvent::pose)
  rejected = 4,       ///< a pose or a capture was rejected (SessionEvent::reason)
  done = 5,           ///< the calibration is computed (CalibrationSession::result())
  failed = 6,         ///< the calibration failed (CalibrationSession::error())
};

/// The kind's name: "state", "wanted", "progress", "captured", "rejected",
/// "done", "failed".
/// @param kind the kind
/// @return a static string ("?" outside the enumeration)
const char* to_string(SessionEventKind kind) noexcept;

/// Why a pose or a capture was rejected.
enum class SessionRejectReason : int {
  none = 0,                  ///< not a rejection
  moved_during_capture = 1,  ///< motion, a jolt or drift during the capture: restart the pose
  wrong_pose = 2,            ///< still in another canonical pose than the one wanted
  already_captured = 3,      ///< still in a pose (or direction) already captured
  too_far = 4,               ///< beyond the tolerance of the nearest axis pose (at no axis pose)
  not_still = 5,             ///< capture_now() while the sensor is not still
  bad_turn = 6,  ///< ferraris: a turn about the wrong axis, the wrong way, short, long or saturated
  /// restart_capture(): samples were lost (a sequence gap, a dropped link) or the
  /// user abandoned the capture; the pose is captured again from the next still run.
  /// C++ only: the C API never calls restart_capture(), so never reports it.
  interrupted = 7,
};

/// The reason's name: "none", "moved during capture", "wrong pose", "pose
/// already captured", "too far from the required direction", "not still",
/// "turn rejected", "capture interrupted".
/// @param reason the reason
/// @return a static string ("?" outside the enumeration)
const char* to_string(SessionRejectReason reason) noexcept;

/// Length of SessionEvent::message including the terminating zero.
inline constexpr std::size_t kSessionMessageSize = 200;

/// One event of a session: plain data, trivially copyable, for a GUI, the
/// CLI and the C API alike. Fields that do not apply to an event keep their
/// defaults (-1, false, NaN-free zeros).
struct SessionEvent {
  /// What happened.
  SessionEventKind kind = SessionEventKind::state_changed;
  /// Time of the sample that caused it, seconds (the monitor's time base,
  /// PoseFeedback::t_s; manual calls use the last sample's time).
  double t_s = 0.0;
  /// The session's state after the event.
  SessionState state = SessionState::waiting;
  /// Pose index (in the method's order, see @ref session_pose_indices) the event is
  /// about: the one captured, being captured, rejected as already captured
  /// or too far; otherwise the announced (first missing) pose; -1 when none
  /// (every pose captured). multi-position: the capture index.
  int pose = -1;
  /// Whether `wanted` holds a canonical pose (never for multi-position).
  bool has_wanted = false;
  /// The canonical pose wanted (announced, or being captured).
  CanonicalPose wanted = CanonicalPose::pos_z;
  /// Whether `actual` holds the canonical pose the sensor is in.
  bool has_actual = false;
  /// The canonical pose nearest to the measured up direction.
  CanonicalPose actual = CanonicalPose::pos_z;
  /// The measured unit up direction (x, y, z), sensor frame; zero when unknown.
  std::array<double, 3> up{{0.0, 0.0, 0.0}};
  /// An angle, radians: from the measured up direction to the pose's axis
  /// (rejected too_far, captured), to the nearest captured direction
  /// (multi-position already_captured), or the drift (moved_during_capture).
  double angle_rad = 0.0;
  /// Progress of the current capture, percent (0..100).
  double progress_pct = 0.0;
  /// Progress of the whole session, percent: (captured + current capture's
  /// fraction) / required * 100.
  double overall_pct = 0.0;
  /// Poses captured so far.
  int captured_count = 0;
  /// Poses the method needs.
  int required_count = 0;
  /// Why (rejected events only).
  SessionRejectReason reason = SessionRejectReason::none;
  /// done: RMS of the residuals |S (m - b)| - gravity of the pose means,
  /// calibrated units.
  double residual_rms = 0.0;
  /// done: largest |residual|, calibrated units.
  double residual_max = 0.0;
  /// A sentence for display, e.g. "wrong pose: sensor is in -Y up, wanted +x
  /// up"; zero-terminated, truncated to fit.
  char message[kSessionMessageSize] = {};

  /// `up` as a vector.
  /// @return the measured up direction
  Vec3 up_vec() const { return Vec3(up[0], up[1], up[2]); }
};

static_assert(std::is_trivially_copyable<SessionEvent>::value,
              "SessionEvent must stay plain data (C API)");

/// Options of a CalibrationSession.
struct SessionOptions {
  /// The procedure.
  SessionMethod method = SessionMethod::six_position;
  /// Time a pose must be held still to be captured, seconds (> 0): the
  /// captured samples span it from the first to the last.
  double still_time_s = 5.0;
  /// gram-schmidt / six-position: largest angle between the measured up
  /// direction and the pose's axis, radians (in (0, 45 deg]). Default 10 deg.
  double tolerance_rad = 10.0 * kRadPerDeg;
  /// multi-position: smallest angle between a new direction and every
  /// captured one, radians (in (0, 90 deg]). Default 30 deg.
  double min_separation_rad = 30.0 * kRadPerDeg;
  /// multi-position: poses to capture (kMultiPositionMinPoses to 1000).
  std::size_t poses = 12;
  /// Capture any missing pose of the method (true) or only the announced
  /// one, the first missing in the method's order (false). gram-schmidt and
  /// six-position only.
  bool any_order = true;
  /// Still for this long (PoseFeedback::still_duration_s, which includes the
  /// monitor window) before a pose is rejected, seconds (>= 0).
  double settle_s = 2.0;
  /// The same rejection (reason and pose) is repeated at most this often
  /// while it persists, seconds; 0 = given once until the sensor moves.
  double repeat_rejection_s = 5.0;
  /// Largest drift of the up direction during a capture, radians (> 0).
  double max_drift_rad = 3.0 * kRadPerDeg;
  /// Capacity of the event queue (16 to 1000000).
  std::size_t event_capacity = 256;
  /// Still detection: window, thresholds (raw units unless a calibration is
  /// set here, which then also applies to the direction checks; captures
  /// always hold raw samples), spike and saturation tests. Its
  /// `required_up` and `tolerance_rad` are not used.
  PoseMonitorOptions monitor;
  /// The zero of the raw accelerometer, raw units, subtracted before the up
  /// direction is judged (the captures keep the raw samples): for raw
  /// unsigned counts with the zero at 32768, whose raw readings all point
  /// along about (1, 1, 1) from the origin. Used only when `monitor` has no
  /// accelerometer calibration (which then sets the directions); none = 0.
  std::optional<Vec3> accel_zero;
  /// gram-schmidt: gravity, raw gravity and limits of calibrate_gram_schmidt().
  GramSchmidtOptions gram_schmidt;
  /// gram-schmidt: the bias, raw units; none = the 3-pose rule (bias_three_pose()).
  std::optional<Vec3> gram_schmidt_bias;
  /// six-position: options of calibrate_six_position().
  SixPositionOptions six_position;
  /// multi-position: options of calibrate_multi_position().
  MultiPositionOptions multi_position;
  /// ferraris: options of calibrate_ferraris() and of the turn checks
  /// (rotation_angle_rad, nominal_gyro_sensitivity, angle_tolerance,
  /// max_off_axis_deg, allow_reversed_rotation, gyro_output_unit; the
  /// accelerometer half's gravity and limits in `ferraris.accel`).
  FerrarisOptions ferraris;

  /// Sets the units of the raw input for every part: the monitor's
  /// thresholds (PoseMonitorOptions::set_units()), the raw gravity
  /// (`input_gravity`) of the methods, and the nominal gyroscope sensitivity
  /// of the Ferraris turn checks.
  /// @param accel_units_per_g raw accelerometer units per g (16384 for counts at +-2 g)
  /// @param gyro_units_per_dps raw gyroscope units per deg/s
  /// @return *this
  SessionOptions& set_units(double accel_units_per_g, double gyro_units_per_dps);
  /// Sets the magnitude calibrated output has at rest for the methods
  /// (1 = g, kStandardGravity_mps2 = m/s^2).
  /// @param gravity the magnitude, > 0
  /// @return *this
  SessionOptions& set_gravity(double gravity);
};

/// One captured pose.
struct SessionCapture {
  /// Whether this pose is captured (gram-schmidt / six-position keep one
  /// entry per pose of the method; multi-position only captured ones).
  bool captured = false;
  /// The pose index (method order; multi-position: capture order).
  int pose = -1;
  /// Statistics of the raw accelerometer samples of the capture.
  BlockStats raw;
  /// Statistics of the raw gyroscope samples of the capture (when the
  /// samples had a gyroscope: has_gyro).
  BlockStats gyro;
  /// Whether `gyro` holds statistics.
  bool has_gyro = false;
  /// ferraris, poses 6..8: the turn's integrals (empty for a still pose).
  std::optional<FerrarisTurn> turn;
  /// Unit up direction of the capture (the normalised monitor window mean
  /// when it completed; calibrated when the monitor has a calibration).
  Vec3 up = Vec3::Zero();
  /// Time of the first captured sample, seconds.
  double t_begin_s = 0.0;
  /// Time of the last captured sample, seconds.
  double t_end_s = 0.0;
  /// Captured by capture_now() (possibly shorter than still_time_s).
  bool manual = false;
};

/// The outcome of a completed session.
struct SessionResult {
  /// The method that ran.
  SessionMethod method = SessionMethod::six_position;
  /// The calibration: calibrated = S (raw - b).
  TriadCalibration calibration;
  /// The magnitude calibrated output has at rest (the method's gravity).
  double gravity = 1.0;
  /// Residuals of the calibration on the pose means.
  CalibrationQuality quality;
  /// The captures in the method's pose order.
  std::vector<SessionCapture> captures;
  /// gram-schmidt: everything the method computed.
  std::optional<GramSchmidtResult> gram_schmidt;
  /// gram-schmidt: the bias used and its uncertainty.
  std::optional<BiasEstimate> gram_schmidt_bias;
  /// six-position: everything the method computed (with uncertainties).
  std::optional<SixPositionResult> six_position;
  /// multi-position: everything the method computed.
  std::optional<MultiPositionResult> multi_position;
  /// ferraris: everything the method computed (the accelerometer half is
  /// `calibration`; the gyroscope is ferraris->gyro).
  std::optional<FerrarisResult> ferraris;
  /// The method's warnings and those of the quality check.
  std::vector<std::string> warnings;
};

/// What the still detection of a session has seen: for telling why a
/// session captured nothing (e.g. a gyroscope in raw counts whose noise is
/// above every threshold in deg/s, so the sensor never looks still).
struct SessionStillness {
  /// Samples pushed with a full monitor window (PoseFeedback::window_full).
  std::uint64_t full_windows = 0;
  /// Of them, still (below every threshold, without spike or saturation).
  std::uint64_t still_windows = 0;
  /// Of them, not still only because of the gyroscope: the accelerometer's
  /// window variance was within its threshold, the gyroscope's was not.
  std::uint64_t gyro_only_moving = 0;
  /// Smallest accelerometer window variance seen (input units^2; +inf when
  /// no window was full).
  double min_accel_variance = 0.0;
  /// Smallest gyroscope window variance among the windows whose
  /// accelerometer was within its threshold (input units^2; +inf when none).
  double min_gyro_variance_accel_quiet = 0.0;
  /// The monitor's accelerometer threshold (PoseMonitorOptions::still).
  double accel_threshold = 0.0;
  /// The monitor's gyroscope threshold.
  double gyro_threshold = 0.0;
};

/// The guided calibration session (specification: @ref session).
///
/// One session serves one sensor from one thread. It is movable; copying
/// copies its buffers.
class CalibrationSession {
 public:
  /// Checks the options and allocates the monitor, the event queue and the
  /// capture storage. The first events (state waiting, the first pose
  /// wanted) are queued.
  /// @param options the options
  /// @return the session, or ErrorCode::invalid_argument naming the option
  ///         out of its domain (or the monitor's error)
  static Result<CalibrationSession> create(const SessionOptions& options);

  /// Feeds one sample (raw units; time in seconds). Ignored in the done,
  /// failed and cancelled states (the monitor still follows the sensor so
  /// that redo() can resume) and when the monitor rejects it (non-finite).
  /// Allocates only when it completes the last pose.
  /// @param s the sample
  /// @return the state after the sample
  SessionState push(const Sample& s);

  /// Takes the next event from the queue.
  /// @param out the event, when there is one
  /// @return false when the queue is empty
  bool poll(SessionEvent& out) noexcept;
  /// Takes every queued event (allocates the vector).
  /// @return the events, oldest first
  std::vector<SessionEvent> drain();
  /// Events waiting in the queue.
  /// @return the count
  std::size_t pending() const noexcept { return queue_n_; }
  /// Events dropped because the queue was full (the oldest go first).
  /// @return the count since creation
  std::uint64_t dropped_events() const noexcept { return dropped_; }
  /// What the still detection has seen since creation (see SessionStillness).
  /// @return the counts and the smallest variances
  SessionStillness stillness() const noexcept;
  /// Why the sensor never looked still, in words, when it never did although
  /// windows were full; empty otherwise. E.g. "the gyroscope never looked
  /// still: ... are the gyroscope readings raw counts? give the gyroscope
  /// units per deg/s (131 for counts of a +-250 dps part)".
  /// @return the sentence, or an empty string
  std::string stillness_hint() const;

  /// Captures the pose the sensor is still in now, from the samples
  /// accumulated since it became still in it, without waiting for
  /// still_time_s and without the tolerance check. A Rejected event (and the
  /// error) when the sensor is not still or has fewer than 2 still samples
  /// (not_still), when the pose is not one of the method's or not the one
  /// wanted with any_order = false (wrong_pose), or when it is already
  /// captured (already_captured). Completes the session like an automatic
  /// capture when it was the last pose.
  /// @return success, or ErrorCode::degenerate with the reason
  ///         (ErrorCode::invalid_argument after done, failed or cancel)
  Status capture_now();
  /// Discards pose k so that it is captured again; after done or failed the
  /// session reopens (the result is cleared). multi-position: the captures
  /// after k move down by one. A capture in progress is abandoned.
  /// @param k the pose index (method order; multi-position: capture order)
  /// @return success, or ErrorCode::out_of_range when k is not a captured
  ///         pose, ErrorCode::invalid_argument after cancel()
  Status redo(int k);
  /// Ends the session: state cancelled, further samples are ignored.
  void cancel();
  /// Abandons what the samples so far were building: the still run, the
  /// capture or Ferraris turn in progress, and the monitor's window (its
  /// stillness spans the samples before). For a stream that lost samples (a
  /// sequence gap, a dropped link), whose capture must not bridge the gap, or
  /// for a user who abandons a capture. A capture (or turn) in progress ends
  /// with a Rejected event, reason interrupted, whose message names the pose,
  /// how far it had got and `why` (e.g. "12 samples lost"); the session then
  /// waits (state waiting) and captures the pose again from the next still
  /// run (no need to move first). Allocates nothing. No effect after done,
  /// failed or cancel() (but the monitor's window is still reset).
  /// @param why the cause, for the message (may be nullptr)
  /// @return true when a capture or turn was in progress (and was abandoned)
  bool restart_capture(const char* why) noexcept;

  /// The current state.
  /// @return the state
  SessionState state() const noexcept { return state_; }
  /// The options, as given.
  /// @return the options
  const SessionOptions& options() const noexcept { return opt_; }
  /// Poses the method needs (3, 6 or SessionOptions::poses).
  /// @return the count
  int required_count() const noexcept { return required_; }
  /// Poses captured so far.
  /// @return the count
  int captured_count() const noexcept { return captured_n_; }
  /// Whether pose k is captured.
  /// @param k the pose index
  /// @return true when captured (false out of range)
  bool is_captured(int k) const noexcept;
  /// The canonical pose the session wants next (the first missing one);
  /// none for multi-position or when every pose is in.
  /// @return the pose
  std::optional<CanonicalPose> wanted_pose() const noexcept;
  /// The captures: gram-schmidt / six-position one entry per pose of the
  /// method (SessionCapture::captured tells which are in), multi-position one
  /// per captured pose in capture order.
  /// @return the captures
  const std::vector<SessionCapture>& captures() const noexcept { return captures_; }
  /// The missing poses in words, e.g. "-Y up, -Z up" or "5 more directions
  /// (at least 30 deg from the captured ones)"; empty when none is missing.
  /// @return the text
  std::string missing_description() const;
  /// The monitor's feedback after the last sample (for a live display).
  /// @return the feedback
  const PoseFeedback& feedback() const noexcept { return monitor_.feedback(); }
  /// The result, when the state is done.
  /// @return the result, or nullptr
  const SessionResult* result() const noexcept { return result_ ? &*result_ : nullptr; }
  /// The error of the calibration, when the state is failed.
  /// @return the error (code ok otherwise)
  const Error& error() const noexcept { return error_; }

 private:
  /// Verdict on a still up direction.
  struct Verdict {
    SessionRejectReason reason = SessionRejectReason::none;  // none = acceptable
    int pose = -1;                                           // the pose it would be / is already
    CanonicalPose actual = CanonicalPose::pos_z;
    bool has_actual = false;
    double angle_rad = 0.0;
  };

  CalibrationSession(const SessionOptions& o, PoseMonitor m);
  Verdict classify(const Vec3& up, bool check_tolerance) const noexcept;
  int wanted_index() const noexcept;
  CanonicalPose pose_canonical(int k) const noexcept;
  void pose_name(int k, char* buf, std::size_t n) const noexcept;
  SessionEvent make_event(SessionEventKind kind) const noexcept;
  void emit(const SessionEvent& e) noexcept;
  void set_state(SessionState s, const char* why) noexcept;
  void announce() noexcept;
  void reject(const Verdict& v, const Vec3& up, bool force) noexcept;
  void reject_moved(const char* what, double angle_rad) noexcept;
  void emit_progress(double fraction) noexcept;
  void start_run(const Vec3& up, const Vec3& raw, const Vec3* gyro) noexcept;
  void store_capture(int pose, bool manual);
  void finish();
  // finish()'s steps: each method's calibration from the captures, into the result
  Status finish_gram_schmidt(SessionResult& r) const;
  Status finish_six_position(SessionResult& r) const;
  Status finish_ferraris(SessionResult& r) const;
  Status finish_multi_position(SessionResult& r) const;
  void report_failed(const Error& err);
  void report_done(SessionResult r);
  // ferraris turns
  bool turns_phase() const noexcept;
  int wanted_turn_axis() const noexcept;
  SessionState push_turn(const Sample& s, const PoseFeedback& fb);
  void reject_turn(const char* message) noexcept;
  void reset_turn() noexcept;

  SessionOptions opt_;
  PoseMonitor monitor_;
  int required_ = 0;
  int captured_n_ = 0;
  std::vector<SessionCapture> captures_;
  SessionState state_ = SessionState::waiting;

  // The current still run: raw samples since the sensor became still here.
  bool run_active_ = false;
  RunningStats run_;
  double run_t0_ = 0.0;
  double run_t1_ = 0.0;
  Vec3 run_up0_ = Vec3::Zero();
  Vec3 last_up_ = Vec3::Zero();
  bool capturing_ = false;
  int capture_pose_ = -1;
  int progress_step_ = 0;      // tenths of the capture reported so far
  double capture_frac_ = 0.0;  // fraction of still_time_s captured so far
  bool awaiting_move_ = false;
  double t_now_ = 0.0;
  SessionStillness stillness_;  // counts of the still detection (stillness())

  // The still run's gyroscope samples (captures of still poses).
  RunningStats run_gyro_;
  // ferraris: the turn in progress.
  enum class TurnState { idle, armed, turning };
  TurnState turn_state_ = TurnState::idle;
  int turn_axis_ = -1;
  FerrarisTurn turn_cur_, turn_prev_;  // integrals: the current chunk and the one before
  double turn_chunk_t0_ = 0.0;         // start of the current chunk (while armed)
  double turn_t0_ = 0.0;               // the first moving sample
  double turn_pause_t0_ = -1.0;        // still again but short of the angle: since when
  double last_sample_t_ = 0.0;
  bool have_last_sample_ = false;
  bool turn_saturated_ = false;
  Vec3 turn_bias_ = Vec3::Zero();  // the six still poses' gyroscope mean

  // Rate limit of rejections.
  bool have_last_reject_ = false;
  SessionRejectReason last_reason_ = SessionRejectReason::none;
  int last_reject_pose_ = -1;
  double last_reject_t_ = 0.0;

  // Event ring.
  std::vector<SessionEvent> queue_;
  std::size_t queue_head_ = 0;
  std::size_t queue_n_ = 0;
  std::uint64_t dropped_ = 0;

  std::optional<SessionResult> result_;
  Error error_{ErrorCode::ok, ""};
};

}  // namespace imucal
