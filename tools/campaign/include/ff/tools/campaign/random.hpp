#pragma once
// The campaign's random numbers: defined bit for bit (SplitMix64 to derive seeds, xoshiro256** to
// draw), not by the standard library's distributions, whose outputs are implementation-defined.
// So a run's draws depend only on the campaign seed and the run's index, on any machine, whichever
// shard or worker runs it. Host code.
#include <cmath>
#include <cstdint>
#include <limits>

#include "ff/hal/sim/random.hpp"

namespace ff::campaign {

// SplitMix64's output for state z: a bijective 64-bit mix (Steele, Lea, Flood 2014).
constexpr std::uint64_t mix64(std::uint64_t z) { return hal::sim::splitmix64(z); }

// The seed of run `index` of a campaign seeded `campaign_seed`, and of its stream `stream`
// (0: the parameters, then one per noise source of the run).
constexpr std::uint64_t derive_seed(std::uint64_t campaign_seed, std::uint64_t index, std::uint64_t stream = 0) {
  return mix64(mix64(campaign_seed) ^ mix64(index * 0x100000001B3ull + stream));
}

// The draws: hal/sim's xoshiro256** (the simulator's noise generator), with a uniform in the open
// interval (0, 1), which the quantile functions need, and integers below n.
class Rng {
 public:
  explicit Rng(std::uint64_t seed) : g_(seed) {}
  std::uint64_t next() { return g_.next(); }
  // Uniform in (0, 1): 53 random bits, offset by half a step.
  double uniform() { return (static_cast<double>(g_.next() >> 11) + 0.5) * 0x1.0p-53; }
  // Uniform integer in [0, n), n > 0, without modulo bias.
  std::uint64_t below(std::uint64_t n) { return g_.uniform_to(n - 1); }

 private:
  hal::sim::Xoshiro256 g_;
};

// The standard normal CDF Φ and its inverse. Φ⁻¹ is Acklam's rational approximation (relative
// error 1.15e-9) refined by one Halley step on erfc, which brings it to about 1e-15.
inline double normal_cdf(double x) { return 0.5 * std::erfc(-x / std::sqrt(2.0)); }
double normal_quantile(double p);

}  // namespace ff::campaign
