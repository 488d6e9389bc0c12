// Peak memory of a piece of code, measured in a child process so that what the
// rest of the test binary allocated does not count (tests of bounded memory).
#pragma once

#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdio>
#include <exception>
#include <fstream>
#include <functional>
#include <string>

namespace imucal::test {

/// What run_measuring_memory() saw.
struct ChildMemory {
  bool ran = false;          ///< the child ran fn to its end (no crash, no exception)
  std::string result;        ///< what fn returned
  long peak_growth_kb = -1;  ///< child's peak resident set (VmHWM) minus its RSS before fn
  std::string failure;       ///< why the child did not run fn to its end
};

/// A value of /proc/self/status ("VmRSS", "VmHWM", "VmSize") in kB, or -1.
inline long proc_status_kb(const char* key) {
  std::ifstream in("/proc/self/status");
  std::string line;
  const std::string k = std::string(key) + ":";
  while (std::getline(in, line))
    if (line.compare(0, k.size(), k) == 0) return std::stol(line.substr(k.size()));
  return -1;
}

/// Runs fn in a forked child and reports what it returned and its peak memory
/// growth. Outside the sanitizer builds the child's address space is also
/// capped at its size at the fork plus `cap_extra_mb`, so that a regression
/// fails quickly with std::bad_alloc instead of taking the machine's memory.
inline ChildMemory run_measuring_memory(const std::function<std::string()>& fn, long cap_extra_mb) {
  ChildMemory r;
  int fds[2];
  if (pipe(fds) != 0) {
    r.failure = "pipe failed";
    return r;
  }
  std::fflush(nullptr);
  const pid_t pid = fork();
  if (pid < 0) {
    r.failure = "fork failed";
    return r;
  }
  if (pid == 0) {
    close(fds[0]);
    bool sanitized = false;
#if defined(__SANITIZE_ADDRESS__) || defined(__SANITIZE_THREAD__)
    sanitized = true;
#endif
#if defined(__has_feature)
#if __has_feature(address_sanitizer) || __has_feature(thread_sanitizer) || \
    __has_feature(memory_sanitizer)
    sanitized = true;
#endif
#endif
    if (!sanitized) {
      const long vm_kb = proc_status_kb("VmSize");
      if (vm_kb > 0) {
        rlimit lim{};
        lim.rlim_cur = lim.rlim_max = static_cast<rlim_t>(vm_kb + cap_extra_mb * 1024) * 1024;
        setrlimit(RLIMIT_AS, &lim);
      }
    }
    const long before = proc_status_kb("VmRSS");
    std::string result;
    int code = 0;
    try {
      result = fn();
    } catch (const std::exception& e) {
      result = std::string("exception: ") + e.what();
      code = 2;
    }
    const long hwm = proc_status_kb("VmHWM");
    const std::string report =
        std::to_string(code) + " " + std::to_string(hwm - before) + " " + result;
    for (std::size_t done = 0; done < report.size();) {
      const ssize_t w = write(fds[1], report.data() + done, report.size() - done);
      if (w <= 0) break;
      done += static_cast<std::size_t>(w);
    }
    _exit(0);
  }
  close(fds[1]);
  std::string out;
  char buf[256];
  for (;;) {
    const ssize_t n = read(fds[0], buf, sizeof buf);
    if (n <= 0) break;
    out.append(buf, static_cast<std::size_t>(n));
  }
  close(fds[0]);
  int status = 0;
  waitpid(pid, &status, 0);
  if (!WIFEXITED(status) || out.empty()) {
    r.failure = WIFSIGNALED(status) ? "child killed by signal " + std::to_string(WTERMSIG(status))
                                    : "child reported nothing";
    return r;
  }
  int code = -1;
  long growth = -1;
  int consumed = 0;
  if (std::sscanf(out.c_str(), "%d %ld %n", &code, &growth, &consumed) < 2) {
    r.failure = "unreadable child report: " + out;
    return r;
  }
  r.peak_growth_kb = growth;
  const std::string rest = out.substr(static_cast<std::size_t>(consumed));
  if (code == 2) {
    r.failure = rest;
    return r;
  }
  r.ran = true;
  r.result = rest;
  return r;
}

}  // namespace imucal::test
