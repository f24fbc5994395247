#pragma once
// What the bare-metal images share of the outside world through semihosting: formatted lines on
// the host's console, and a file read in blocks as the ByteSource that the stored configuration
// and the replay input are read from. No heap: the buffer lives in the object, which an image
// keeps in static storage.
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstring>

#include "app/byte_reader.hpp"
#include "ff/hal/baremetal/semihosting.hpp"

namespace ff::images {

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

}  // namespace ff::images
