#include "ff/hal/log/candump.hpp"

#include <cerrno>
#include <cinttypes>
#include <cstdlib>
#include <cstring>

namespace ff::hal::log {
namespace {

constexpr char kHex[] = "0123456789ABCDEF";
constexpr std::uint32_t kErrorIdMask = 0x1FFFFFFFu | CanFrame::kErrorFlag;

int hex_value(char c) {
  if (c >= '0' && c <= '9') return c - '0';
  if (c >= 'A' && c <= 'F') return c - 'A' + 10;
  if (c >= 'a' && c <= 'f') return c - 'a' + 10;
  return -1;
}

bool is_space(char c) { return c == ' ' || c == '\t'; }

std::string quoted(std::string_view s) {
  std::string q;
  q.reserve(s.size() + 2);
  q.push_back('\'');
  q.append(s.data(), s.size());
  q.push_back('\'');
  return q;
}

// The identifier of text ("III#" or "IIIIIIII#") into f.id; digits: 3 or 8.
bool parse_identifier(std::string_view text, CanFrame& f, std::size_t& digits, std::string& error) {
  if (text.size() > 3 && text[3] == '#') {
    digits = 3;
  } else if (text.size() > 8 && text[8] == '#') {
    digits = 8;
  } else {
    error = "bad identifier in " + quoted(text) + " (expected 3 or 8 hex digits, then '#')";
    return false;
  }
  std::uint32_t id = 0;
  for (std::size_t i = 0; i < digits; ++i) {
    const int v = hex_value(text[i]);
    if (v < 0) {
      error = "bad identifier " + quoted(text.substr(0, digits)) + " (not hexadecimal)";
      return false;
    }
    id = id << 4 | static_cast<std::uint32_t>(v);
  }
  if (digits == 3) {
    if (id > CanFrame::kStandardMask) {
      error = "standard identifier " + quoted(text.substr(0, 3)) + " above 7FF";
      return false;
    }
    f.id = id;
  } else if ((id & CanFrame::kErrorFlag) != 0) {
    if ((id & ~kErrorIdMask) != 0) {
      error = "bad error frame identifier " + quoted(text.substr(0, 8));
      return false;
    }
    f.id = id;
  } else {
    if (id > CanFrame::kExtendedMask) {
      error = "extended identifier " + quoted(text.substr(0, 8)) + " above 1FFFFFFF";
      return false;
    }
    f.id = id | CanFrame::kExtendedFlag;
  }
  return true;
}

// A remote frame: text[i] is just after the 'R', where an optional length digit 0..8 ends the text.
bool parse_remote(std::string_view text, std::size_t i, CanFrame& f, std::string& error) {
  if (f.is_error()) {
    error = "an error frame cannot be a remote frame: " + quoted(text);
    return false;
  }
  f.id |= CanFrame::kRemoteFlag;
  if (i < text.size()) {
    const int v = hex_value(text[i]);
    if (v < 0 || v > 8 || i + 1 != text.size()) {
      error = "bad remote frame length in " + quoted(text) + " (expected R or R0..R8)";
      return false;
    }
    f.len = static_cast<std::uint8_t>(v);
  }
  return true;
}

// A data frame from text[i] on: "#F" and the flags digit of a CAN FD frame, then the data bytes
// (two hex digits each, '.' between them allowed), then a classic frame's "_D" len8_dlc.
bool parse_data(std::string_view text, std::size_t i, CanFrame& f, std::string& error) {
  std::size_t max_len = 8;
  if (i < text.size() && text[i] == '#') {
    ++i;
    const int v = i < text.size() ? hex_value(text[i]) : -1;
    if (v < 0) {
      error = "missing CAN FD flags digit after '##' in " + quoted(text);
      return false;
    }
    f.flags = static_cast<std::uint8_t>(CanFrame::kFdFlag | (static_cast<std::uint8_t>(v) & (CanFrame::kBrsFlag | CanFrame::kEsiFlag)));
    max_len = 64;
    ++i;
  }
  std::size_t len = 0;
  while (i < text.size()) {
    if (text[i] == '.') {
      ++i;
      continue;
    }
    if (text[i] == '_' && !f.is_fd() && len == 8 && i + 2 == text.size() && hex_value(text[i + 1]) >= 9) break;  // len8_dlc
    if (i + 1 >= text.size()) {
      error = "odd number of hex digits in the data of " + quoted(text);
      return false;
    }
    const int hi = hex_value(text[i]);
    const int lo = hex_value(text[i + 1]);
    if (hi < 0 || lo < 0) {
      error = "bad hex digit in the data of " + quoted(text);
      return false;
    }
    if (len == max_len) {
      error = "too many data bytes in " + quoted(text) + " (at most " + std::to_string(max_len) + ")";
      return false;
    }
    f.data[len++] = static_cast<std::uint8_t>(hi << 4 | lo);
    i += 2;
  }
  f.len = static_cast<std::uint8_t>(len);
  return true;
}

bool parse_frame(std::string_view text, CanFrame& f, std::string& error) {
  f = CanFrame{};
  std::size_t digits = 0;
  if (!parse_identifier(text, f, digits, error)) return false;
  const std::size_t i = digits + 1;
  if (i < text.size() && (text[i] == 'R' || text[i] == 'r')) return parse_remote(text, i + 1, f, error);
  return parse_data(text, i, f, error);
}

// The decimal digits at s[i..] into value (digits: how many), i past them; false at a digit beyond
// max_digits.
bool read_decimal(std::string_view s, std::size_t& i, std::size_t max_digits, std::uint64_t& value,
                  std::size_t& digits) {
  while (i < s.size() && s[i] >= '0' && s[i] <= '9') {
    if (digits == max_digits) return false;
    value = value * 10 + static_cast<std::uint64_t>(s[i] - '0');
    ++digits;
    ++i;
  }
  return true;
}

// The "(seconds.fraction)" that starts a line, in ns; i is left just after the ')'.
bool parse_time_stamp(std::string_view line, std::size_t& i, std::uint64_t& time_ns, std::string& error) {
  if (line.empty() || line[0] != '(') {
    error = "expected '(' and a time stamp at the start of the line";
    return false;
  }
  i = 1;
  std::uint64_t sec = 0;
  std::size_t sec_digits = 0;
  if (!read_decimal(line, i, 19, sec, sec_digits)) {
    error = "time stamp too large";
    return false;
  }
  if (sec_digits == 0 || i >= line.size() || line[i] != '.') {
    error = "bad time stamp (expected (seconds.microseconds))";
    return false;
  }
  ++i;
  std::uint64_t frac = 0;
  std::size_t frac_digits = 0;
  if (!read_decimal(line, i, 9, frac, frac_digits)) {
    error = "bad time stamp (more than 9 fractional digits)";
    return false;
  }
  if (frac_digits == 0 || i >= line.size() || line[i] != ')') {
    error = "bad time stamp (expected (seconds.microseconds))";
    return false;
  }
  ++i;
  for (std::size_t k = frac_digits; k < 9; ++k) frac *= 10;
  if (sec > (UINT64_MAX - frac) / 1'000'000'000ull) {
    error = "time stamp too large";
    return false;
  }
  time_ns = sec * 1'000'000'000ull + frac;
  return true;
}

// The optional direction mark after the frame: "T" (sent), "R" (received) or none.
bool parse_direction(std::string_view mark, Direction& direction, std::string& error) {
  direction = Direction::kNone;
  if (mark == "T") {
    direction = Direction::kSent;
  } else if (mark == "R") {
    direction = Direction::kReceived;
  } else if (!mark.empty()) {
    error = "unexpected text " + quoted(mark) + " after the frame";
    return false;
  }
  return true;
}

}  // namespace

std::size_t format_frame(const CanFrame& f, std::span<char> out) {
  char buf[kMaxFrameText];
  std::size_t n = 0;
  auto put_hex = [&](std::uint32_t v, int digits) {
    for (int d = digits - 1; d >= 0; --d) buf[n++] = kHex[(v >> (4 * d)) & 0xFu];
  };
  if (f.is_error()) {
    put_hex(f.id & kErrorIdMask, 8);
  } else if ((f.id & CanFrame::kExtendedFlag) != 0) {
    put_hex(f.id & CanFrame::kExtendedMask, 8);
  } else {
    put_hex(f.id & CanFrame::kStandardMask, 3);
  }
  buf[n++] = '#';
  if (!f.is_fd() && !f.is_error() && (f.id & CanFrame::kRemoteFlag) != 0) {
    buf[n++] = 'R';
    if (f.len > 0 && f.len <= 8) buf[n++] = static_cast<char>('0' + f.len);
  } else {
    std::size_t len = f.len;
    if (f.is_fd()) {
      buf[n++] = '#';
      buf[n++] = kHex[f.flags & 0x0Fu];
      if (len > 64) len = 64;
    } else if (len > 8) {
      len = 8;
    }
    for (std::size_t i = 0; i < len; ++i) put_hex(f.data[i], 2);
  }
  buf[n] = '\0';
  if (out.size() < n + 1) return 0;
  std::memcpy(out.data(), buf, n + 1);
  return n;
}

std::string format_line(const CanFrame& frame, std::uint64_t time_ns, std::string_view interface_name, Direction direction) {
  char text[kMaxFrameText];
  format_frame(frame, text);
  char stamp[40];
  (void)std::snprintf(stamp, sizeof(stamp), "(%010" PRIu64 ".%06" PRIu64 ") ", static_cast<std::uint64_t>(time_ns / 1'000'000'000u),
                static_cast<std::uint64_t>((time_ns % 1'000'000'000u) / 1000u));
  std::string line = stamp;
  line += interface_name;
  line += ' ';
  line += text;
  if (direction == Direction::kSent) line += " T";
  if (direction == Direction::kReceived) line += " R";
  return line;
}

// ---------------------------------------------------------------------------------------------

CandumpWriter::CandumpWriter(const std::string& path, std::string interface_name, bool mark_direction) {
  open(path, std::move(interface_name), mark_direction);
}

CandumpWriter::~CandumpWriter() { close(); }

bool CandumpWriter::open(const std::string& path, std::string interface_name, bool mark_direction) {
  close();
  path_ = path;
  interface_ = std::move(interface_name);
  mark_direction_ = mark_direction;
  lines_ = 0;
  error_.clear();
  if (interface_.empty() || interface_.find_first_of(" \t\n") != std::string::npos) {
    error_ = "bad interface name " + quoted(interface_) + " for a candump log";
    return false;
  }
  file_ = std::fopen(path.c_str(), "w");
  if (file_ == nullptr) {
    error_ = "cannot write candump log " + path + ": " + std::strerror(errno);
    return false;
  }
  return true;
}

void CandumpWriter::close() {
  // A buffered line that cannot be written shows up only here: keep the first error.
  if (file_ != nullptr && std::fclose(file_) != 0 && error_.empty())
    error_ = "closing candump log " + path_ + " failed: " + std::strerror(errno);
  file_ = nullptr;
}

void CandumpWriter::flush() {
  if (file_ != nullptr && std::fflush(file_) != 0 && error_.empty())
    error_ = "write to " + path_ + " failed: " + std::strerror(errno);
}

bool CandumpWriter::write(const CanFrame& frame, std::uint64_t time_ns, Direction direction) {
  if (file_ == nullptr) return false;
  char text[kMaxFrameText];
  format_frame(frame, text);
  const char* mark = "";
  if (mark_direction_ && direction == Direction::kSent) mark = " T";
  if (mark_direction_ && direction == Direction::kReceived) mark = " R";
  const int r = std::fprintf(file_, "(%010" PRIu64 ".%06" PRIu64 ") %s %s%s\n", static_cast<std::uint64_t>(time_ns / 1'000'000'000u),
                             static_cast<std::uint64_t>((time_ns % 1'000'000'000u) / 1000u), interface_.c_str(), text, mark);
  if (r < 0) {
    error_ = "write to " + path_ + " failed: " + std::strerror(errno);
    return false;
  }
  ++lines_;
  return true;
}

// ---------------------------------------------------------------------------------------------

bool parse_line(std::string_view line, CandumpRecord& out, std::string& error) {
  while (!line.empty() && (line.back() == '\n' || line.back() == '\r' || is_space(line.back()))) line.remove_suffix(1);
  std::size_t i = 0;
  std::uint64_t time_ns = 0;
  if (!parse_time_stamp(line, i, time_ns, error)) return false;

  auto token = [&]() {
    while (i < line.size() && is_space(line[i])) ++i;
    const std::size_t start = i;
    while (i < line.size() && !is_space(line[i])) ++i;
    return line.substr(start, i - start);
  };
  const std::string_view ifname = token();
  const std::string_view frame = token();
  if (ifname.empty() || frame.empty()) {
    error = "expected '(time) interface frame'";
    return false;
  }
  Direction direction = Direction::kNone;
  if (!parse_direction(token(), direction, error)) return false;
  if (!token().empty()) {
    error = "unexpected text after the frame";
    return false;
  }
  CanFrame f;
  if (!parse_frame(frame, f, error)) return false;
  f.stamp_ns = time_ns;
  out.time_ns = f.stamp_ns;
  out.interface_name.assign(ifname.data(), ifname.size());
  out.frame = f;
  out.direction = direction;
  return true;
}

CandumpReader::~CandumpReader() {
  if (file_ != nullptr) (void)std::fclose(file_);  // read-only: nothing is lost if closing fails
}

bool CandumpReader::open(const std::string& path) {
  if (file_ != nullptr) (void)std::fclose(file_);  // read-only: nothing is lost if closing fails
  path_ = path;
  line_ = 0;
  error_.clear();
  file_ = std::fopen(path.c_str(), "r");
  if (file_ == nullptr) {
    error_ = "cannot read candump log " + path + ": " + std::strerror(errno);
    return false;
  }
  return true;
}

bool CandumpReader::next(CandumpRecord& out) {
  if (file_ == nullptr || !error_.empty()) return false;
  std::string line;
  for (;;) {
    line.clear();
    int c = 0;
    while ((c = std::fgetc(file_)) != EOF && c != '\n') line.push_back(static_cast<char>(c));
    if (c == EOF && line.empty()) {
      if (std::ferror(file_) != 0) error_ = path_ + ":" + std::to_string(line_ + 1) + ": read error";
      return false;
    }
    ++line_;
    if (line.find_first_not_of(" \t\r") == std::string::npos) continue;  // blank line
    std::string why;
    if (!parse_line(line, out, why)) {
      error_ = path_ + ":" + std::to_string(line_) + ": " + why;
      return false;
    }
    out.line = line_;
    return true;
  }
}

bool read_candump(const std::string& path, std::vector<CandumpRecord>& out, std::string& error) {
  out.clear();
  CandumpReader reader;
  if (!reader.open(path)) {
    error = reader.error();
    return false;
  }
  CandumpRecord r;
  while (reader.next(r)) out.push_back(r);
  if (reader.failed()) {
    error = reader.error();
    return false;
  }
  error.clear();
  return true;
}

}  // namespace ff::hal::log
