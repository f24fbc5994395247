#include "ff/hal/slcan/slcan.hpp"

namespace ff::hal::slcan {
namespace {

constexpr char kBel = '\x07';
constexpr std::array<char, 16> kHex{'0', '1', '2', '3', '4', '5', '6', '7', '8', '9', 'A', 'B', 'C', 'D', 'E', 'F'};
constexpr std::array<std::uint8_t, 16> kFdLengths{0, 1, 2, 3, 4, 5, 6, 7, 8, 12, 16, 20, 24, 32, 48, 64};
constexpr std::size_t kStandardIdDigits = 3;
constexpr std::size_t kExtendedIdDigits = 8;
constexpr std::size_t kStampDigits = 4;
constexpr std::uint8_t kClassicMaxLen = 8;

int hex_value(char c) {
  if (c >= '0' && c <= '9') return c - '0';
  if (c >= 'A' && c <= 'F') return c - 'A' + 10;
  if (c >= 'a' && c <= 'f') return c - 'a' + 10;
  return -1;
}

bool is_frame_letter(char c) {
  switch (c) {
    case 't': case 'T': case 'r': case 'R': case 'd': case 'D': case 'b': case 'B':
      return true;
    default:
      return false;
  }
}

bool is_letter(char c) { return (c >= 'A' && c <= 'Z') || (c >= 'a' && c <= 'z'); }
bool is_upper(char c) { return c >= 'A' && c <= 'Z'; }
bool is_printable(char c) { return c >= ' ' && c <= '~'; }

// Decodes the frame line s[0..n) (no '\r'); s[0] is one of t T r R d D b B.
Error decode_frame(const char* s, std::size_t n, CanFrame& f) {
  f = CanFrame{};
  const char kind = s[0];
  const bool extended = is_upper(kind);
  const bool remote = kind == 'r' || kind == 'R';
  const bool fd = kind == 'd' || kind == 'D' || kind == 'b' || kind == 'B';
  const bool brs = kind == 'b' || kind == 'B';
  const std::size_t id_digits = extended ? kExtendedIdDigits : kStandardIdDigits;

  std::size_t i = 1;
  std::uint32_t id = 0;
  for (std::size_t k = 0; k < id_digits; ++k, ++i) {
    if (i >= n) return Error::kTruncated;
    const int v = hex_value(s[i]);
    if (v < 0) return Error::kBadCharacter;
    id = id << 4U | static_cast<std::uint32_t>(v);
  }
  if (id > (extended ? CanFrame::kExtendedMask : CanFrame::kStandardMask)) return Error::kBadIdentifier;

  if (i >= n) return Error::kTruncated;
  const int code = hex_value(s[i]);
  if (code < 0) return Error::kBadCharacter;
  ++i;
  if (!fd && code > kClassicMaxLen) return Error::kBadLength;
  const std::uint8_t len = fd ? kFdLengths[static_cast<std::size_t>(code)] : static_cast<std::uint8_t>(code);

  for (std::size_t k = i; k < n; ++k)
    if (hex_value(s[k]) < 0) return Error::kBadCharacter;
  const std::size_t rest = n - i;
  const std::size_t data_digits = remote ? 0 : 2U * len;
  if (rest < data_digits) return Error::kTruncated;
  if (rest != data_digits && rest != data_digits + kStampDigits) return Error::kBadLength;

  for (std::size_t b = 0; b < data_digits / 2; ++b, i += 2)
    f.data[b] = static_cast<std::uint8_t>(hex_value(s[i]) << 4 | hex_value(s[i + 1]));
  f.id = id | (extended ? CanFrame::kExtendedFlag : 0U) | (remote ? CanFrame::kRemoteFlag : 0U);
  f.len = len;
  f.flags = fd ? static_cast<std::uint8_t>(CanFrame::kFdFlag | (brs ? CanFrame::kBrsFlag : 0U)) : std::uint8_t{0};
  return Error::kNone;
}

}  // namespace

std::uint8_t fd_dlc_to_len(std::uint8_t dlc) { return dlc < kFdLengths.size() ? kFdLengths[dlc] : kFdLengths.back(); }

int fd_len_to_dlc(std::uint8_t len) {
  for (std::size_t code = 0; code < kFdLengths.size(); ++code)
    if (kFdLengths[code] == len) return static_cast<int>(code);
  return -1;
}

std::size_t encode(const CanFrame& f, char* out, std::size_t size) {
  if (out == nullptr || f.is_error()) return 0;
  const bool extended = (f.id & CanFrame::kExtendedFlag) != 0;
  const bool remote = (f.id & CanFrame::kRemoteFlag) != 0;
  const std::uint32_t id = f.id & CanFrame::kExtendedMask;
  if (!extended && id > CanFrame::kStandardMask) return 0;

  char kind = 't';
  std::uint8_t code = 0;
  if (f.is_fd()) {
    const int dlc = fd_len_to_dlc(f.len);
    if (remote || dlc < 0) return 0;  // CAN FD has no remote frames
    code = static_cast<std::uint8_t>(dlc);
    kind = (f.flags & CanFrame::kBrsFlag) != 0 ? 'b' : 'd';
  } else {
    if (f.len > kClassicMaxLen) return 0;
    code = f.len;
    kind = remote ? 'r' : 't';
  }
  if (extended) kind = static_cast<char>(kind - 'a' + 'A');

  const std::size_t id_digits = extended ? kExtendedIdDigits : kStandardIdDigits;
  const std::size_t data_bytes = remote ? 0 : f.len;
  const std::size_t total = 1 + id_digits + 1 + 2 * data_bytes + 1;
  if (size < total) return 0;

  std::size_t i = 0;
  out[i++] = kind;
  for (std::size_t k = id_digits; k > 0; --k) out[i++] = kHex[(id >> (4U * (k - 1))) & 0xFU];
  out[i++] = kHex[code];
  for (std::size_t b = 0; b < data_bytes; ++b) {
    out[i++] = kHex[f.data[b] >> 4U];
    out[i++] = kHex[f.data[b] & 0xFU];
  }
  out[i++] = '\r';
  return i;
}

const char* to_string(Error e) {
  switch (e) {
    case Error::kNone: return "none";
    case Error::kTooLong: return "line too long";
    case Error::kBadCharacter: return "bad character";
    case Error::kBadLength: return "bad length";
    case Error::kBadIdentifier: return "bad identifier";
    case Error::kTruncated: return "truncated line";
  }
  return "unknown error";
}

const char* to_string(LineKind k) {
  switch (k) {
    case LineKind::kNone: return "none";
    case LineKind::kFrame: return "frame";
    case LineKind::kAck: return "ack";
    case LineKind::kNack: return "nack";
    case LineKind::kCommand: return "command";
    case LineKind::kError: return "error";
  }
  return "unknown";
}

void Decoder::reset() {
  buffers_[0][0] = '\0';
  buffers_[1][0] = '\0';
  current_ = 0;
  last_ = 1;
  length_ = 0;
  skipping_ = false;
  error_ = Error::kNone;
  errors_ = 0;
}

LineKind Decoder::fail(Error e) {
  ++errors_;
  error_ = e;
  return LineKind::kError;
}

LineKind Decoder::feed(char c, CanFrame& out) {
  if (skipping_) {
    if (c == '\r') skipping_ = false;
    return LineKind::kNone;
  }
  if (c == '\r') return finish_line(out);
  if (c == kBel) {
    if (length_ != 0) {  // a line cut short by an error answer
      ++errors_;
      error_ = Error::kTruncated;
    }
    length_ = 0;
    buffers_[current_][0] = '\0';
    last_ = current_;
    current_ ^= 1U;
    return LineKind::kNack;
  }
  if (c == '\n' && length_ == 0) return LineKind::kNone;
  if (length_ == kMaxInputLine) {
    buffers_[current_][length_] = '\0';
    last_ = current_;
    current_ ^= 1U;
    length_ = 0;
    skipping_ = true;
    return fail(Error::kTooLong);
  }
  buffers_[current_][length_++] = c;
  return LineKind::kNone;
}

LineKind Decoder::finish_line(CanFrame& out) {
  const std::size_t n = length_;
  const char* s = buffers_[current_].data();
  buffers_[current_][n] = '\0';
  last_ = current_;
  current_ ^= 1U;
  length_ = 0;
  if (n == 0) return LineKind::kAck;
  if (is_frame_letter(s[0])) {
    CanFrame f;
    const Error e = decode_frame(s, n, f);
    if (e != Error::kNone) return fail(e);
    out = f;
    return LineKind::kFrame;
  }
  if (!is_letter(s[0])) return fail(Error::kBadCharacter);
  for (std::size_t i = 1; i < n; ++i)
    if (!is_printable(s[i])) return fail(Error::kBadCharacter);
  return LineKind::kCommand;
}

}  // namespace ff::hal::slcan
