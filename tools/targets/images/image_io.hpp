#pragma once
// What the bare-metal images share of the outside world through semihosting: formatted lines on
// the host's console, and a file read in blocks as the ByteSource that the stored configuration
// and the replay input are read from. No heap: the buffer lives in the object, which an image
// keeps in static storage.
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstring>

#include "ff/firmware/app/byte_reader.hpp"
#include "ff/hal/baremetal/semihosting.hpp"
#include "timing_stats.hpp"

// The stack's bounds, from the linker script (hal/baremetal/mps2_an500.ld).
extern "C" std::uint32_t __stack_limit, __stack_top;  // NOLINT(bugprone-reserved-identifier): the linker's names

namespace ff::images {

inline constexpr std::uint32_t kStackPaint = 0xA5A5A5A5u;

// Fills the unused stack with a pattern; the high-water mark is where it stops.
__attribute__((noinline)) inline void paint_stack() {
  std::uint32_t* p = &__stack_limit;
  auto* sp = static_cast<std::uint32_t*>(__builtin_frame_address(0)) - 64;
  while (p < sp) *p++ = kStackPaint;
}
// Bytes of stack used since paint_stack(): from the top down to the first untouched word.
inline std::uint32_t stack_used_bytes() {
  const std::uint32_t* p = &__stack_limit;
  while (*p == kStackPaint) ++p;
  return static_cast<std::uint32_t>(reinterpret_cast<std::uintptr_t>(&__stack_top) - reinterpret_cast<std::uintptr_t>(p));
}

// printf to the host's console, one line of at most kMax characters (longer ones are cut).
template <typename... Args>
void print(const char* fmt, Args... args) {
  constexpr std::size_t kMax = 240;
  char line[kMax];
  const int n = std::snprintf(line, sizeof line, fmt, args...);
  if (n > 0)
    hal::baremetal::semihosting::write(line, static_cast<std::size_t>(n) < sizeof line ? static_cast<std::size_t>(n)
                                                                                        : sizeof line - 1);
}

// A host file through semihosting, read in blocks of kBlock bytes.
template <std::size_t kBlock>
class SemihostFile final : public app::ByteSource {
 public:
  bool open(const char* path) {
    handle_ = hal::baremetal::semihosting::open_read(path);
    return handle_ >= 0;
  }
  bool read(void* out, std::size_t size) override {
    auto* p = static_cast<std::uint8_t*>(out);
    while (size > 0) {
      if (pos_ == len_) {
        const long n = hal::baremetal::semihosting::read(handle_, buffer_, sizeof buffer_);
        if (n <= 0) return false;
        len_ = static_cast<std::size_t>(n);
        pos_ = 0;
      }
      std::size_t k = len_ - pos_;
      if (k > size) k = size;
      std::memcpy(p, buffer_ + pos_, k);
      pos_ += k;
      p += k;
      size -= k;
    }
    return true;
  }
  void close() {
    if (handle_ >= 0) hal::baremetal::semihosting::close(handle_);
    handle_ = -1;
  }

 private:
  int handle_ = -1;
  std::uint8_t buffer_[kBlock];
  std::size_t len_ = 0, pos_ = 0;
};

// One line of the report: `s` in instructions (-icount shift=0: 1 ns of emulated time per
// instruction, so ticks × ns per tick), ± one tick. Nothing if `s` has no samples.
inline void print_timing(const char* what, const TimingStats& s, std::uint32_t ns_per_tick) {
  if (s.count == 0) return;
  const unsigned long long max_i = static_cast<unsigned long long>(s.max) * ns_per_tick;
  const unsigned long long mean_i = s.sum * ns_per_tick / s.count;
  const unsigned long long min_i = static_cast<unsigned long long>(s.min) * ns_per_tick;
  print("timing: %-12s n=%-6llu instructions min %llu mean %llu max %llu (+-%u)\n", what,
        static_cast<unsigned long long>(s.count), min_i, mean_i, max_i, ns_per_tick);
}

}  // namespace ff::images
