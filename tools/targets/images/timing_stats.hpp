#pragma once
// Min / mean / max of a per-frame count (CMSDK timer ticks), kept without storing the samples: what
// the images report of the parts of each frame.
#include <cstdint>

namespace ff::images {

struct TimingStats {
  std::uint64_t count = 0, sum = 0;
  std::uint32_t max = 0, min = 0xFFFFFFFFu;
  void add(std::uint32_t t) {
    ++count;
    sum += t;
    if (t > max) max = t;
    if (t < min) min = t;
  }
};

}  // namespace ff::images
