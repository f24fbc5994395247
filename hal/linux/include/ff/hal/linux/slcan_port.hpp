#pragma once
// The slcan port: a CanPort over a serial line speaking slcan (hal/slcan: one ASCII frame a line,
// ended by '\r'). The other end is a USB-CAN adapter, the UART of the bare-metal image under qemu,
// or anything else that speaks the protocol.
//
// - open(spec): spec is PATH or PATH@BAUD. PATH is a character device (a tty or a pty's slave:
//   opened O_RDWR|O_NOCTTY|O_NONBLOCK, termios raw 8N1 without flow control, BAUD if given, else
//   115200; the rate is meaningless on a pty) or a Unix-domain stream socket (connected; qemu's
//   `-serial unix:PATH,server=on,wait=off`). A PATH that does not exist yet, or a socket nobody
//   listens on yet, is retried every 10 ms for options.connect_timeout_ms, since the peer may create
//   it a moment later; a missing parent directory fails at once. A '@' followed by a '/' is part of
//   the path, not a rate.
// - adapter_setup (a real adapter): on open, sends "C\r" (close the channel), "S<n>\r" (bit rate;
//   S8 = 1 Mbit/s) and "O\r" (open) and waits for each answer: '\r' is OK, BEL to S or O fails
//   open() with an error naming the command. BEL to C is accepted: Lawicel adapters answer BEL to C
//   when the channel is already closed, which it is after power-up. No answer in
//   options.answer_timeout_ms fails open().
// - send() never blocks: the frame's line goes into a bounded output buffer
//   (options.tx_buffer_bytes) and the port writes what the fd takes. A frame that does not fit is
//   refused (kBusError, counted in counters().tx_would_block); one that slcan cannot represent
//   (error frame, bad length) is refused and counted in tx_errors(). Buffered lines are written on
//   every later send(), receive(), flush() and wait_readable(). tx_frames counts frames buffered.
// - receive() reads what the fd has into the decoder (up to a bounded amount a call) and returns
//   the oldest decoded frame, stamped with CLOCK_MONOTONIC at the read. Decoded frames wait in a
//   queue of options.rx_queue_frames (beyond it: dropped, counted in rx_overflows). A malformed
//   line adds to line_errors() and to counters().error_frames, and last_line_error() describes
//   the last one ("bad identifier: 't8001'"). An adapter's BEL outside set-up counts in nacks()
//   (a refused transmission); its other answers ("\r", "z", "Z") are ignored.
// - A peer hang-up (end of file, ECONNRESET, EPIPE, EIO of a pty whose master closed) closes the fd:
//   closed() is then true, error() says what happened, state() is kBusOff (bus_off counts it), and
//   send() refuses; frames decoded before the hang-up can still be received.
//
// Not thread-safe; one port per thread.
#include <cstddef>
#include <cstdint>
#include <deque>
#include <string>
#include <vector>

#include "ff/hal/can_port.hpp"
#include "ff/hal/slcan/slcan.hpp"

namespace ff::hal::slcan {

struct SlcanOptions {
  bool adapter_setup = false;       // send C, S<bitrate_code>, O on open and check the answers
  char bitrate_code = '8';          // S0..S8: 10k, 20k, 50k, 100k, 125k, 250k, 500k, 800k, 1M bit/s
  int connect_timeout_ms = 2000;    // retry a missing path / a refused connection this long
  int answer_timeout_ms = 500;      // adapter_setup: wait this long for each answer
  std::size_t tx_buffer_bytes = 4096;
  std::size_t rx_queue_frames = 1024;
};

class SlcanPort final : public CanPort {
 public:
  enum class Link : std::uint8_t { kNone, kTerminal, kSocket };

  static constexpr unsigned kDefaultBaud = 115200;

  SlcanPort() = default;
  ~SlcanPort();
  SlcanPort(const SlcanPort&) = delete;
  SlcanPort& operator=(const SlcanPort&) = delete;

  // Opens the link named by `spec` (above). False with error() set on failure, e.g.
  // "slcan device '/dev/ttyACM0': No such file or directory (waited 2000 ms for it to appear)".
  // Reopening closes first.
  bool open(const std::string& spec);
  bool open(const std::string& spec, const SlcanOptions& options);
  // Takes over an already open, connected fd (a socketpair or a pty in tests, a fd a launcher
  // passed): made non-blocking, no termios change; adapter_setup applies. Closes it on failure.
  bool adopt(int fd, const std::string& name, const SlcanOptions& options = {});
  void close();

  [[nodiscard]] bool is_open() const { return fd_ >= 0; }
  [[nodiscard]] bool closed() const { return hung_up_; }  // the peer hung up (not a local close())
  [[nodiscard]] const std::string& error() const { return error_; }
  [[nodiscard]] const std::string& path() const { return path_; }
  [[nodiscard]] unsigned baud() const { return baud_; }
  [[nodiscard]] Link link() const { return link_; }
  [[nodiscard]] int fd() const { return fd_; }
  [[nodiscard]] int last_errno() const { return last_errno_; }

  // Waits until a decoded frame is queued, up to timeout_ms (-1: forever), reading the fd into the
  // decoder and writing buffered output meanwhile. True at once if a frame is queued; false on
  // timeout, on a hang-up (closed() then true) or on a closed port.
  bool wait_readable(int timeout_ms);
  // Writes what the fd takes of the buffered output; false if the port is not open (or just hung up).
  bool flush();
  [[nodiscard]] std::size_t tx_pending() const { return tx_end_ - tx_begin_; }

  Status send(const CanFrame& frame) override;
  bool receive(CanFrame& out) override;
  [[nodiscard]] BusState state() const override { return state_; }
  [[nodiscard]] const CanCounters& counters() const override { return counters_; }

  [[nodiscard]] std::uint64_t line_errors() const { return line_errors_; }
  [[nodiscard]] Error last_line_error_kind() const { return last_line_error_kind_; }
  [[nodiscard]] const std::string& last_line_error() const { return last_line_error_; }
  [[nodiscard]] std::uint64_t nacks() const { return nacks_; }
  [[nodiscard]] std::uint64_t tx_errors() const { return tx_errors_; }
  [[nodiscard]] std::size_t rx_queued() const { return rx_.size(); }

 private:
  bool fail(std::string message, int err);
  void reset_state(const SlcanOptions& options);
  // The open spec "PATH" or "PATH@BAUD" into path_ and baud_.
  bool parse_spec(const std::string& spec);
  bool open_terminal();
  // Connects to the Unix-domain socket at path_: true if connected; else false, with retry set if
  // nobody listens yet and time_left (the socket is closed), or after fail().
  bool connect_socket(bool time_left, bool& retry);
  bool adapter_setup();
  bool command(const char* text, bool bel_ok);
  bool write_raw(const char* data, std::size_t size);
  // Reads one chunk into the decoder: 1 bytes read, 0 nothing to read, -1 hang-up or error.
  int read_chunk();
  // Reads chunks until the fd has no more, up to a bounded amount; stops early once a frame is
  // queued if `until_frame`.
  void drain(bool until_frame);
  void handle(LineKind kind, const CanFrame& frame, std::uint64_t stamp_ns);
  void hang_up(std::string why, int err);

  int fd_ = -1;
  Link link_ = Link::kNone;
  bool hung_up_ = false;
  unsigned baud_ = kDefaultBaud;
  std::string path_;
  std::string error_;
  SlcanOptions options_{};
  Decoder decoder_{};
  std::deque<CanFrame> rx_;
  std::vector<char> tx_;
  std::size_t tx_begin_ = 0;
  std::size_t tx_end_ = 0;
  BusState state_ = BusState::kErrorActive;
  CanCounters counters_{};
  std::uint64_t line_errors_ = 0;
  Error last_line_error_kind_ = Error::kNone;
  std::string last_line_error_;
  std::uint64_t nacks_ = 0;
  std::uint64_t tx_errors_ = 0;
  int last_errno_ = 0;
  // adapter_setup: the first answer since the last command was sent.
  bool in_setup_ = false;
  bool answered_ = false;
  LineKind answer_ = LineKind::kNone;
  std::string answer_text_;
};

}  // namespace ff::hal::slcan
