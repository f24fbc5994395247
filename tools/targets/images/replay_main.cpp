// The bare-metal replay image (N = 3): reads a replay input file (tools/targets/make_replay_input)
// through semihosting, runs the CANopen master and the executive on it cycle by cycle, and
// compares every frame the firmware sends with the recorded run's. Prints the counts, the first
// mismatch if any, the instructions per step (CMSDK timer; exact under qemu -icount shift=0) and
// the stack high-water mark, and exits 0 if every frame is equal, 1 otherwise, 2 on bad input.
//
//   qemu-system-arm -M mps2-an500 -nographic -icount shift=0
//     -semihosting-config enable=on,target=native,arg=freefloat-replay,arg=INPUT -kernel freefloat-replay.elf
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <new>

#include "ff/hal/baremetal/board.hpp"
#include "ff/hal/baremetal/cmsdk_timer.hpp"
#include "ff/hal/baremetal/semihosting.hpp"
#include "ff/tools/run/exit_code.hpp"
#include "image_io.hpp"
#include "replay_engine.hpp"

namespace sh = ff::hal::baremetal::semihosting;
namespace bm = ff::hal::baremetal;
namespace rp = ff::replay;


namespace {

using ff::images::paint_stack;
using ff::images::print;
using ff::images::print_timing;
using ff::images::stack_used_bytes;
using ff::tools::kExitBadInput;
using ff::tools::kExitOk;
using ff::tools::kExitRunFailed;

constexpr int kJoints = 3;



class TimerSource final : public rp::StepTimer {
 public:
  explicit TimerSource(bm::CmsdkTimer& t) : timer_(t) {}
  std::uint32_t ticks() override { return timer_.ticks(); }

 private:
  bm::CmsdkTimer& timer_;
};

// Static storage without static constructors or destructors: constructed in place once.
alignas(rp::Replay<kJoints>) std::uint8_t replay_storage[sizeof(rp::Replay<kJoints>)];
ff::images::SemihostFile<4096> input;
ff::model::ModelParams<kJoints> params;
rp::Setup<kJoints> setup;


// The input file named on the semihosting command line (its last word): header, set-up and params.
int open_input(const char*& path) {
  static char cmdline[256] = {};
  if (!sh::command_line(cmdline, sizeof cmdline)) {
    print("replay: no command line (give the input file with -semihosting-config ...,arg=IMAGE,arg=INPUT)\n");
    return kExitBadInput;
  }
  path = cmdline;
  for (char* c = cmdline; *c != '\0'; ++c)
    if (*c == ' ') path = c + 1;
  if (!input.open(path)) {
    print("replay: cannot open %s\n", path);
    return kExitBadInput;
  }
  return kExitOk;
}

// What the replay found: the frames and commands compared, the first mismatch, the timings, the
// stack and RAM figures.
void print_result(const rp::Result& r, std::uint32_t ns_per_tick) {
  print("replay: %u start-up polls, %u cycles, %u executive steps (%u outer)\n", r.startup_polls, r.cycles, r.steps,
        r.outer_steps);
  print("replay: firmware frames %llu/%llu equal; RPDO payloads %llu/%llu bit-exact; frames fed %llu\n",
        static_cast<unsigned long long>(r.frames_out_equal), static_cast<unsigned long long>(r.frames_out),
        static_cast<unsigned long long>(r.rpdo_equal), static_cast<unsigned long long>(r.rpdo_frames),
        static_cast<unsigned long long>(r.frames_in));
  print("replay: commands (doubles) %llu/%llu bit-identical to the host's, max |difference| %.3e (cycle %u)\n",
        static_cast<unsigned long long>(r.commands_bit_equal), static_cast<unsigned long long>(r.commands),
        r.max_command_diff, r.max_command_diff_cycle);
  if (r.have_mismatch) {
    char want[40] = "-", got[40] = "-";
    if (!r.first.missing) rp::format_frame(r.first.got, got, sizeof got);
    if (!r.first.extra) rp::format_frame(r.first.expected, want, sizeof want);
    print("replay: FIRST MISMATCH record %u (%c, t = %llu ns), frame %u: recorded %s, firmware %s; %llu mismatches\n",
          r.first.record, r.first.kind, static_cast<unsigned long long>(r.first.t_ns), static_cast<unsigned>(r.first.index),
          want, got, static_cast<unsigned long long>(r.mismatches));
  }
  if (r.stepped_mismatches != 0)
    print("replay: the executive ran in %llu cycles where the recorded one did not (or not where it did)\n",
          static_cast<unsigned long long>(r.stepped_mismatches));
  print_timing("poll outer", r.poll_outer, ns_per_tick);
  print_timing("poll inner", r.poll_inner, ns_per_tick);
  print_timing("step outer", r.step_outer, ns_per_tick);
  print_timing("step inner", r.step_inner, ns_per_tick);
  print_timing("cycle outer", r.cycle_outer, ns_per_tick);
  print_timing("cycle inner", r.cycle_inner, ns_per_tick);
  print("stack: high-water mark %u bytes\n", stack_used_bytes());
  print("ram: firmware objects Model<3> %u + CanopenMaster<3> %u + Executive<3> %u bytes; replay harness %u bytes\n",
        static_cast<unsigned>(sizeof(ff::model::Model<kJoints>)),
        static_cast<unsigned>(sizeof(ff::canopen::CanopenMaster<kJoints>)),
        static_cast<unsigned>(sizeof(ff::executive::Executive<kJoints>)),
        static_cast<unsigned>(sizeof(rp::Replay<kJoints>) - sizeof(ff::model::Model<kJoints>) -
                              sizeof(ff::canopen::CanopenMaster<kJoints>) - sizeof(ff::executive::Executive<kJoints>) +
                              sizeof(input) + sizeof(params) + sizeof(setup)));
  print("replay: %s\n", r.passed() ? "PASS" : "FAIL");
}

}  // namespace

int main() {
  paint_stack();
  const char* path = nullptr;
  if (const int code = open_input(path); code != kExitOk) return code;
  rp::Reader in(input);
  rp::Header header;
  if (!rp::read_header(in, header)) {
    print("replay: %s is not a replay input of version %u\n", path, rp::kVersion);
    return kExitBadInput;
  }
  if (!rp::read_setup<kJoints>(in, header, setup, params)) {
    print("replay: %s: %s (this image: N = %d)\n", path, setup.error, kJoints);
    return kExitBadInput;
  }
  print("replay: %s, %s input, N = %d: %u start-up polls, %u cycles\n", path, header.mode == 1 ? "velocity" : "torque",
        kJoints, setup.startup_records, setup.cycle_records);

  bm::CmsdkTimer timer(bm::board::kTimer0Base, bm::board::kSysclkHz);
  timer.start();
  TimerSource timer_source(timer);
  auto* replay = new (replay_storage) rp::Replay<kJoints>(params, setup);
  const rp::Result r = replay->run(in, &timer_source);
  if (r.error != nullptr) {
    char fault[160];
    ff::canopen::describe(r.fault, fault, sizeof fault);
    print("replay: ERROR after %u records: %s (master: %s)\n", r.records, r.error, fault);
    return kExitBadInput;
  }
  print_result(r, 1'000'000'000u / timer.pclk_hz());
  return r.passed() ? kExitOk : kExitRunFailed;
}
