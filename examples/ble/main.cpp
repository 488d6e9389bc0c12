// imucal-ble: feeds libimucal from an MPU-6050 board over Bluetooth LE (BlueZ,
// D-Bus) or a serial line. See README-less usage in --help and PROTOCOL.md.
#include <CLI/CLI.hpp>
#include <csignal>
#include <iostream>
#include <memory>
#include <string>

#include <unistd.h>

#include "calibrate.hpp"
#include "imucal_examples/common.hpp"
#include "imucal_examples/help.hpp"
#include "transports.hpp"

namespace imucal::ble_app {

volatile std::sig_atomic_t g_stop = 0;

namespace {

extern "C" void on_signal(int) { g_stop = 1; }

void install_signal_handlers() {
  struct sigaction sa {};
  sa.sa_handler = on_signal;
  sigemptyset(&sa.sa_mask);
  sa.sa_flags = 0;  // no SA_RESTART: a blocking poll returns EINTR
  sigaction(SIGINT, &sa, nullptr);
  sigaction(SIGTERM, &sa, nullptr);
  sigaction(SIGHUP, &sa, nullptr);
  std::signal(SIGPIPE, SIG_IGN);
}

void add_session_options(CLI::App* cmd, SessionOptions& o) {
  cmd->add_option("--calibration", o.calibration_path,
                  "imucal calibration file (JSON or reference CSV) applied to each sample");
  cmd->add_option("--calibration-input", o.calibration_input,
                  "units the calibration was fitted on: g (decoded values, g and deg/s) or "
                  "counts (register values)")
      ->check(CLI::IsMember({"g", "counts"}))
      ->default_str("g");
  cmd->add_option("--target", o.target, "required up axis of the sensor (+x, -x, ..., -z)")
      ->capture_default_str();
  cmd->add_option("--tolerance-deg", o.tolerance_deg, "pose tolerance, degrees")
      ->capture_default_str();
  cmd->add_option("--record", o.record_path,
                  "CSV file receiving every good sample, raw and calibrated");
  cmd->add_option("--max-samples", o.max_samples, "stop after this many samples (0: no limit)")
      ->capture_default_str();
  // Range checks (in words, naming the option) are Session::create's: -1, nan or inf would
  // otherwise mean "no limit" and run forever.
  cmd->add_option("--max-seconds", o.max_seconds,
                  "stop after this many seconds (0: no limit; a finite number >= 0)")
      ->capture_default_str();
  cmd->add_option("--status-interval", o.status_interval_s,
                  "seconds between live status blocks (0: none)")
      ->capture_default_str();
  cmd->add_flag("--json", o.json,
                "print the summary as one JSON object on stdout (no live status blocks)");
}

std::unique_ptr<Session> make_session(const SessionOptions& o) {
  auto s = Session::create(o, std::cout, std::cerr);
  if (!s) {
    std::cerr << "imucal-ble: error: " << s.error().message << "\n";
    if (o.json)
      print_json_error(std::cout, o.command, imucal::examples::error_code_name(s.error().code),
                       s.error().message);
    return nullptr;
  }
  return std::move(*s);
}

void add_link_options(CLI::App* cmd, StreamOptions& stream) {
  cmd->add_option("--scan-seconds", stream.scan_seconds,
                  "discovery time when BlueZ does not know the device yet, seconds")
      ->capture_default_str();
  cmd->add_option("--connect-timeout", stream.connect_timeout_s,
                  "seconds allowed for connecting and resolving the services")
      ->capture_default_str();
  cmd->add_option("--max-reconnects", stream.max_reconnects,
                  "failed reconnection attempts in a row before giving up (-1: never)")
      ->capture_default_str();
  cmd->add_option("--backoff", stream.backoff_initial_s,
                  "first wait before reconnecting, seconds (doubles per failure)")
      ->capture_default_str();
  cmd->add_option("--backoff-max", stream.backoff_max_s, "longest wait, seconds")
      ->capture_default_str();
}

void add_calibrate_options(CLI::App* cmd, CalibrateOptions& o, double& report_max_s) {
  cmd->add_option("--method", o.method,
                  "procedure: gram-schmidt (+x, +y, +z up), six-position, multi-position "
                  "(--poses directions), ferraris (six poses and a turn about each axis)")
      ->check(CLI::IsMember({"gram-schmidt", "six-position", "multi-position", "ferraris"}))
      ->capture_default_str();
  cmd->add_option("--output,-o", o.output,
                  "calibration file to write (.json or .csv); an existing calibration file keeps "
                  "its other blocks")
      ->required();
  cmd->add_flag("--replace", o.replace, "rewrite --output whole instead of updating its blocks");
  cmd->add_option("--record", o.record_path, "CSV file receiving every good sample");
  cmd->add_option("--report", o.report_path,
                  "also write the calibration report page (HTML with SVG plots) to this file; "
                  "keeps the session's samples (up to --report-max-s)");
  cmd->add_option("--report-max-s", report_max_s,
                  "--report: seconds of samples kept for the page (reserved at 1 kHz, 64 bytes "
                  "a sample)")
      ->check(CLI::Range(1.0, 3600.0))
      ->capture_default_str();
  cmd->add_option("--still-s", o.still_s, "time each pose must be held still, seconds")
      ->capture_default_str();
  cmd->add_option("--tolerance-deg", o.tolerance_deg,
                  "largest angle between the sensor's up axis and the pose's, degrees")
      ->capture_default_str();
  cmd->add_option("--separation-deg", o.separation_deg,
                  "multi-position: smallest angle between two captured directions, degrees")
      ->capture_default_str();
  cmd->add_option("--poses", o.poses, "multi-position: directions to capture (9 to 1000)")
      ->capture_default_str();
  cmd->add_option("--rotation-angle-deg", o.rotation_angle_deg,
                  "ferraris: signed angle of each turn, degrees (360: counter-clockwise seen "
                  "from above)")
      ->capture_default_str();
  cmd->add_option("--input-units", o.input_units,
                  "what the calibration is fitted on and applies to: g (decoded values, g and "
                  "deg/s) or counts (register values)")
      ->check(CLI::IsMember({"g", "counts"}))
      ->capture_default_str();
  cmd->add_option("--status-interval", o.status_interval_s,
                  "when the display (stdout, stderr with --json) is not a terminal: seconds "
                  "between status blocks (0: events only)")
      ->capture_default_str();
  cmd->add_option("--max-seconds", o.max_seconds, "give up after this many seconds (0: no limit)")
      ->capture_default_str();
  cmd->add_flag("--json", o.json,
                "print the result (or the error object) as one JSON object on stdout; the status "
                "display, the table and the messages go to stderr");
}

}  // namespace
}  // namespace imucal::ble_app

int main(int argc, char** argv) {
  using namespace imucal::ble_app;
  CLI::App app{
      "imucal-ble: live calibration and pose feedback from an MPU-6050 sensor board "
      "(wire format: examples/ble/PROTOCOL.md)"};
  app.require_subcommand(1);

  SessionOptions serial_session;
  serial_session.command = "serial";
  SerialOptions serial;
  auto* cmd_serial = app.add_subcommand("serial", "read COBS-framed packets from a serial port");
  cmd_serial->add_option("--device", serial.device, "serial device, e.g. /dev/ttyUSB0")->required();
  cmd_serial->add_option("--baud", serial.baud, "line speed, bits/s")->capture_default_str();
  add_session_options(cmd_serial, serial_session);

#ifdef IMUCAL_BLE_HAVE_SDBUS
  ScanOptions scan;
  auto* cmd_scan = app.add_subcommand("scan", "list the Bluetooth LE devices in range");
  cmd_scan->add_option("--seconds", scan.seconds, "discovery time, seconds")->capture_default_str();

  SessionOptions stream_session;
  StreamOptions stream;
  auto* cmd_stream =
      app.add_subcommand("stream", "connect to a sensor board and stream its samples");
  cmd_stream->add_option("--address", stream.address, "Bluetooth address AA:BB:CC:DD:EE:FF")
      ->required();
  cmd_stream
      ->add_option("--scan-seconds", stream.scan_seconds,
                   "discovery time when BlueZ does not know the device yet, seconds")
      ->capture_default_str();
  cmd_stream
      ->add_option("--connect-timeout", stream.connect_timeout_s,
                   "seconds allowed for connecting and resolving the services")
      ->capture_default_str();
  cmd_stream
      ->add_option("--max-reconnects", stream.max_reconnects,
                   "failed reconnection attempts in a row before giving up (-1: never)")
      ->capture_default_str();
  cmd_stream
      ->add_option("--backoff", stream.backoff_initial_s,
                   "first wait before reconnecting, seconds (doubles per failure)")
      ->capture_default_str();
  cmd_stream->add_option("--backoff-max", stream.backoff_max_s, "longest wait, seconds")
      ->capture_default_str();
  add_session_options(cmd_stream, stream_session);
#endif

  CalibrateOptions calibrate;
  double report_max_s = 600.0;  // --report-max-s
  StreamOptions calibrate_link;
  SerialOptions calibrate_serial;
  auto* cmd_calibrate = app.add_subcommand(
      "calibrate",
      "guided calibration on the live stream (BLE --address or serial --device): status block, "
      "keys space/r/c/q, then the parameter table and the saved calibration");
  auto* opt_address = cmd_calibrate->add_option(
      "--address", calibrate_link.address, "Bluetooth address AA:BB:CC:DD:EE:FF of the sensor");
  auto* opt_device = cmd_calibrate->add_option(
      "--device", calibrate_serial.device, "serial device instead of Bluetooth, e.g. /dev/ttyUSB0");
  opt_address->excludes(opt_device);
  cmd_calibrate->add_option("--baud", calibrate_serial.baud, "--device: line speed, bits/s")
      ->capture_default_str();
  add_link_options(cmd_calibrate, calibrate_link);
  add_calibrate_options(cmd_calibrate, calibrate, report_max_s);
  imucal::examples::prepare_help(app);  // the defaults, then the exit codes, in every --help

  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int rc = app.exit(e);
    if (rc == 0) return 0;
    // --json: the usage error is also the JSON error object on stdout
    bool json = false;
    std::string command;
    for (int i = 1; i < argc; ++i) {
      const std::string arg = argv[i];
      json = json || arg == "--json";
      if (command.empty() &&
          (arg == "serial" || arg == "stream" || arg == "scan" || arg == "calibrate"))
        command = arg;
    }
    if (json)
      print_json_error(std::cout, command.empty() ? "imucal-ble" : command, "usage", e.what());
    return imucal::examples::kExitUsage;  // like imucal: 2 for every usage error (not CLI11's own
                                          // codes)
  }
  install_signal_handlers();

  if (cmd_calibrate->parsed()) {
    // An error before the session: the message, and with --json the error object.
    const auto fail = [&](int rc, const char* code, const std::string& message) {
      std::cerr << "imucal-ble: error: " << message << "\n";
      if (calibrate.json) print_json_error(std::cout, "calibrate", code, message);
      return rc;
    };
    if (calibrate_link.address.empty() && calibrate_serial.device.empty())
      return fail(imucal::examples::kExitUsage, "usage",
                  "calibrate: give the sensor: --address AA:BB:CC:DD:EE:FF (Bluetooth) or "
                  "--device /dev/ttyUSB0 (serial)");
    const bool ble = !calibrate_link.address.empty();
#ifdef IMUCAL_BLE_HAVE_SDBUS
    if (ble && !valid_address(calibrate_link.address))
      return fail(kExitError, "invalid_argument",
                  "--address: '" + calibrate_link.address +
                      "' is not a Bluetooth address (expected six hex pairs like "
                      "AA:BB:CC:DD:EE:FF)");
#else
    if (ble)
      return fail(kExitError, "unsupported",
                  "--address: this imucal-ble was built without Bluetooth (sdbus-c++ not found); "
                  "use --device");
#endif
    if (!ble && calibrate_serial.device == calibrate.output)
      return fail(kExitError, "invalid_argument",
                  "--output '" + calibrate.output +
                      "' is the serial --device: refusing to write a calibration there");
    if (!calibrate.report_path.empty()) calibrate.keep_recording_s = report_max_s;
    // The display redraws in place when the stream it goes to is a terminal.
    calibrate.redraw = ::isatty(calibrate.json ? STDERR_FILENO : STDOUT_FILENO) == 1;
    RawTerminal terminal;  // restores the terminal on every way out
    calibrate.keys = terminal.active();
    auto s = LiveCalibration::create(calibrate, std::cout, std::cerr);
    if (!s)
      return fail(kExitError, imucal::examples::error_code_name(s.error().code), s.error().message);
    int rc = kExitError;
#ifdef IMUCAL_BLE_HAVE_SDBUS
    if (ble) rc = run_stream(calibrate_link, **s);
#endif
    if (!ble) rc = run_serial(calibrate_serial, **s);
    // A transport failure before the session's end (the device would not open,
    // the link could not be made): its message is on stderr already.
    if (!(*s)->json_printed() && (*s)->exit_status(rc) != 0)
      (*s)->json_error("io",
                       !(*s)->transport_error().empty() ? (*s)->transport_error()
                       : ble ? "the Bluetooth link to " + calibrate_link.address + " failed"
                             : "reading the serial device " + calibrate_serial.device + " failed");
    return (*s)->exit_status(rc);
  }

  // A transport error before the summary (the device does not open): with --json
  // also the error object.
  const auto finish_session = [](Session& s, int rc, const SessionOptions& o) {
    if (rc != 0 && o.json && !s.summary_printed())
      print_json_error(std::cout, o.command, "io",
                       s.transport_error().empty() ? "the transport failed" : s.transport_error());
    return rc;
  };
  if (cmd_serial->parsed()) {
    auto s = make_session(serial_session);
    return s ? finish_session(*s, run_serial(serial, *s), serial_session) : kExitError;
  }
#ifdef IMUCAL_BLE_HAVE_SDBUS
  if (cmd_scan->parsed()) return run_scan(scan);
  if (cmd_stream->parsed()) {
    if (!valid_address(stream.address)) {
      const std::string m = "--address: '" + stream.address +
                            "' is not a Bluetooth address (expected six hex pairs like "
                            "AA:BB:CC:DD:EE:FF)";
      std::cerr << "imucal-ble: error: " << m << "\n";
      if (stream_session.json) print_json_error(std::cout, "stream", "invalid_argument", m);
      return kExitError;
    }
    auto s = make_session(stream_session);
    return s ? finish_session(*s, run_stream(stream, *s), stream_session) : kExitError;
  }
#endif
  return kExitError;
}
