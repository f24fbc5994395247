#pragma once
// The null-space term variants that the frame benchmarks time for a redundant arm, each set on an
// executive configuration (the forms of firmware/control/null_space.hpp): none, plain joint
// damping, the damped dynamically consistent projection on the six-row task, and the projection
// with the reaction null space on a position-only task. The gains are those of
// sim/scenarios/arm7_singular.yaml and arm7_reach_position.yaml: k = 20 1/s for every joint,
// λ_ε = 0.01, K_φ = 1 1/s, δ the default. Header-only and allocation-free: the host microbench and
// the bare-metal frame-bench image share it, so both time the same four configurations.
#include <cstddef>
#include <cstdint>

#include "ff/firmware/control/null_space.hpp"
#include "ff/firmware/control/tracking_law.hpp"
#include "ff/firmware/executive/executive.hpp"

namespace ff::bench {

enum class NullSpaceVariant : std::uint8_t { kNone, kJointDamping, kProjected, kProjectedReaction };

inline constexpr NullSpaceVariant kNullSpaceVariants[] = {NullSpaceVariant::kNone, NullSpaceVariant::kJointDamping,
                                                          NullSpaceVariant::kProjected,
                                                          NullSpaceVariant::kProjectedReaction};

inline constexpr double kVariantDamping = 20.0;             // k_i, 1/s, every joint
inline constexpr double kVariantSingularEigenvalue = 0.01;  // λ_ε, 1/kg
inline constexpr double kVariantAttitudeGain = 5.0;         // K_φ, 1/s (arm7_reach_position.yaml's)

// The name of a variant as the benchmarks print it (the suffix of the frame's benchmark name).
inline const char* variant_name(NullSpaceVariant v) {
  switch (v) {
    case NullSpaceVariant::kNone: return "none";
    case NullSpaceVariant::kJointDamping: return "joint_damping";
    case NullSpaceVariant::kProjected: return "projected";
    case NullSpaceVariant::kProjectedReaction: return "projected_reaction";
  }
  return "?";
}

// Replaces the configuration's null-space gains and task rows with the variant's: the reaction
// variant acts on the position rows only (a 4-D null space for 7 joints), the others on all six.
template <int N>
void apply_null_space_variant(executive::ExecutiveConfig& config, NullSpaceVariant v) {
  control::NullSpaceGains g;
  const bool reaction = v == NullSpaceVariant::kProjectedReaction;
  if (v == NullSpaceVariant::kJointDamping) g.form = control::NullSpaceForm::kJointDamping;
  if (v == NullSpaceVariant::kProjected || reaction) g.form = control::NullSpaceForm::kProjected;
  if (v != NullSpaceVariant::kNone)
    for (int i = 0; i < N; ++i) g.damping[static_cast<std::size_t>(i)] = kVariantDamping;
  g.singular_eigenvalue = kVariantSingularEigenvalue;
  g.reaction = reaction;
  g.attitude_gain = reaction ? kVariantAttitudeGain : 0.0;
  config.gains.null_space = g;
  config.gains.task_rows =
      reaction ? control::TrackingGains::kPositionRows : control::TrackingGains::kAllTaskRows;
}

}  // namespace ff::bench
