#pragma once
// Reading little-endian binary input (the stored configuration, the replay input) from any byte
// source, without the heap: a FILE* on a Linux target or the host, semihosting on the bare-metal
// image. Integers are assembled byte by byte, so the reader gives the same values on a big-endian
// CPU; doubles travel as their IEEE-754 bits in a little-endian u64.
//
// Once a read fails (the end of the input, or an error) the reader stays failed: every later read
// gives zeros and reads nothing, so a caller can read a whole block and test ok() once.
#include <cstddef>
#include <cstdint>
#include <cstring>

namespace ff::app {

// Where the bytes come from.
class ByteSource {
 public:
  // Reads exactly `size` bytes; false at the end of the input or on an error.
  virtual bool read(void* out, std::size_t size) = 0;

 protected:
  ~ByteSource() = default;
};

class Reader {
 public:
  explicit Reader(ByteSource& source) : source_(source) {}
  bool ok() const { return ok_; }
  std::uint8_t u8() {
    std::uint8_t b = 0;
    get(&b, 1);
    return b;
  }
  std::uint16_t u16() {
    std::uint8_t b[2] = {};
    get(b, 2);
    return static_cast<std::uint16_t>(b[0] | (b[1] << 8));
  }
  std::uint32_t u32() {
    std::uint8_t b[4] = {};
    get(b, 4);
    return static_cast<std::uint32_t>(b[0]) | (static_cast<std::uint32_t>(b[1]) << 8) |
           (static_cast<std::uint32_t>(b[2]) << 16) | (static_cast<std::uint32_t>(b[3]) << 24);
  }
  std::uint64_t u64() {
    const std::uint64_t lo = u32();
    const std::uint64_t hi = u32();
    return lo | (hi << 32);
  }
  std::int32_t i32() { return static_cast<std::int32_t>(u32()); }
  double f64() {
    const std::uint64_t bits = u64();
    double d = 0.0;
    std::memcpy(&d, &bits, sizeof d);  // a bit pattern into a scalar: not a struct on the wire
    return d;
  }
  void bytes(void* out, std::size_t size) { get(out, size); }

 private:
  void get(void* out, std::size_t size) {
    if (ok_ && !source_.read(out, size)) ok_ = false;
    if (!ok_) std::memset(out, 0, size);
  }
  ByteSource& source_;
  bool ok_ = true;
};

// Bytes already in memory (a block linked into the image, a file read whole on a host). Never
// reads outside [data, data + size).
class MemorySource final : public ByteSource {
 public:
  MemorySource(const std::uint8_t* data, std::size_t size) : data_(data), size_(size) {}
  bool read(void* out, std::size_t size) override {
    if (size > size_ - pos_) return false;
    if (size != 0) std::memcpy(out, data_ + pos_, size);
    pos_ += size;
    return true;
  }
  [[nodiscard]] std::size_t position() const { return pos_; }
  [[nodiscard]] std::size_t remaining() const { return size_ - pos_; }

 private:
  const std::uint8_t* data_;
  std::size_t size_;
  std::size_t pos_ = 0;
};

// Bits of a double, for exact comparisons and ulp distances.
inline std::uint64_t bits_of(double d) {
  std::uint64_t u = 0;
  std::memcpy(&u, &d, sizeof u);
  return u;
}

}  // namespace ff::app
