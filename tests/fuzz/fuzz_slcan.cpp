// The slcan (Lawicel ASCII) codec of hal/slcan: the input, a byte at a time, through
// slcan::Decoder, then "\rt1232AABB\r"; and CAN frames made of the same bytes through encode().
// The harness keeps its own model of the header's line discipline (where a line ends, BEL, "\r\n",
// the overlong-line skip) and its own check of a frame line, and holds the decoder to it.
// Properties, at every byte:
//   - the result is the one the header prescribes for that byte and the line it ends: kNone inside
//     a line, kAck for an empty line, kNack for BEL, kCommand for a printable line that starts with
//     a letter that is no frame letter, kFrame exactly for a well-formed frame line, kError with an
//     error() the line really has (a line with several faults may report any of them), kTooLong
//     exactly at the character after kMaxInputLine of them, then nothing until '\r';
//   - errors() never decreases and goes up by one exactly for kError and for a BEL that cuts a
//     partial line (kNack, error() kTruncated, as the header says); error() changes only then;
//   - line() is NUL-terminated within kMaxInputLine + 1 characters, holds the last complete line
//     (the overlong line's beginning after kTooLong, "" after BEL), and stays so while the next
//     line arrives;
//   - a kFrame is representable (standard id <= 0x7FF unless extended, extended <= 0x1FFFFFFF,
//     classic len <= 8, FD len one of the FD lengths, no error flag, stamp_ns 0, no data on a
//     remote frame), its kind is the one its letter names, encode() writes it as the line it came
//     from (upper case, without a time stamp), and that line decodes to the same frame again;
//   - after any input, "\rt1232AABB\r" gives kNone up to its last '\r' and then exactly that frame;
//     after reset() in whatever state the input left, "t1232AABB\r" alone does, and the error
//     count, error() and line() start again from zero;
//   - encode() of an arbitrary frame writes exactly what it returns: the whole line if the frame
//     is representable and `size` has room for it, nothing otherwise; never past `size` (a canary
//     after it), never a NUL, one '\r' at the end; the line decodes to the frame as slcan carries
//     it (ESI, stray flags and a remote frame's data dropped), with or without a Z1 time stamp.
#include <array>
#include <cstring>
#include <string>
#include <string_view>

#include "ff/hal/slcan/slcan.hpp"
#include "fuzz_common.hpp"

namespace sl = ff::hal::slcan;
using ff::fuzz::describe_frame;
using ff::hal::CanFrame;
using sl::Error;
using sl::LineKind;

namespace {

constexpr char kBel = '\x07';
// The CAN FD lengths (ISO 11898-1), written out here rather than taken from the codec.
constexpr std::array<std::uint8_t, 16> kFdLengths{0, 1, 2, 3, 4, 5, 6, 7, 8, 12, 16, 20, 24, 32, 48, 64};

std::string show(std::string_view s) {
  std::string q = "'";
  for (const char c : s.substr(0, 300)) {
    if (c >= 0x20 && c < 0x7F) {
      q += c;
    } else {
      char b[8];
      std::snprintf(b, sizeof(b), "\\x%02X", static_cast<unsigned char>(c));
      q += b;
    }
  }
  return q + "'";
}

int hex_digit(char c) {
  if (c >= '0' && c <= '9') return c - '0';
  if (c >= 'a' && c <= 'f') return c - 'a' + 10;
  if (c >= 'A' && c <= 'F') return c - 'A' + 10;
  return -1;
}

char upper(char c) { return c >= 'a' && c <= 'z' ? static_cast<char>(c - 'a' + 'A') : c; }

bool fd_length(std::size_t len) {
  for (const std::uint8_t l : kFdLengths)
    if (l == len) return true;
  return false;
}

bool is_frame_letter(char c) { return std::string_view("tTrRdDbB").find(c) != std::string_view::npos; }
bool is_letter(char c) { return (c >= 'A' && c <= 'Z') || (c >= 'a' && c <= 'z'); }

unsigned bit(Error e) { return 1U << static_cast<unsigned>(e); }

std::string errors_text(unsigned set) {
  std::string s;
  for (unsigned e = 1; e < 8; ++e)
    if ((set & (1U << e)) != 0) s += std::string(s.empty() ? "" : ", ") + sl::to_string(static_cast<Error>(e));
  return s.empty() ? "none" : s;
}

// Every fault of the frame line s (first character a frame letter, no '\r'), as the header lists
// them; 0 for a well-formed line.
unsigned frame_line_faults(std::string_view s) {
  const char kind = s[0];
  const bool extended = kind >= 'A' && kind <= 'Z';
  const bool remote = kind == 'r' || kind == 'R';
  const bool fd = !remote && kind != 't' && kind != 'T';
  const std::size_t id_digits = extended ? 8 : 3;
  unsigned faults = 0;
  for (std::size_t i = 1; i < s.size(); ++i)
    if (hex_digit(s[i]) < 0) faults |= bit(Error::kBadCharacter);
  if (s.size() < 1 + id_digits + 1) faults |= bit(Error::kTruncated);  // id or length digit missing
  if (s.size() >= 1 + id_digits) {
    std::uint64_t id = 0;
    bool hex = true;
    for (std::size_t i = 1; i <= id_digits; ++i) {
      const int v = hex_digit(s[i]);
      hex = hex && v >= 0;
      id = id * 16 + static_cast<std::uint64_t>(v < 0 ? 0 : v);
    }
    if (hex && id > (extended ? 0x1FFFFFFFu : 0x7FFu)) faults |= bit(Error::kBadIdentifier);
  }
  if (s.size() >= 1 + id_digits + 1) {
    const int code = hex_digit(s[1 + id_digits]);
    if (code >= 0) {
      if (!fd && code > 8) {
        faults |= bit(Error::kBadLength);
      } else {
        const std::size_t len = fd ? kFdLengths[static_cast<std::size_t>(code)] : static_cast<std::size_t>(code);
        const std::size_t digits = remote ? 0 : 2 * len;
        const std::size_t rest = s.size() - (1 + id_digits + 1);
        if (rest < digits) faults |= bit(Error::kTruncated);
        else if (rest != digits && rest != digits + 4) faults |= bit(Error::kBadLength);
      }
    }
  }
  return faults;
}

bool same_frame(const CanFrame& a, const CanFrame& b) {
  return a.id == b.id && a.len == b.len && a.flags == b.flags && a.data == b.data && a.stamp_ns == b.stamp_ns;
}

// `line` (with its '\r') through a fresh decoder, a byte at a time: kNone up to the '\r', then
// kFrame. `context()` says what the line is (only built when a property fails).
template <class Context>
CanFrame decode_alone(std::string_view line, const Context& context) {
  sl::Decoder d;
  CanFrame f;
  for (std::size_t i = 0; i + 1 < line.size(); ++i)
    FF_PROPERTY(d.feed(line[i], f) == LineKind::kNone, context() + ": " + show(line));
  const LineKind k = d.feed(line.back(), f);
  FF_PROPERTY(k == LineKind::kFrame && d.errors() == 0,
              context() + ": " + show(line) + " gave " + sl::to_string(k) + " " + sl::to_string(d.error()));
  return f;
}

// A frame the decoder returned for `line` (its text, without '\r').
void check_frame(const CanFrame& f, std::string_view line) {
  const auto what = [&] { return describe_frame(f) + " from " + show(line); };
  const char kind = line[0];
  const bool extended = kind >= 'A' && kind <= 'Z';
  const bool remote = kind == 'r' || kind == 'R';
  const bool fd = !remote && kind != 't' && kind != 'T';
  const bool brs = kind == 'b' || kind == 'B';

  FF_PROPERTY(((f.id & CanFrame::kExtendedFlag) != 0) == extended, what());
  FF_PROPERTY(((f.id & CanFrame::kRemoteFlag) != 0) == remote, what());
  FF_PROPERTY(!f.is_error(), what());
  if (extended) FF_PROPERTY((f.id & ~(CanFrame::kExtendedFlag | CanFrame::kRemoteFlag)) <= CanFrame::kExtendedMask, what());
  else FF_PROPERTY((f.id & ~CanFrame::kRemoteFlag) <= CanFrame::kStandardMask, what());
  FF_PROPERTY(f.flags == (fd ? CanFrame::kFdFlag | (brs ? CanFrame::kBrsFlag : 0) : 0), what());
  FF_PROPERTY(fd ? fd_length(f.len) : f.len <= 8, what());
  FF_PROPERTY(f.stamp_ns == 0, what());
  for (std::size_t i = remote ? 0 : f.len; i < f.data.size(); ++i) FF_PROPERTY(f.data[i] == 0, what());

  std::array<char, sl::kMaxLine + 1> buf{};
  const std::size_t n = sl::encode(f, buf.data(), sl::kMaxLine);
  FF_PROPERTY(n > 0 && n <= sl::kMaxLine && buf[n - 1] == '\r', what() + " encodes to " + std::to_string(n));
  const std::string_view encoded(buf.data(), n - 1);
  // The line is the canonical one (up to the case of the hex digits), or that and a time stamp.
  FF_PROPERTY(line.size() == encoded.size() || line.size() == encoded.size() + 4,
              what() + " encodes to " + show(encoded));
  FF_PROPERTY(line[0] == encoded[0], what() + " encodes to " + show(encoded));
  for (std::size_t i = 1; i < encoded.size(); ++i)
    FF_PROPERTY(upper(line[i]) == encoded[i], what() + " encodes to " + show(encoded));
  const CanFrame again = decode_alone(std::string_view(buf.data(), n), [&] { return "round trip of " + what(); });
  FF_PROPERTY(same_frame(again, f), what() + " came back as " + describe_frame(again));
}

// The decoder and the header's model of it, side by side.
class Checker {
 public:
  void feed(char c) {
    CanFrame out;
    out.id = 0xFFFFFFFFu;  // not a frame the decoder can give: a kFrame must have written `out`
    out.stamp_ns = 1;
    const std::uint64_t errors_before = d_.errors();
    const LineKind got = d_.feed(c, out);
    const auto what = [&] {
      return std::string("byte ") + show(std::string_view(&c, 1)) + " at " + std::to_string(fed_) + ": got " +
             sl::to_string(got) + " (" + sl::to_string(d_.error()) + "), partial line now " + show(partial_);
    };
    ++fed_;

    LineKind want = LineKind::kNone;
    unsigned allowed = 0;     // for kError: the faults the line has
    bool cut_line = false;    // a BEL that discards a partial line
    bool completed = false;   // line() changes to `line_`
    if (skipping_) {
      if (c == '\r') skipping_ = false;
    } else if (c == '\r') {
      completed = true;
      line_ = partial_;
      partial_.clear();
      if (line_.empty()) {
        want = LineKind::kAck;
      } else if (is_frame_letter(line_[0])) {
        allowed = frame_line_faults(line_);
        want = allowed == 0 ? LineKind::kFrame : LineKind::kError;
      } else {
        bool printable = is_letter(line_[0]);
        for (const char x : line_) printable = printable && x >= ' ' && x <= '~';
        want = printable ? LineKind::kCommand : LineKind::kError;
        allowed = bit(Error::kBadCharacter);
      }
    } else if (c == kBel) {
      want = LineKind::kNack;
      cut_line = !partial_.empty();
      completed = true;
      line_.clear();
      partial_.clear();
    } else if (c == '\n' && partial_.empty()) {
      // "\r\n": the '\n' where a line would start is ignored
    } else if (partial_.size() == sl::kMaxInputLine) {
      want = LineKind::kError;
      allowed = bit(Error::kTooLong);
      completed = true;
      line_ = partial_;
      partial_.clear();
      skipping_ = true;
    } else {
      partial_.push_back(c);
    }

    FF_PROPERTY(got == want, what() + ", expected " + sl::to_string(want) + " for line " + show(line_) +
                                 (allowed != 0 ? " with " + errors_text(allowed) : std::string()));
    const bool counted = got == LineKind::kError || cut_line;
    FF_PROPERTY(d_.errors() == errors_before + (counted ? 1 : 0),
                what() + ": errors() " + std::to_string(errors_before) + " -> " + std::to_string(d_.errors()));
    if (got == LineKind::kError) {
      FF_PROPERTY((allowed & bit(d_.error())) != 0, what() + ", the line " + show(line_) + " has " + errors_text(allowed));
      error_ = d_.error();
    } else if (cut_line) {
      error_ = Error::kTruncated;
    }
    FF_PROPERTY(d_.error() == error_, what() + ": error() should still be " + sl::to_string(error_));

    // line(): NUL-terminated inside its buffer, the last complete line, unchanged in between.
    const char* l = d_.line();
    FF_PROPERTY(l != nullptr && strnlen(l, sl::kMaxInputLine + 1) <= sl::kMaxInputLine, what());
    FF_PROPERTY(line_.size() <= sl::kMaxInputLine && std::memcmp(l, line_.data(), line_.size()) == 0 &&
                    l[line_.size()] == '\0',
                what() + ": line() is " + show(l) + ", expected " + show(line_) + (completed ? "" : " (unchanged)"));

    if (got == LineKind::kFrame) {
      check_frame(out, line_);
      last_frame_ = out;
    }
    last_ = got;
  }

  // reset(): the decoder forgets the partial line (or the skipped overlong one), the last line,
  // error() and errors(); so does the model.
  void reset() {
    d_.reset();
    FF_PROPERTY(d_.errors() == 0 && d_.error() == Error::kNone && d_.line() != nullptr && d_.line()[0] == '\0',
                "after reset(): errors() " + std::to_string(d_.errors()) + ", error() " + sl::to_string(d_.error()));
    partial_.clear();
    line_.clear();
    skipping_ = false;
    error_ = Error::kNone;
  }

  [[nodiscard]] LineKind last() const { return last_; }
  [[nodiscard]] const CanFrame& last_frame() const { return last_frame_; }

 private:
  sl::Decoder d_;
  std::string partial_;  // the line being received, as the model sees it
  std::string line_;     // what line() must hold
  bool skipping_ = false;
  Error error_ = Error::kNone;
  LineKind last_ = LineKind::kNone;
  CanFrame last_frame_{};
  std::size_t fed_ = 0;
};

// An arbitrary frame for encode(): a control byte (bit 0 extended, 1 remote, 2 BRS, 3 FD, 4 ESI,
// 6 the identifier word and a flags byte taken as they are, error flag and stray bits included;
// 7 the length byte as it is, up to 255), the identifier word, the length byte, then the data.
struct EncodeCase {
  CanFrame frame;
  std::uint8_t size_byte = 0;
};

EncodeCase read_encode_case(ff::fuzz::Bytes& in) {
  EncodeCase c;
  CanFrame& f = c.frame;
  const std::uint8_t ctl = in.u8();
  const std::uint32_t id = in.u32();
  const bool raw = (ctl & 0x40u) != 0;
  const bool extended = (ctl & 0x01u) != 0;
  f.id = raw ? id : id & (extended ? CanFrame::kExtendedMask : CanFrame::kStandardMask);
  if (extended) f.id |= CanFrame::kExtendedFlag;
  if ((ctl & 0x02u) != 0) f.id |= CanFrame::kRemoteFlag;
  f.flags = static_cast<std::uint8_t>(((ctl & 0x04u) != 0 ? CanFrame::kBrsFlag : 0) |
                                      ((ctl & 0x08u) != 0 ? CanFrame::kFdFlag : 0) |
                                      ((ctl & 0x10u) != 0 ? CanFrame::kEsiFlag : 0));
  if (raw) f.flags = static_cast<std::uint8_t>(f.flags | in.u8());
  const std::uint8_t len = in.u8();
  f.len = (ctl & 0x80u) != 0 ? len : static_cast<std::uint8_t>(len % (f.is_fd() ? 65u : 9u));
  c.size_byte = in.u8();
  for (std::size_t i = 0; i < f.len && i < f.data.size(); ++i) f.data[i] = in.u8();
  return c;
}

void check_encode(const EncodeCase& c) {
  const CanFrame& f = c.frame;
  const bool extended = (f.id & CanFrame::kExtendedFlag) != 0;
  const bool remote = (f.id & CanFrame::kRemoteFlag) != 0;
  const std::uint32_t raw_id = f.id & CanFrame::kExtendedMask;
  const bool representable = !f.is_error() && (extended || raw_id <= CanFrame::kStandardMask) &&
                             (f.is_fd() ? !remote && fd_length(f.len) : f.len <= 8);
  const std::size_t needed = 1 + (extended ? 8 : 3) + 1 + (remote ? 0 : 2 * std::size_t{f.len}) + 1;
  // Sizes around the line's length (one short, exact, one or two over), or anything up to 127.
  const std::size_t size = (c.size_byte & 0x80u) != 0 ? needed - 1 + (c.size_byte & 3u) : c.size_byte;
  const std::size_t expect = representable && size >= needed ? needed : 0;

  constexpr char kCanary = '\x5A';
  std::array<char, 1024> buf;  // needed is at most 1 + 8 + 1 + 510 + 1
  buf.fill(kCanary);
  const std::size_t n = sl::encode(f, buf.data(), size);
  const auto what = [&] {
    return describe_frame(f) + " size " + std::to_string(size) + ": wrote " + std::to_string(n) + " " +
           show(std::string_view(buf.data(), n < buf.size() ? n : 0));
  };
  FF_PROPERTY(n == expect, what() + ", expected " + std::to_string(expect));
  FF_PROPERTY(n <= size, what());
  for (std::size_t i = n; i < buf.size(); ++i) FF_PROPERTY(buf[i] == kCanary, what() + ", touched byte " + std::to_string(i));
  for (std::size_t i = 0; i < n; ++i) FF_PROPERTY(buf[i] != '\0', what() + ", NUL at " + std::to_string(i));
  FF_PROPERTY(sl::encode(f, nullptr, size) == 0, what());
  if (n == 0) return;
  FF_PROPERTY(n <= sl::kMaxLine && buf[n - 1] == '\r' && std::memchr(buf.data(), '\r', n - 1) == nullptr, what());

  CanFrame want;  // the frame as slcan carries it
  want.id = raw_id | (extended ? CanFrame::kExtendedFlag : 0) | (remote ? CanFrame::kRemoteFlag : 0);
  want.len = f.len;
  want.flags = static_cast<std::uint8_t>(f.is_fd() ? CanFrame::kFdFlag | (f.flags & CanFrame::kBrsFlag) : 0);
  if (!remote) std::memcpy(want.data.data(), f.data.data(), f.len);
  const std::string line(buf.data(), n);
  const CanFrame back = decode_alone(line, what);
  FF_PROPERTY(same_frame(back, want), what() + " decodes to " + describe_frame(back) + ", expected " + describe_frame(want));
  // With a Lawicel Z1 time stamp after it: the same frame.
  const CanFrame stamped = decode_alone(line.substr(0, n - 1) + "fA09\r", [&] { return what() + " with a time stamp"; });
  FF_PROPERTY(same_frame(stamped, want), what() + " with a time stamp decodes to " + describe_frame(stamped));
}

void check_fd_codes(std::uint8_t len) {
  const int code = sl::fd_len_to_dlc(len);
  int want = -1;
  for (std::size_t k = 0; k < kFdLengths.size(); ++k)
    if (kFdLengths[k] == len) want = static_cast<int>(k);
  FF_PROPERTY(code == want, "fd_len_to_dlc(" + std::to_string(len) + ") = " + std::to_string(code));
  if (len < kFdLengths.size()) FF_PROPERTY(sl::fd_dlc_to_len(len) == kFdLengths[len], std::to_string(len));
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  // The decoder: the input, then a clean frame line after a '\r'.
  Checker checker;
  for (std::size_t i = 0; i < size; ++i) checker.feed(static_cast<char>(data[i]));
  CanFrame want;
  want.id = 0x123;
  want.len = 2;
  want.data[0] = 0xAA;
  want.data[1] = 0xBB;
  // A copy of the decoder in the state the input left it in, reset: the next line is read afresh,
  // without a '\r' before it.
  Checker after_reset = checker;
  after_reset.reset();
  for (const char c : std::string_view("t1232AABB\r")) after_reset.feed(c);
  FF_PROPERTY(after_reset.last() == LineKind::kFrame && same_frame(after_reset.last_frame(), want),
              std::string("after reset(), the line gave ") + sl::to_string(after_reset.last()));
  constexpr std::string_view kResync = "\rt1232AABB\r";
  for (std::size_t i = 0; i < kResync.size(); ++i) {
    checker.feed(kResync[i]);
    if (i > 0 && i + 1 < kResync.size())
      FF_PROPERTY(checker.last() == LineKind::kNone, "resync line, character " + std::to_string(i));
  }
  FF_PROPERTY(checker.last() == LineKind::kFrame && same_frame(checker.last_frame(), want),
              std::string("after the input, the resync line gave ") + sl::to_string(checker.last()) + " " +
                  describe_frame(checker.last_frame()));

  // The encoder: frames made of the same bytes.
  ff::fuzz::Bytes in(data, size);
  while (!in.empty()) {
    const EncodeCase c = read_encode_case(in);
    check_encode(c);
    check_fd_codes(c.frame.len);
  }
  return 0;
}
