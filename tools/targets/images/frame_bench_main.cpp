// The bare-metal frame-bench image (N = 7): reads stored configurations
// (`freefloat config SCENARIO --mode M --out CONFIG`) through semihosting and, for each, times the
// executive's outer frame with each null-space term (tools/bench/null_space_variants.hpp): the
// configuration's mode, minor_frames_per_outer = 1 (every frame runs the outer law), the
// variant's gains in place of the stored ones. The executive runs on an in-image lockstep port
// holding one fixed, healthy measurement (tools/bench/fixed_measurement.hpp) at each of two poses
// (kPoses: arm7_singular's start and its stretched pose near the singularity), as the host
// microbench's outer-frame cases do at the start.
// Prints per variant the min / median / max instructions of one step() (CMSDK timer; exact under
// qemu -icount shift=0 to within one tick) and exits 0 if every timed frame returned kOk as an
// outer frame, 1 otherwise, 2 on bad input. tools/targets/frame_bench.py runs it.
//
//   qemu-system-arm -M mps2-an500 -nographic -icount shift=0
//     -semihosting-config enable=on,target=native,arg=freefloat-frame-bench,arg=CONFIG[,arg=CONFIG...]
//     -kernel freefloat-frame-bench.elf
#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <new>

#include "ff/firmware/app/stored_config.hpp"
#include "ff/firmware/executive/executive.hpp"
#include "ff/hal/baremetal/board.hpp"
#include "ff/hal/baremetal/cmsdk_timer.hpp"
#include "ff/hal/baremetal/semihosting.hpp"
#include "ff/hal/sim/lockstep_port.hpp"
#include "ff/tools/run/exit_code.hpp"
#include "fixed_measurement.hpp"
#include "image_io.hpp"
#include "null_space_variants.hpp"

namespace sh = ff::hal::baremetal::semihosting;
namespace bm = ff::hal::baremetal;

namespace {

using ff::images::paint_stack;
using ff::images::print;
using ff::images::stack_used_bytes;
using ff::tools::kExitBadInput;
using ff::tools::kExitOk;
using ff::tools::kExitRunFailed;

constexpr int kJoints = 7;
constexpr int kMaxConfigs = 4;
// Timed frames per variant (odd: the median is one sample), after kWarmupFrames untimed ones.
constexpr int kFrames = 101;
constexpr int kWarmupFrames = 2;
constexpr std::uint32_t kBudgetCycles = 300'000;  // a 1 ms frame of a 300 MHz core

// The poses each variant is timed at, degrees (the stored configuration carries no state):
//   start      q0 of sim/scenarios/arm7_singular.yaml and arm7_reach.yaml, far from singular: the
//              projection's exact path (Cholesky factorisations only);
//   stretched  arm7_singular's pose at t = 5 s (projected term, velocity input), near the
//              singularity: Λ⁻¹ has an eigenvalue below λ_ε, the damped path (eigenvalues).
struct Pose {
  const char* name;
  double q_deg[kJoints];
};
constexpr Pose kPoses[] = {
    {"start", {10, 40, -15, -70, 20, 60, -30}},
    {"stretched", {69.1774, 17.0045, -130.1504, 2.0779, 133.1382, 16.2832, -96.7694}},
};

// Static storage without static constructors or destructors: constructed in place per variant.
alignas(ff::model::Model<kJoints>) std::uint8_t model_storage[sizeof(ff::model::Model<kJoints>)];
alignas(ff::executive::Executive<kJoints>) std::uint8_t exec_storage[sizeof(ff::executive::Executive<kJoints>)];
alignas(ff::hal::sim::LockstepPort) std::uint8_t port_storage[sizeof(ff::hal::sim::LockstepPort)];
ff::images::SemihostFile<512> config_file;
ff::app::ControllerConfig<kJoints> config;
ff::model::ModelParams<kJoints> params;
std::uint32_t samples[kFrames];
char cmdline[256] = {};

struct Summary {
  std::uint32_t min = 0, median = 0, max = 0;  // instructions of one outer frame
  bool ok = true;                               // every frame kOk and an outer frame
  ff::executive::ExecutiveStatus status = ff::executive::ExecutiveStatus::kOk;  // the first failure
};

// The semihosting command line's words after the program name, in place: the configurations.
int config_paths(const char* (&paths)[kMaxConfigs]) {
  if (!sh::command_line(cmdline, sizeof cmdline)) return -1;
  int n = -1;  // the first word is the program's name
  char* p = cmdline;
  while (*p != '\0' && n < kMaxConfigs) {
    while (*p == ' ') ++p;
    if (*p == '\0') break;
    if (n >= 0) paths[n] = p;
    ++n;
    while (*p != ' ' && *p != '\0') ++p;
    if (*p == ' ') *p++ = '\0';
  }
  return n < 0 ? 0 : n;
}

// The stored configuration at `path` into `config` and `params`.
bool load_config(const char* path) {
  if (!config_file.open(path)) {
    print("frame-bench: cannot open %s\n", path);
    return false;
  }
  ff::app::Reader in(config_file);
  ff::app::StoredConfigHeader header;
  const char* error = "";
  const bool ok = ff::app::read_config_header(in, header) && header.joints == static_cast<std::uint32_t>(kJoints) &&
                  ff::app::read_config<kJoints>(in, header, config, params, error);
  config_file.close();
  if (!ok) print("frame-bench: %s is not a stored configuration (version %u) for N = %d: %s\n", path,
                 ff::app::kConfigVersion, kJoints, error);
  return ok;
}

// One variant: a fresh model, port and executive on the stored configuration with the variant's
// gains, the outer frame timed kFrames times.
Summary time_variant(bm::CmsdkTimer& timer, ff::bench::NullSpaceVariant v, const Pose& pose) {
  ff::executive::ExecutiveConfig ec = config.executive;
  ec.minor_frames_per_outer = 1;
  ff::bench::apply_null_space_variant<kJoints>(ec, v);
  auto* model = new (model_storage) ff::model::Model<kJoints>(params);
  auto* port = new (port_storage) ff::hal::sim::LockstepPort(kJoints);
  ff::model::JointVector<kJoints> q;
  for (int i = 0; i < kJoints; ++i) q(i) = pose.q_deg[i] * (3.14159265358979323846 / 180.0);
  ff::bench::publish_fixed_measurement<kJoints>(*port, q, 0);
  const ff::executive::Ports ports{port, port, port, nullptr, nullptr, nullptr};
  auto* exec = new (exec_storage) ff::executive::Executive<kJoints>(*model, ec, ports, config.faults);
  Summary s;
  s.status = exec->init();
  s.ok = s.status == ff::executive::ExecutiveStatus::kOk;
  for (int k = 0; s.ok && k < kWarmupFrames + kFrames; ++k) {
    const std::uint32_t t0 = timer.ticks();
    const ff::executive::ExecutiveStatus st = exec->step();
    const std::uint32_t t1 = timer.ticks();
    if (st != ff::executive::ExecutiveStatus::kOk || !exec->last_record().outer_step) {
      s.ok = false;
      s.status = st;
    }
    if (k >= kWarmupFrames) samples[k - kWarmupFrames] = t1 - t0;
  }
  exec->~Executive();
  port->~LockstepPort();
  model->~Model();
  if (!s.ok) return s;
  std::sort(samples, samples + kFrames);
  const std::uint32_t ns_per_tick = 1'000'000'000u / timer.pclk_hz();
  s.min = samples[0] * ns_per_tick;
  s.median = samples[kFrames / 2] * ns_per_tick;
  s.max = samples[kFrames - 1] * ns_per_tick;
  return s;
}

// Every variant on the configuration read last; false if a frame failed.
bool bench_config(bm::CmsdkTimer& timer, const char* path) {
  const bool velocity = config.executive.mode == ff::executive::InputMode::kVelocity;
  print("frame-bench: %s, %s input, N = %d, %d outer frames per variant\n", path, velocity ? "velocity" : "torque",
        kJoints, kFrames);
  bool all_ok = true;
  const std::uint32_t tick_ns = 1'000'000'000u / timer.pclk_hz();
  for (const Pose& pose : kPoses) {
    for (const ff::bench::NullSpaceVariant v : ff::bench::kNullSpaceVariants) {
      const Summary s = time_variant(timer, v, pose);
      if (!s.ok) {
        print("frame: %s %s %s FAILED (%s)\n", velocity ? "velocity" : "torque", ff::bench::variant_name(v), pose.name,
              ff::executive::to_string(s.status));
        all_ok = false;
        continue;
      }
      print("frame: %s %s %s n=%d instructions min %u median %u max %u (+-%u) budget %.2f %%\n",
            velocity ? "velocity" : "torque", ff::bench::variant_name(v), pose.name, kFrames, s.min, s.median, s.max,
            tick_ns, 100.0 * static_cast<double>(s.median) / kBudgetCycles);
    }
  }
  return all_ok;
}

}  // namespace

int main() {
  paint_stack();
  const char* paths[kMaxConfigs] = {};
  const int n = config_paths(paths);
  if (n <= 0) {
    print("frame-bench: usage: -semihosting-config ...,arg=freefloat-frame-bench,arg=CONFIG[,arg=CONFIG...]\n");
    return kExitBadInput;
  }
  bm::CmsdkTimer timer(bm::board::kTimer0Base, bm::board::kSysclkHz);
  timer.start();
  bool all_ok = true;
  for (int i = 0; i < n; ++i) {
    if (!load_config(paths[i])) return kExitBadInput;
    all_ok = bench_config(timer, paths[i]) && all_ok;
  }
  print("stack: high-water mark %u bytes\n", stack_used_bytes());
  print("ram: Model<7> %u + Executive<7> %u + LockstepPort %u bytes\n",
        static_cast<unsigned>(sizeof(ff::model::Model<kJoints>)),
        static_cast<unsigned>(sizeof(ff::executive::Executive<kJoints>)),
        static_cast<unsigned>(sizeof(ff::hal::sim::LockstepPort)));
  print("frame-bench: %s\n", all_ok ? "PASS" : "FAIL");
  return all_ok ? kExitOk : kExitRunFailed;
}
