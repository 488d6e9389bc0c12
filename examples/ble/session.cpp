// One sensor's stream: decode, calibrate, monitor, record, report.
#include "session.hpp"

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <limits>

#include <nlohmann/json.hpp>

#include "imucal/calibration_io.hpp"
#include "imucal/version.hpp"

namespace imucal::ble_app {
namespace {

// Messages of one error kind shown before they are only counted.
constexpr std::uint64_t kMaxShownPerKind = 20;

std::string fmt(const char* f, double a) {
  char b[64];
  std::snprintf(b, sizeof b, f, a);
  return b;
}

std::string vec(const Vec3& v, const char* f = "%+.4f") {
  return "(" + fmt(f, v.x()) + ", " + fmt(f, v.y()) + ", " + fmt(f, v.z()) + ")";
}

}  // namespace

Result<Vec3> parse_target(const std::string& s) {
  return examples::parse_axis(s, "--target", "an axis (expected +x, -x, +y, -y, +z or -z)");
}

StreamSink::StreamSink(std::ostream& out, std::ostream& err)
    : out_(out), err_(err), splitter_(ble::cobs_max_encoded_size(ble::kMaxPacketSize + 2)) {}

void StreamSink::note(const std::string& text) { err_ << "imucal-ble: " << text << std::endl; }

void StreamSink::fail_transport(const std::string& message) {
  err_ << "imucal-ble: error: " << message << std::endl;
  transport_error_ = message;
}

void StreamSink::report_error(const Status& st, ble::DecodeErrorKind kind) {
  const auto k = static_cast<std::size_t>(kind);
  if (shown_[k] < kMaxShownPerKind) {
    note(st.error().message);
  } else if (shown_[k] == kMaxShownPerKind) {
    note(std::string("further '") + ble::to_string(kind) +
         "' packets are counted in the summary, not shown");
  }
  ++shown_[k];
}

template <class Decode>
void StreamSink::decode_and_handle(Decode&& decode) {
  if (!accepting()) return;
  const auto before = decoder_.stats().errors;
  Status st = decode();
  if (!st.ok()) {
    for (std::size_t k = 0; k < ble::kDecodeErrorKinds; ++k)
      if (decoder_.stats().errors[k] != before[k])
        report_error(st, static_cast<ble::DecodeErrorKind>(k));
    return;
  }
  handle(packet_);
}

void StreamSink::on_packet(const std::uint8_t* data, std::size_t size) {
  decode_and_handle([&] { return decoder_.decode(data, size, packet_); });
}

void StreamSink::on_serial_bytes(const std::uint8_t* data, std::size_t size) {
  splitter_.feed(data, size, [this](const std::uint8_t* f, std::size_t n) {
    decode_and_handle([&] { return decoder_.decode_serial_frame(f, n, packet_); });
  });
}

Session::Session(const SessionOptions& o, std::ostream& out, std::ostream& err)
    : StreamSink(out, err), opt_(o) {}

Session::~Session() {
  if (csv_) std::fclose(csv_);
}

static Status check_seconds_option(const char* option, double value, const char* zero_means) {
  if (std::isfinite(value) && value >= 0.0) return Status::success();
  return make_error(ErrorCode::invalid_argument, std::string(option) + ": " + fmt("%g", value) +
                                                     " is not a duration: expected 0 (" +
                                                     zero_means +
                                                     ") or a positive, finite number of seconds");
}

Result<std::unique_ptr<Session>> Session::create(const SessionOptions& o, std::ostream& out,
                                                 std::ostream& err) {
  if (auto st = check_seconds_option("--max-seconds", o.max_seconds, "no limit"); !st)
    return st.error();
  if (auto st = check_seconds_option("--status-interval", o.status_interval_s, "no status blocks");
      !st)
    return st.error();
  std::unique_ptr<Session> s(new Session(o, out, err));
  if (o.calibration_input != "g" && o.calibration_input != "counts")
    return make_error(ErrorCode::invalid_argument,
                      "--calibration-input: '" + o.calibration_input + "' (expected g or counts)");
  s->cal_on_counts_ = o.calibration_input == "counts";
  if (!o.calibration_path.empty()) {
    auto file = examples::load_calibration_checked(
        o.calibration_path, examples::NeededBlocks::accelerometer_or_gyroscope);
    if (!file) return file.error();
    auto applier = StreamApplier::create(1);
    if (!applier) return applier.error();
    // A block calibrated to magnitude G (e.g. 9.80665 for m/s^2) gives g / deg/s once S is
    // divided by G: S (x - b) / G = (S / G) (x - b).
    auto set = [&](const std::optional<CalibrationBlock>& block, Triad triad) -> Status {
      if (!block) return Status{};
      TriadCalibration c = block->cal;
      c.S /= block->gravity;
      return applier->set_calibration(0, triad, c);
    };
    if (auto st = set(file->accelerometer, Triad::accelerometer); !st) return st.error();
    if (auto st = set(file->gyroscope, Triad::gyroscope); !st) return st.error();
    s->accel_cal_ = file->accelerometer.has_value();
    s->gyro_cal_ = file->gyroscope.has_value();
    s->applier_.emplace(std::move(*applier));
  }
  auto up = parse_target(o.target);
  if (!up) return up.error();
  if (!(o.tolerance_deg >= 0.0 && o.tolerance_deg <= 180.0))
    return make_error(ErrorCode::invalid_argument, "--tolerance-deg: must be in [0, 180]");
  PoseMonitorOptions mo;
  mo.window_s = 1.0;
  mo.sample_rate_hz = 0.0;  // the device timestamps
  mo.max_sample_rate_hz = 1000.0;
  mo.required_up = *up;
  mo.tolerance_rad = o.tolerance_deg * kRadPerDeg;
  auto mon = PoseMonitor::create(mo);
  if (!mon) return mon.error();
  s->monitor_.emplace(std::move(*mon));
  if (!o.record_path.empty()) {
    s->csv_ = std::fopen(o.record_path.c_str(), "w");
    if (!s->csv_)
      return make_error(ErrorCode::io,
                        "cannot create " + o.record_path + ": " + std::strerror(errno));
    std::fputs(
        "t_s,seq,ax_raw,ay_raw,az_raw,gx_raw,gy_raw,gz_raw,temp_raw,"
        "ax_g,ay_g,az_g,gx_dps,gy_dps,gz_dps,temp_C\n",
        s->csv_);
    std::fflush(s->csv_);
  }
  s->start_ = s->last_status_ = std::chrono::steady_clock::now();
  return s;
}

double Session::elapsed_s() const {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
}

bool Session::done() const {
  if (opt_.max_samples > 0 && rows_ >= opt_.max_samples) return true;
  if (opt_.max_seconds > 0.0 && elapsed_s() >= opt_.max_seconds) return true;
  return false;
}

double Session::seconds_left() const {
  if (opt_.max_seconds <= 0.0) return std::numeric_limits<double>::max();
  return std::max(0.0, opt_.max_seconds - elapsed_s());
}

void Session::handle(const ble::DecodedPacket& p) {
  const auto& st = decoder_.stats();
  if (p.lost_before > 0)
    note(std::to_string(p.lost_before) + " samples lost before packet " +
         std::to_string(st.received) + " (sequence " + std::to_string(p.seq) + ", expected " +
         std::to_string(p.expected_seq) + ")");
  if (p.counter_fault)
    note("sequence counter fault at packet " + std::to_string(st.received) + ": sequence " +
         std::to_string(p.seq) + ", expected " + std::to_string(p.expected_seq) +
         " (the counter claims " + std::to_string(p.counter_claimed_lost) +
         " lost samples), but the device clock shows " +
         (p.lost_before == 0 ? std::string("no gap")
                             : std::to_string(p.lost_before) + " missing samples") +
         ": counted as " + std::to_string(p.lost_before) + " lost; continuing from sequence " +
         std::to_string(p.seq));
  if (p.restarted)
    note("the sensor restarted its stream at packet " + std::to_string(st.received) +
         " (sequence " + std::to_string(p.seq) + ")");
  const std::size_t n = std::min<std::size_t>(p.count, ble::kMaxSamplesPerPacket);
  // The packet's triads through the stream applier, one batch per triad.
  auto calibrate = [&](Triad triad, double* out) {
    for (std::size_t i = 0; i < n; ++i) {
      const ble::DecodedSample& d = p.samples[i];
      const bool accel = triad == Triad::accelerometer;
      for (int k = 0; k < 3; ++k)
        in_[3 * i + static_cast<std::size_t>(k)] =
            cal_on_counts_ ? static_cast<double>(accel ? d.raw.accel[k] : d.raw.gyro[k])
                           : (accel ? d.sample.accel : *d.sample.gyro)(k);
    }
    if (auto st = applier_->apply_aos(0, triad, in_, out, n); !st)
      note("calibration: " + st.error().message);
  };
  if (accel_cal_) calibrate(Triad::accelerometer, accel_out_);
  if (gyro_cal_) calibrate(Triad::gyroscope, gyro_out_);
  for (std::size_t i = 0; i < n; ++i) {
    if (opt_.max_samples > 0 && rows_ >= opt_.max_samples) break;
    const ble::DecodedSample& d = p.samples[i];
    Vec3 a = d.sample.accel, g = *d.sample.gyro;
    if (accel_cal_) a = Vec3(accel_out_[3 * i], accel_out_[3 * i + 1], accel_out_[3 * i + 2]);
    if (gyro_cal_) g = Vec3(gyro_out_[3 * i], gyro_out_[3 * i + 1], gyro_out_[3 * i + 2]);
    monitor_->push(d.sample.t_s, a, g);
    last_accel_ = a;
    last_gyro_ = g;
    last_temp_C_ = *d.sample.temp_C;
    have_last_ = true;
    if (csv_) {
      std::fprintf(csv_, "%.6f,%llu,%d,%d,%d,%d,%d,%d,%d,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%.4f\n",
                   static_cast<double>(d.t_us) * 1e-6, static_cast<unsigned long long>(d.index),
                   d.raw.accel[0], d.raw.accel[1], d.raw.accel[2], d.raw.gyro[0], d.raw.gyro[1],
                   d.raw.gyro[2], d.raw.temp, a.x(), a.y(), a.z(), g.x(), g.y(), g.z(),
                   *d.sample.temp_C);
    }
    ++rows_;
  }
  // Every packet reaches the file before the next one is read: a crash loses
  // nothing that was received (the issue asks for at most the last second).
  if (csv_) std::fflush(csv_);
}

void Session::tick() {
  if (opt_.json || opt_.status_interval_s <= 0.0) return;
  const auto now = std::chrono::steady_clock::now();
  if (std::chrono::duration<double>(now - last_status_).count() < opt_.status_interval_s) return;
  last_status_ = now;
  print_status();
}

// The status block of `imucal monitor` (its four lines), preceded by the
// stream's counters.
void Session::print_status() {
  const auto& st = decoder_.stats();
  const PoseFeedback& fb = monitor_->feedback();
  char line[256];
  std::snprintf(line, sizeof line, "stream %.1f s: %llu samples  %.1f Hz  lost %llu  rejected %llu",
                elapsed_s(), static_cast<unsigned long long>(st.samples), fb.sample_rate_hz,
                static_cast<unsigned long long>(st.lost_samples),
                static_cast<unsigned long long>(st.rejected()));
  out_ << line << "\n";
  if (!have_last_ || !fb.valid()) {
    out_ << "waiting for samples\n" << std::flush;
    return;
  }
  const char* state = !fb.window_full ? "FILLING" : (fb.still ? "STILL" : "MOVING");
  std::snprintf(line, sizeof line, "t %.2f s   %s", fb.t_s, state);
  out_ << line;
  if (fb.still) out_ << fmt(" for %.1f s", fb.still_duration_s);
  const double a = fb.angle_rad() * kDegPerRad, tol = fb.tolerance_rad * kDegPerRad;
  std::snprintf(line, sizeof line, "\ntilt %s %6.2f deg (tolerance %.2f deg) %s\n",
                examples::tilt_gauge(a, tol).c_str(), a, tol,
                fb.within_tolerance() ? "within tolerance" : "OUT of tolerance");
  out_ << line;
  const Vec3 up = fb.up();
  std::snprintf(line, sizeof line,
                "up (%.3f, %.3f, %.3f)  nearest %s  |a| - expected %+.4f  spikes %zu  "
                "saturated %zu\n",
                up.x(), up.y(), up.z(), to_string(fb.nearest_pose()), fb.magnitude_error(),
                fb.spikes, fb.saturated);
  out_ << line << "correction: " << describe(fb.correction()) << "\n";
  out_ << "last sample: accel " << vec(last_accel_) << " g  gyro " << vec(last_gyro_, "%+.2f")
       << " dps  temp " << fmt("%.2f", last_temp_C_) << " C\n"
       << std::flush;
}

void Session::print_summary(const std::string& reason) {
  if (csv_) std::fflush(csv_);
  summary_printed_ = true;
  if (opt_.json) {
    print_json_summary(reason);
    return;
  }
  if (opt_.status_interval_s > 0.0) print_status();  // the final state, then the summary
  const auto& st = decoder_.stats();
  out_ << "summary (" << reason << "):\n";
  out_ << "  samples: " << st.samples << " in " << st.accepted << " packets over "
       << fmt("%.1f", elapsed_s()) << " s";
  if (decoder_.sample_period_us() > 0.0)
    out_ << " (device rate " << fmt("%.1f", 1e6 / decoder_.sample_period_us()) << " Hz)";
  out_ << "\n";
  out_ << "  lost samples: " << st.lost_samples << " in " << st.gaps << " gaps\n";
  out_ << "  counter faults: " << st.counter_faults;
  if (st.counter_faults > 0)
    out_ << " (sequence jumps the device clock contradicts, claiming " << st.counter_claimed_lost
         << " lost samples; not counted as lost, the clock's count is used)";
  out_ << "\n";
  out_ << "  rejected packets: " << st.rejected();
  if (st.rejected() > 0) {
    std::string sep = " (";
    for (std::size_t k = 0; k < ble::kDecodeErrorKinds; ++k)
      if (st.errors[k] > 0) {
        out_ << sep << ble::to_string(static_cast<ble::DecodeErrorKind>(k)) << " " << st.errors[k];
        sep = ", ";
      }
    out_ << ")";
  }
  out_ << "\n";
  out_ << "  restarts: " << st.restarts << ", reconnects: " << reconnects_
       << ", clock wraps: " << st.timestamp_wraps << "\n";
  if (csv_) out_ << "  recorded: " << opt_.record_path << " (" << rows_ << " samples)\n";
  const PoseFeedback& fb = monitor_->feedback();
  if (fb.valid())
    out_ << "  last pose: up " << vec(fb.up(), "%+.3f") << ", "
         << fmt("%.2f", fb.angle_rad() * kDegPerRad) << " deg from the target, "
         << (fb.placed_ok() ? "placed OK" : (fb.still ? "still, not OK" : "not still")) << "\n";
  out_ << std::flush;
}

void print_json_error(std::ostream& out, const std::string& command, const std::string& code,
                      const std::string& message) {
  const nlohmann::json j{{"command", command},
                         {"version", version_string()},
                         {"error", {{"code", code}, {"message", message}}}};
  out << j.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace) << "\n" << std::flush;
}

void Session::print_json_summary(const std::string& reason) {
  const auto& st = decoder_.stats();
  nlohmann::json rejected = nlohmann::json::object();
  for (std::size_t k = 0; k < ble::kDecodeErrorKinds; ++k)
    rejected[ble::to_string(static_cast<ble::DecodeErrorKind>(k))] = st.errors[k];
  nlohmann::json j{
      {"command", opt_.command},
      {"version", version_string()},
      {"reason", reason},
      {"seconds", elapsed_s()},
      {"packets", {{"received", st.received}, {"accepted", st.accepted}}},
      {"samples", st.samples},
      {"device_rate_hz", decoder_.sample_period_us() > 0.0
                             ? nlohmann::json(1e6 / decoder_.sample_period_us())
                             : nlohmann::json(nullptr)},
      {"lost_samples", st.lost_samples},
      {"gaps", st.gaps},
      {"counter_faults", st.counter_faults},
      {"counter_claimed_lost_samples", st.counter_claimed_lost},
      {"rejected_packets", st.rejected()},
      {"rejected", rejected},
      {"restarts", st.restarts},
      {"reconnects", reconnects_},
      {"clock_wraps", st.timestamp_wraps},
      {"recorded", csv_ ? nlohmann::json{{"path", opt_.record_path}, {"samples", rows_}}
                        : nlohmann::json(nullptr)}};
  const PoseFeedback& fb = monitor_->feedback();
  if (fb.valid()) {
    const Vec3 up = fb.up();
    j["last_pose"] = {{"up", {up.x(), up.y(), up.z()}},
                      {"angle_deg", fb.angle_rad() * kDegPerRad},
                      {"still", fb.still},
                      {"placed_ok", fb.placed_ok()}};
  } else {
    j["last_pose"] = nullptr;
  }
  out_ << j.dump(2) << "\n" << std::flush;
}

}  // namespace imucal::ble_app
