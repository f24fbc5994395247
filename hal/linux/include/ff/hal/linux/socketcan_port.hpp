#pragma once
// The SocketCAN port: a Linux CAN_RAW socket bound to one interface (can0, vcan0, ...).
//
// - Non-blocking throughout: send() uses MSG_DONTWAIT; a full queue (ENOBUFS or EAGAIN) is counted
//   in counters().tx_would_block and returned as kBusError, and the caller retries later.
// - Receive filters (CAN_RAW_FILTER) for the identifiers the process serves; none: receive all.
// - Error frames (CAN_RAW_ERR_FILTER: TX_TIMEOUT, LOSTARB, CRTL, PROT, TRX, ACK, BUSOFF, BUSERROR,
//   RESTARTED) are consumed by receive() and turned into state() and counters(), never returned.
//   CRTL data[1]: RX/TX_WARNING -> kErrorWarning, RX/TX_PASSIVE -> kErrorPassive, ACTIVE ->
//   kErrorActive, RX_OVERFLOW -> rx_overflows; BUSOFF -> kBusOff (bus_off counts transitions);
//   RESTARTED -> kErrorActive; LOSTARB -> lost_arbitration; TX_TIMEOUT -> tx_timeouts.
//   Frames the kernel dropped for a full socket receive queue (SO_RXQ_OVFL) add to rx_overflows.
// - Receive time stamps from SO_TIMESTAMPNS (the kernel's arrival time of the frame, on
//   CLOCK_REALTIME). By default CanFrame::stamp_ns holds that value as is (ns since the epoch,
//   what candump prints). StampClock::kMonotonic converts it to CLOCK_MONOTONIC with the
//   realtime-monotonic offset read at receive time (matches hal::Clock, subject to clock steps in
//   between); kMonotonicAtRead stamps with CLOCK_MONOTONIC when the frame was read. The last
//   frame's three times are available from last_rx_times(). Without a kernel stamp the read time
//   is used (on CLOCK_REALTIME for kKernelRealtime).
// - CAN FD (CAN_RAW_FD_FRAMES) when asked for; it needs an interface MTU of 72 (CANFD_MTU).
// - Under a system-call translator that refuses CAN_RAW options with ENOPROTOOPT (qemu-user 7.2;
//   a kernel with CAN never does), open() does without them: the receive filter in user space,
//   the kernel's defaults for loopback and own messages (other values fail), no error frames,
//   stamps at read time; without() names what it did without ("" on a real kernel).
//
// Not thread-safe; one port per thread (several ports may share an interface).
#include <cstdint>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "ff/hal/can_port.hpp"

namespace ff::hal::socketcan {

enum class StampClock : std::uint8_t { kKernelRealtime, kMonotonic, kMonotonicAtRead };

struct SocketCanOptions {
  std::vector<CanFilter> filters;  // empty: receive everything
  bool fd = false;                 // enable CAN FD frames (fails if the interface MTU is 16)
  bool receive_own = false;        // CAN_RAW_RECV_OWN_MSGS
  bool loopback = true;            // CAN_RAW_LOOPBACK (other sockets on this host see our frames)
  bool error_frames = true;        // CAN_RAW_ERR_FILTER with the classes above
  int sndbuf_bytes = 0;            // SO_SNDBUF if > 0 (a small buffer reaches ENOBUFS/EAGAIN sooner)
  int rcvbuf_bytes = 0;            // SO_RCVBUF if > 0
  StampClock stamp_clock = StampClock::kKernelRealtime;
};

struct RxTimes {
  std::uint64_t kernel_realtime_ns = 0;  // SO_TIMESTAMPNS (0: none came with the frame)
  std::uint64_t read_realtime_ns = 0;    // CLOCK_REALTIME when recvmsg returned
  std::uint64_t read_monotonic_ns = 0;   // CLOCK_MONOTONIC when recvmsg returned
};

class SocketCanPort final : public CanPort {
 public:
  // The error-frame classes enabled (CAN_ERR_* of linux/can/error.h).
  static constexpr std::uint32_t kErrorMask = 0x1u | 0x2u | 0x4u | 0x8u | 0x10u | 0x20u | 0x40u | 0x80u | 0x100u;

  SocketCanPort() = default;
  ~SocketCanPort();
  SocketCanPort(const SocketCanPort&) = delete;
  SocketCanPort& operator=(const SocketCanPort&) = delete;
  SocketCanPort(SocketCanPort&& other) noexcept;
  SocketCanPort& operator=(SocketCanPort&& other) noexcept;

  // Opens a CAN_RAW socket on `ifname`. False with error() set on failure, e.g.
  // "this kernel has no CAN support (socket(PF_CAN) failed: Address family not supported by
  // protocol)" or "no network interface 'vcan0' (...); create it with ...". Reopening closes first.
  bool open(std::string_view ifname, std::span<const CanFilter> filters = {}, bool fd = false);
  bool open(std::string_view ifname, const SocketCanOptions& options);
  // Takes over an already connected datagram socket carrying struct can_frame / canfd_frame
  // records (a socket created by a privileged helper, or a socketpair in tests). No CAN socket
  // options are set; the port makes it non-blocking and asks for SO_TIMESTAMPNS (best effort).
  bool adopt(int socket_fd, std::string_view name, bool fd_frames = false, StampClock clock = StampClock::kKernelRealtime);
  void close();

  [[nodiscard]] bool is_open() const { return fd_ >= 0; }
  [[nodiscard]] const std::string& error() const { return error_; }
  [[nodiscard]] const std::string& interface_name() const { return ifname_; }
  [[nodiscard]] int fd() const { return fd_; }
  [[nodiscard]] bool fd_enabled() const { return fd_frames_; }
  [[nodiscard]] int mtu() const { return mtu_; }  // of the interface at open(); 0 if unknown
  // Waits until a frame (or an error frame) can be read, up to timeout_ms (-1: forever). False on
  // timeout, error, or a closed port.
  bool wait_readable(int timeout_ms);

  Status send(const CanFrame& frame) override;
  bool receive(CanFrame& out) override;
  // As receive(), and reports the frame's time stamps.
  bool receive(CanFrame& out, RxTimes& times);
  [[nodiscard]] BusState state() const override { return state_; }
  [[nodiscard]] const CanCounters& counters() const override { return counters_; }

  // Beyond CanCounters: sends that failed for another reason than a full queue (ENETDOWN, ...),
  // and the errno of the last failure of send() or receive().
  [[nodiscard]] std::uint64_t tx_errors() const { return tx_errors_; }
  [[nodiscard]] int last_errno() const { return last_errno_; }
  // The controller's error counters from the last error frame that carried them (data[6], [7]).
  [[nodiscard]] std::uint8_t tx_error_count() const { return tx_error_count_; }
  [[nodiscard]] std::uint8_t rx_error_count() const { return rx_error_count_; }
  [[nodiscard]] const RxTimes& last_rx_times() const { return last_times_; }
  // What open() had to do without (see above); empty when every option was set.
  [[nodiscard]] const std::string& without() const { return without_; }

  // Applies an error frame (can_id with CanFrame::kErrorFlag, 8 data bytes) to state and counters.
  // receive() calls it; public so that the decoding can be tested without a CAN bus.
  void apply_error_frame(const CanFrame& error_frame);

 private:
  bool fail(std::string message);
  void reset_state();
  void note_without(const char* what);
  // open()'s steps; each fails (closing the socket, with error()) or returns true.
  bool create_socket();
  bool find_interface(int& ifindex);  // ifname_'s index and MTU; it must be up
  bool set_can_raw_options(const SocketCanOptions& options);
  bool set_socket_options(const SocketCanOptions& options);
  bool bind_interface(int ifindex);
  [[nodiscard]] bool passes_user_filter(std::uint32_t can_id) const;

  int fd_ = -1;
  bool fd_frames_ = false;
  int mtu_ = 0;
  StampClock stamp_clock_ = StampClock::kKernelRealtime;
  std::string ifname_;
  std::string error_;
  BusState state_ = BusState::kErrorActive;
  CanCounters counters_{};
  std::uint64_t tx_errors_ = 0;
  int last_errno_ = 0;
  std::uint32_t kernel_drops_ = 0;  // last SO_RXQ_OVFL value
  std::uint8_t tx_error_count_ = 0;
  std::uint8_t rx_error_count_ = 0;
  RxTimes last_times_{};
  std::vector<CanFilter> user_filters_;  // the receive filter, when the kernel's was refused
  std::string without_;
};

}  // namespace ff::hal::socketcan
