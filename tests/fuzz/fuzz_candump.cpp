// The candump -L log reader of hal/log: arbitrary text, line by line through parse_line() and as a
// whole file through CandumpReader / read_candump().
// Properties:
//   - parse_line() either gives a record or an error message, never both, never neither;
//   - a parsed record formats (format_line) into a line that parses back to the same record (time
//     to the microsecond, which is what the format keeps), and formatting that again gives the
//     same text: the writer and the reader agree;
//   - the whole-file reader stops at the first bad line with "<file>:<line>: <why>", and the
//     records before it are exactly those parse_line() accepts, in order, with their line numbers.
#include <cstring>
#include <string>
#include <string_view>
#include <vector>

#include "ff/hal/log/candump.hpp"
#include "fuzz_common.hpp"

using ff::hal::CanFrame;
namespace lg = ff::hal::log;

namespace {

bool same_frame(const CanFrame& a, const CanFrame& b) {
  return a.id == b.id && a.len == b.len && a.flags == b.flags && std::memcmp(a.data.data(), b.data.data(), a.len) == 0;
}

std::string show(std::string_view s) {
  std::string q = "'";
  for (const char c : s.substr(0, 200)) {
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

// What the reader does with one physical line: blank lines are skipped.
bool blank(std::string_view line) { return line.find_first_not_of(" \t\r") == std::string_view::npos; }

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);

  // Line by line, as the reader splits them ('\n' only).
  struct Expect {
    bool ok;
    lg::CandumpRecord record;
    std::size_t line;
  };
  std::vector<Expect> expected;
  std::size_t start = 0, line_no = 0;
  while (start < text.size()) {
    std::size_t end = text.find('\n', start);
    if (end == std::string_view::npos) end = text.size();
    const std::string_view line = text.substr(start, end - start);
    start = end + 1;
    ++line_no;
    if (blank(line)) continue;
    // The file reader sees the line up to a NUL as it is (std::string keeps NULs); so does this.
    lg::CandumpRecord r;
    std::string error;
    const bool ok = lg::parse_line(line, r, error);
    FF_PROPERTY(ok == error.empty(), show(line) + " -> ok " + std::to_string(ok) + ", error " + show(error));
    expected.push_back({ok, r, line_no});
    if (!ok) break;

    // Writer and reader agree.
    const lg::Direction dir = r.direction;
    const std::string again = lg::format_line(r.frame, r.time_ns, r.interface_name, dir);
    lg::CandumpRecord back;
    std::string error2;
    FF_PROPERTY(lg::parse_line(again, back, error2), show(line) + " formats as " + show(again) + ": " + error2);
    FF_PROPERTY(same_frame(back.frame, r.frame), show(line) + " formats as " + show(again));
    FF_PROPERTY(back.time_ns == r.time_ns / 1000 * 1000, show(line) + " formats as " + show(again));
    FF_PROPERTY(back.interface_name == r.interface_name && back.direction == dir, show(line) + " formats as " + show(again));
    FF_PROPERTY(lg::format_line(back.frame, back.time_ns, back.interface_name, back.direction) == again,
                show(line) + " formats as " + show(again));
    // format_frame alone: always fits the documented buffer.
    char buf[lg::kMaxFrameText];
    const std::size_t n = lg::format_frame(r.frame, buf);
    FF_PROPERTY(n > 0 && n < sizeof(buf) && std::strlen(buf) == n, show(line));
  }

  // The whole file.
  const auto path = ff::fuzz::scratch_dir() / "input.log";
  ff::fuzz::write_file(path, data, size);
  std::vector<lg::CandumpRecord> records;
  std::string error;
  const bool ok = lg::read_candump(path.string(), records, error);
  const bool all_ok = expected.empty() || expected.back().ok;
  FF_PROPERTY(ok == all_ok, "read_candump " + std::to_string(ok) + " (" + error + "), line by line " + std::to_string(all_ok));
  FF_PROPERTY(ok == error.empty(), "read_candump " + std::to_string(ok) + " with error " + show(error));
  if (!ok) {
    const std::string prefix = path.string() + ":" + std::to_string(expected.back().line) + ": ";
    FF_PROPERTY(error.compare(0, prefix.size(), prefix) == 0 && error.size() > prefix.size(),
                show(error) + " does not start with " + show(prefix));
  }
  const std::size_t good = expected.size() - (all_ok ? 0 : 1);
  FF_PROPERTY(records.size() == good, std::to_string(records.size()) + " records, expected " + std::to_string(good));
  for (std::size_t i = 0; i < good; ++i) {
    const lg::CandumpRecord& a = records[i];
    const lg::CandumpRecord& b = expected[i].record;
    FF_PROPERTY(a.line == expected[i].line && same_frame(a.frame, b.frame) && a.time_ns == b.time_ns &&
                    a.interface_name == b.interface_name && a.direction == b.direction,
                "record " + std::to_string(i) + " differs from its line");
  }
  return 0;
}
