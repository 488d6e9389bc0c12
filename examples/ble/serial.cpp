// imucal-ble serial: COBS-framed packets from a serial line (termios raw mode).
#include <fcntl.h>
#include <poll.h>
#include <termios.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <iostream>

#include "transports.hpp"

namespace imucal::ble_app {
namespace {

bool baud_constant(int baud, speed_t& out) {
  struct Entry {
    int baud;
    speed_t code;
  };
  static constexpr Entry kTable[] = {{9600, B9600},       {19200, B19200},    {38400, B38400},
                                     {57600, B57600},     {115200, B115200},  {230400, B230400},
                                     {460800, B460800},   {500000, B500000},  {921600, B921600},
                                     {1000000, B1000000}, {2000000, B2000000}};
  for (const Entry& e : kTable)
    if (e.baud == baud) {
      out = e.code;
      return true;
    }
  return false;
}

}  // namespace

int run_serial(const SerialOptions& o, StreamSink& s) {
  speed_t speed = B115200;
  if (!baud_constant(o.baud, speed)) {
    s.fail_transport("--baud " + std::to_string(o.baud) +
                     " is not supported (9600, 19200, 38400, 57600, 115200, 230400, 460800, "
                     "500000, 921600, 1000000, 2000000)");
    return kExitError;
  }
  const int fd = ::open(o.device.c_str(), O_RDWR | O_NOCTTY | O_NONBLOCK | O_CLOEXEC);
  if (fd < 0) {
    s.fail_transport("cannot open " + o.device + ": " + std::strerror(errno));
    return kExitError;
  }
  termios tio{};
  if (::tcgetattr(fd, &tio) != 0) {
    s.fail_transport(o.device + " is not a serial device: " + std::strerror(errno));
    ::close(fd);
    return kExitError;
  }
  ::cfmakeraw(&tio);
  tio.c_cflag |= CLOCAL | CREAD;
  tio.c_cc[VMIN] = 0;
  tio.c_cc[VTIME] = 0;
  ::cfsetispeed(&tio, speed);
  ::cfsetospeed(&tio, speed);
  // TCSANOW: bytes already waiting in the input queue are kept.
  if (::tcsetattr(fd, TCSANOW, &tio) != 0) {
    s.fail_transport("cannot set raw mode at " + std::to_string(o.baud) + " baud on " + o.device +
                     ": " + std::strerror(errno));
    ::close(fd);
    return kExitError;
  }
  s.note("reading " + o.device + " at " + std::to_string(o.baud) + " baud");

  std::string reason = "stopped";
  std::uint8_t buf[4096];
  while (true) {
    if (g_stop) {
      reason = "interrupted";
      break;
    }
    if (s.done()) {
      reason = "limit reached";
      break;
    }
    pollfd p{fd, POLLIN, 0};
    const int timeout_ms = static_cast<int>(std::min(100.0, s.seconds_left() * 1000.0)) + 1;
    const int r = ::poll(&p, 1, timeout_ms);
    if (r < 0) {
      if (errno == EINTR) continue;
      s.fail_transport("poll " + o.device + ": " + std::strerror(errno));
      reason = "error";
      break;
    }
    bool closed = false;
    if (r > 0 && (p.revents & (POLLIN | POLLHUP | POLLERR))) {
      // Drain what is there; EIO or POLLHUP without data: the other end closed.
      while (true) {
        const ssize_t n = ::read(fd, buf, sizeof buf);
        if (n > 0) {
          s.on_serial_bytes(buf, static_cast<std::size_t>(n));
          if (s.done()) break;
          continue;
        }
        // A tty in raw mode with VMIN = VTIME = 0 returns 0 when it has no data;
        // the other end closing shows as POLLHUP or EIO.
        if (n == 0 || errno == EAGAIN || errno == EINTR) {
          if (p.revents & (POLLHUP | POLLERR)) closed = true;
          break;
        }
        closed = true;  // EIO: hang-up
        break;
      }
    }
    s.tick();
    if (closed) {
      s.note(o.device + " closed (hang-up)");
      reason = "device closed";
      break;
    }
  }
  ::close(fd);
  s.print_summary(reason);
  return reason == "error" ? kExitError : 0;
}

}  // namespace imucal::ble_app
