// imucal-ble calibrate: the guided calibration on the live stream (calibrate.hpp).
#include "calibrate.hpp"

#include <fcntl.h>
#include <poll.h>
#include <sys/ioctl.h>
#include <sys/stat.h>
#include <termios.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <csignal>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <iomanip>
#include <limits>
#include <sstream>

#include <nlohmann/json.hpp>

#include "imucal/output_file.hpp"
#include "imucal/pose.hpp"
#include "imucal/version.hpp"
#include "imucal_examples/common.hpp"
#include "imucal_examples/report_html.hpp"

namespace imucal::ble_app {
namespace {

constexpr double kMaxRateHz = 1000.0;  // the monitor's highest sample rate
constexpr double kRingMarginS = 3.0;   // window + a burst of packets between ticks
constexpr double kMaxStillS = 120.0;   // bounds the ring (120 s at 1 kHz: 3.9 MB)
constexpr std::size_t kEventCapacity = 1024;
constexpr std::size_t kLogCapacity = 256;
constexpr double kRedrawS = 0.2;

std::string fmt(const char* f, double a) {
  char b[96];
  std::snprintf(b, sizeof b, f, a);
  return b;
}

std::string vec(const Vec3& v, const char* f) {
  return "(" + fmt(f, v.x()) + ", " + fmt(f, v.y()) + ", " + fmt(f, v.z()) + ")";
}

// ------------------------------------------------------------------ terminal

termios g_saved_tio;
volatile std::sig_atomic_t g_raw_active = 0;
termios g_raw_tio;

void restore_terminal() noexcept {
  if (g_raw_active) ::tcsetattr(STDIN_FILENO, TCSANOW, &g_saved_tio);
}

extern "C" void on_fatal_signal(int sig) {
  restore_terminal();  // tcsetattr is async-signal-safe
  g_raw_active = 0;
  std::signal(sig, SIG_DFL);
  ::raise(sig);
}

extern "C" void on_stop_signal(int) {
  restore_terminal();
  std::signal(SIGTSTP, SIG_DFL);
  ::raise(SIGTSTP);  // stops here; SIGCONT resumes below
}

extern "C" void on_continue_signal(int) {
  if (g_raw_active) ::tcsetattr(STDIN_FILENO, TCSANOW, &g_raw_tio);
  struct sigaction sa {};
  sa.sa_handler = on_stop_signal;
  sigemptyset(&sa.sa_mask);
  sigaction(SIGTSTP, &sa, nullptr);
}

extern "C" void restore_terminal_at_exit() { restore_terminal(); }

/// The block's lines cut to the terminal's width, so that each takes one row and
/// the redraw moves up by the right count.
std::string fit_to_terminal(const std::string& block) {
  winsize ws{};
  if (::ioctl(STDOUT_FILENO, TIOCGWINSZ, &ws) != 0 || ws.ws_col < 20) return block;
  const std::size_t width = ws.ws_col - 1u;
  std::string out;
  std::size_t begin = 0;
  while (begin < block.size()) {
    std::size_t end = block.find('\n', begin);
    if (end == std::string::npos) end = block.size();
    out.append(block, begin, std::min(end - begin, width));
    out += '\n';
    begin = end + 1;
  }
  return out;
}

bool is_device_or_link(const std::string& path, std::string& what) {
  struct stat st {};
  if (::lstat(path.c_str(), &st) != 0) return false;
  if (S_ISLNK(st.st_mode)) {
    what = "a symbolic link";
    return true;
  }
  if (S_ISCHR(st.st_mode) || S_ISBLK(st.st_mode)) {
    what = "a device";
    return true;
  }
  if (S_ISFIFO(st.st_mode) || S_ISSOCK(st.st_mode)) {
    what = "a pipe or socket";
    return true;
  }
  return false;
}

/// The accelerometer's 1-sigma of S and b when the method gives them.
bool accel_sigma(const SessionResult& r, Mat3& uS, Vec3& ub) {
  if (r.gram_schmidt && r.gram_schmidt->has_uncertainty) {
    uS = r.gram_schmidt->uncertainty.S;
    ub = r.gram_schmidt->uncertainty.bias;
    return true;
  }
  const SixPositionResult* six = r.six_position ? &*r.six_position
                                 : r.ferraris   ? &r.ferraris->accel
                                                : nullptr;
  if (six && six->has_uncertainty) {
    uS = six->uncertainty.S;
    ub = six->uncertainty.bias;
    return true;
  }
  return false;
}

}  // namespace

// ------------------------------------------------------------------ RawTerminal

RawTerminal::RawTerminal() {
  if (!::isatty(STDIN_FILENO)) return;
  if (::tcgetattr(STDIN_FILENO, &g_saved_tio) != 0) return;
  g_raw_tio = g_saved_tio;
  g_raw_tio.c_lflag &= static_cast<tcflag_t>(~(ICANON | ECHO));  // ISIG kept: Ctrl-C works
  g_raw_tio.c_cc[VMIN] = 0;
  g_raw_tio.c_cc[VTIME] = 0;
  static bool registered = false;
  if (!registered) {
    std::atexit(restore_terminal_at_exit);
    struct sigaction sa {};
    sa.sa_handler = on_fatal_signal;
    sigemptyset(&sa.sa_mask);
    for (int sig : {SIGQUIT, SIGSEGV, SIGBUS, SIGFPE, SIGILL, SIGABRT})
      sigaction(sig, &sa, nullptr);
    sa.sa_handler = on_stop_signal;
    sigaction(SIGTSTP, &sa, nullptr);
    sa.sa_handler = on_continue_signal;
    sigaction(SIGCONT, &sa, nullptr);
    registered = true;
  }
  if (::tcsetattr(STDIN_FILENO, TCSANOW, &g_raw_tio) != 0) return;
  g_raw_active = 1;
  active_ = true;
}

RawTerminal::~RawTerminal() {
  restore_terminal();
  g_raw_active = 0;
}

// ------------------------------------------------------------------ creation

LiveCalibration::LiveCalibration(const CalibrateOptions& o, std::ostream& out, std::ostream& err)
    : StreamSink(out, err), opt_(o) {}

LiveCalibration::~LiveCalibration() {
  if (csv_) std::fclose(csv_);
}

Result<std::unique_ptr<LiveCalibration>> LiveCalibration::create(const CalibrateOptions& o,
                                                                 std::ostream& out,
                                                                 std::ostream& err) {
  auto method = parse_session_method(o.method);
  if (!method)
    return make_error(ErrorCode::invalid_argument, "--method: " + method.error().message);
  if (o.output.empty())
    return make_error(ErrorCode::invalid_argument,
                      "--output: a calibration file to write is required (.json or .csv)");
  if (!(o.still_s > 0.0 && o.still_s <= kMaxStillS))
    return make_error(ErrorCode::invalid_argument, "--still-s: " + fmt("%g", o.still_s) +
                                                       " is out of range (0, " +
                                                       fmt("%g", kMaxStillS) + "] seconds");
  if (!(o.tolerance_deg > 0.0 && o.tolerance_deg <= 45.0))
    return make_error(
        ErrorCode::invalid_argument,
        "--tolerance-deg: " + fmt("%g", o.tolerance_deg) + " is out of range (0, 45] degrees");
  if (o.input_units != "g" && o.input_units != "counts")
    return make_error(ErrorCode::invalid_argument,
                      "--input-units: '" + o.input_units + "' (expected g or counts)");
  if (!(std::isfinite(o.max_seconds) && o.max_seconds >= 0.0))
    return make_error(ErrorCode::invalid_argument,
                      "--max-seconds: " + fmt("%g", o.max_seconds) +
                          " is not a duration: expected 0 (no limit) or a positive, finite "
                          "number of seconds");
  if (!(std::isfinite(o.status_interval_s) && o.status_interval_s >= 0.0))
    return make_error(ErrorCode::invalid_argument,
                      "--status-interval: " + fmt("%g", o.status_interval_s) +
                          " is not a duration (0: no status lines)");
  // The output: never over the recording, a device or a link.
  std::string what;
  if (is_device_or_link(o.output, what))
    return make_error(ErrorCode::invalid_argument,
                      "--output '" + o.output + "' is " + what +
                          ": refusing to write a calibration there (give a .json or .csv file)");
  if (!o.record_path.empty()) {
    std::error_code ec1, ec2;
    const auto a = std::filesystem::weakly_canonical(o.output, ec1);
    const auto b = std::filesystem::weakly_canonical(o.record_path, ec2);
    if ((!ec1 && !ec2 && a == b) || o.output == o.record_path)
      return make_error(ErrorCode::invalid_argument,
                        "--output '" + o.output + "' is the same file as --record '" +
                            o.record_path + "': choose another name for one of them");
    if (auto st = check_output_is_not_input(o.output, "--output", {{o.record_path, "--record"}});
        !st)
      return st.error();
    if (is_device_or_link(o.record_path, what) && what != "a device")
      return make_error(ErrorCode::invalid_argument, "--record '" + o.record_path + "' is " + what +
                                                         ": refusing to write the recording there");
  }
  // The report page: its own file, never over the calibration, the recording, a device or a link.
  if (!o.report_path.empty()) {
    if (o.report_path == o.output || o.report_path == o.record_path || o.report_path == "-")
      return make_error(ErrorCode::invalid_argument,
                        "--report '" + o.report_path +
                            "': the report page needs its own file name (not --output, --record "
                            "or -)");
    if (is_device_or_link(o.report_path, what) && what != "a device")
      return make_error(ErrorCode::invalid_argument, "--report '" + o.report_path + "' is " + what +
                                                         ": refusing to write the page there");
    std::vector<NamedPath> others = {{o.output, "--output"}};
    if (!o.record_path.empty()) others.push_back({o.record_path, "--record"});
    if (auto st = check_output_is_not_input(o.report_path, "--report", others); !st)
      return st.error();
    if (!(o.keep_recording_s > 0.0))
      return make_error(ErrorCode::invalid_argument,
                        "--report: no samples are kept for the page (--report-max-s must be "
                        "at least 1 s)");
  }
  // An existing output must be a calibration file (its other blocks are kept) unless --replace.
  struct stat st {};
  if (!o.replace && ::stat(o.output.c_str(), &st) == 0 && S_ISREG(st.st_mode)) {
    auto old = load_calibration(o.output);
    if (!old)
      return make_error(ErrorCode::invalid_argument,
                        "--output '" + o.output + "' exists and is not a calibration file (" +
                            old.error().message +
                            "); refusing to overwrite it: choose another name or pass --replace");
  }
  // --json: stdout carries the JSON object alone; the display goes to stderr.
  std::unique_ptr<LiveCalibration> s(new LiveCalibration(o, o.json ? err : out, err));
  if (o.json) s->json_out_ = &out;
  s->method_ = *method;
  s->counts_ = o.input_units == "counts";
  s->ring_cap_ = static_cast<std::size_t>(std::ceil((o.still_s + kRingMarginS) * kMaxRateHz));
  s->ring_t_.resize(s->ring_cap_);
  s->ring_a_.resize(s->ring_cap_);
  const std::size_t fixed = *method == SessionMethod::gram_schmidt   ? 3
                            : *method == SessionMethod::six_position ? 6
                            : *method == SessionMethod::ferraris     ? 9
                                                                     : 0;
  s->pose_t_.resize(fixed);
  s->pose_a_.resize(fixed);
  for (std::size_t k = 0; k < fixed; ++k) {  // captures allocate nothing
    s->pose_t_[k].reserve(s->ring_cap_);
    s->pose_a_[k].reserve(s->ring_cap_);
  }
  s->capture_order_.reserve(1024);
  s->events_.reserve(kEventCapacity);
  s->log_.reserve(kLogCapacity);
  if (!o.record_path.empty()) {
    s->csv_ = std::fopen(o.record_path.c_str(), "w");
    if (!s->csv_)
      return make_error(ErrorCode::io,
                        "--record: cannot create " + o.record_path + ": " + std::strerror(errno));
    std::fputs(
        "t_s,seq,ax_raw,ay_raw,az_raw,gx_raw,gy_raw,gz_raw,temp_raw,"
        "ax_g,ay_g,az_g,gx_dps,gy_dps,gz_dps,temp_C\n",
        s->csv_);
    std::fflush(s->csv_);
  }
  s->start_ = s->last_draw_ = std::chrono::steady_clock::now();
  return s;
}

Status LiveCalibration::start_session(const ble::DecodedPacket& p) {
  accel_range_ = p.accel_range;
  gyro_range_ = p.gyro_range;
  accel_per_g_ = counts_ ? ble::accel_lsb_per_g(p.accel_range) : 1.0;
  gyro_per_dps_ = counts_ ? ble::gyro_lsb_per_dps(p.gyro_range) : 1.0;
  imucal::SessionOptions so;
  so.method = method_;
  so.still_time_s = opt_.still_s;
  so.tolerance_rad = opt_.tolerance_deg * kRadPerDeg;
  so.min_separation_rad = opt_.separation_deg * kRadPerDeg;
  so.poses = opt_.poses;
  so.event_capacity = 1024;
  so.monitor.window_s = 1.0;
  so.monitor.sample_rate_hz = 0.0;  // the device timestamps
  so.monitor.max_sample_rate_hz = kMaxRateHz;
  so.set_units(accel_per_g_, gyro_per_dps_);
  // Saturation: the full scale of the ranges the header gives.
  so.monitor.accel_full_scale = (counts_ ? 32767.0 : 32767.0 / ble::accel_lsb_per_g(p.accel_range));
  so.monitor.gyro_full_scale = (counts_ ? 32767.0 : 32767.0 / ble::gyro_lsb_per_dps(p.gyro_range));
  so.ferraris.rotation_angle_rad = opt_.rotation_angle_deg * kRadPerDeg;
  auto created = CalibrationSession::create(so);
  if (!created) return created.error();
  ses_.emplace(std::move(*created));
  take_events();
  if (opt_.keep_recording_s > 0.0) {
    // The rate is not known from one packet; reserve for the monitor's highest.
    recording_cap_ = static_cast<std::size_t>(std::ceil(opt_.keep_recording_s * kMaxRateHz));
    recording_.t_s.reserve(recording_cap_);
    recording_.accel.reserve(recording_cap_);
    recording_.gyro.reserve(recording_cap_);
    recording_.temp_C.reserve(recording_cap_);
  }
  return Status::success();
}

// ------------------------------------------------------------------ the per-packet path

bool LiveCalibration::accepting() const { return !finished_ && !quit_ && fatal_.empty(); }

void LiveCalibration::handle(const ble::DecodedPacket& p) {
  if (!ses_) {
    if (auto st = start_session(p); !st) {
      fatal_ = st.error().message;
      fatal_code_ = examples::error_code_name(st.error().code);
      return;
    }
  } else if (counts_ && (p.accel_range != accel_range_ || p.gyro_range != gyro_range_)) {
    fatal_code_ = "unsupported";
    fatal_ = "the sensor changed its full-scale range during the session (accelerometer code " +
             std::to_string(static_cast<int>(accel_range_)) + " -> " +
             std::to_string(static_cast<int>(p.accel_range)) + ", gyroscope code " +
             std::to_string(static_cast<int>(gyro_range_)) + " -> " +
             std::to_string(static_cast<int>(p.gyro_range)) +
             "): counts of different ranges cannot be calibrated together";
    return;
  }
  if (p.lost_before > 0 || p.restarted) {
    // Samples lost: the capture in progress must not bridge the gap. (Rare: the
    // message may allocate.)
    char why[96];
    if (p.restarted)
      std::snprintf(why, sizeof why, "the sensor restarted its stream");
    else
      std::snprintf(why, sizeof why, "%llu samples lost",
                    static_cast<unsigned long long>(p.lost_before));
    restart(why);
  }
  const std::size_t n = std::min<std::size_t>(p.count, ble::kMaxSamplesPerPacket);
  for (std::size_t i = 0; i < n; ++i) {
    const ble::DecodedSample& d = p.samples[i];
    Sample s = d.sample;
    if (counts_) {
      s.accel = Vec3(d.raw.accel[0], d.raw.accel[1], d.raw.accel[2]);
      s.gyro = Vec3(d.raw.gyro[0], d.raw.gyro[1], d.raw.gyro[2]);
    }
    ring_t_[ring_head_] = s.t_s;
    ring_a_[ring_head_] = s.accel;
    ring_head_ = ring_head_ + 1 == ring_cap_ ? 0 : ring_head_ + 1;
    if (ring_n_ < ring_cap_) ++ring_n_;
    if (recording_cap_ > 0) {
      if (recording_.size() < recording_cap_) {
        recording_.t_s.push_back(s.t_s);
        recording_.accel.push_back(s.accel);
        recording_.gyro.push_back(*s.gyro);
        recording_.temp_C.push_back(*s.temp_C);
      } else if (!recording_full_said_) {
        recording_full_said_ = true;
        log_line("the recording kept for the report is full (" +
                 fmt("%.0f", opt_.keep_recording_s) + " s at 1 kHz); later samples are not kept");
      }
    }
    if (csv_)
      std::fprintf(csv_, "%.6f,%llu,%d,%d,%d,%d,%d,%d,%d,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%.4f\n",
                   static_cast<double>(d.t_us) * 1e-6, static_cast<unsigned long long>(d.index),
                   d.raw.accel[0], d.raw.accel[1], d.raw.accel[2], d.raw.gyro[0], d.raw.gyro[1],
                   d.raw.gyro[2], d.raw.temp, d.sample.accel.x(), d.sample.accel.y(),
                   d.sample.accel.z(), d.sample.gyro->x(), d.sample.gyro->y(), d.sample.gyro->z(),
                   *d.sample.temp_C);
    ++samples_;
    have_sample_ = true;
    if (paused_) continue;  // (a packet queued before the drop was noticed)
    ses_->push(s);
    take_events();
    if (ses_->state() == SessionState::done || ses_->state() == SessionState::failed) break;
  }
  if (csv_) std::fflush(csv_);
}

void LiveCalibration::take_events() {
  SessionEvent e;
  while (ses_->poll(e)) {
    if (e.kind == SessionEventKind::captured) on_captured(e);
    if (events_.size() < events_.capacity())
      events_.push_back(e);
    else
      ++events_dropped_;
  }
}

void LiveCalibration::on_captured(const SessionEvent& e) {
  const int k = e.pose;
  if (k < 0) return;
  const SessionCapture* c = nullptr;
  for (const SessionCapture& x : ses_->captures())
    if (x.pose == k && x.captured) c = &x;
  if (c == nullptr) return;
  capture_order_.push_back(k);
  if (c->turn) return;  // a Ferraris turn: no still samples for the table
  if (method_ == SessionMethod::multi_position && static_cast<std::size_t>(k) >= pose_t_.size()) {
    pose_t_.resize(static_cast<std::size_t>(k) + 1);  // multi-position allocates per capture
    pose_a_.resize(static_cast<std::size_t>(k) + 1);
  }
  auto& t = pose_t_[static_cast<std::size_t>(k)];
  auto& a = pose_a_[static_cast<std::size_t>(k)];
  t.clear();
  a.clear();
  // The ring's samples in [t_begin, t_end], oldest first.
  const std::size_t first = (ring_head_ + ring_cap_ - ring_n_) % ring_cap_;
  for (std::size_t j = 0; j < ring_n_; ++j) {
    const std::size_t i = (first + j) % ring_cap_;
    if (ring_t_[i] >= c->t_begin_s && ring_t_[i] <= c->t_end_s) {
      t.push_back(ring_t_[i]);
      a.push_back(ring_a_[i]);
    }
  }
}

void LiveCalibration::restart(const char* why) {
  if (!ses_) return;
  if (ses_->restart_capture(why)) ++restarts_for_gaps_;
  take_events();
}

std::size_t LiveCalibration::kept_samples(int k) const {
  return k >= 0 && static_cast<std::size_t>(k) < pose_t_.size()
             ? pose_t_[static_cast<std::size_t>(k)].size()
             : 0;
}

// ------------------------------------------------------------------ keys and link

void LiveCalibration::on_key(char key) {
  if (finished_ || quit_) return;
  if (key == 'q' || key == 'Q') {
    quit_ = true;
    if (ses_) ses_->cancel();
    log_line("key q: quit; nothing is saved");
    return;
  }
  if (!ses_) {
    log_line(std::string("key ") + (key == ' ' ? "space" : std::string(1, key)) +
             ": no samples yet");
    return;
  }
  if (key == ' ') {
    auto st = ses_->capture_now();
    if (st) log_line("key space: captured now");
    // a refusal comes as a rejected event with its reason
    take_events();
  } else if (key == 'r' || key == 'R') {
    if (capture_order_.empty()) {
      log_line("key r: no pose captured yet, nothing to redo");
      return;
    }
    const int k = capture_order_.back();
    capture_order_.pop_back();
    const std::string name = pose_label(k);
    if (auto st = ses_->redo(k); !st) {
      log_line("key r: " + st.error().message);
      return;
    }
    if (method_ == SessionMethod::multi_position) {
      pose_t_.erase(pose_t_.begin() + k);
      pose_a_.erase(pose_a_.begin() + k);
      for (int& j : capture_order_)
        if (j > k) --j;
    } else {
      pose_t_[static_cast<std::size_t>(k)].clear();
      pose_a_[static_cast<std::size_t>(k)].clear();
    }
    log_line("key r: redo " + name + ": place it again");
    take_events();
  } else if (key == 'c' || key == 'C') {
    if (!ses_->restart_capture("cancelled with the c key"))
      log_line("key c: no capture in progress to cancel");
    take_events();
  }
}

void LiveCalibration::read_keys() {
  if (!opt_.keys) return;
  char buf[32];
  while (true) {
    pollfd p{STDIN_FILENO, POLLIN, 0};
    if (::poll(&p, 1, 0) <= 0 || !(p.revents & POLLIN)) return;
    const ssize_t n = ::read(STDIN_FILENO, buf, sizeof buf);
    if (n <= 0) return;
    for (ssize_t i = 0; i < n; ++i) on_key(buf[i]);
  }
}

void LiveCalibration::on_link_lost() {
  paused_ = true;
  restart("link lost");
  log_line("PAUSED: link lost; the session resumes after the reconnect");
  display(true);
}

void LiveCalibration::on_link_restored() {
  StreamSink::on_link_restored();
  paused_ = false;
  restart("link restored");  // the monitor's window must not span the outage
  log_line("resumed: link restored");
  display(true);
}

void LiveCalibration::note(const std::string& text) { log_line("imucal-ble: " + text); }

// ------------------------------------------------------------------ state

double LiveCalibration::elapsed_s() const {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
}

bool LiveCalibration::done() const {
  if (quit_ || !fatal_.empty()) return true;
  if (ses_ && (ses_->state() == SessionState::done || ses_->state() == SessionState::failed))
    return true;
  return opt_.max_seconds > 0.0 && elapsed_s() >= opt_.max_seconds;
}

double LiveCalibration::seconds_left() const {
  if (opt_.max_seconds <= 0.0) return std::numeric_limits<double>::max();
  return std::max(0.0, opt_.max_seconds - elapsed_s());
}

std::string LiveCalibration::pose_label(int k) const {
  if (method_ == SessionMethod::multi_position) return "pose " + std::to_string(k + 1);
  if (method_ == SessionMethod::ferraris && k >= 6)
    return std::string("turn about +") + "xyz"[k - 6];
  if (method_ == SessionMethod::gram_schmidt)
    return to_string(k == 0   ? CanonicalPose::pos_x
                     : k == 1 ? CanonicalPose::pos_y
                              : CanonicalPose::pos_z);
  return to_string(static_cast<CanonicalPose>(k));
}

// ------------------------------------------------------------------ display

void LiveCalibration::log_line(const std::string& line) {
  if (log_.size() < kLogCapacity) log_.push_back(line);
}

void LiveCalibration::tick() {
  read_keys();
  display(false);
}

void LiveCalibration::display(bool force) {
  // The events taken in the per-packet path, as log lines.
  for (const SessionEvent& e : events_) {
    if (e.kind == SessionEventKind::progress) {
      capture_pct_ = e.progress_pct;
      capture_text_ = e.message;
      continue;
    }
    if (e.kind == SessionEventKind::pose_wanted) last_wanted_ = e.message;
    if (e.kind == SessionEventKind::state_changed && e.state == SessionState::capturing) {
      capture_pct_ = 0.0;
      capture_text_ = e.message;
    }
    if (e.kind == SessionEventKind::captured) capture_text_.clear();
    if (e.kind == SessionEventKind::done || e.kind == SessionEventKind::failed)
      last_wanted_.clear();
    std::string line = fmt("%9.2f s  ", e.t_s);
    if (e.kind == SessionEventKind::rejected) {
      line += std::string("REJECTED (") + to_string(e.reason) + "): " + e.message;
      last_rejection_ = e.message;  // starts with the reason in words
      last_rejection_t_ = e.t_s;
      if (e.reason == SessionRejectReason::moved_during_capture ||
          e.reason == SessionRejectReason::interrupted)
        capture_text_.clear();
    } else {
      line += e.message;  // "captured ...", "wanted: ...", "state: ..."
    }
    log_line(line);
  }
  events_.clear();
  if (events_dropped_ > 0) {
    log_line(std::to_string(events_dropped_) + " events not shown (too many between two ticks)");
    events_dropped_ = 0;
  }
  const auto now = std::chrono::steady_clock::now();
  const double since = std::chrono::duration<double>(now - last_draw_).count();
  const bool due = opt_.redraw ? since >= kRedrawS
                               : opt_.status_interval_s > 0.0 && since >= opt_.status_interval_s;
  if (!force && log_.empty() && !due) return;
  std::ostringstream os;
  if (opt_.redraw && block_lines_ > 0)  // to the block's first line, erase to the end
    os << "\x1b[" << block_lines_ << "F\x1b[J";
  for (const std::string& l : log_) os << l << "\n";
  log_.clear();
  if (opt_.redraw || due || force) {
    std::ostringstream block;
    print_block(block);
    std::string b = block.str();
    if (opt_.redraw) b = fit_to_terminal(b);
    os << b;
    block_lines_ = static_cast<std::size_t>(std::count(b.begin(), b.end(), '\n'));
    last_draw_ = now;
  } else {
    block_lines_ = 0;
  }
  out_ << os.str() << std::flush;
}

const char* LiveCalibration::keys_line() const {
  return opt_.keys ? "keys: space capture now  r redo the last pose  c cancel the capture  q quit\n"
                   : "keys: none (standard input is not a terminal); Ctrl-C stops, nothing saved\n";
}

void LiveCalibration::print_block(std::ostream& os) {
  const char* rule = "--------------------------------------------------------------------------";
  os << rule << "\n";
  if (!ses_) {
    os << "imucal-ble calibrate (" << opt_.method << "): waiting for the first packet"
       << (paused_ ? "  [PAUSED: link lost, reconnecting]" : "") << "\n";
    os << keys_line();
    return;
  }
  const CalibrationSession& s = *ses_;
  os << "imucal-ble calibrate (" << opt_.method << "): " << s.captured_count() << " of "
     << s.required_count() << " poses captured, state " << to_string(s.state())
     << (paused_ ? "  [PAUSED: link lost, reconnecting]" : "") << "\n";
  const PoseFeedback& fb = s.feedback();
  const auto wanted = s.wanted_pose();
  if (wanted)
    os << "wanted: " << to_string(*wanted) << "   missing: " << s.missing_description() << "\n";
  else if (s.captured_count() < s.required_count())
    os << "wanted: " << s.missing_description() << "\n";
  if (!last_wanted_.empty()) os << "  " << last_wanted_ << "\n";
  if (!fb.valid() || !have_sample_) {
    os << "sensor: waiting for samples\n";
  } else {
    const char* state = !fb.window_full ? "FILLING" : (fb.still ? "STILL" : "MOVING");
    os << "sensor: " << state;
    if (fb.still) os << fmt(" for %.1f s", fb.still_duration_s);
    os << "   nearest " << to_string(fb.nearest_pose()) << "   up " << vec(fb.up(), "%+.3f")
       << "\n";
    if (wanted) {
      const Vec3 target = canonical_up(*wanted);
      auto corr = pose_correction(fb.up(), target);
      const double a = corr ? corr->angle_rad * kDegPerRad : std::nan("");
      os << "tilt " << examples::tilt_gauge(a, opt_.tolerance_deg) << fmt(" %6.2f deg", a)
         << " from " << to_string(*wanted) << fmt(" (tolerance %.1f deg)", opt_.tolerance_deg)
         << "\n";
      if (corr) os << "correction: " << describe(*corr) << "\n";
    }
  }
  if (s.state() == SessionState::capturing) {
    const int cells = static_cast<int>(std::lround(capture_pct_ / 5.0));
    os << "capture: [" << std::string(static_cast<std::size_t>(cells), '#')
       << std::string(static_cast<std::size_t>(20 - std::min(20, cells)), '-') << "] "
       << fmt("%3.0f %%", capture_pct_) << "  " << capture_text_ << "\n";
  } else {
    os << "capture: none in progress (hold a wanted pose still for " << fmt("%.1f s", opt_.still_s)
       << ")\n";
  }
  if (!last_rejection_.empty())
    os << "last rejection" << fmt(" (t %.2f s)", last_rejection_t_) << ": " << last_rejection_
       << "\n";
  const auto& st = decoder_.stats();
  os << "stream: " << st.samples << " samples, lost " << st.lost_samples << " in " << st.gaps
     << " gaps; captures restarted for lost samples: " << restarts_for_gaps_ << "; reconnects "
     << reconnects_ << "\n";
  os << keys_line();
}

// ------------------------------------------------------------------ the end

LiveReportInput LiveCalibration::report_input() const {
  LiveReportInput in;
  in.recording = &recording_;
  if (ses_)
    for (const SessionCapture& c : ses_->captures())
      if (c.captured) in.captures.push_back({pose_label(c.pose), c.t_begin_s, c.t_end_s, c.manual});
  in.blocks = written_ ? &*written_ : nullptr;
  in.result = ses_ ? ses_->result() : nullptr;
  in.table = table_ ? &*table_ : nullptr;
  in.output = opt_.output;
  in.input_units = opt_.input_units;
  return in;
}

int LiveCalibration::exit_status(int transport_status) const {
  return transport_status != 0 ? transport_status : exit_;
}

void LiveCalibration::json_error(const std::string& code, const std::string& message) {
  if (!json_out_ || json_printed_) return;
  print_json_error(*json_out_, "calibrate", code, message);
  json_printed_ = true;
}

void LiveCalibration::print_summary(const std::string& reason) {
  if (csv_) std::fflush(csv_);
  display(true);
  block_lines_ = 0;  // the block stays on screen; what follows goes below it
  // A failure: its message on stderr, with --json also the error object on stdout.
  const auto fail = [&](const char* code, const std::string& message) {
    err_ << "imucal-ble: error: " << message << "\n";
    json_error(code, message);
    exit_ = kExitError;
  };
  if (!fatal_.empty()) return fail(fatal_code_, fatal_ + "; nothing saved");
  if (quit_) {
    const std::string m = "quit: " + std::to_string(ses_ ? ses_->captured_count() : 0) + " of " +
                          std::to_string(ses_ ? ses_->required_count() : 0) +
                          " poses captured; nothing saved to " + opt_.output;
    out_ << m << "\n";
    json_error("degenerate", m);
    exit_ = kExitError;
    return;
  }
  if (!ses_)
    return fail("degenerate",
                "session incomplete (" + reason + "): no packet received; nothing saved");
  if (ses_->state() == SessionState::failed)
    return fail(examples::error_code_name(ses_->error().code),
                "the calibration failed: " + ses_->error().message +
                    "; nothing saved (run the session again)");
  if (ses_->state() != SessionState::done) {
    std::string why = ses_->stillness_hint();
    return fail("degenerate", "session incomplete (" + reason +
                                  "): " + std::to_string(ses_->captured_count()) + " of " +
                                  std::to_string(ses_->required_count()) +
                                  " poses captured; missing: " + ses_->missing_description() +
                                  (why.empty() ? "" : "; " + why) + "; nothing saved");
  }
  finish();
}

void LiveCalibration::finish() {
  const SessionResult& r = *ses_->result();
  const std::string raw_unit = counts_ ? "counts" : "g";
  examples::PoseTable t;
  t.method = to_string(r.method);
  t.calibration = r.calibration;
  t.gravity = r.gravity;
  t.raw_gravity = accel_per_g_;
  t.raw_unit = raw_unit;
  t.calibrated_unit = "g";
  t.sensor_axis_angles_deg = examples::sensor_axis_angles_deg(r.calibration);
  for (const SessionCapture& c : r.captures) {
    if (!c.captured || c.turn) continue;
    const auto k = static_cast<std::size_t>(c.pose);
    if (k >= pose_a_.size()) continue;
    int up_axis = -1;
    if (method_ != SessionMethod::multi_position) {
      const CanonicalPose p = nearest_canonical_pose(c.up);
      up_axis = static_cast<int>(p) / 2;
    }
    auto e = examples::make_pose_table_entry(pose_label(c.pose), up_axis, pose_t_[k], pose_a_[k],
                                             r.calibration, r.gravity, accel_per_g_);
    if (!e) {
      out_ << "table: " << e.error().message << "\n";
      continue;
    }
    if (e->raw.count != c.raw.count)
      out_ << "note: pose " << e->label << ": the table holds " << e->raw.count << " of the "
           << c.raw.count << " captured samples (faster than " << kMaxRateHz
           << " Hz? the ring keeps " << ring_cap_ << ")\n";
    t.poses.push_back(std::move(*e));
  }
  out_ << "\nparameter table of the " << t.method << " calibration, per pose:\n";
  examples::print_pose_table(out_, t);
  out_ << "calibration (" << t.method << "): calibrated = S (raw - b), raw in " << raw_unit
       << ", calibrated in g\n";
  Mat3 uS = Mat3::Zero();
  Vec3 ub = Vec3::Zero();
  const bool sigma = accel_sigma(r, uS, ub);
  for (int i = 0; i < 3; ++i) {
    out_ << "  S  [" << fmt("% .9g", r.calibration.S(i, 0)) << " "
         << fmt("% .9g", r.calibration.S(i, 1)) << " " << fmt("% .9g", r.calibration.S(i, 2))
         << "]";
    if (sigma)
      out_ << "   u(S) 1-sigma [" << fmt("%.3g", uS(i, 0)) << " " << fmt("%.3g", uS(i, 1)) << " "
           << fmt("%.3g", uS(i, 2)) << "]";
    out_ << "\n";
  }
  out_ << "  b  [" << fmt("% .9g", r.calibration.b.x()) << " " << fmt("% .9g", r.calibration.b.y())
       << " " << fmt("% .9g", r.calibration.b.z()) << "]";
  if (sigma)
    out_ << "   u(b) 1-sigma [" << fmt("%.3g", ub.x()) << " " << fmt("%.3g", ub.y()) << " "
         << fmt("%.3g", ub.z()) << "]";
  out_ << "\n";
  if (r.multi_position) {
    const auto& u = r.multi_position->uncertainty;
    out_ << "  u(b) 1-sigma " << vec(u.bias_sigma, "%.3g") << " (" << raw_unit << "), scale "
         << vec(u.scale_sigma_ppm, "%.1f") << " ppm, non-orthogonality "
         << vec(u.nonorthogonality_sigma_deg, "%.4f") << " deg\n";
  }
  if (r.ferraris) {
    const GyroCalibration& g = r.ferraris->gyro;
    out_ << "gyroscope (" << to_string(r.ferraris->gyro_output_unit)
         << "): omega = S (raw - b - K_ga a), raw in " << (counts_ ? "counts" : "deg/s") << "\n";
    for (int i = 0; i < 3; ++i)
      out_ << "  S  [" << fmt("% .9g", g.triad.S(i, 0)) << " " << fmt("% .9g", g.triad.S(i, 1))
           << " " << fmt("% .9g", g.triad.S(i, 2)) << "]   u(S) 1-sigma ["
           << fmt("%.3g", r.ferraris->gyro_S_sigma(i, 0)) << " "
           << fmt("%.3g", r.ferraris->gyro_S_sigma(i, 1)) << " "
           << fmt("%.3g", r.ferraris->gyro_S_sigma(i, 2)) << "]\n";
    out_ << "  b  " << vec(g.triad.b, "% .9g") << "   u(b) 1-sigma "
         << vec(r.ferraris->gyro_bias_sigma, "%.3g") << "\n";
  }
  out_ << fmt("residual |S (m - b)| - g over the pose means: RMS %.3g", r.quality.rms_after)
       << fmt(" (max %.3g)", r.quality.max_abs_after) << "\n";
  for (const std::string& w : r.warnings) out_ << "warning: " << w << "\n";
  table_ = std::move(t);
  if (auto st = save(r); !st) {
    err_ << "imucal-ble: error: " << st.error().message << "\n";
    json_error(examples::error_code_name(st.error().code), st.error().message);
    exit_ = kExitError;
    return;
  }
  if (!opt_.report_path.empty()) {
    if (auto st = write_report(r); !st) {
      const std::string m =
          st.error().message + " (the calibration is saved in " + opt_.output + ")";
      err_ << "imucal-ble: error: " << m << "\n";
      json_error(examples::error_code_name(st.error().code), m);
      exit_ = kExitError;
      return;
    }
    out_ << "wrote the report page to " << opt_.report_path << "\n";
  }
  exit_ = 0;
  finished_ = true;
  out_ << std::flush;
  if (json_out_) print_json_result(r);
}

namespace {

nlohmann::json json_vec(const Vec3& v) { return nlohmann::json::array({v.x(), v.y(), v.z()}); }

nlohmann::json json_mat(const Mat3& m) {
  nlohmann::json rows = nlohmann::json::array();
  for (int i = 0; i < 3; ++i) rows.push_back({m(i, 0), m(i, 1), m(i, 2)});
  return rows;
}

nlohmann::json json_stats(const BlockStats& b) {
  return {{"count", b.count},           {"mean", json_vec(b.mean)},  {"min", json_vec(b.min)},
          {"max", json_vec(b.max)},     {"std", json_vec(b.std)},    {"u_a", json_vec(b.u_a)},
          {"u_a2", json_vec(b.u_a2())}, {"u_a3", json_vec(b.u_a3())}};
}

}  // namespace

void LiveCalibration::print_json_result(const SessionResult& r) {
  using nlohmann::json;
  Mat3 uS = Mat3::Zero();
  Vec3 ub = Vec3::Zero();
  const bool sigma = accel_sigma(r, uS, ub);
  json poses = json::array();
  for (const SessionCapture& c : r.captures) {
    if (!c.captured) continue;
    json p{{"pose", pose_label(c.pose)}, {"t_begin_s", c.t_begin_s},   {"t_end_s", c.t_end_s},
           {"manual", c.manual},         {"turn", c.turn.has_value()}, {"up", json_vec(c.up)},
           {"raw", json_stats(c.raw)}};
    poses.push_back(std::move(p));
  }
  json uncertainty = nullptr;
  if (r.multi_position) {
    const auto& u = r.multi_position->uncertainty;
    uncertainty = {{"bias", json_vec(u.bias_sigma)},
                   {"scale_ppm", json_vec(u.scale_sigma_ppm)},
                   {"nonorthogonality_deg", json_vec(u.nonorthogonality_sigma_deg)}};
  } else if (sigma) {
    uncertainty = {{"matrix", json_mat(uS)}, {"bias", json_vec(ub)}};
  }
  const auto& st = decoder_.stats();
  json blocks = json::array({"accelerometer"});
  if (r.ferraris) blocks.push_back("gyroscope");
  json j{{"command", "calibrate"},
         {"version", version_string()},
         {"method", to_string(r.method)},
         {"output", opt_.output},
         {"blocks", blocks},
         {"input_units", opt_.input_units},
         {"matrix", json_mat(r.calibration.S)},
         {"bias", json_vec(r.calibration.b)},
         {"matrix_u", sigma ? json_mat(uS) : json(nullptr)},
         {"bias_u", sigma ? json_vec(ub)
                          : (r.multi_position ? json_vec(r.multi_position->uncertainty.bias_sigma)
                                              : json(nullptr))},
         {"gravity", r.gravity},
         {"uncertainty", uncertainty},
         {"quality",
          {{"count", r.quality.count},
           {"rms_before", r.quality.rms_before},
           {"rms_after", r.quality.rms_after},
           {"max_abs_after", r.quality.max_abs_after}}},
         {"poses", poses},
         {"samples", st.samples},
         {"seconds", elapsed_s()},
         {"lost_samples", st.lost_samples},
         {"gaps", st.gaps},
         {"capture_restarts", restarts_for_gaps_},
         {"reconnects", reconnects_},
         {"recorded", opt_.record_path.empty() ? json(nullptr) : json(opt_.record_path)},
         {"report", opt_.report_path.empty() ? json(nullptr) : json(opt_.report_path)},
         {"warnings", r.warnings}};
  if (r.ferraris) {
    const GyroCalibration& g = r.ferraris->gyro;
    j["gyroscope"] = {{"matrix", json_mat(g.triad.S)},
                      {"bias", json_vec(g.triad.b)},
                      {"matrix_u", json_mat(r.ferraris->gyro_S_sigma)},
                      {"bias_u", json_vec(r.ferraris->gyro_bias_sigma)},
                      {"g_sensitivity", json_mat(g.g_sensitivity)},
                      {"unit", to_string(r.ferraris->gyro_output_unit)},
                      {"input_unit", counts_ ? "counts" : "deg/s"}};
  }
  *json_out_ << j.dump(2, ' ', false, json::error_handler_t::replace) << "\n" << std::flush;
  json_printed_ = true;
}

Status LiveCalibration::write_report(const SessionResult& r) const {
  examples::ReportInput page;
  page.title = "imucal-ble calibrate: " + std::string(to_string(r.method));
  examples::add_session_result(page, r);
  page.method = std::string("imucal-ble calibrate ") + to_string(r.method);
  page.input_path = "live stream";
  page.output_path = opt_.output;
  page.recording = &recording_;
  page.input_gravity = counts_ ? accel_per_g_ : 1.0;
  page.raw_accel_unit = counts_ ? "counts" : "g";
  page.raw_gyro_unit = counts_ ? "counts" : "deg/s";
  if (written_) page.calibration = *written_;  // every block of the file, the kept ones too
  if (recording_full_said_)
    page.warnings.push_back("the recording kept for this page ended after " +
                            std::to_string(recording_.size()) +
                            " samples: later poses show their statistics only");
  if (restarts_for_gaps_ > 0)
    page.notes.push_back(std::to_string(restarts_for_gaps_) +
                         " capture(s) restarted because samples were lost or the link dropped");
  return examples::write_report_html(opt_.report_path, "--report", page);
}

Status LiveCalibration::save(const SessionResult& r) {
  const std::string method = std::string("imucal-ble calibrate ") + to_string(r.method);
  std::vector<std::pair<std::string, CalibrationBlock>> blocks;
  CalibrationBlock acc{r.calibration, r.gravity, method};
  acc.input_unit = counts_ ? "counts" : "g";
  acc.output_unit = "g";
  blocks.emplace_back("accelerometer", acc);
  if (r.ferraris) {
    CalibrationBlock g{r.ferraris->gyro.triad, 1.0, method};
    g.g_sensitivity = r.ferraris->gyro.g_sensitivity;
    g.input_unit = counts_ ? "counts" : "deg/s";
    g.output_unit = to_string(r.ferraris->gyro_output_unit);
    blocks.emplace_back("gyroscope", g);
  }
  const std::string& path = opt_.output;
  std::string what;
  if (is_device_or_link(path, what))  // it may have become one meanwhile
    return make_error(ErrorCode::invalid_argument,
                      "--output '" + path + "' is " + what + ": refusing to write there");
  std::vector<NamedPath> inputs;
  if (!opt_.record_path.empty()) inputs.push_back({opt_.record_path, "--record"});
  std::vector<std::string> removed;
  CalibrationFile file;
  auto saved = examples::write_calibration_blocks({path, opt_.replace, inputs}, blocks, &removed,
                                                  &file);  // atomic, keeps the other blocks
  for (const std::string& f : removed)
    log_line("removed the stale temporary file '" + f + "' of an interrupted earlier run");
  if (!saved) return saved.error();
  written_ = std::move(file);
  out_ << *saved << "\n";
  return Status::success();
}

}  // namespace imucal::ble_app
