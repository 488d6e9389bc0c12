// The transports of imucal-ble: a serial line (always) and BlueZ over D-Bus
// (when built with sdbus-c++).
#pragma once

#include <csignal>
#include <string>

#include "session.hpp"

namespace imucal::ble_app {

/// Set by SIGINT / SIGTERM: the transports stop and the summary is printed.
extern volatile std::sig_atomic_t g_stop;

/// Options of `imucal-ble serial`.
struct SerialOptions {
  std::string device;  ///< e.g. /dev/ttyUSB0
  int baud = 115200;   ///< line speed
};

/// Reads COBS frames from a serial device in raw mode into the session until
/// a limit, Ctrl-C or the device closes. Returns the exit status.
int run_serial(const SerialOptions& o, StreamSink& s);

#ifdef IMUCAL_BLE_HAVE_SDBUS
/// Options of `imucal-ble scan`.
struct ScanOptions {
  double seconds = 10.0;  ///< discovery time
};

/// Lists the devices BlueZ finds (address, name, RSSI, whether they offer the
/// sensor service). Returns the exit status.
int run_scan(const ScanOptions& o);

/// Options of `imucal-ble stream` that concern the link.
struct StreamOptions {
  std::string address;              ///< AA:BB:CC:DD:EE:FF (checked by run_stream)
  double scan_seconds = 5.0;        ///< discovery time when BlueZ does not know the device yet
  double connect_timeout_s = 20.0;  ///< for Connect() and the service resolution
  int max_reconnects = -1;  ///< give up after this many failed attempts in a row (-1 = never)
  double backoff_initial_s = 0.5;  ///< first wait before reconnecting
  double backoff_max_s = 8.0;      ///< longest wait (the wait doubles per failed attempt)
};

/// Connects to the sensor, subscribes to its notifications and feeds the
/// session, reconnecting after a dropped link. Returns the exit status.
int run_stream(const StreamOptions& o, StreamSink& s);

/// Whether `a` is a Bluetooth address "AA:BB:CC:DD:EE:FF" (hex, either case).
bool valid_address(const std::string& a);
#endif

}  // namespace imucal::ble_app
