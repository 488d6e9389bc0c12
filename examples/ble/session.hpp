// What imucal-ble does with the packets of one sensor, whatever the transport:
// decode, calibrate, feed the pose monitor, record to CSV, print the live
// status block and the summary.
#pragma once

#include <chrono>
#include <cstdint>
#include <cstdio>
#include <memory>
#include <optional>
#include <ostream>
#include <string>

#include "imucal/calibration.hpp"
#include "imucal/pose_monitor.hpp"
#include "imucal/result.hpp"
#include "imucal/stream_applier.hpp"
#include "imucal_ble/cobs.hpp"
#include "imucal_ble/protocol.hpp"
#include "imucal_examples/common.hpp"

namespace imucal::ble_app {

/// Exit status of an error (message on stderr), as the imucal tool's.
using examples::kExitError;

/// Options shared by the stream and serial commands.
struct SessionOptions {
  std::string calibration_path;  ///< imucal calibration file (JSON or reference CSV); empty = none
  std::string calibration_input =
      "g";                        ///< what the calibration expects: "g" (decoded units) or "counts"
  std::string target = "+z";      ///< required up axis of the pose monitor
  double tolerance_deg = 5.0;     ///< pose tolerance
  std::string record_path;        ///< CSV to record to; empty = none
  std::uint64_t max_samples = 0;  ///< stop after this many good samples (0 = no limit)
  double max_seconds = 0.0;       ///< stop after this long (0 = no limit)
  double status_interval_s = 1.0;  ///< period of the live status block (0 = never)
  bool json = false;               ///< summary as one JSON object on stdout, no status blocks
  std::string command = "stream";  ///< the subcommand: "command" of the --json summary
};

/// The --json error object of imucal-ble (cmake/schema/error.schema.json), one line on `out`:
/// {"command", "version", "error": {"code", "message"}}; `code` as ErrorCode's name
/// ("invalid_argument", "io", ...) or "usage".
void print_json_error(std::ostream& out, const std::string& command, const std::string& code,
                      const std::string& message);

/// The unit up vector of "+x", "-y", "z", ... (examples::parse_axis()); an error
/// "--target: 'w' is not an axis (expected +x, -x, +y, -y, +z or -z)" otherwise.
Result<Vec3> parse_target(const std::string& s);

/// What the transports feed: the packets of one sensor (decoded here, handled by
/// the derived class), periodic ticks, notes and the link's state. Implemented by
/// Session (`stream`, `serial`) and LiveCalibration (`calibrate`).
class StreamSink {
 public:
  virtual ~StreamSink() = default;
  StreamSink(const StreamSink&) = delete;
  StreamSink& operator=(const StreamSink&) = delete;

  /// One BLE notification (one packet).
  void on_packet(const std::uint8_t* data, std::size_t size);
  /// Bytes from a serial line (COBS frames delimited by 0x00).
  void on_serial_bytes(const std::uint8_t* data, std::size_t size);
  /// Periodic work (status block, keys); call at least a few times per second.
  virtual void tick() = 0;
  /// The command has what it came for (a limit, a finished calibration, a quit key).
  virtual bool done() const = 0;
  /// Seconds until a time limit ends the command (a large number when unlimited).
  virtual double seconds_left() const = 0;
  /// Prints an informational line "imucal-ble: <text>" on stderr.
  virtual void note(const std::string& text);
  /// A transport error that ends the command (a device that does not open, a
  /// link that cannot be made): "imucal-ble: error: <message>" on stderr, kept
  /// for the --json error object (transport_error()).
  void fail_transport(const std::string& message);
  /// The last fail_transport() message, "" when none.
  const std::string& transport_error() const { return transport_error_; }
  /// The link dropped (BLE): the transport reconnects.
  virtual void on_link_lost() {}
  /// The link is back after on_link_lost().
  virtual void on_link_restored() { ++reconnects_; }
  /// Prints the summary (the final state) on stdout; `reason` says why the stream ended.
  virtual void print_summary(const std::string& reason) = 0;
  /// Good samples handled so far.
  virtual std::uint64_t samples() const = 0;
  /// The exit status of the command, given the transport's (0 or kExitError).
  virtual int exit_status(int transport_status) const { return transport_status; }

 protected:
  StreamSink(std::ostream& out, std::ostream& err);
  /// One decoded packet.
  virtual void handle(const ble::DecodedPacket& p) = 0;
  /// Whether packets are still wanted (false once done()).
  virtual bool accepting() const { return !done(); }

  std::ostream& out_;
  std::ostream& err_;
  ble::PacketDecoder decoder_;
  ble::DecodedPacket packet_;
  ble::FrameSplitter splitter_;
  std::uint64_t reconnects_ = 0;
  std::string transport_error_;

 private:
  /// Runs `decode` (filling packet_) unless done; reports its error per kind,
  /// or handles the packet.
  template <class Decode>
  void decode_and_handle(Decode&& decode);
  void report_error(const Status& st, ble::DecodeErrorKind kind);
  std::uint64_t shown_[ble::kDecodeErrorKinds] = {};
};

/// One sensor's stream: decoder, calibration, pose monitor, CSV recorder.
class Session : public StreamSink {
 public:
  /// Checks the options (an error naming the option and its range in words), loads the
  /// calibration, creates the pose monitor and the CSV file.
  static Result<std::unique_ptr<Session>> create(const SessionOptions& o, std::ostream& out,
                                                 std::ostream& err);
  ~Session() override;

  /// Periodic work (status block); call at least a few times per second.
  void tick() override;
  /// A limit (--max-samples, --max-seconds) is reached.
  bool done() const override;
  /// Seconds until --max-seconds ends the session (a large number when unlimited).
  double seconds_left() const override;
  /// Prints the summary block on stdout and flushes the CSV.
  void print_summary(const std::string& reason) override;
  /// Good samples handled (recorded) so far.
  std::uint64_t samples() const override { return rows_; }

  /// Whether print_summary() ran (the summary, or with --json its object, is out).
  bool summary_printed() const { return summary_printed_; }

 private:
  Session(const SessionOptions& o, std::ostream& out, std::ostream& err);
  void handle(const ble::DecodedPacket& p) override;
  void print_status();
  void print_json_summary(const std::string& reason);
  double elapsed_s() const;

  SessionOptions opt_;
  // The calibrations (scaled to g and deg/s) live in a one-sensor StreamApplier, applied to a
  // whole packet at a time; in_/out_ hold a packet's accelerometer or gyroscope triads.
  std::optional<StreamApplier> applier_;
  bool summary_printed_ = false;
  bool accel_cal_ = false, gyro_cal_ = false;
  double in_[3 * ble::kMaxSamplesPerPacket] = {};
  double accel_out_[3 * ble::kMaxSamplesPerPacket] = {};
  double gyro_out_[3 * ble::kMaxSamplesPerPacket] = {};
  bool cal_on_counts_ = false;
  std::optional<PoseMonitor> monitor_;
  std::FILE* csv_ = nullptr;
  std::uint64_t rows_ = 0;
  std::chrono::steady_clock::time_point start_, last_status_;
  bool have_last_ = false;
  Vec3 last_accel_ = Vec3::Zero(), last_gyro_ = Vec3::Zero();
  double last_temp_C_ = 0.0;
};

}  // namespace imucal::ble_app
