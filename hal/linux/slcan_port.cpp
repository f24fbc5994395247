#include "ff/hal/linux/slcan_port.hpp"

#include <fcntl.h>
#include <poll.h>
#include <sys/socket.h>
#include <sys/stat.h>
#include <sys/un.h>
#include <termios.h>
#include <unistd.h>

#include <array>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <ctime>
#include <utility>

namespace ff::hal::slcan {
namespace {

constexpr std::size_t kChunk = 1024;
constexpr int kMaxChunksPerDrain = 64;  // 64 KiB a call at most: receive() stays bounded
constexpr int kRetryMs = 10;
constexpr std::size_t kShownLine = 48;  // characters of a bad line quoted in last_line_error()

std::uint64_t monotonic_ns() {
  timespec ts{};
  ::clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<std::uint64_t>(ts.tv_sec) * 1'000'000'000ULL + static_cast<std::uint64_t>(ts.tv_nsec);
}

std::string errno_text(int e) { return std::string(std::strerror(e)); }

void sleep_ms(int ms) {
  timespec ts{ms / 1000, static_cast<long>(ms % 1000) * 1'000'000L};
  while (::nanosleep(&ts, &ts) != 0 && errno == EINTR) {
  }
}

// Milliseconds left until `deadline_ns` (0 if passed); -1 for no deadline.
int remaining_ms(std::uint64_t deadline_ns, bool forever) {
  if (forever) return -1;
  const std::uint64_t now = monotonic_ns();
  if (now >= deadline_ns) return 0;
  return static_cast<int>((deadline_ns - now + 999'999ULL) / 1'000'000ULL);
}

bool baud_constant(unsigned baud, speed_t& out) {
  struct Rate {
    unsigned baud;
    speed_t constant;
  };
  static constexpr std::array<Rate, 21> kRates{{{1200, B1200},       {2400, B2400},       {4800, B4800},
                                                {9600, B9600},       {19200, B19200},     {38400, B38400},
                                                {57600, B57600},     {115200, B115200},   {230400, B230400},
                                                {460800, B460800},   {500000, B500000},   {576000, B576000},
                                                {921600, B921600},   {1000000, B1000000}, {1152000, B1152000},
                                                {1500000, B1500000}, {2000000, B2000000}, {2500000, B2500000},
                                                {3000000, B3000000}, {3500000, B3500000}, {4000000, B4000000}}};
  for (const Rate& r : kRates) {
    if (r.baud == baud) {
      out = r.constant;
      return true;
    }
  }
  return false;
}

// The line as text fit for a message: quoted, control characters as \xNN, long lines cut.
std::string shown(const char* line) {
  std::string s = "'";
  std::size_t i = 0;
  for (; i < kShownLine && line[i] != '\0'; ++i) {
    const char c = line[i];
    if (c >= ' ' && c <= '~') {
      s.push_back(c);
    } else {
      std::array<char, 8> hex{};
      if (std::snprintf(hex.data(), hex.size(), "\\x%02X", static_cast<unsigned>(static_cast<unsigned char>(c))) > 0) s += hex.data();
    }
  }
  s.push_back('\'');
  if (line[i] != '\0') s += "...";
  return s;
}

std::string parent_directory(const std::string& path) {
  const std::size_t slash = path.find_last_of('/');
  if (slash == std::string::npos) return ".";
  if (slash == 0) return "/";
  return path.substr(0, slash);
}

}  // namespace

SlcanPort::~SlcanPort() { close(); }

void SlcanPort::close() {
  if (fd_ >= 0) ::close(fd_);
  fd_ = -1;
}

void SlcanPort::reset_state(const SlcanOptions& options) {
  options_ = options;
  if (options_.tx_buffer_bytes < kMaxLine) options_.tx_buffer_bytes = kMaxLine;
  if (options_.rx_queue_frames == 0) options_.rx_queue_frames = 1;
  link_ = Link::kNone;
  hung_up_ = false;
  baud_ = kDefaultBaud;
  path_.clear();
  error_.clear();
  decoder_.reset();
  rx_.clear();
  tx_.assign(options_.tx_buffer_bytes, '\0');
  tx_begin_ = 0;
  tx_end_ = 0;
  state_ = BusState::kErrorActive;
  counters_ = CanCounters{};
  line_errors_ = 0;
  last_line_error_kind_ = Error::kNone;
  last_line_error_.clear();
  nacks_ = 0;
  tx_errors_ = 0;
  last_errno_ = 0;
  in_setup_ = false;
  answered_ = false;
  answer_ = LineKind::kNone;
  answer_text_.clear();
}

bool SlcanPort::fail(std::string message, int err) {
  close();
  error_ = std::move(message);
  last_errno_ = err;
  return false;
}

void SlcanPort::hang_up(std::string why, int err) {
  close();
  hung_up_ = true;
  last_errno_ = err;
  error_ = "slcan link '" + path_ + "': " + std::move(why);
  if (state_ != BusState::kBusOff) ++counters_.bus_off;
  state_ = BusState::kBusOff;
  tx_begin_ = tx_end_ = 0;
}

bool SlcanPort::open(const std::string& spec) { return open(spec, SlcanOptions{}); }

bool SlcanPort::open(const std::string& spec, const SlcanOptions& options) {
  close();
  reset_state(options);
  if (!parse_spec(spec)) return false;

  const std::uint64_t deadline = monotonic_ns() + static_cast<std::uint64_t>(options_.connect_timeout_ms > 0 ? options_.connect_timeout_ms : 0) * 1'000'000ULL;
  for (;;) {
    const bool time_left = monotonic_ns() < deadline;
    struct stat st {};
    if (::stat(path_.c_str(), &st) != 0) {
      const int e = errno;
      struct stat dir {};
      const bool may_appear = e == ENOENT && ::stat(parent_directory(path_).c_str(), &dir) == 0 && S_ISDIR(dir.st_mode);
      if (may_appear && time_left) {
        sleep_ms(kRetryMs);
        continue;
      }
      return fail("slcan device '" + path_ + "': " + errno_text(e) +
                      (may_appear && options_.connect_timeout_ms > 0
                           ? " (waited " + std::to_string(options_.connect_timeout_ms) + " ms for it to appear)"
                           : std::string()),
                  e);
    }
    if (S_ISCHR(st.st_mode)) return open_terminal() && (!options_.adapter_setup || adapter_setup());
    if (!S_ISSOCK(st.st_mode))
      return fail("slcan device '" + path_ + "': neither a character device (tty) nor a Unix-domain socket", ENOTSOCK);
    bool retry = false;
    if (connect_socket(time_left, retry)) return !options_.adapter_setup || adapter_setup();
    if (!retry) return false;
    sleep_ms(kRetryMs);
  }
}

bool SlcanPort::parse_spec(const std::string& spec) {
  path_ = spec;
  const std::size_t at = spec.find_last_of('@');
  if (at != std::string::npos && spec.find('/', at) == std::string::npos) {
    path_ = spec.substr(0, at);
    const std::string rate = spec.substr(at + 1);
    unsigned long value = 0;
    bool digits = !rate.empty() && rate.size() <= 8;
    for (const char c : rate) {
      digits = digits && c >= '0' && c <= '9';
      if (digits) value = value * 10 + static_cast<unsigned long>(c - '0');
    }
    speed_t unused{};
    if (!digits || !baud_constant(static_cast<unsigned>(value), unused))
      return fail("slcan device '" + spec + "': bad baud rate '" + rate + "' (1200 ... 4000000, a standard rate)", EINVAL);
    baud_ = static_cast<unsigned>(value);
  }
  if (path_.empty()) return fail("slcan: no device path in '" + spec + "'", EINVAL);
  return true;
}

bool SlcanPort::connect_socket(bool time_left, bool& retry) {
  sockaddr_un addr{};
  addr.sun_family = AF_UNIX;
  if (path_.size() >= sizeof(addr.sun_path))
    return fail("slcan socket '" + path_ + "': path longer than " + std::to_string(sizeof(addr.sun_path) - 1) + " characters", ENAMETOOLONG);
  std::memcpy(addr.sun_path, path_.c_str(), path_.size() + 1);
  fd_ = ::socket(AF_UNIX, SOCK_STREAM | SOCK_NONBLOCK | SOCK_CLOEXEC, 0);
  if (fd_ < 0) return fail("slcan socket '" + path_ + "': socket(AF_UNIX) failed: " + errno_text(errno), errno);
  // NOLINTNEXTLINE(cppcoreguidelines-pro-type-reinterpret-cast): connect(2) takes the generic sockaddr; sockaddr_un is its Unix form
  if (::connect(fd_, reinterpret_cast<const sockaddr*>(&addr), sizeof(addr)) == 0) {
    link_ = Link::kSocket;
    return true;
  }
  const int e = errno;
  close();
  // Nobody listens yet (a stale socket file of an earlier run, or the server is starting), or
  // its backlog is full: retry.
  if ((e == ECONNREFUSED || e == EAGAIN || e == ENOENT || e == EINTR) && time_left) {
    retry = true;
    return false;
  }
  return fail("slcan socket '" + path_ + "': connect failed: " + errno_text(e) +
                  (options_.connect_timeout_ms > 0 ? " (for " + std::to_string(options_.connect_timeout_ms) + " ms)" : std::string()),
              e);
}

bool SlcanPort::open_terminal() {
  fd_ = ::open(path_.c_str(), O_RDWR | O_NOCTTY | O_NONBLOCK | O_CLOEXEC);
  if (fd_ < 0) return fail("slcan device '" + path_ + "': " + errno_text(errno), errno);
  termios t{};
  if (::tcgetattr(fd_, &t) != 0) {
    const int e = errno;
    return fail("slcan device '" + path_ + "' is not a terminal (tcgetattr: " + errno_text(e) + ")", e);
  }
  ::cfmakeraw(&t);
  t.c_cflag &= ~static_cast<tcflag_t>(CSIZE | PARENB | CSTOPB | CRTSCTS);
  t.c_cflag |= static_cast<tcflag_t>(CS8 | CLOCAL | CREAD);
  t.c_iflag &= ~static_cast<tcflag_t>(IXON | IXOFF | IXANY);
  // VMIN 1: with O_NONBLOCK a read without data fails with EAGAIN; VMIN 0 would make it return 0,
  // which is how a hang-up looks.
  t.c_cc[VMIN] = 1;
  t.c_cc[VTIME] = 0;
  speed_t speed{};
  baud_constant(baud_, speed);
  if (::cfsetispeed(&t, speed) != 0 || ::cfsetospeed(&t, speed) != 0 || ::tcsetattr(fd_, TCSANOW, &t) != 0) {
    const int e = errno;
    return fail("slcan device '" + path_ + "': cannot set raw 8N1 at " + std::to_string(baud_) + " baud: " + errno_text(e), e);
  }
  ::tcflush(fd_, TCIOFLUSH);  // what an adapter sent before we listened is a partial line at best
  link_ = Link::kTerminal;
  return true;
}

bool SlcanPort::adopt(int fd, const std::string& name, const SlcanOptions& options) {
  close();
  reset_state(options);
  path_ = name;
  if (fd < 0) return fail("slcan adopt '" + name + "': invalid fd", EBADF);
  fd_ = fd;
  const int flags = ::fcntl(fd_, F_GETFL, 0);
  if (flags < 0 || ::fcntl(fd_, F_SETFL, flags | O_NONBLOCK) < 0)
    return fail("slcan adopt '" + name + "': fcntl(O_NONBLOCK) failed: " + errno_text(errno), errno);
  struct stat st {};
  link_ = ::fstat(fd_, &st) == 0 && S_ISSOCK(st.st_mode) ? Link::kSocket : Link::kTerminal;
  return !options_.adapter_setup || adapter_setup();
}

// ---------------------------------------------------------------- adapter set-up

bool SlcanPort::adapter_setup() {
  in_setup_ = true;
  const std::string rate = std::string("S") + options_.bitrate_code + "\r";
  const bool ok = options_.bitrate_code >= '0' && options_.bitrate_code <= '8'
                      ? command("C\r", true) && command(rate.c_str(), false) && command("O\r", false)
                      : fail("slcan adapter on '" + path_ + "': bad bit-rate code '" + options_.bitrate_code + "' (S0..S8)", EINVAL);
  in_setup_ = false;
  return ok;
}

bool SlcanPort::command(const char* text, bool bel_ok) {
  std::string name(text);
  name.pop_back();  // without the '\r'
  answered_ = false;
  if (!write_raw(text, std::strlen(text)))
    return fail("slcan adapter on '" + path_ + "': cannot send '" + name + "': " + (error_.empty() ? "output full" : error_), last_errno_);
  const std::uint64_t deadline = monotonic_ns() + static_cast<std::uint64_t>(options_.answer_timeout_ms) * 1'000'000ULL;
  while (!answered_) {
    if (fd_ < 0) return fail("slcan adapter on '" + path_ + "': no answer to '" + name + "': " + error_, last_errno_);
    const int wait = remaining_ms(deadline, false);
    if (wait == 0)
      return fail("slcan adapter on '" + path_ + "': no answer to '" + name + "' within " +
                      std::to_string(options_.answer_timeout_ms) + " ms (an slcan adapter? at " + std::to_string(baud_) + " baud?)",
                  ETIMEDOUT);
    pollfd p{fd_, static_cast<short>(POLLIN | (tx_pending() > 0 ? POLLOUT : 0)), 0};
    const int r = ::poll(&p, 1, wait);
    if (r < 0 && errno != EINTR) return fail("slcan adapter on '" + path_ + "': poll failed: " + errno_text(errno), errno);
    if (r <= 0) continue;
    if ((p.revents & POLLOUT) != 0) flush();
    if ((p.revents & (POLLIN | POLLHUP | POLLERR | POLLNVAL)) != 0) drain(false);
  }
  if (answer_ == LineKind::kAck || (answer_ == LineKind::kNack && bel_ok)) return true;
  if (answer_ == LineKind::kNack)
    return fail("slcan adapter on '" + path_ + "' refused '" + name + "' (answered BEL)", EPROTO);
  return fail("slcan adapter on '" + path_ + "' answered " + answer_text_ + " to '" + name + "' (expected '\\r' or BEL)", EPROTO);
}

// ---------------------------------------------------------------- output

bool SlcanPort::write_raw(const char* data, std::size_t size) {
  if (fd_ < 0) return false;
  if (tx_.size() - tx_end_ < size) {
    flush();
    if (fd_ < 0) return false;
    if (tx_begin_ > 0) {  // make the free space contiguous
      std::memmove(tx_.data(), tx_.data() + tx_begin_, tx_end_ - tx_begin_);
      tx_end_ -= tx_begin_;
      tx_begin_ = 0;
    }
    if (tx_.size() - tx_end_ < size) return false;
  }
  std::memcpy(tx_.data() + tx_end_, data, size);
  tx_end_ += size;
  flush();
  return true;
}

bool SlcanPort::flush() {
  while (fd_ >= 0 && tx_begin_ < tx_end_) {
    const std::size_t size = tx_end_ - tx_begin_;
    const ssize_t n = link_ == Link::kSocket ? ::send(fd_, tx_.data() + tx_begin_, size, MSG_NOSIGNAL | MSG_DONTWAIT)
                                             : ::write(fd_, tx_.data() + tx_begin_, size);
    if (n > 0) {
      tx_begin_ += static_cast<std::size_t>(n);
      continue;
    }
    if (n < 0 && errno == EINTR) continue;
    if (n == 0 || errno == EAGAIN || errno == EWOULDBLOCK) break;  // the fd is full: keep the rest
    const int e = errno;
    const bool peer_gone = e == EIO || e == ECONNRESET || e == EPIPE || e == ENOTCONN;
    hang_up(peer_gone ? "the peer hung up (write: " + errno_text(e) + ")" : "write failed: " + errno_text(e), e);
  }
  if (tx_begin_ == tx_end_) tx_begin_ = tx_end_ = 0;
  return fd_ >= 0;
}

Status SlcanPort::send(const CanFrame& frame) {
  if (fd_ < 0) return Status::kBusError;
  std::array<char, kMaxLine> line{};
  const std::size_t n = encode(frame, line.data(), line.size());
  if (n == 0) {
    ++tx_errors_;
    return Status::kBusError;
  }
  if (!write_raw(line.data(), n)) {
    if (fd_ >= 0) ++counters_.tx_would_block;
    return Status::kBusError;
  }
  ++counters_.tx_frames;
  return fd_ >= 0 ? Status::kOk : Status::kBusError;
}

// ---------------------------------------------------------------- input

void SlcanPort::handle(LineKind kind, const CanFrame& frame, std::uint64_t stamp_ns) {
  if (decoder_.errors() != line_errors_) {  // a malformed line (kError, or a partial line cut by BEL)
    counters_.error_frames += decoder_.errors() - line_errors_;
    line_errors_ = decoder_.errors();
    last_line_error_kind_ = decoder_.error();
    last_line_error_ = std::string(to_string(decoder_.error())) + ": " +
                       (kind == LineKind::kNack ? std::string("a partial line ended by BEL") : shown(decoder_.line()));
  }
  switch (kind) {
    case LineKind::kFrame:
      if (rx_.size() >= options_.rx_queue_frames) {
        ++counters_.rx_overflows;
        return;
      }
      rx_.push_back(frame);
      rx_.back().stamp_ns = stamp_ns;
      ++counters_.rx_frames;
      return;
    case LineKind::kAck:
    case LineKind::kNack:
    case LineKind::kCommand:
      if (in_setup_) {
        if (!answered_) {
          answered_ = true;
          answer_ = kind;
          answer_text_ = kind == LineKind::kCommand ? shown(decoder_.line()) : std::string();
        }
      } else if (kind == LineKind::kNack) {
        ++nacks_;
      }
      return;
    case LineKind::kNone:
    case LineKind::kError:
      return;
  }
}

int SlcanPort::read_chunk() {
  if (fd_ < 0) return -1;
  std::array<char, kChunk> buf{};
  ssize_t n = -1;
  do {
    n = ::read(fd_, buf.data(), buf.size());
  } while (n < 0 && errno == EINTR);
  if (n < 0) {
    const int e = errno;
    if (e == EAGAIN || e == EWOULDBLOCK) return 0;
    const bool peer_gone = e == EIO || e == ECONNRESET || e == EPIPE || e == ENOTCONN;
    hang_up(peer_gone ? "the peer hung up (read: " + errno_text(e) + ")" : "read failed: " + errno_text(e), e);
    return -1;
  }
  if (n == 0) {
    hang_up("the peer hung up (end of file)", 0);
    return -1;
  }
  const std::uint64_t stamp = monotonic_ns();
  CanFrame f;
  for (ssize_t i = 0; i < n; ++i) {
    const LineKind k = decoder_.feed(buf[static_cast<std::size_t>(i)], f);
    if (k != LineKind::kNone || decoder_.errors() != line_errors_) handle(k, f, stamp);
  }
  return 1;
}

void SlcanPort::drain(bool until_frame) {
  for (int i = 0; i < kMaxChunksPerDrain; ++i) {
    if (read_chunk() <= 0) return;
    if (until_frame && !rx_.empty()) return;
  }
}

bool SlcanPort::receive(CanFrame& out) {
  if (rx_.empty() && fd_ >= 0) drain(true);
  if (tx_pending() > 0) flush();
  if (rx_.empty()) return false;
  out = rx_.front();
  rx_.pop_front();
  return true;
}

bool SlcanPort::wait_readable(int timeout_ms) {
  if (!rx_.empty()) return true;
  const bool forever = timeout_ms < 0;
  const std::uint64_t deadline = monotonic_ns() + static_cast<std::uint64_t>(forever ? 0 : timeout_ms) * 1'000'000ULL;
  while (fd_ >= 0) {
    pollfd p{fd_, static_cast<short>(POLLIN | (tx_pending() > 0 ? POLLOUT : 0)), 0};
    const int r = ::poll(&p, 1, remaining_ms(deadline, forever));
    if (r < 0) {
      if (errno == EINTR) continue;
      last_errno_ = errno;
      return false;
    }
    if (r == 0) return false;  // timed out
    if ((p.revents & POLLOUT) != 0) flush();
    if ((p.revents & POLLNVAL) != 0) {
      hang_up("the fd is not open (POLLNVAL)", EBADF);
      return false;
    }
    if ((p.revents & (POLLIN | POLLHUP | POLLERR)) != 0) {
      const int got = read_chunk();
      if (got > 0) drain(false);
      // Hang-up or error reported, yet nothing to read: the link is gone (never spin on it).
      if (got == 0 && (p.revents & (POLLHUP | POLLERR)) != 0 && (p.revents & POLLIN) == 0)
        hang_up((p.revents & POLLHUP) != 0 ? "the peer hung up (POLLHUP)" : "error on the link (POLLERR)", EPIPE);
    }
    if (!rx_.empty()) return true;
    if (!forever && monotonic_ns() >= deadline) return false;
  }
  return false;
}

}  // namespace ff::hal::slcan
