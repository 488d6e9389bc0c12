// imucal-ble: feeds libimucal from an MPU-6050 board over Bluetooth LE (BlueZ,
// D-Bus) or a serial line. See README-less usage in --help and PROTOCOL.md.
#include <CLI/CLI.hpp>
#include <csignal>
#include <iostream>
#include <memory>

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
  std::signal(SIGPIPE, SIG_IGN);
}

void add_session_options(CLI::App* cmd, SessionOptions& o) {
  cmd->add_option("--calibration", o.calibration_path,
                  "imucal calibration file (JSON or reference CSV) applied to each sample");
  cmd->add_option("--calibration-input", o.calibration_input,
                  "units the calibration was fitted on: g (decoded values, default) or counts "
                  "(register values)")
      ->check(CLI::IsMember({"g", "counts"}));
  cmd->add_option("--target", o.target, "required up axis of the sensor (+x, -x, ..., -z)")
      ->capture_default_str();
  cmd->add_option("--tolerance-deg", o.tolerance_deg, "pose tolerance, degrees")
      ->capture_default_str();
  cmd->add_option("--record", o.record_path,
                  "CSV file receiving every good sample, raw and calibrated");
  cmd->add_option("--max-samples", o.max_samples, "stop after this many samples (0: no limit)");
  // Range checks (in words, naming the option) are Session::create's: -1, nan or inf would
  // otherwise mean "no limit" and run forever.
  cmd->add_option("--max-seconds", o.max_seconds,
                  "stop after this many seconds (0: no limit; a finite number >= 0)");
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
    return nullptr;
  }
  return std::move(*s);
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
  SerialOptions serial;
  auto* cmd_serial = app.add_subcommand("serial", "read COBS-framed packets from a serial port");
  cmd_serial->add_option("--device", serial.device, "serial device, e.g. /dev/ttyUSB0")->required();
  cmd_serial->add_option("--baud", serial.baud, "line speed")->capture_default_str();
  add_session_options(cmd_serial, serial_session);

#ifdef IMUCAL_BLE_HAVE_SDBUS
  ScanOptions scan;
  auto* cmd_scan = app.add_subcommand("scan", "list the Bluetooth LE devices in range");
  cmd_scan->add_option("--seconds", scan.seconds, "discovery time")->capture_default_str();

  SessionOptions stream_session;
  StreamOptions stream;
  auto* cmd_stream =
      app.add_subcommand("stream", "connect to a sensor board and stream its samples");
  cmd_stream->add_option("--address", stream.address, "Bluetooth address AA:BB:CC:DD:EE:FF")
      ->required();
  cmd_stream
      ->add_option("--scan-seconds", stream.scan_seconds,
                   "discovery time when BlueZ does not know the device yet")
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

  CLI11_PARSE(app, argc, argv);
  install_signal_handlers();

  if (cmd_serial->parsed()) {
    auto s = make_session(serial_session);
    return s ? run_serial(serial, *s) : kExitError;
  }
#ifdef IMUCAL_BLE_HAVE_SDBUS
  if (cmd_scan->parsed()) return run_scan(scan);
  if (cmd_stream->parsed()) {
    if (!valid_address(stream.address)) {
      std::cerr << "imucal-ble: error: --address: '" << stream.address
                << "' is not a Bluetooth address (expected six hex pairs like "
                   "AA:BB:CC:DD:EE:FF)\n";
      return kExitError;
    }
    auto s = make_session(stream_session);
    return s ? run_stream(stream, *s) : kExitError;
  }
#endif
  return kExitError;
}
