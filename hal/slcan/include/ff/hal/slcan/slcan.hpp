#pragma once
// The serial-line CAN protocol (slcan, the Lawicel ASCII protocol of CANUSB/CAN232 adapters and of
// Linux's slcan line discipline): one frame per line, ended by '\r'.
//
//   t1238DEADBEEF00112233     standard data frame: 3 id digits, length digit 0..8, 2 digits a byte
//   T123456788DEADBEEF...     extended (29-bit) data frame: 8 id digits
//   r1238 / R123456788        remote frames: the length digit is the requested DLC, no data
//   d123F<128 digits>         CAN FD without bit-rate switch (standard id; D: extended); the length
//   b123F<128 digits>         digit is the FD DLC code 0..F (9..F = 12,16,20,24,32,48,64 bytes);
//                             b/B: with bit-rate switch
//   t12320011ABCD             a trailing 4-digit time stamp (Lawicel Z1 mode) is accepted, ignored
//   "\r" / BEL (0x07)         an adapter's OK / error answer to a command
//   S8, O, C, V, N, Z1, ...   commands (to an adapter) and their answers (V1013, z, ...)
//
// Shared by the host port (hal/linux/slcan_port) and the bare-metal firmware's UART side: no heap,
// no exceptions, no RTTI, no recursion, every loop bounded by a line's length.
#include <array>
#include <cstddef>
#include <cstdint>

#include "ff/hal/can_port.hpp"

namespace ff::hal::slcan {

// Longest line: 'T'/'B'/'D' + 8 id digits + 1 length digit + 64*2 data digits + '\r'.
inline constexpr std::size_t kMaxLine = 1 + 8 + 1 + 128 + 1;
// Longest line the decoder accepts, without its '\r': kMaxLine's content plus a 4-digit time stamp.
inline constexpr std::size_t kMaxInputLine = kMaxLine - 1 + 4;

// CAN FD data length codes: the byte count of DLC code 0..15, and the code of a byte count (-1 if
// no DLC has exactly that many bytes, e.g. 9..11).
[[nodiscard]] std::uint8_t fd_dlc_to_len(std::uint8_t dlc);
[[nodiscard]] int fd_len_to_dlc(std::uint8_t len);

// The slcan line of `f` including its final '\r': t/T (data, 11/29-bit), r/R (remote), and for
// CAN FD d/D (no bit-rate switch) and b/B (with BRS), whose length digit is the FD DLC code 0..F.
// Returns the number of characters written, 0 if `f` cannot be represented (bad length for its
// kind, an error frame, an FD remote frame, a standard identifier above 0x7FF) or `size` is too
// small. Never writes a NUL. Hex digits are upper case. The FD error state indicator (kEsiFlag) has
// no slcan form and is not sent.
std::size_t encode(const CanFrame& f, char* out, std::size_t size);

enum class LineKind : std::uint8_t {
  kNone,     // no complete line yet
  kFrame,    // a frame line: `out` holds the frame
  kAck,      // an empty line ("\r"): an adapter's OK
  kNack,     // BEL (0x07): an adapter's error answer
  kCommand,  // another command line (S, O, C, V, N, Z, ...): its text is in line()
  kError,    // a malformed line: error() says what, the decoder has resynchronised
};

enum class Error : std::uint8_t { kNone, kTooLong, kBadCharacter, kBadLength, kBadIdentifier, kTruncated };

// "none", "line too long", "bad character", "bad length", "bad identifier", "truncated line".
[[nodiscard]] const char* to_string(Error e);
[[nodiscard]] const char* to_string(LineKind k);

// Incremental decoder: feed it every received byte; it never blocks and keeps no more than one line.
//
// - A line ends at '\r'. A '\n' where a line would start (after '\r', as some adapters send
//   "\r\n") is ignored; anywhere else it is a bad character of the line.
// - BEL is a complete answer of its own (kNack). A partial line before it is discarded and counted
//   as a malformed line (errors(), error() = kTruncated), but the result is kNack.
// - A line longer than kMaxInputLine is reported once, as kError kTooLong, at the character that
//   overflows; everything up to the next '\r' is then skipped (line() holds the line's beginning).
// - A line starting with t/T/r/R/d/D/b/B is a frame line: kFrame or kError. A line starting with
//   another letter is kCommand if it is printable ASCII, else kError kBadCharacter; a line
//   starting with anything else is kError kBadCharacter.
// - Frame lines: id digits missing, the length digit missing or fewer data digits than the length
//   says: kTruncated; a character that is not a hex digit: kBadCharacter; a standard id above 0x7FF
//   or an extended one above 0x1FFFFFFF: kBadIdentifier; a classic length digit above 8, more data
//   digits than the length says (other than a 4-digit time stamp), or data digits on a remote
//   frame: kBadLength.
// - The decoded frame's stamp_ns is 0 (the port stamps it).
class Decoder {
 public:
  LineKind feed(char c, CanFrame& out);
  [[nodiscard]] Error error() const { return error_; }         // of the last kError
  // The last complete line (or, after kTooLong, the overlong line's beginning), NUL-terminated,
  // without '\r'; "" before the first one and for BEL. Valid until the next line completes.
  [[nodiscard]] const char* line() const { return buffers_[last_].data(); }
  [[nodiscard]] std::uint64_t errors() const { return errors_; }  // malformed lines so far
  // Forgets the partial line, the last line and the error count.
  void reset();

 private:
  LineKind finish_line(CanFrame& out);
  LineKind fail(Error e);

  // Two buffers: the line being received and the last complete one (line()), swapped at each end
  // of a line, so that line() stays valid while the next line arrives.
  std::array<std::array<char, kMaxInputLine + 1>, 2> buffers_{};
  std::size_t current_ = 0;
  std::size_t last_ = 1;
  std::size_t length_ = 0;  // of the line being received
  bool skipping_ = false;   // after kTooLong, until the next '\r'
  Error error_ = Error::kNone;
  std::uint64_t errors_ = 0;
};

}  // namespace ff::hal::slcan
