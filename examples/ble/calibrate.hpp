// imucal-ble calibrate: the guided calibration (imucal::CalibrationSession) on
// the live stream of one sensor, whatever the transport. Decodes each packet,
// feeds its samples to the session, keeps the samples of the captures for the
// parameter table, shows the status block and reads the keys; when every pose
// is in, prints the before/after table and saves the calibration.
#pragma once

#include <array>
#include <chrono>
#include <cstdint>
#include <cstdio>
#include <memory>
#include <optional>
#include <ostream>
#include <string>
#include <vector>

#include "imucal/calibration_io.hpp"
#include "imucal/recording.hpp"
#include "imucal/session.hpp"
#include "imucal_examples/pose_table.hpp"
#include "session.hpp"

namespace imucal::ble_app {

/// Options of `imucal-ble calibrate` (and `calibrate --device`).
struct CalibrateOptions {
  std::string method = "six-position";  ///< gram-schmidt, six-position, multi-position, ferraris
  std::string output;                   ///< calibration file to write (.json or .csv)
  bool replace = false;                 ///< rewrite --output whole instead of updating a block
  std::string record_path;              ///< CSV receiving every good sample; empty = none
  /// The calibration report page (HTML, report_html.hpp) written when the
  /// calibration is saved; empty = none. Keeps the raw samples (keep_recording_s).
  std::string report_path;
  double still_s = 5.0;               ///< time each pose is held still, s
  double tolerance_deg = 10.0;        ///< largest angle from a pose's axis, degrees
  double separation_deg = 30.0;       ///< multi-position: smallest angle between directions
  std::size_t poses = 12;             ///< multi-position: poses to capture
  double rotation_angle_deg = 360.0;  ///< ferraris: signed angle of each turn
  /// What the calibration is fitted on and takes as input: "g" (the decoded
  /// values: g and deg/s) or "counts" (the register values).
  std::string input_units = "g";
  double status_interval_s = 1.0;  ///< not a terminal: seconds between status lines (0: none)
  double max_seconds = 0.0;        ///< give up after this long (0: no limit)
  /// Keep the session's raw samples in a Recording (for a report) up to this
  /// many seconds at the device's rate (0: not kept). Reserved when the first
  /// packet gives the rate; samples past it are not kept (said once).
  double keep_recording_s = 0.0;
  /// Whether the status block is redrawn in place (a terminal) or printed as
  /// plain lines; decided by the caller (isatty).
  bool redraw = false;
  /// Whether keys are read from standard input (a terminal in raw mode).
  bool keys = false;
  /// `--json`: the result (or the error object) is one JSON object on the `out`
  /// stream given to create(); the status display, the event lines and the
  /// parameter table go to its `err` stream instead.
  bool json = false;
};

/// One capture interval of the session, for a report: the pose's label and its span.
struct CaptureInterval {
  std::string label;  ///< "+X up", "pose 4", "turn about +z"
  double t_begin_s = 0.0;
  double t_end_s = 0.0;
  bool manual = false;  ///< captured with the space key
};

/// What a calibration report (`--report report.html`, built on this) needs of a
/// live session: the raw recording (when CalibrateOptions::keep_recording_s > 0),
/// the capture intervals with their labels, the blocks written, the result.
struct LiveReportInput {
  const Recording* recording = nullptr;        ///< the raw samples kept (may be empty)
  std::vector<CaptureInterval> captures;       ///< in the method's pose order
  const CalibrationFile* blocks = nullptr;     ///< the blocks written to output
  const SessionResult* result = nullptr;       ///< the session's result (when done)
  const examples::PoseTable* table = nullptr;  ///< the per-pose table (when done)
  std::string output;                          ///< the calibration file written
  std::string input_units;                     ///< "g" or "counts"
};

/// The live calibration session of `imucal-ble calibrate`.
class LiveCalibration : public StreamSink {
 public:
  /// Checks the options (errors name the option), prepares the sample ring,
  /// the capture storage and the CSV. The CalibrationSession is created with
  /// the first packet, which gives the full-scale ranges (counts). With
  /// CalibrateOptions::json, `out` receives only the final JSON object and
  /// everything else goes to `err`.
  static Result<std::unique_ptr<LiveCalibration>> create(const CalibrateOptions& o,
                                                         std::ostream& out, std::ostream& err);
  ~LiveCalibration() override;

  void tick() override;
  bool done() const override;
  double seconds_left() const override;
  void note(const std::string& text) override;
  void on_link_lost() override;
  void on_link_restored() override;
  /// The end: the table and the save when the session is done, otherwise why not.
  void print_summary(const std::string& reason) override;
  std::uint64_t samples() const override { return samples_; }
  int exit_status(int transport_status) const override;

  /// A key pressed: ' ' capture now, 'r' redo the last pose, 'c' cancel the
  /// capture in progress, 'q' quit without saving. Others are ignored.
  void on_key(char key);
  /// Reads the keys waiting on standard input (when CalibrateOptions::keys).
  void read_keys();

  /// The session (after the first packet), for tests.
  const CalibrationSession* session() const { return ses_ ? &*ses_ : nullptr; }
  /// Samples kept of the capture of pose k (in the session's pose order).
  std::size_t kept_samples(int k) const;
  /// The raw recording kept for a report (CalibrateOptions::keep_recording_s).
  const Recording& recording() const { return recording_; }
  /// Everything a report needs (valid while this object lives).
  LiveReportInput report_input() const;
  /// --json: whether the result or an error object has been printed.
  bool json_printed() const { return json_printed_; }
  /// --json: prints the error object (command "calibrate") on the JSON stream,
  /// once; nothing without --json.
  void json_error(const std::string& code, const std::string& message);
  /// The event lines and the status block printed since the last call are
  /// flushed to the output; tests call it instead of tick() to avoid reading keys.
  void refresh() { display(false); }

 private:
  LiveCalibration(const CalibrateOptions& o, std::ostream& out, std::ostream& err);
  void handle(const ble::DecodedPacket& p) override;
  bool accepting() const override;
  Status start_session(const ble::DecodedPacket& p);
  void take_events();
  void on_captured(const SessionEvent& e);
  void restart(const char* why);
  void display(bool force);
  void print_block(std::ostream& os);
  const char* keys_line() const;
  void log_line(const std::string& line);
  std::string pose_label(int k) const;
  void finish();
  Status save(const SessionResult& r);
  /// Writes the report page (--report) of the finished session, atomically.
  Status write_report(const SessionResult& r) const;
  /// --json: the result object of the saved calibration.
  void print_json_result(const SessionResult& r);
  double elapsed_s() const;

  CalibrateOptions opt_;
  SessionMethod method_ = SessionMethod::six_position;
  std::optional<CalibrationSession> ses_;
  bool counts_ = false;
  double accel_per_g_ = 1.0, gyro_per_dps_ = 1.0;
  ble::AccelRange accel_range_ = ble::AccelRange::g2;
  ble::GyroRange gyro_range_ = ble::GyroRange::dps250;
  std::string fatal_;  // an error that ends the command (range change, session error)
  const char* fatal_code_ = "invalid_argument";  // its --json error code
  std::ostream* json_out_ = nullptr;             // --json: where the JSON object goes
  bool json_printed_ = false;

  // The last samples fed to the session, a ring sized for a capture at the
  // monitor's highest rate: a captured pose's samples are copied from it.
  std::size_t ring_cap_ = 0, ring_head_ = 0, ring_n_ = 0;
  std::vector<double> ring_t_;
  std::vector<Vec3> ring_a_;
  // Per pose (the session's order): the samples of its capture.
  std::vector<std::vector<double>> pose_t_;
  std::vector<std::vector<Vec3>> pose_a_;
  std::vector<int> capture_order_;  // poses in the order captured (for 'r')

  // Events taken from the session in the per-packet path, shown by display().
  std::vector<SessionEvent> events_;
  std::uint64_t events_dropped_ = 0;
  std::vector<std::string> log_;  // lines to print above the status block
  std::string last_rejection_;
  double last_rejection_t_ = 0.0;
  std::string last_wanted_;
  std::string capture_text_;
  double capture_pct_ = 0.0;
  std::uint64_t lost_pending_ = 0;  // samples lost before the packet being handled
  std::uint64_t restarts_for_gaps_ = 0;

  std::FILE* csv_ = nullptr;
  Recording recording_;
  std::size_t recording_cap_ = 0;
  bool recording_full_said_ = false;
  std::uint64_t samples_ = 0;
  bool paused_ = false;
  bool quit_ = false;
  bool finished_ = false;
  int exit_ = kExitError;
  std::size_t block_lines_ = 0;
  std::chrono::steady_clock::time_point start_, last_draw_;
  bool have_sample_ = false;

  std::optional<examples::PoseTable> table_;
  std::optional<CalibrationFile> written_;
};

/// The exit status of `calibrate`'s transport run and the session's end, and
/// the terminal: raw (non-canonical, no echo) keys while alive, restored on
/// every exit path (destructor, exit(), fatal and stop signals).
class RawTerminal {
 public:
  /// Puts standard input in raw mode when it is a terminal.
  RawTerminal();
  ~RawTerminal();
  RawTerminal(const RawTerminal&) = delete;
  RawTerminal& operator=(const RawTerminal&) = delete;
  /// Whether standard input is a terminal now in raw mode.
  bool active() const { return active_; }

 private:
  bool active_ = false;
};

}  // namespace imucal::ble_app
