#pragma once
// Optional per-phase timing hook of the executive.
//
// The executive calls the observer, when one is set in ExecutiveConfig, at the start of a minor
// frame and at the end of each phase that ran in it. The observer owns the time source (a host
// runtime reads CLOCK_MONOTONIC); the executive only marks boundaries, so with no observer the
// cost is one null test per mark. An implementation must not allocate, throw or block: it runs
// inside the 1 kHz frame.
#include <cstdint>

namespace ff::executive {

// The phases of one minor frame, in the order they run. A phase that does not run in a frame
// (the outer law on n-1 of every n frames, the inner loop in torque mode, the write on torque-mode
// frames without an outer step) is not marked.
enum class Phase : std::uint8_t {
  kRead = 0,     // HAL reads of the joints and the navigation sample
  kEstimate,     // base pose carried forward, momentum estimate, kinematics (+ inertia when needed)
  kOuterLaw,     // J*, the tracking law of Eq. (2) (outer frames only)
  kInnerLoop,    // H* and its factorisation at outer frames, C* and Eq. (5) (velocity input only)
  kWrite,        // the command to the joint I/O port
};
inline constexpr int kPhaseCount = 5;

class PhaseObserver {
 public:
  // The frame begins (before the first read).
  virtual void frame_begin() = 0;
  // `phase` has just ended; it began at the previous mark of this frame.
  virtual void phase_end(Phase phase) = 0;

 protected:
  ~PhaseObserver() = default;
};

}  // namespace ff::executive
