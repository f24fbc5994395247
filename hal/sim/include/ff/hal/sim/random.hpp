#pragma once
// A portable pseudo-random number generator for the simulator's dispersions (the virtual bus's
// frame jitter, the navigation node's noise): xoshiro256** (Blackman and Vigna, 2018) seeded from
// one 64-bit seed through splitmix64, as its authors recommend. The integer stream is defined by
// integer arithmetic alone, so a seed gives the same numbers on every platform and compiler, which
// the standard library's distributions do not promise (std::normal_distribution's output is
// implementation-defined). uniform() and normal_pair() are IEEE-754 double arithmetic on that
// stream; normal_pair() also calls std::log, std::sqrt, std::cos and std::sin (std::sqrt is
// correctly rounded everywhere; the others may differ in the last bit between C libraries).
// Host/simulation code; header-only, no allocation.
#include <array>
#include <cmath>
#include <cstdint>

namespace ff::hal::sim {

// One step of splitmix64: advances `state` and returns the next output.
constexpr std::uint64_t splitmix64(std::uint64_t& state) {
  state += 0x9E3779B97F4A7C15ull;
  std::uint64_t z = state;
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  return z ^ (z >> 31);
}

// A seed for stream `stream` of a run seeded with `seed` (e.g. one per bus): distinct streams of
// one seed, and the same stream of distinct seeds, get unrelated generator states.
constexpr std::uint64_t derive_seed(std::uint64_t seed, std::uint64_t stream) {
  std::uint64_t s = stream;
  const std::uint64_t mixed = splitmix64(s);
  return seed ^ mixed;
}

class Xoshiro256 {
 public:
  explicit constexpr Xoshiro256(std::uint64_t seed = 0) {
    std::uint64_t sm = seed;
    for (std::uint64_t& w : s_) w = splitmix64(sm);  // never all zero
  }

  // The next 64 random bits.
  constexpr std::uint64_t next() {
    const std::uint64_t result = rotl(s_[1] * 5, 7) * 9;
    const std::uint64_t t = s_[1] << 17;
    s_[2] ^= s_[0];
    s_[3] ^= s_[1];
    s_[1] ^= s_[2];
    s_[0] ^= s_[3];
    s_[2] ^= t;
    s_[3] = rotl(s_[3], 45);
    return result;
  }

  // Uniform in [0, bound] (both ends included), without modulo bias: draws that fall in the
  // incomplete last block of the 2^64 range are rejected.
  constexpr std::uint64_t uniform_to(std::uint64_t bound) {
    if (bound == ~0ull) return next();
    const std::uint64_t range = bound + 1;
    const std::uint64_t reject_below = (0 - range) % range;  // 2^64 mod range
    for (;;) {
      const std::uint64_t r = next();
      if (r >= reject_below) return r % range;
    }
  }

  // Uniform in [0, 1), in steps of 2^-53.
  constexpr double uniform() { return static_cast<double>(next() >> 11) * 0x1.0p-53; }

  // Two independent standard normal deviates (Box-Muller): r = sqrt(-2 ln u1), a = r cos(2 pi u2),
  // b = r sin(2 pi u2), with u1 in (0, 1] and u2 in [0, 1), drawn in that order.
  void normal_pair(double& a, double& b) {
    const double u1 = 1.0 - uniform();
    const double u2 = uniform();
    const double r = std::sqrt(-2.0 * std::log(u1));
    constexpr double kTwoPi = 6.283185307179586476925286766559;
    a = r * std::cos(kTwoPi * u2);
    b = r * std::sin(kTwoPi * u2);
  }

 private:
  static constexpr std::uint64_t rotl(std::uint64_t x, int k) { return (x << k) | (x >> (64 - k)); }
  std::array<std::uint64_t, 4> s_{};
};

}  // namespace ff::hal::sim
