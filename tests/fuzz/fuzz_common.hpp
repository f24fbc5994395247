#pragma once
// Shared by the libFuzzer harnesses of tests/fuzz: the property check, a front-to-back reader of
// the fuzz input, CAN frames made of fuzz bytes, a port that queues them, and a private temporary
// directory for the loaders that read files.
//
// A harness defines LLVMFuzzerTestOneInput(data, size). It is linked either with libFuzzer
// (-fsanitize=fuzzer, FF_BUILD_FUZZERS) or with replay_main.cpp (FF_FUZZ_REPLAY), which runs the
// files of the corpus through it once. A property that does not hold prints what was wrong and
// aborts, which both count as a finding.
#include <unistd.h>

#include <array>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <limits>
#include <string>
#include <string_view>
#include <vector>

#include "ff/hal/can_port.hpp"

namespace ff::fuzz {

[[noreturn]] inline void property_failed(const char* file, int line, const char* expr, const std::string& what) {
  std::fprintf(stderr, "%s:%d: property violated: %s\n  %s\n", file, line, expr, what.c_str());
  std::fflush(stderr);
  std::abort();
}

}  // namespace ff::fuzz

// FF_PROPERTY(condition, message): the harness's property; `message` is a std::string expression
// (only evaluated when the property fails).
#define FF_PROPERTY(cond, msg)                                                      \
  do {                                                                              \
    if (!(cond)) ::ff::fuzz::property_failed(__FILE__, __LINE__, #cond, (msg));     \
  } while (false)

namespace ff::fuzz {

// Reads the input from the front: seeds stay readable and mutations of a prefix keep the rest.
class Bytes {
 public:
  Bytes(const std::uint8_t* data, std::size_t size) : data_(data), size_(size) {}
  [[nodiscard]] bool empty() const { return pos_ >= size_; }
  [[nodiscard]] std::size_t remaining() const { return size_ - pos_; }
  std::uint8_t u8() { return pos_ < size_ ? data_[pos_++] : 0; }
  std::uint16_t u16() { return static_cast<std::uint16_t>(u8() | (u8() << 8)); }
  std::uint32_t u32() { return static_cast<std::uint32_t>(u16()) | (static_cast<std::uint32_t>(u16()) << 16); }

 private:
  const std::uint8_t* data_;
  std::size_t size_;
  std::size_t pos_ = 0;
};

// A CAN frame from the input: u16 with the 11-bit identifier and flag bits, a length byte, then the
// data. Flags (high bits of the u16): 0x0800 extended (the id becomes 29 bits with the next u16),
// 0x1000 remote, 0x2000 error frame, 0x4000 CAN FD. Lengths beyond the frame's maximum are cut.
inline hal::CanFrame read_frame(Bytes& in) {
  hal::CanFrame f;
  const std::uint16_t head = in.u16();
  std::uint32_t id = head & hal::CanFrame::kStandardMask;
  if ((head & 0x0800u) != 0) id = (id | (static_cast<std::uint32_t>(in.u16()) << 11)) | hal::CanFrame::kExtendedFlag;
  if ((head & 0x1000u) != 0) id |= hal::CanFrame::kRemoteFlag;
  if ((head & 0x2000u) != 0) id |= hal::CanFrame::kErrorFlag;
  f.id = id;
  const bool fd = (head & 0x4000u) != 0;
  if (fd) f.flags = hal::CanFrame::kFdFlag;
  const std::uint8_t len = in.u8();
  f.len = static_cast<std::uint8_t>(len % (fd ? 65u : 9u));
  for (std::size_t i = 0; i < f.len; ++i) f.data[i] = in.u8();
  return f;
}

// A port whose receive queue the harness fills and whose sent frames it inspects.
class QueuePort final : public hal::CanPort {
 public:
  static constexpr std::size_t kDepth = 512;

  bool push(const hal::CanFrame& f) {
    if (count_ == kDepth) return false;
    rx_[(head_ + count_) % kDepth] = f;
    ++count_;
    return true;
  }
  void clear_rx() { head_ = count_ = 0; }
  [[nodiscard]] std::size_t queued() const { return count_; }

  // Every sent frame goes to `on_send` (if set) and is counted.
  hal::Status send(const hal::CanFrame& f) override {
    ++counters_.tx_frames;
    if (on_send != nullptr) on_send(f, context);
    return refuse_sends ? hal::Status::kBusError : hal::Status::kOk;
  }
  bool receive(hal::CanFrame& out) override {
    if (count_ == 0) return false;
    out = rx_[head_];
    head_ = (head_ + 1) % kDepth;
    --count_;
    ++counters_.rx_frames;
    return true;
  }
  [[nodiscard]] hal::BusState state() const override { return hal::BusState::kErrorActive; }
  [[nodiscard]] const hal::CanCounters& counters() const override { return counters_; }

  void (*on_send)(const hal::CanFrame&, void*) = nullptr;
  void* context = nullptr;
  bool refuse_sends = false;

 private:
  std::array<hal::CanFrame, kDepth> rx_{};
  std::size_t head_ = 0, count_ = 0;
  hal::CanCounters counters_{};
};

// A classic data frame with an 11-bit identifier: what a CANopen node sends.
inline bool classic_standard(const hal::CanFrame& f) {
  return (f.id & (hal::CanFrame::kExtendedFlag | hal::CanFrame::kRemoteFlag | hal::CanFrame::kErrorFlag)) == 0 &&
         !f.is_fd();
}

// Every frame a harness's node sent, in order: QueuePort::on_send = &SentFrames::record,
// context = the SentFrames.
struct SentFrames {
  std::vector<hal::CanFrame> frames;
  static void record(const hal::CanFrame& f, void* ctx) { static_cast<SentFrames*>(ctx)->frames.push_back(f); }
};

// A measurement from a u16 of the input: raw × scale, except four raw values that stand for NaN,
// +inf, -inf and a huge finite value, so that mutations reach them.
inline double special_value(std::uint16_t raw, double scale) {
  switch (raw) {
    case 0x8000: return std::numeric_limits<double>::quiet_NaN();
    case 0x7FFF: return std::numeric_limits<double>::infinity();
    case 0x8001: return -std::numeric_limits<double>::infinity();
    case 0x7FFE: return 1e300;
    default: return static_cast<std::int16_t>(raw) * scale;
  }
}

// A directory of this process's own under $TMPDIR (or /tmp), removed at exit.
inline const std::filesystem::path& scratch_dir() {
  static const std::filesystem::path dir = [] {
    const char* t = std::getenv("TMPDIR");
    std::filesystem::path d = std::filesystem::path(t != nullptr && *t != '\0' ? t : "/tmp") /
                              ("ff-fuzz-" + std::to_string(::getpid()));
    std::filesystem::create_directories(d);
    std::atexit([] {
      std::error_code ec;
      std::filesystem::remove_all(scratch_dir(), ec);
    });
    return d;
  }();
  return dir;
}

inline void write_file(const std::filesystem::path& p, const std::uint8_t* data, std::size_t size) {
  std::ofstream out(p, std::ios::binary | std::ios::trunc);
  out.write(reinterpret_cast<const char*>(data), static_cast<std::streamsize>(size));
}

inline std::string hex(std::uint32_t v) {
  char b[16];
  std::snprintf(b, sizeof(b), "0x%X", static_cast<unsigned>(v));
  return b;
}

inline std::string describe_frame(const hal::CanFrame& f) {
  std::string s = "id " + hex(f.id) + " len " + std::to_string(f.len) + " flags " + hex(f.flags) + " [";
  for (std::size_t i = 0; i < f.len && i < 64; ++i) {
    char b[4];
    std::snprintf(b, sizeof(b), "%02X", f.data[i]);
    s += b;
  }
  return s + "]";
}

}  // namespace ff::fuzz
