// Safe output paths: atomic replacement of regular files through unique
// temporary names, writing through symbolic links, direct writes to devices
// and FIFOs, refusal of everything else, cleanup of temporary files on
// signals and after a SIGKILLed run. POSIX.
#include "imucal/output_file.hpp"

#include "io/output_fault.hpp"

#include <dirent.h>
#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <chrono>
#include <csignal>
#include <cstdint>
#include <cstring>
#include <random>
#include <system_error>
#include <utility>

namespace imucal {
namespace {

using detail::OutputFault;

std::string errno_text(int err) { return std::generic_category().message(err); }

Error io_error(const std::string& path, const std::string& what) {
  return make_error(ErrorCode::io, "cannot write '" + path + "': " + what);
}

// ---------------------------------------------------------------- faults

std::atomic<int> g_fault{0};
std::atomic<int> g_fault_errno{0};

// The injected errno for `f` (consumed), or 0.
int take_fault(OutputFault f) {
  int want = static_cast<int>(f);
  if (g_fault.load(std::memory_order_relaxed) != want) return 0;
  if (!g_fault.compare_exchange_strong(want, 0)) return 0;
  return g_fault_errno.load();
}

// ------------------------------------------- temporary files for signals
//
// A fixed table the signal handler can read without locks or allocation.
// Each slot has a sequence number (odd while its name changes) so the
// handler only unlinks a name it copied whole.

constexpr int kSlots = 64;
constexpr std::size_t kNameMax = 4096;
struct Slot {
  std::atomic<unsigned> seq{0};
  std::atomic<bool> used{false};  // owned by an OutputFile
  std::atomic<bool> live{false};  // name holds a temporary file to remove
  char name[kNameMax];
};
Slot g_slots[kSlots];

int register_temp(const std::string& name) {
  if (name.size() >= kNameMax) return -1;
  for (int i = 0; i < kSlots; ++i) {
    bool expected = false;
    if (!g_slots[i].used.compare_exchange_strong(expected, true)) continue;
    Slot& s = g_slots[i];
    s.seq.fetch_add(1);  // odd: changing
    std::memcpy(s.name, name.c_str(), name.size() + 1);
    s.live.store(true);
    s.seq.fetch_add(1);  // even: stable
    return i;
  }
  return -1;  // table full: the file is still removed on every normal path
}

void unregister_temp(int i) noexcept {
  if (i < 0) return;
  Slot& s = g_slots[i];
  s.seq.fetch_add(1);
  s.live.store(false);
  s.seq.fetch_add(1);
  s.used.store(false);
}

extern "C" void remove_temps_and_reraise(int sig) {
  const int saved = errno;
  for (Slot& s : g_slots) {
    const unsigned a = s.seq.load();
    if ((a & 1U) != 0 || !s.live.load()) continue;
    char copy[kNameMax];
    std::memcpy(copy, s.name, kNameMax);
    copy[kNameMax - 1] = '\0';
    if (s.seq.load() != a) continue;
    ::unlink(copy);
  }
  errno = saved;
  std::signal(sig, SIG_DFL);
  std::raise(sig);
}

// ------------------------------------------------------------- paths

// The folder of `p`: "." for a bare name (so messages name the file as given).
std::string dir_of(const std::string& p) {
  const std::size_t slash = p.find_last_of('/');
  if (slash == std::string::npos) return ".";
  if (slash == 0) return "/";
  return p.substr(0, slash);
}

std::string base_of(const std::string& p) {
  const std::size_t slash = p.find_last_of('/');
  return slash == std::string::npos ? p : p.substr(slash + 1);
}

// Where `path` leads: follows symbolic links (a dangling link leads to the
// file it names, to be created). Fills `st` for an existing final target.
Result<std::string> follow_links(const std::string& path, struct stat& st, bool& exists) {
  std::string p = path;
  for (int hop = 0; hop < 40; ++hop) {
    if (::lstat(p.c_str(), &st) != 0) {
      if (errno == ENOENT) {
        exists = false;
        return p;
      }
      return io_error(path, errno_text(errno));
    }
    if (!S_ISLNK(st.st_mode)) {
      exists = true;
      return p;
    }
    std::string link(4096, '\0');
    const ssize_t n = ::readlink(p.c_str(), link.data(), link.size());
    if (n < 0)
      return io_error(path, "cannot read the symbolic link '" + p + "': " + errno_text(errno));
    link.resize(static_cast<std::size_t>(n));
    p = (!link.empty() && link[0] == '/') ? link : dir_of(p) + "/" + link;
  }
  return io_error(path, "too many levels of symbolic links");
}

// `base.tmp.<pid>[.<suffix>]` -> pid, or -1 when `name` is no temporary file
// of `base`.
long temp_owner(const std::string& name, const std::string& base) {
  const std::string prefix = base + ".tmp.";
  if (name.size() <= prefix.size() || name.compare(0, prefix.size(), prefix) != 0) return -1;
  long pid = 0;
  std::size_t i = prefix.size();
  for (; i < name.size() && name[i] >= '0' && name[i] <= '9'; ++i) {
    if (pid > 100000000L) return -1;
    pid = pid * 10 + (name[i] - '0');
  }
  if (i == prefix.size() || pid <= 0) return -1;
  if (i != name.size() && name[i] != '.') return -1;
  return pid;
}

bool process_gone(long pid) { return ::kill(static_cast<pid_t>(pid), 0) != 0 && errno == ESRCH; }

// Removes `dir/base.tmp.<pid>[.x]` regular files of ours whose process is gone.
std::vector<std::string> remove_stale(const std::string& dir, const std::string& base) {
  std::vector<std::string> removed;
  DIR* d = ::opendir(dir.c_str());
  if (d == nullptr) return removed;
  while (const dirent* e = ::readdir(d)) {
    const std::string name = e->d_name;
    const long pid = temp_owner(name, base);
    if (pid < 0 || pid == static_cast<long>(::getpid()) || !process_gone(pid)) continue;
    const std::string full = dir == "." ? name : dir + "/" + name;
    struct stat st {};
    if (::lstat(full.c_str(), &st) != 0 || !S_ISREG(st.st_mode) || st.st_uid != ::geteuid())
      continue;
    if (::unlink(full.c_str()) == 0) removed.push_back(full);
  }
  ::closedir(d);
  return removed;
}

std::string unique_suffix() {
  static std::atomic<unsigned long> counter{0};
  // Seeded from the clock, the process and the thread (std::random_device may
  // throw where no entropy source exists); O_EXCL makes a clash harmless.
  thread_local unsigned char here = 0;
  thread_local std::mt19937_64 rng{
      static_cast<unsigned long long>(std::chrono::steady_clock::now().time_since_epoch().count()) ^
      (static_cast<unsigned long long>(::getpid()) << 40) ^
      static_cast<unsigned long long>(reinterpret_cast<std::uintptr_t>(&here))};
  static const char digits[] = "abcdefghijklmnopqrstuvwxyz0123456789";
  std::string s;
  unsigned long long r = rng() ^ (counter.fetch_add(1) * 0x9E3779B97F4A7C15ULL);
  for (int i = 0; i < 8; ++i) {
    s.push_back(digits[r % 36]);
    r /= 36;
  }
  return s;
}

const char* kind_name(mode_t m) {
  if (S_ISDIR(m)) return "a directory";
  if (S_ISBLK(m)) return "a block device (a disk)";
  if (S_ISSOCK(m)) return "a socket";
  return "not a regular file, character device or FIFO";
}

}  // namespace

// ------------------------------------------------------------- OutputFile

Result<OutputFile> OutputFile::open(const std::string& path) {
  if (path.empty())
    return make_error(ErrorCode::invalid_argument, "cannot write a file with an empty name");
  OutputFile out;
  out.path_ = path;
  out.done_ = false;
  if (path == "-") {
    out.kind_ = OutputKind::standard_output;
    out.target_ = path;
    out.fd_ = STDOUT_FILENO;
    return out;
  }
  struct stat st {};
  bool exists = false;
  auto target = follow_links(path, st, exists);
  if (!target) return target.error();
  out.target_ = *target;
  const std::string via = out.target_ == path ? "" : " (the target of the link '" + path + "')";
  if (exists && (S_ISCHR(st.st_mode) || S_ISFIFO(st.st_mode))) {
    out.kind_ = OutputKind::stream;
    const int fd = ::open(out.target_.c_str(), O_WRONLY | O_NOCTTY | O_CLOEXEC);
    if (fd < 0) return io_error(path, errno_text(errno));
    out.fd_ = fd;
    return out;
  }
  if (exists && !S_ISREG(st.st_mode))
    return make_error(ErrorCode::invalid_argument, "cannot write '" + path + "': '" + out.target_ +
                                                       "'" + via + " is " + kind_name(st.st_mode));
  if (exists && ::access(out.target_.c_str(), W_OK) != 0)
    return io_error(path, "'" + out.target_ + "'" + via + " is read-only: " + errno_text(errno));
  out.kind_ = OutputKind::regular_file;
  out.keep_mode_ = exists ? static_cast<unsigned>(st.st_mode & 07777) : 0U;

  const std::string dir = dir_of(out.target_), base = base_of(out.target_);
  out.removed_stale_ = remove_stale(dir, base);
  const std::string stem =
      out.target_ + ".tmp." + std::to_string(static_cast<long>(::getpid())) + ".";
  for (int attempt = 0; attempt < 100; ++attempt) {
    out.temp_ = stem + unique_suffix();
    out.slot_ =
        register_temp(out.temp_);  // before the file exists: a signal in between is harmless
    int err = take_fault(OutputFault::create_temp);
    int fd = -1;
    if (err == 0) {
      fd = ::open(out.temp_.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0666);
      if (fd < 0) err = errno;
    }
    if (fd >= 0) {
      out.fd_ = fd;
      return out;
    }
    unregister_temp(out.slot_);
    out.slot_ = -1;
    if (err == EEXIST) continue;
    const std::string reason =
        err == ENOENT ? "the folder '" + dir + "' does not exist (" + errno_text(err) + ")"
                      : "cannot create temporary file '" + out.temp_ + "' in '" + dir +
                            "': " + errno_text(err);
    out.temp_.clear();
    out.done_ = true;
    return io_error(path, reason);
  }
  out.done_ = true;
  return io_error(path, "cannot find a free temporary file name in '" + dir + "'");
}

OutputFile::OutputFile(OutputFile&& o) noexcept
    : path_(std::move(o.path_)),
      target_(std::move(o.target_)),
      temp_(std::move(o.temp_)),
      kind_(o.kind_),
      fd_(o.fd_),
      done_(o.done_),
      keep_mode_(o.keep_mode_),
      slot_(o.slot_),
      removed_stale_(std::move(o.removed_stale_)) {
  o.fd_ = -1;
  o.done_ = true;
  o.slot_ = -1;
  o.temp_.clear();
}

OutputFile& OutputFile::operator=(OutputFile&& o) noexcept {
  if (this != &o) {
    abandon();
    path_ = std::move(o.path_);
    target_ = std::move(o.target_);
    temp_ = std::move(o.temp_);
    kind_ = o.kind_;
    fd_ = o.fd_;
    done_ = o.done_;
    keep_mode_ = o.keep_mode_;
    slot_ = o.slot_;
    removed_stale_ = std::move(o.removed_stale_);
    o.fd_ = -1;
    o.done_ = true;
    o.slot_ = -1;
    o.temp_.clear();
  }
  return *this;
}

OutputFile::~OutputFile() { abandon(); }

void OutputFile::release() noexcept {
  if (fd_ >= 0 && kind_ != OutputKind::standard_output) ::close(fd_);
  fd_ = -1;
  done_ = true;
}

Status OutputFile::write(std::string_view data) {
  if (done_ || fd_ < 0)
    return make_error(ErrorCode::io, "cannot write '" + path_ + "': the output is already closed");
  if (const int err = take_fault(OutputFault::write); err != 0)
    return io_error(path_, errno_text(err));
  const char* p = data.data();
  std::size_t left = data.size();
  while (left > 0) {
    const ssize_t n = ::write(fd_, p, left);
    if (n < 0) {
      if (errno == EINTR) continue;
      return io_error(path_, errno_text(errno));
    }
    p += n;
    left -= static_cast<std::size_t>(n);
  }
  return Status::success();
}

Status OutputFile::commit() {
  if (done_)
    return make_error(ErrorCode::io, "cannot write '" + path_ + "': the output is already closed");
  if (kind_ == OutputKind::standard_output) {
    done_ = true;
    fd_ = -1;
    return Status::success();
  }
  if (kind_ == OutputKind::stream) {
    const int fd = fd_;
    fd_ = -1;
    done_ = true;
    if (::close(fd) != 0 && errno != EINTR) return io_error(path_, errno_text(errno));
    return Status::success();
  }
  int err = 0;
  if (keep_mode_ != 0 && ::fchmod(fd_, static_cast<mode_t>(keep_mode_)) != 0) err = errno;
  if (err == 0 && ::fsync(fd_) != 0) err = errno;
  if (::close(fd_) != 0 && err == 0 && errno != EINTR) err = errno;
  fd_ = -1;
  if (err != 0) {
    abandon();
    return io_error(path_, "writing '" + temp_ + "' failed: " + errno_text(err));
  }
  err = take_fault(OutputFault::rename);
  if (err == 0 && ::rename(temp_.c_str(), target_.c_str()) != 0) err = errno != 0 ? errno : EIO;
  if (err != 0) {
    const std::string tmp = temp_;
    abandon();
    return io_error(path_, "cannot rename '" + tmp + "' over it: " + errno_text(err));
  }
  // Make the rename itself durable.
  const int dfd = ::open(dir_of(target_).c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  if (dfd >= 0) {
    ::fsync(dfd);
    ::close(dfd);
  }
  unregister_temp(slot_);
  slot_ = -1;
  temp_.clear();
  done_ = true;
  return Status::success();
}

void OutputFile::abandon() noexcept {
  release();
  if (!temp_.empty()) ::unlink(temp_.c_str());
  unregister_temp(slot_);
  slot_ = -1;
  temp_.clear();
}

// ------------------------------------------------------------- helpers

Status write_file_atomic(const std::string& path, std::string_view contents) {
  auto out = OutputFile::open(path);
  if (!out) return out.error();
  if (auto st = out->write(contents); !st) return st;
  return out->commit();
}

Status check_output_is_not_input(const std::string& output, const std::string& output_option,
                                 const std::vector<NamedPath>& inputs) {
  struct stat so {};
  const int r = output == "-" ? ::fstat(STDOUT_FILENO, &so) : ::stat(output.c_str(), &so);
  if (r != 0 || !S_ISREG(so.st_mode)) return Status::success();
  for (const NamedPath& in : inputs) {
    if (in.path.empty()) continue;
    struct stat si {};
    const int ri = in.path == "-" ? ::fstat(STDIN_FILENO, &si) : ::stat(in.path.c_str(), &si);
    if (ri != 0 || !S_ISREG(si.st_mode)) continue;
    if (si.st_dev == so.st_dev && si.st_ino == so.st_ino) {
      const std::string out_name = output == "-" ? "standard output" : "'" + output + "'";
      const std::string in_name = in.path == "-" ? "standard input" : "'" + in.path + "'";
      return make_error(ErrorCode::invalid_argument,
                        output_option + " " + out_name + " is the same file as " + in.option + " " +
                            in_name + ": refusing to overwrite an input; choose another output");
    }
  }
  return Status::success();
}

std::vector<std::string> remove_stale_temporaries(const std::string& path) {
  if (path.empty() || path == "-") return {};
  struct stat st {};
  bool exists = false;
  auto target = follow_links(path, st, exists);
  if (!target || (exists && !S_ISREG(st.st_mode))) return {};
  return remove_stale(dir_of(*target), base_of(*target));
}

void remove_temporaries_on_signal() {
  static std::atomic<bool> installed{false};
  if (installed.exchange(true)) return;
  for (const int sig : {SIGINT, SIGTERM, SIGHUP}) {
    struct sigaction sa {};
    sa.sa_handler = remove_temps_and_reraise;
    sigemptyset(&sa.sa_mask);
    sa.sa_flags = 0;
    struct sigaction old {};
    ::sigaction(sig, nullptr, &old);
    if (old.sa_handler == SIG_IGN) continue;  // e.g. nohup: keep ignoring
    ::sigaction(sig, &sa, nullptr);
  }
}

namespace detail {
void inject_output_fault(OutputFault fault, int err) {
  g_fault_errno.store(err);
  g_fault.store(static_cast<int>(fault));
}

}  // namespace detail
}  // namespace imucal
