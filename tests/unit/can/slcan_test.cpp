// The slcan codec (hal/slcan): exact lines of known frames of every kind, the FD length codes,
// frames it must refuse, random round trips, every decoder error with the resynchronisation after
// it, and byte-at-a-time streams of mixed lines.
#include <gtest/gtest.h>

#include <cstring>
#include <random>
#include <string>
#include <string_view>
#include <vector>

#include "ff/hal/slcan/slcan.hpp"

namespace ff::hal::slcan {
namespace {

CanFrame frame(std::uint32_t id, std::vector<std::uint8_t> data, std::uint8_t flags = 0) {
  CanFrame f;
  f.id = id;
  f.flags = flags;
  f.len = static_cast<std::uint8_t>(data.size());
  for (std::size_t i = 0; i < data.size(); ++i) f.data[i] = data[i];
  return f;
}

CanFrame remote(std::uint32_t id, std::uint8_t dlc) {
  CanFrame f;
  f.id = id | CanFrame::kRemoteFlag;
  f.len = dlc;
  return f;
}

std::vector<std::uint8_t> counting(std::size_t n, std::uint8_t first = 0) {
  std::vector<std::uint8_t> v(n);
  for (std::size_t i = 0; i < n; ++i) v[i] = static_cast<std::uint8_t>(first + i);
  return v;
}

std::string hex_of(const std::vector<std::uint8_t>& v) {
  static constexpr char kDigits[] = "0123456789ABCDEF";
  std::string s;
  for (const std::uint8_t b : v) {
    s.push_back(kDigits[b >> 4]);
    s.push_back(kDigits[b & 0xF]);
  }
  return s;
}

std::string encoded(const CanFrame& f) {
  std::array<char, kMaxLine + 8> buf{};
  buf.fill('#');
  const std::size_t n = encode(f, buf.data(), kMaxLine);
  EXPECT_LE(n, kMaxLine);
  for (std::size_t i = 0; i < n; ++i) EXPECT_NE(buf[i], '\0') << "NUL at " << i;
  EXPECT_EQ(buf[n], '#') << "wrote past its line";
  return std::string(buf.data(), n);
}

void expect_same(const CanFrame& a, const CanFrame& b) {
  EXPECT_EQ(a.id, b.id);
  EXPECT_EQ(a.len, b.len);
  EXPECT_EQ(a.flags, b.flags);
  const bool is_remote = (a.id & CanFrame::kRemoteFlag) != 0;
  if (!is_remote) {
    for (std::size_t i = 0; i < a.len; ++i) EXPECT_EQ(a.data[i], b.data[i]) << "byte " << i;
  }
}

struct Result {
  LineKind kind = LineKind::kNone;
  CanFrame frame{};
  Error error = Error::kNone;
  std::string line;
};

// Feeds `bytes` one at a time and collects every result that is not kNone.
std::vector<Result> feed_all(Decoder& d, std::string_view bytes) {
  std::vector<Result> out;
  for (const char c : bytes) {
    CanFrame f;
    const LineKind k = d.feed(c, f);
    if (k == LineKind::kNone) continue;
    Result r;
    r.kind = k;
    r.frame = f;
    r.error = k == LineKind::kError ? d.error() : Error::kNone;
    r.line = d.line();
    out.push_back(r);
  }
  return out;
}

// One line in, exactly one result out (the line ends with its terminator).
Result feed_line(Decoder& d, std::string_view bytes) {
  const std::vector<Result> r = feed_all(d, bytes);
  EXPECT_EQ(r.size(), 1u) << "for " << testing::PrintToString(std::string(bytes));
  return r.empty() ? Result{} : r.front();
}

// ---------------------------------------------------------------- encode: exact lines

TEST(SlcanEncode, ClassicDataFrames) {
  EXPECT_EQ(encoded(frame(0x123, {0x11, 0x22, 0x33})), "t1233112233\r");
  EXPECT_EQ(encoded(frame(0x080, {})), "t0800\r");
  EXPECT_EQ(encoded(frame(0x000, {0x05})), "t000105\r");
  EXPECT_EQ(encoded(frame(0x7FF, {0xDE, 0xAD, 0xBE, 0xEF, 0x00, 0x01, 0xab, 0xcd})), "t7FF8DEADBEEF0001ABCD\r");
  EXPECT_EQ(encoded(frame(0x12345678 | CanFrame::kExtendedFlag, {0xAB, 0xCD})), "T123456782ABCD\r");
  EXPECT_EQ(encoded(frame(0x00000001 | CanFrame::kExtendedFlag, {})), "T000000010\r");
  EXPECT_EQ(encoded(frame(0x1FFFFFFF | CanFrame::kExtendedFlag, counting(8, 0xF8))), "T1FFFFFFF8F8F9FAFBFCFDFEFF\r");
}

TEST(SlcanEncode, RemoteFrames) {
  EXPECT_EQ(encoded(remote(0x7FF, 8)), "r7FF8\r");
  EXPECT_EQ(encoded(remote(0x701, 0)), "r7010\r");
  EXPECT_EQ(encoded(remote(0x1FFFFFFF | CanFrame::kExtendedFlag, 0)), "R1FFFFFFF0\r");
  EXPECT_EQ(encoded(remote(0x00ABCDEF | CanFrame::kExtendedFlag, 4)), "R00ABCDEF4\r");
  CanFrame with_data = remote(0x123, 2);  // a remote frame's data bytes are not sent
  with_data.data[0] = 0xAA;
  EXPECT_EQ(encoded(with_data), "r1232\r");
}

TEST(SlcanEncode, FdFrames) {
  EXPECT_EQ(encoded(frame(0x123, {0x01, 0x02}, CanFrame::kFdFlag)), "d12320102\r");
  EXPECT_EQ(encoded(frame(0x123, {0x01, 0x02}, CanFrame::kFdFlag | CanFrame::kBrsFlag)), "b12320102\r");
  EXPECT_EQ(encoded(frame(0x00000123 | CanFrame::kExtendedFlag, {}, CanFrame::kFdFlag)), "D000001230\r");
  EXPECT_EQ(encoded(frame(0x10000000 | CanFrame::kExtendedFlag, {0xFF}, CanFrame::kFdFlag | CanFrame::kBrsFlag)),
            "B100000001FF\r");
  const std::vector<std::uint8_t> twelve = counting(12);
  EXPECT_EQ(encoded(frame(0x123, twelve, CanFrame::kFdFlag)), "d1239" + hex_of(twelve) + "\r");
  const std::vector<std::uint8_t> sixty_four = counting(64, 0xC0);
  const std::string longest = encoded(frame(0x1FFFFFFF | CanFrame::kExtendedFlag, sixty_four, CanFrame::kFdFlag | CanFrame::kBrsFlag));
  EXPECT_EQ(longest, "B1FFFFFFFF" + hex_of(sixty_four) + "\r");
  EXPECT_EQ(longest.size(), kMaxLine);
  // ESI has no slcan form: the frame goes without it.
  EXPECT_EQ(encoded(frame(0x123, {0x01}, CanFrame::kFdFlag | CanFrame::kEsiFlag)), "d123101\r");
  // Eight bytes or fewer: the length digit is the byte count, as for classic frames.
  EXPECT_EQ(encoded(frame(0x123, counting(8), CanFrame::kFdFlag)), "d1238" + hex_of(counting(8)) + "\r");
}

TEST(SlcanEncode, FdLengthCodes9ToF) {
  const std::uint8_t lengths[] = {12, 16, 20, 24, 32, 48, 64};
  const char codes[] = {'9', 'A', 'B', 'C', 'D', 'E', 'F'};
  for (std::size_t i = 0; i < 7; ++i) {
    SCOPED_TRACE(static_cast<int>(lengths[i]));
    EXPECT_EQ(fd_len_to_dlc(lengths[i]), 9 + static_cast<int>(i));
    EXPECT_EQ(fd_dlc_to_len(static_cast<std::uint8_t>(9 + i)), lengths[i]);
    const std::vector<std::uint8_t> data = counting(lengths[i], static_cast<std::uint8_t>(i * 16));
    const std::string line = encoded(frame(0x456, data, CanFrame::kFdFlag | CanFrame::kBrsFlag));
    EXPECT_EQ(line, std::string("b456") + codes[i] + hex_of(data) + "\r");
    EXPECT_EQ(line.size(), 1 + 3 + 1 + 2u * lengths[i] + 1);
    // and back, with the code in lower case too
    for (const bool lower : {false, true}) {
      std::string in = line;
      if (lower && in[4] >= 'A') in[4] = static_cast<char>(in[4] - 'A' + 'a');
      Decoder d;
      const Result r = feed_line(d, in);
      ASSERT_EQ(r.kind, LineKind::kFrame) << to_string(r.error) << " for " << in;
      expect_same(r.frame, frame(0x456, data, CanFrame::kFdFlag | CanFrame::kBrsFlag));
    }
  }
  for (std::uint8_t len = 0; len <= 8; ++len) EXPECT_EQ(fd_len_to_dlc(len), len);
  for (const std::uint8_t bad : std::initializer_list<std::uint8_t>{9, 10, 11, 13, 25, 33, 63, 65, 255}) EXPECT_EQ(fd_len_to_dlc(bad), -1) << int{bad};
}

TEST(SlcanEncode, RefusesWhatSlcanCannotSay) {
  std::array<char, kMaxLine> buf{};
  CanFrame error_frame = frame(CanFrame::kErrorFlag | 0x004, counting(8));
  EXPECT_EQ(encode(error_frame, buf.data(), buf.size()), 0u);
  EXPECT_EQ(encode(frame(0x123, counting(9)), buf.data(), buf.size()), 0u);  // classic DLC 9
  CanFrame long_classic = frame(0x123, counting(8));
  long_classic.len = 64;
  EXPECT_EQ(encode(long_classic, buf.data(), buf.size()), 0u);
  for (const std::uint8_t bad : std::initializer_list<std::uint8_t>{9, 10, 11, 13, 63}) {
    CanFrame f = frame(0x123, counting(bad), CanFrame::kFdFlag);
    EXPECT_EQ(encode(f, buf.data(), buf.size()), 0u) << int{bad};
  }
  CanFrame too_long_fd = frame(0x123, counting(64), CanFrame::kFdFlag);
  too_long_fd.len = 65;
  EXPECT_EQ(encode(too_long_fd, buf.data(), buf.size()), 0u);
  CanFrame remote_fd = remote(0x123, 0);
  remote_fd.flags = CanFrame::kFdFlag;
  EXPECT_EQ(encode(remote_fd, buf.data(), buf.size()), 0u);
  EXPECT_EQ(encode(remote(0x123, 9), buf.data(), buf.size()), 0u);
  EXPECT_EQ(encode(frame(0x800, {}), buf.data(), buf.size()), 0u);  // 12 bits without the extended flag
  EXPECT_EQ(encode(frame(0x123, {}), nullptr, 100), 0u);
}

TEST(SlcanEncode, NeedsRoomForTheWholeLine) {
  const CanFrame f = frame(0x123, {0x11, 0x22, 0x33});  // "t1233112233\r": 12 characters
  std::array<char, 16> buf{};
  buf.fill('#');
  EXPECT_EQ(encode(f, buf.data(), 11), 0u);
  EXPECT_EQ(buf[0], '#') << "wrote into a buffer that was too small";
  EXPECT_EQ(encode(f, buf.data(), 0), 0u);
  EXPECT_EQ(encode(f, buf.data(), 12), 12u);
  EXPECT_EQ(std::string(buf.data(), 12), "t1233112233\r");
  EXPECT_EQ(buf[12], '#');
}

// ---------------------------------------------------------------- decode: known lines

TEST(SlcanDecode, EveryFrameKind) {
  struct Case {
    const char* line;
    CanFrame frame;
  };
  const Case cases[] = {
      {"t1233112233\r", frame(0x123, {0x11, 0x22, 0x33})},
      {"t0800\r", frame(0x080, {})},
      {"T123456782ABCD\r", frame(0x12345678 | CanFrame::kExtendedFlag, {0xAB, 0xCD})},
      {"r7FF8\r", remote(0x7FF, 8)},
      {"R1FFFFFFF0\r", remote(0x1FFFFFFF | CanFrame::kExtendedFlag, 0)},
      {"d12320102\r", frame(0x123, {0x01, 0x02}, CanFrame::kFdFlag)},
      {"D000001230\r", frame(0x123 | CanFrame::kExtendedFlag, {}, CanFrame::kFdFlag)},
      {"b12320102\r", frame(0x123, {0x01, 0x02}, CanFrame::kFdFlag | CanFrame::kBrsFlag)},
      {"B100000001FF\r", frame(0x10000000 | CanFrame::kExtendedFlag, {0xFF}, CanFrame::kFdFlag | CanFrame::kBrsFlag)},
      // lower-case hex digits
      {"t7ff8deadbeef0001abcd\r", frame(0x7FF, {0xDE, 0xAD, 0xBE, 0xEF, 0x00, 0x01, 0xAB, 0xCD})},
      {"T1fffffff1aB\r", frame(0x1FFFFFFF | CanFrame::kExtendedFlag, {0xAB})},
      // a Lawicel Z1 time stamp after the data, and after a remote frame's length
      {"t12321122BEEF\r", frame(0x123, {0x11, 0x22})},
      {"t1230ffff\r", frame(0x123, {})},
      {"r12380000\r", remote(0x123, 8)},
  };
  for (const Case& c : cases) {
    SCOPED_TRACE(c.line);
    Decoder d;
    const Result r = feed_line(d, c.line);
    ASSERT_EQ(r.kind, LineKind::kFrame) << to_string(r.error);
    expect_same(r.frame, c.frame);
    EXPECT_EQ(r.frame.stamp_ns, 0u);
    std::string without_cr(c.line);
    without_cr.pop_back();
    EXPECT_EQ(r.line, without_cr);
    EXPECT_EQ(d.errors(), 0u);
  }
}

TEST(SlcanDecode, LongestLineWithTimeStampFits) {
  const std::vector<std::uint8_t> data = counting(64, 0x40);
  const std::string line = "D1ABCDEF0F" + hex_of(data) + "1234\r";
  ASSERT_EQ(line.size() - 1, kMaxInputLine);
  Decoder d;
  const Result r = feed_line(d, line);
  ASSERT_EQ(r.kind, LineKind::kFrame) << to_string(r.error);
  expect_same(r.frame, frame(0x1ABCDEF0 | CanFrame::kExtendedFlag, data, CanFrame::kFdFlag));
}

TEST(SlcanDecode, AdapterAnswersAndCommands) {
  Decoder d;
  EXPECT_EQ(feed_line(d, "\r").kind, LineKind::kAck);
  EXPECT_STREQ(d.line(), "");
  EXPECT_EQ(feed_line(d, "\x07").kind, LineKind::kNack);
  Result v = feed_line(d, "V1013\r");
  EXPECT_EQ(v.kind, LineKind::kCommand);
  EXPECT_EQ(v.line, "V1013");
  EXPECT_EQ(feed_line(d, "z\r").kind, LineKind::kCommand);  // an adapter's OK to a 't' command
  EXPECT_EQ(feed_line(d, "S8\r").line, "S8");
  EXPECT_EQ(feed_line(d, "N A1\r").kind, LineKind::kCommand);
  EXPECT_EQ(d.errors(), 0u);
}

TEST(SlcanDecode, NewlineAfterCarriageReturnIsIgnored) {
  Decoder d;
  const std::vector<Result> r = feed_all(d, "t1230\r\nt124111\r\n\r\n\nV1\r\n");
  ASSERT_EQ(r.size(), 4u);
  EXPECT_EQ(r[0].kind, LineKind::kFrame);
  EXPECT_EQ(r[1].kind, LineKind::kFrame);
  EXPECT_EQ(r[1].frame.data[0], 0x11);
  EXPECT_EQ(r[2].kind, LineKind::kAck);
  EXPECT_EQ(r[3].kind, LineKind::kCommand);
  EXPECT_EQ(r[3].line, "V1");
  EXPECT_EQ(d.errors(), 0u);
  // Inside a line, '\n' is a bad character, and the next line decodes.
  const std::vector<Result> mid = feed_all(d, "t12\n30\rt1230\r");
  ASSERT_EQ(mid.size(), 2u);
  EXPECT_EQ(mid[0].kind, LineKind::kError);
  EXPECT_EQ(mid[0].error, Error::kBadCharacter);
  EXPECT_EQ(mid[1].kind, LineKind::kFrame);
}

TEST(SlcanDecode, LineStaysValidWhileTheNextArrives) {
  Decoder d;
  ASSERT_EQ(feed_line(d, "t1230\r").kind, LineKind::kFrame);
  CanFrame f;
  for (const char c : std::string("T1234")) EXPECT_EQ(d.feed(c, f), LineKind::kNone);
  EXPECT_STREQ(d.line(), "t1230");
  EXPECT_EQ(d.feed('\r', f), LineKind::kError);  // "T1234": 8 id digits needed
  EXPECT_STREQ(d.line(), "T1234");
  EXPECT_EQ(d.error(), Error::kTruncated);
}

TEST(SlcanDecode, ErrorNames) {
  EXPECT_STREQ(to_string(Error::kNone), "none");
  EXPECT_STREQ(to_string(Error::kTooLong), "line too long");
  EXPECT_STREQ(to_string(Error::kBadCharacter), "bad character");
  EXPECT_STREQ(to_string(Error::kBadLength), "bad length");
  EXPECT_STREQ(to_string(Error::kBadIdentifier), "bad identifier");
  EXPECT_STREQ(to_string(Error::kTruncated), "truncated line");
  EXPECT_STREQ(to_string(LineKind::kFrame), "frame");
  EXPECT_STREQ(to_string(LineKind::kNack), "nack");
}

// ---------------------------------------------------------------- decode: errors and resync

struct BadLine {
  std::string line;  // with its '\r'
  Error error;
};

class SlcanDecodeError : public ::testing::TestWithParam<BadLine> {};

TEST_P(SlcanDecodeError, ReportedOnceThenTheNextLineDecodes) {
  const BadLine& bad = GetParam();
  Decoder d;
  // A good line before, the bad one, a good one after: byte at a time.
  const std::vector<Result> r = feed_all(d, "t1110\r" + bad.line + "t22221234\r");
  ASSERT_EQ(r.size(), 3u);
  EXPECT_EQ(r[0].kind, LineKind::kFrame);
  ASSERT_EQ(r[1].kind, LineKind::kError);
  EXPECT_EQ(r[1].error, bad.error) << "got " << to_string(r[1].error);
  EXPECT_EQ(d.error(), bad.error);
  EXPECT_EQ(d.errors(), 1u);
  ASSERT_EQ(r[2].kind, LineKind::kFrame);
  expect_same(r[2].frame, frame(0x222, {0x12, 0x34}));
}

INSTANTIATE_TEST_SUITE_P(
    EveryKind, SlcanDecodeError,
    ::testing::Values(
        // kBadIdentifier: above 0x7FF / 0x1FFFFFFF
        BadLine{"t8000\r", Error::kBadIdentifier}, BadLine{"tFFF0\r", Error::kBadIdentifier},
        BadLine{"r8008\r", Error::kBadIdentifier}, BadLine{"T200000000\r", Error::kBadIdentifier},
        BadLine{"RFFFFFFFF0\r", Error::kBadIdentifier}, BadLine{"d8000\r", Error::kBadIdentifier},
        // kBadLength: classic DLC above 8, too many data digits, data on a remote frame
        BadLine{"t1239000000000000000000\r", Error::kBadLength}, BadLine{"r123F\r", Error::kBadLength},
        BadLine{"t123111223\r", Error::kBadLength}, BadLine{"t1231112233445\r", Error::kBadLength},
        BadLine{"t12311122\r", Error::kBadLength}, BadLine{"t12311AABBCCDD\r", Error::kBadLength},
        BadLine{"r1230AB\r", Error::kBadLength}, BadLine{"r1238123\r", Error::kBadLength},
        // kTruncated: the id, the length digit or data digits missing
        BadLine{"t\r", Error::kTruncated}, BadLine{"t12\r", Error::kTruncated}, BadLine{"t123\r", Error::kTruncated},
        BadLine{"T1234567\r", Error::kTruncated}, BadLine{"T12345678\r", Error::kTruncated},
        BadLine{"t123211\r", Error::kTruncated}, BadLine{"t1232112\r", Error::kTruncated},
        BadLine{"d1239" + std::string(22, '0') + "\r", Error::kTruncated}, BadLine{"bFFF0\r", Error::kBadIdentifier},
        // kBadCharacter: not hex, control characters, a line that starts with no letter
        BadLine{"t12G0\r", Error::kBadCharacter}, BadLine{"t123G\r", Error::kBadCharacter},
        BadLine{"t1231GG\r", Error::kBadCharacter}, BadLine{"t1232 1122\r", Error::kBadCharacter},
        BadLine{std::string("t1231\0" "1\r", 8), Error::kBadCharacter}, BadLine{"1230\r", Error::kBadCharacter},
        BadLine{"#\r", Error::kBadCharacter}, BadLine{"V1\x01\r", Error::kBadCharacter},
        BadLine{"\x7F\r", Error::kBadCharacter}, BadLine{"t1230\x1b\r", Error::kBadCharacter},
        // kTooLong: longer than kMaxInputLine, with or without frame letters
        BadLine{"T" + std::string(300, '1') + "\r", Error::kTooLong}, BadLine{std::string(kMaxInputLine + 1, 'V') + "\r", Error::kTooLong}));

TEST(SlcanDecode, OverlongLineIsOneErrorAndResyncsAtCarriageReturn) {
  CanFrame f;
  // 2000 characters without '\r' (nor BEL), frame letters and '\n' among them: one error.
  Decoder d;
  std::size_t errors_seen = 0;
  for (int i = 0; i < 2000; ++i) {
    if (d.feed("t123\nB00x"[i % 9], f) == LineKind::kError) {
      ++errors_seen;
      EXPECT_EQ(d.error(), Error::kTooLong);
    }
  }
  EXPECT_EQ(errors_seen, 1u);
  EXPECT_EQ(d.errors(), 1u);
  EXPECT_EQ(d.feed('\r', f), LineKind::kNone);
  const std::vector<Result> next = feed_all(d, "t1230\r");
  ASSERT_EQ(next.size(), 1u);
  EXPECT_EQ(next[0].kind, LineKind::kFrame);
  // A clean overlong line: exactly one error, reported at the overflowing character.
  Decoder clean;
  std::size_t at = 0, errs = 0;
  for (std::size_t i = 0; i < 5000; ++i) {
    if (clean.feed('1', f) == LineKind::kError) {
      ++errs;
      at = i;
    }
  }
  EXPECT_EQ(errs, 1u);
  EXPECT_EQ(at, kMaxInputLine);
  EXPECT_EQ(clean.error(), Error::kTooLong);
  EXPECT_EQ(std::strlen(clean.line()), kMaxInputLine);  // the overlong line's beginning
  EXPECT_EQ(clean.feed('\r', f), LineKind::kNone);      // the end of the skipped line
  EXPECT_EQ(clean.errors(), 1u);
  const std::vector<Result> after = feed_all(clean, "t7FF0\r");
  ASSERT_EQ(after.size(), 1u);
  EXPECT_EQ(after[0].kind, LineKind::kFrame);
  EXPECT_EQ(after[0].frame.id, 0x7FFu);
}

TEST(SlcanDecode, BelCutsAPartialLine) {
  Decoder d;
  const std::vector<Result> r = feed_all(d, "t12\x07t1230\r");
  ASSERT_EQ(r.size(), 2u);
  EXPECT_EQ(r[0].kind, LineKind::kNack);
  EXPECT_EQ(d.errors(), 1u);  // the cut line counts as malformed
  EXPECT_EQ(d.error(), Error::kTruncated);
  EXPECT_EQ(r[1].kind, LineKind::kFrame);
  EXPECT_EQ(r[1].frame.id, 0x123u);
  // A BEL on its own is no error.
  EXPECT_EQ(feed_line(d, "\x07").kind, LineKind::kNack);
  EXPECT_EQ(d.errors(), 1u);
}

TEST(SlcanDecode, ResetForgetsEverything) {
  Decoder d;
  feed_all(d, "t8000\rt12");
  ASSERT_EQ(d.errors(), 1u);
  d.reset();
  EXPECT_EQ(d.errors(), 0u);
  EXPECT_EQ(d.error(), Error::kNone);
  EXPECT_STREQ(d.line(), "");
  const std::vector<Result> r = feed_all(d, "30\rt1230\r");  // "30" is no longer the end of "t12"
  ASSERT_EQ(r.size(), 2u);
  EXPECT_EQ(r[0].kind, LineKind::kError);
  EXPECT_EQ(r[0].error, Error::kBadCharacter);
  EXPECT_EQ(r[1].kind, LineKind::kFrame);
  // After a reset in the middle of a skipped overlong line, the decoder listens again at once.
  d.reset();
  feed_all(d, std::string(kMaxInputLine + 10, '1'));
  d.reset();
  const std::vector<Result> r2 = feed_all(d, "t1230\r");
  ASSERT_EQ(r2.size(), 1u);
  EXPECT_EQ(r2[0].kind, LineKind::kFrame);
}

// ---------------------------------------------------------------- round trips and streams

CanFrame random_frame(std::mt19937& rng) {
  static constexpr std::uint8_t kFd[] = {0, 1, 2, 3, 4, 5, 6, 7, 8, 12, 16, 20, 24, 32, 48, 64};
  CanFrame f;
  const bool extended = (rng() & 1U) != 0;
  f.id = extended ? (rng() & CanFrame::kExtendedMask) | CanFrame::kExtendedFlag : rng() & CanFrame::kStandardMask;
  switch (rng() % 4) {
    case 0:  // classic data
      f.len = static_cast<std::uint8_t>(rng() % 9);
      break;
    case 1:  // remote
      f.id |= CanFrame::kRemoteFlag;
      f.len = static_cast<std::uint8_t>(rng() % 9);
      return f;
    case 2:  // FD
      f.flags = CanFrame::kFdFlag;
      f.len = kFd[rng() % 16];
      break;
    default:  // FD with BRS
      f.flags = CanFrame::kFdFlag | CanFrame::kBrsFlag;
      f.len = kFd[rng() % 16];
      break;
  }
  for (std::size_t i = 0; i < f.len; ++i) f.data[i] = static_cast<std::uint8_t>(rng());
  return f;
}

TEST(SlcanRoundTrip, RandomFramesOfEveryKind) {
  std::mt19937 rng(20240611);
  Decoder d;
  int kinds[8] = {};
  for (int n = 0; n < 20000; ++n) {
    const CanFrame f = random_frame(rng);
    std::array<char, kMaxLine> buf{};
    const std::size_t len = encode(f, buf.data(), buf.size());
    ASSERT_GT(len, 0u);
    ASSERT_EQ(buf[len - 1], '\r');
    const char* kinds_text = "tTrRdDbB";
    ++kinds[std::strchr(kinds_text, buf[0]) - kinds_text];
    // lower-case the hex digits of every other frame: the decoder takes both
    std::string line(buf.data(), len);
    if (n % 2 == 1)
      for (std::size_t i = 1; i < line.size(); ++i)
        if (line[i] >= 'A' && line[i] <= 'F') line[i] = static_cast<char>(line[i] - 'A' + 'a');
    const Result r = feed_line(d, line);
    ASSERT_EQ(r.kind, LineKind::kFrame) << to_string(r.error) << " for " << line;
    expect_same(r.frame, f);
    if (::testing::Test::HasFailure()) return;
  }
  for (int k = 0; k < 8; ++k) EXPECT_GT(kinds[k], 1000) << "tTrRdDbB"[k];
  EXPECT_EQ(d.errors(), 0u);
}

TEST(SlcanRoundTrip, MixedStreamByteAtATime) {
  // Frames, answers, commands and malformed lines in one stream, fed a byte at a time: every
  // result in order, nothing lost around the bad lines.
  std::mt19937 rng(7);
  std::string stream;
  std::vector<LineKind> expected_kinds;
  std::vector<CanFrame> expected_frames;
  for (int n = 0; n < 3000; ++n) {
    switch (rng() % 6) {
      case 0:
        stream += "\r";
        expected_kinds.push_back(LineKind::kAck);
        break;
      case 1:
        stream += "\x07";
        expected_kinds.push_back(LineKind::kNack);
        break;
      case 2:
        stream += "t8000\r";  // bad identifier
        expected_kinds.push_back(LineKind::kError);
        break;
      case 3:
        stream += "V1013\r\n";
        expected_kinds.push_back(LineKind::kCommand);
        break;
      default: {
        const CanFrame f = random_frame(rng);
        std::array<char, kMaxLine> buf{};
        stream.append(buf.data(), encode(f, buf.data(), buf.size()));
        expected_kinds.push_back(LineKind::kFrame);
        expected_frames.push_back(f);
        break;
      }
    }
  }
  Decoder d;
  const std::vector<Result> r = feed_all(d, stream);
  ASSERT_EQ(r.size(), expected_kinds.size());
  std::size_t frames = 0, errors = 0;
  for (std::size_t i = 0; i < r.size(); ++i) {
    ASSERT_EQ(r[i].kind, expected_kinds[i]) << "result " << i;
    if (r[i].kind == LineKind::kFrame) expect_same(r[i].frame, expected_frames[frames++]);
    if (r[i].kind == LineKind::kError) {
      ++errors;
      EXPECT_EQ(r[i].error, Error::kBadIdentifier);
    }
  }
  EXPECT_EQ(frames, expected_frames.size());
  EXPECT_EQ(d.errors(), errors);
  EXPECT_GT(errors, 100u);
}

TEST(SlcanRoundTrip, RandomNoiseNeverBreaksTheDecoder) {
  // Arbitrary bytes: whatever comes out, a clean frame line after a '\r' decodes.
  std::mt19937 rng(99);
  Decoder d;
  CanFrame f;
  for (int round = 0; round < 200; ++round) {
    const int n = static_cast<int>(rng() % 400);
    for (int i = 0; i < n; ++i) {
      const LineKind k = d.feed(static_cast<char>(rng() & 0xFFU), f);
      if (k == LineKind::kFrame) {
        EXPECT_LE(f.len, 64);
      }
    }
    const std::vector<Result> r = feed_all(d, "\rt32111A\r");
    ASSERT_FALSE(r.empty());
    EXPECT_EQ(r.back().kind, LineKind::kFrame);
    EXPECT_EQ(r.back().frame.id, 0x321u);
    EXPECT_EQ(r.back().frame.data[0], 0x1A);
  }
}

}  // namespace
}  // namespace ff::hal::slcan
