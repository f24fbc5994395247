#pragma once
// A lock-free single-producer single-consumer ring of fixed capacity, allocated once.
//
// The real-time thread pushes (never blocks, never allocates: a full ring drops the item and counts
// it); a non-real-time thread pops and does the slow work (formatting, writing a file).
#include <atomic>
#include <cstddef>
#include <cstdint>
#include <memory>

namespace ff::tools::rt {

template <typename T>
class SpscRing {  // NOLINT(clang-analyzer-optin.performance.Padding): the padding is the point: head, tail and dropped on their own cache lines (no false sharing)
 public:
  // `capacity` is rounded up to a power of two (at least 2).
  explicit SpscRing(std::size_t capacity) : mask_(round_up(capacity) - 1), items_(new T[mask_ + 1]) {}

  // Producer side.
  bool try_push(const T& item) {
    const std::size_t head = head_.load(std::memory_order_relaxed);
    if (head - tail_.load(std::memory_order_acquire) > mask_) {
      dropped_.fetch_add(1, std::memory_order_relaxed);
      return false;
    }
    items_[head & mask_] = item;
    head_.store(head + 1, std::memory_order_release);
    return true;
  }
  // Producer side, in place: the slot the next push fills, or nullptr when the ring is full (the
  // drop is counted). The producer writes only what it needs of the slot (no copy of a whole T, so
  // fewer cache lines go back and forth between the threads) and then publishes it with commit();
  // a slot it does not commit is simply claimed again by the next claim().
  T* claim() {
    const std::size_t head = head_.load(std::memory_order_relaxed);
    if (head - tail_.load(std::memory_order_acquire) > mask_) {
      dropped_.fetch_add(1, std::memory_order_relaxed);
      return nullptr;
    }
    return &items_[head & mask_];
  }
  void commit() { head_.store(head_.load(std::memory_order_relaxed) + 1, std::memory_order_release); }
  // Consumer side.
  bool try_pop(T& out) {
    const std::size_t tail = tail_.load(std::memory_order_relaxed);
    if (tail == head_.load(std::memory_order_acquire)) return false;
    out = items_[tail & mask_];
    tail_.store(tail + 1, std::memory_order_release);
    return true;
  }

  [[nodiscard]] std::size_t capacity() const { return mask_ + 1; }
  [[nodiscard]] std::size_t size() const {
    return head_.load(std::memory_order_acquire) - tail_.load(std::memory_order_acquire);
  }
  [[nodiscard]] std::uint64_t dropped() const { return dropped_.load(std::memory_order_relaxed); }

 private:
  static std::size_t round_up(std::size_t n) {
    std::size_t p = 2;
    while (p < n) p <<= 1;
    return p;
  }
  std::size_t mask_;
  std::unique_ptr<T[]> items_;
  alignas(64) std::atomic<std::size_t> head_{0};
  alignas(64) std::atomic<std::size_t> tail_{0};
  alignas(64) std::atomic<std::uint64_t> dropped_{0};
};

}  // namespace ff::tools::rt
