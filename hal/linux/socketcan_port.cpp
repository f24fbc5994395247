#include "ff/hal/linux/socketcan_port.hpp"

#include <fcntl.h>
#include <linux/can.h>
#include <linux/can/error.h>
#include <linux/can/raw.h>
#include <net/if.h>
#include <poll.h>
#include <sys/ioctl.h>
#include <sys/socket.h>
#include <sys/uio.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <ctime>
#include <utility>

namespace ff::hal::socketcan {
namespace {

static_assert(CanFrame::kExtendedFlag == CAN_EFF_FLAG);
static_assert(CanFrame::kRemoteFlag == CAN_RTR_FLAG);
static_assert(CanFrame::kErrorFlag == CAN_ERR_FLAG);
static_assert(CanFrame::kBrsFlag == CANFD_BRS);
static_assert(CanFrame::kEsiFlag == CANFD_ESI);
static_assert(SocketCanPort::kErrorMask ==
              (CAN_ERR_TX_TIMEOUT | CAN_ERR_LOSTARB | CAN_ERR_CRTL | CAN_ERR_PROT | CAN_ERR_TRX |
               CAN_ERR_ACK | CAN_ERR_BUSOFF | CAN_ERR_BUSERROR | CAN_ERR_RESTARTED));

std::uint64_t clock_ns(clockid_t id) {
  timespec ts{};
  ::clock_gettime(id, &ts);
  return static_cast<std::uint64_t>(ts.tv_sec) * 1'000'000'000ull + static_cast<std::uint64_t>(ts.tv_nsec);
}

std::string errno_text(int e) { return std::string(std::strerror(e)); }

bool set_int_option(int fd, int level, int name, int value) {
  return ::setsockopt(fd, level, name, &value, sizeof(value)) == 0;
}

// The receive time stamp (SCM_TIMESTAMPNS) and the kernel's drop count (SO_RXQ_OVFL, added to
// rx_overflows since the last one, kernel_drops) of a received message.
void read_control_messages(msghdr& msg, RxTimes& times, std::uint32_t& kernel_drops, std::uint64_t& rx_overflows) {
  for (cmsghdr* c = CMSG_FIRSTHDR(&msg); c != nullptr; c = CMSG_NXTHDR(&msg, c)) {
    if (c->cmsg_level != SOL_SOCKET) continue;
    if (c->cmsg_type == SCM_TIMESTAMPNS && c->cmsg_len >= CMSG_LEN(sizeof(timespec))) {
      timespec ts{};
      std::memcpy(&ts, CMSG_DATA(c), sizeof(ts));
      times.kernel_realtime_ns = static_cast<std::uint64_t>(ts.tv_sec) * 1'000'000'000ull + static_cast<std::uint64_t>(ts.tv_nsec);
    } else if (c->cmsg_type == SO_RXQ_OVFL && c->cmsg_len >= CMSG_LEN(sizeof(std::uint32_t))) {
      std::uint32_t drops = 0;
      std::memcpy(&drops, CMSG_DATA(c), sizeof(drops));
      rx_overflows += static_cast<std::uint32_t>(drops - kernel_drops);  // wraps correctly
      kernel_drops = drops;
    }
  }
}

// A received CAN (is_fd false) or CAN FD frame, its length capped at the kind's maximum.
CanFrame to_frame(const canfd_frame& cf, bool is_fd) {
  CanFrame f;
  f.id = cf.can_id;
  f.len = is_fd ? (cf.len > CANFD_MAX_DLEN ? std::uint8_t{CANFD_MAX_DLEN} : cf.len)
                : (cf.len > CAN_MAX_DLEN ? std::uint8_t{CAN_MAX_DLEN} : cf.len);
  f.flags = is_fd ? static_cast<std::uint8_t>(CanFrame::kFdFlag | (cf.flags & (CANFD_BRS | CANFD_ESI))) : std::uint8_t{0};
  std::memcpy(f.data.data(), cf.data, f.len);
  return f;
}

// A received frame's stamp on the given clock.
std::uint64_t stamp_ns(StampClock clock, const RxTimes& times) {
  const std::uint64_t kernel = times.kernel_realtime_ns;
  switch (clock) {
    case StampClock::kKernelRealtime:
      return kernel != 0 ? kernel : times.read_realtime_ns;
    case StampClock::kMonotonic: {
      const std::uint64_t age = (kernel != 0 && kernel <= times.read_realtime_ns) ? times.read_realtime_ns - kernel : 0;
      return times.read_monotonic_ns >= age ? times.read_monotonic_ns - age : 0;
    }
    case StampClock::kMonotonicAtRead:
      return times.read_monotonic_ns;
  }
  return 0;
}

}  // namespace

SocketCanPort::~SocketCanPort() { close(); }

SocketCanPort::SocketCanPort(SocketCanPort&& other) noexcept { *this = std::move(other); }

SocketCanPort& SocketCanPort::operator=(SocketCanPort&& other) noexcept {
  if (this == &other) return *this;
  close();
  fd_ = std::exchange(other.fd_, -1);
  fd_frames_ = other.fd_frames_;
  mtu_ = other.mtu_;
  stamp_clock_ = other.stamp_clock_;
  ifname_ = std::move(other.ifname_);
  error_ = std::move(other.error_);
  state_ = other.state_;
  counters_ = other.counters_;
  tx_errors_ = other.tx_errors_;
  last_errno_ = other.last_errno_;
  kernel_drops_ = other.kernel_drops_;
  tx_error_count_ = other.tx_error_count_;
  rx_error_count_ = other.rx_error_count_;
  last_times_ = other.last_times_;
  user_filters_ = std::move(other.user_filters_);
  without_ = std::move(other.without_);
  return *this;
}

void SocketCanPort::close() {
  if (fd_ >= 0) ::close(fd_);
  fd_ = -1;
}

void SocketCanPort::reset_state() {
  fd_frames_ = false;
  mtu_ = 0;
  error_.clear();
  state_ = BusState::kErrorActive;
  counters_ = CanCounters{};
  tx_errors_ = 0;
  last_errno_ = 0;
  kernel_drops_ = 0;
  tx_error_count_ = 0;
  rx_error_count_ = 0;
  last_times_ = RxTimes{};
  user_filters_.clear();
  without_.clear();
}

void SocketCanPort::note_without(const char* what) {
  if (!without_.empty()) without_ += "; ";
  without_ += what;
}

bool SocketCanPort::fail(std::string message) {
  close();
  error_ = std::move(message);
  return false;
}

bool SocketCanPort::open(std::string_view ifname, std::span<const CanFilter> filters, bool fd) {
  SocketCanOptions o;
  o.filters.assign(filters.begin(), filters.end());
  o.fd = fd;
  return open(ifname, o);
}

bool SocketCanPort::open(std::string_view ifname, const SocketCanOptions& options) {
  close();
  reset_state();
  ifname_ = std::string(ifname);
  stamp_clock_ = options.stamp_clock;
  if (ifname.empty() || ifname.size() >= IFNAMSIZ)
    return fail("invalid CAN interface name '" + ifname_ + "' (1 to " + std::to_string(IFNAMSIZ - 1) + " characters)");
  if (options.filters.size() > CAN_RAW_FILTER_MAX)
    return fail("too many CAN filters: " + std::to_string(options.filters.size()) + " (at most " + std::to_string(CAN_RAW_FILTER_MAX) + ")");
  int ifindex = 0;
  return create_socket() && find_interface(ifindex) && set_can_raw_options(options) && set_socket_options(options) &&
         bind_interface(ifindex);
}

bool SocketCanPort::create_socket() {
  fd_ = ::socket(PF_CAN, SOCK_RAW | SOCK_NONBLOCK | SOCK_CLOEXEC, CAN_RAW);
  if (fd_ < 0) {
    const int e = errno;
    last_errno_ = e;
    if (e == EAFNOSUPPORT || e == EPROTONOSUPPORT || e == ESOCKTNOSUPPORT)
      return fail("this kernel has no CAN support (socket(PF_CAN) failed: " + errno_text(e) + ")");
    return fail("socket(PF_CAN, SOCK_RAW, CAN_RAW) failed: " + errno_text(e));
  }
  return true;
}

bool SocketCanPort::find_interface(int& ifindex) {
  ifreq ifr{};
  std::memcpy(ifr.ifr_name, ifname_.data(), ifname_.size());
  if (::ioctl(fd_, SIOCGIFINDEX, &ifr) < 0) {
    const int e = errno;
    last_errno_ = e;
    return fail("no network interface '" + ifname_ + "' (SIOCGIFINDEX: " + errno_text(e) +
                "); create a virtual one with: ip link add dev " + ifname_ + " type vcan && ip link set up " + ifname_);
  }
  ifindex = ifr.ifr_ifindex;
  if (::ioctl(fd_, SIOCGIFMTU, &ifr) == 0) mtu_ = ifr.ifr_mtu;
  if (::ioctl(fd_, SIOCGIFFLAGS, &ifr) == 0 && (ifr.ifr_flags & IFF_UP) == 0)
    return fail("CAN interface '" + ifname_ + "' is down; bring it up with: ip link set up " + ifname_);
  return true;
}

bool SocketCanPort::set_can_raw_options(const SocketCanOptions& options) {
  // ENOPROTOOPT for a CAN_RAW or time-stamp option: the socket is a real CAN socket but whoever
  // translates the system calls does not know the option (qemu-user 7.2 refuses every SOL_CAN_RAW
  // option and SO_TIMESTAMPNS; a kernel with CAN never does). The port then does without it where
  // it can: the receive filter in user space, the kernel's defaults for loopback (on) and own
  // messages (off), no error frames, stamps at read time. without() says what it did without.
  if (!options.filters.empty()) {
    std::vector<can_filter> f(options.filters.size());
    for (std::size_t i = 0; i < f.size(); ++i) f[i] = can_filter{options.filters[i].id, options.filters[i].mask};
    if (::setsockopt(fd_, SOL_CAN_RAW, CAN_RAW_FILTER, f.data(), static_cast<socklen_t>(f.size() * sizeof(can_filter))) < 0) {
      if (errno != ENOPROTOOPT)
        return fail("setsockopt(CAN_RAW_FILTER) on '" + ifname_ + "' failed: " + errno_text(errno));
      user_filters_ = options.filters;
      note_without("CAN_RAW_FILTER refused: filtering in user space");
    }
  }
  if (options.error_frames) {
    const can_err_mask_t mask = kErrorMask;
    if (::setsockopt(fd_, SOL_CAN_RAW, CAN_RAW_ERR_FILTER, &mask, sizeof(mask)) < 0) {
      if (errno != ENOPROTOOPT)
        return fail("setsockopt(CAN_RAW_ERR_FILTER) on '" + ifname_ + "' failed: " + errno_text(errno));
      note_without("CAN_RAW_ERR_FILTER refused: no error frames (bus state not seen)");
    }
  }
  // The kernel's defaults: loopback on, own messages off.
  if (!set_int_option(fd_, SOL_CAN_RAW, CAN_RAW_LOOPBACK, options.loopback ? 1 : 0) &&
      !(errno == ENOPROTOOPT && options.loopback))
    return fail("setsockopt(CAN_RAW_LOOPBACK) failed: " + errno_text(errno));
  if (!set_int_option(fd_, SOL_CAN_RAW, CAN_RAW_RECV_OWN_MSGS, options.receive_own ? 1 : 0) &&
      !(errno == ENOPROTOOPT && !options.receive_own))
    return fail("setsockopt(CAN_RAW_RECV_OWN_MSGS) failed: " + errno_text(errno));
  if (options.fd) {
    if (mtu_ != static_cast<int>(CANFD_MTU))
      return fail("CAN interface '" + ifname_ + "' has MTU " + std::to_string(mtu_) + "; CAN FD needs " +
                  std::to_string(CANFD_MTU) + ": ip link set " + ifname_ + " mtu 72");
    if (!set_int_option(fd_, SOL_CAN_RAW, CAN_RAW_FD_FRAMES, 1))
      return fail("setsockopt(CAN_RAW_FD_FRAMES) on '" + ifname_ + "' failed: " + errno_text(errno));
    fd_frames_ = true;
  }
  return true;
}

bool SocketCanPort::set_socket_options(const SocketCanOptions& options) {
  if (!set_int_option(fd_, SOL_SOCKET, SO_TIMESTAMPNS, 1)) {
    if (errno != ENOPROTOOPT) return fail("setsockopt(SO_TIMESTAMPNS) failed: " + errno_text(errno));
    note_without("SO_TIMESTAMPNS refused: stamps at read time");
  }
  set_int_option(fd_, SOL_SOCKET, SO_RXQ_OVFL, 1);  // best effort: drop counts
  if (options.sndbuf_bytes > 0) set_int_option(fd_, SOL_SOCKET, SO_SNDBUF, options.sndbuf_bytes);
  if (options.rcvbuf_bytes > 0) set_int_option(fd_, SOL_SOCKET, SO_RCVBUF, options.rcvbuf_bytes);
  return true;
}

bool SocketCanPort::bind_interface(int ifindex) {
  sockaddr_can addr{};
  addr.can_family = AF_CAN;
  addr.can_ifindex = ifindex;
  // NOLINTNEXTLINE(cppcoreguidelines-pro-type-reinterpret-cast): bind(2) takes the generic sockaddr; sockaddr_can is its CAN form
  if (::bind(fd_, reinterpret_cast<const sockaddr*>(&addr), sizeof(addr)) < 0) {
    const int e = errno;
    last_errno_ = e;
    return fail("bind to '" + ifname_ + "' failed: " + errno_text(e) + (e == ENODEV ? " (is it a CAN interface?)" : ""));
  }
  return true;
}

bool SocketCanPort::adopt(int socket_fd, std::string_view name, bool fd_frames, StampClock clock) {
  close();
  reset_state();
  ifname_ = std::string(name);
  stamp_clock_ = clock;
  if (socket_fd < 0) return fail("adopt: invalid socket");
  fd_ = socket_fd;
  const int flags = ::fcntl(fd_, F_GETFL, 0);
  if (flags < 0 || ::fcntl(fd_, F_SETFL, flags | O_NONBLOCK) < 0) return fail("adopt: fcntl(O_NONBLOCK) failed: " + errno_text(errno));
  set_int_option(fd_, SOL_SOCKET, SO_TIMESTAMPNS, 1);
  fd_frames_ = fd_frames;
  mtu_ = fd_frames ? static_cast<int>(CANFD_MTU) : static_cast<int>(CAN_MTU);
  return true;
}

bool SocketCanPort::wait_readable(int timeout_ms) {
  if (fd_ < 0) return false;
  pollfd p{fd_, POLLIN, 0};
  for (;;) {
    const int r = ::poll(&p, 1, timeout_ms);
    if (r < 0 && errno == EINTR) continue;  // a signal: wait again (the timeout restarts)
    if (r < 0) last_errno_ = errno;
    return r > 0 && (p.revents & POLLIN) != 0;
  }
}

Status SocketCanPort::send(const CanFrame& frame) {
  if (fd_ < 0 || frame.is_error()) return Status::kBusError;
  canfd_frame cf{};
  std::size_t size = CAN_MTU;
  cf.can_id = frame.id;
  if (frame.is_fd()) {
    if (!fd_frames_ || frame.len > CANFD_MAX_DLEN) return Status::kBusError;
    size = CANFD_MTU;
    cf.len = frame.len;
    cf.flags = static_cast<__u8>(frame.flags & (CANFD_BRS | CANFD_ESI));
  } else {
    if (frame.len > CAN_MAX_DLEN) return Status::kBusError;
    cf.len = frame.len;  // same offset as can_frame::len
  }
  std::memcpy(cf.data, frame.data.data(), frame.len);
  for (;;) {
    const ssize_t n = ::send(fd_, &cf, size, MSG_DONTWAIT | MSG_NOSIGNAL);
    if (n == static_cast<ssize_t>(size)) {
      ++counters_.tx_frames;
      return Status::kOk;
    }
    if (n < 0 && errno == EINTR) continue;
    const int e = n < 0 ? errno : EMSGSIZE;
    last_errno_ = e;
    if (e == ENOBUFS || e == EAGAIN || e == EWOULDBLOCK) {
      ++counters_.tx_would_block;
    } else {
      ++tx_errors_;
    }
    return Status::kBusError;
  }
}

bool SocketCanPort::receive(CanFrame& out) {
  RxTimes t;
  return receive(out, t);
}

bool SocketCanPort::receive(CanFrame& out, RxTimes& times) {
  if (fd_ < 0) return false;
  for (;;) {
    canfd_frame cf{};
    iovec iov{&cf, sizeof(cf)};
    alignas(cmsghdr) char control[CMSG_SPACE(sizeof(timespec)) + CMSG_SPACE(sizeof(std::uint32_t)) + 64];
    msghdr msg{};
    msg.msg_iov = &iov;
    msg.msg_iovlen = 1;
    msg.msg_control = control;
    msg.msg_controllen = sizeof(control);
    const ssize_t n = ::recvmsg(fd_, &msg, MSG_DONTWAIT);
    if (n < 0) {
      if (errno == EINTR) continue;
      if (errno != EAGAIN && errno != EWOULDBLOCK) last_errno_ = errno;
      return false;
    }
    times = RxTimes{};
    times.read_realtime_ns = clock_ns(CLOCK_REALTIME);
    times.read_monotonic_ns = clock_ns(CLOCK_MONOTONIC);
    read_control_messages(msg, times, kernel_drops_, counters_.rx_overflows);
    const bool is_fd = n == static_cast<ssize_t>(CANFD_MTU);
    if ((msg.msg_flags & MSG_TRUNC) != 0 || (!is_fd && n != static_cast<ssize_t>(CAN_MTU))) continue;  // not a CAN frame

    CanFrame f = to_frame(cf, is_fd);
    last_times_ = times;
    if (f.is_error()) {
      apply_error_frame(f);
      continue;
    }
    if (!user_filters_.empty() && !passes_user_filter(f.id)) continue;
    f.stamp_ns = stamp_ns(stamp_clock_, times);
    ++counters_.rx_frames;
    out = f;
    return true;
  }
}

bool SocketCanPort::passes_user_filter(std::uint32_t can_id) const {
  // As the kernel's raw filter: any filter passes the frame; CAN_INV_FILTER in a filter's
  // identifier inverts its match.
  return std::ranges::any_of(user_filters_, [can_id](const CanFilter& f) {
    const bool match = ((can_id ^ f.id) & f.mask & ~static_cast<std::uint32_t>(CAN_INV_FILTER)) == 0;
    return match != ((f.id & CAN_INV_FILTER) != 0);
  });
}

void SocketCanPort::apply_error_frame(const CanFrame& error_frame) {
  ++counters_.error_frames;
  const std::uint32_t cls = error_frame.id & CAN_ERR_MASK;
  if ((cls & CAN_ERR_TX_TIMEOUT) != 0) ++counters_.tx_timeouts;
  if ((cls & CAN_ERR_LOSTARB) != 0) ++counters_.lost_arbitration;
  if ((cls & CAN_ERR_CRTL) != 0) {
    const std::uint8_t d1 = error_frame.data[1];
    if ((d1 & CAN_ERR_CRTL_RX_OVERFLOW) != 0) ++counters_.rx_overflows;
    if ((d1 & (CAN_ERR_CRTL_RX_PASSIVE | CAN_ERR_CRTL_TX_PASSIVE)) != 0) {
      state_ = BusState::kErrorPassive;
    } else if ((d1 & (CAN_ERR_CRTL_RX_WARNING | CAN_ERR_CRTL_TX_WARNING)) != 0) {
      state_ = BusState::kErrorWarning;
    } else if ((d1 & CAN_ERR_CRTL_ACTIVE) != 0) {
      state_ = BusState::kErrorActive;
    }
  }
  if ((cls & CAN_ERR_BUSOFF) != 0) {
    if (state_ != BusState::kBusOff) ++counters_.bus_off;
    state_ = BusState::kBusOff;
  }
  if ((cls & CAN_ERR_RESTARTED) != 0) state_ = BusState::kErrorActive;
  if ((cls & CAN_ERR_CNT) != 0 || error_frame.data[6] != 0 || error_frame.data[7] != 0) {
    tx_error_count_ = error_frame.data[6];
    rx_error_count_ = error_frame.data[7];
  }
}

}  // namespace ff::hal::socketcan
