// The controller image (freefloat-fw.elf, N = 3; freefloat-fw-n7.elf, N = 7): the controller
// application (ff::app::Controller: the CANopen master, the executive, the fault protection) on
// the bare-metal port, its CAN bus a UART speaking slcan (hal/baremetal/uart_slcan_port.hpp). With
// freefloat-sim at the other end of the UART it is the processor in the loop (tools/targets/pil.sh).
//
//   qemu-system-arm -M mps2-an500 -nographic -monitor none -icount shift=0
//     -semihosting-config enable=on,target=native,arg=freefloat-fw,arg=CONFIG[,arg=DURATION_S[,arg=TIMEOUT_S]]
//     -chardev socket,id=can,path=SOCKET,server=on,wait=on -serial chardev:can -kernel freefloat-fw.elf
//
// CONFIG: the stored configuration (`freefloat config SCENARIO --mode M --out CONFIG`, read through
// semihosting; the input mode is in it, so one image serves both modes). DURATION_S: the frames to
// run, in s (default 15). TIMEOUT_S: the longest wait for a frame from the simulator, in s of the
// CMSDK timer (default 2).
//
// The loop is the lockstep loop of the two-process CAN run (tools/run/fw_process.cpp):
//   start-up  startup_tick(t) every 1 ms of controller time, each tick waiting at most 1 ms of timer
//             time for a frame, until the master is operational (or has failed);
//   cycles    begin_cycle(t) (SYNC out: the SYNC is the simulator's clock, t advances 1 ms a cycle),
//             receive() until every frame due has arrived, compute() (warm-up, then one executive
//             step a frame, the RPDOs out), until the configured number of frames has run;
//   end       Controller::stop() (NMT stop: the simulator ends its run), the summary, exit.
// The CMSDK timer measures the instructions of each frame (exact under -icount shift=0: 1 ns of
// emulated time per instruction, 40 ns a tick). A bad link is an error, never a hang: no frame within
// TIMEOUT_S, a malformed slcan line (printed with its error), a UART overrun or a ring overflow.
//
// Exit status: 0 the run completed, 1 it failed (start-up, warm-up, link, timeout), 2 bad input.
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <new>

#include "ff/firmware/app/byte_reader.hpp"
#include "ff/firmware/app/controller.hpp"
#include "ff/firmware/app/stored_config.hpp"
#include "ff/firmware/fault/fault.hpp"
#include "ff/hal/baremetal/board.hpp"
#include "ff/hal/baremetal/cmsdk_timer.hpp"
#include "ff/hal/baremetal/cmsdk_uart.hpp"
#include "ff/hal/baremetal/semihosting.hpp"
#include "ff/hal/baremetal/uart_slcan_port.hpp"
#include "ff/tools/run/exit_code.hpp"
#include "image_io.hpp"
#include "timing_stats.hpp"

#ifndef FF_IMAGE_JOINTS
#define FF_IMAGE_JOINTS 3
#endif

namespace sh = ff::hal::baremetal::semihosting;
namespace bm = ff::hal::baremetal;

namespace {

using ff::tools::kExitBadInput;
using ff::tools::kExitOk;
using ff::tools::kExitRunFailed;
using ff::images::paint_stack;
using ff::images::print;
using ff::images::stack_used_bytes;

constexpr int kJoints = FF_IMAGE_JOINTS;
constexpr std::uint64_t kMs = 1'000'000;
// UART0 at PCLK / 16 (1.5625 Mbaud on the MPS2's 25 MHz): the fastest the CMSDK UART allows, above
// the 1 Mbit/s of the CAN bus it carries. qemu's socket backend ignores the rate.
constexpr std::uint32_t kUartBaudDiv = 16;
// Start-up that has not finished after this much controller time has failed (the master's own
// timeouts are shorter; this bounds a master that keeps waiting).
constexpr std::uint64_t kStartupLimitNs = 10'000 * kMs;


using ff::images::print_timing;
using ff::images::TimingStats;

// A non-negative decimal number ("15", "2.5"); false if `s` is not one.
bool parse_seconds(const char* s, double& out) {
  double v = 0.0, scale = 0.0;
  bool digits = false;
  for (std::size_t i = 0; i < 32 && s[i] != '\0'; ++i) {
    const char c = s[i];
    if (c == '.' && scale == 0.0) {
      scale = 1.0;
    } else if (c >= '0' && c <= '9') {
      digits = true;
      if (scale == 0.0) {
        v = v * 10.0 + (c - '0');
      } else {
        scale *= 0.1;
        v += (c - '0') * scale;
      }
    } else {
      return false;
    }
  }
  out = v;
  return digits;
}

// The command line's words, split in place (at most kMaxWords).
constexpr int kMaxWords = 4;
int split_words(char* line, const char* (&words)[kMaxWords]) {
  int n = 0;
  char* p = line;
  for (std::size_t i = 0; i < 512 && n < kMaxWords; ++i) {
    while (*p == ' ') ++p;
    if (*p == '\0') break;
    words[n++] = p;
    while (*p != ' ' && *p != '\0') ++p;
    if (*p == ' ') *p++ = '\0';
  }
  return n;
}

// Static storage without static constructors or destructors: constructed in place once.
alignas(ff::app::Controller<kJoints>) std::uint8_t controller_storage[sizeof(ff::app::Controller<kJoints>)];
ff::images::SemihostFile<512> config_file;
ff::app::ControllerConfig<kJoints> config;
ff::model::ModelParams<kJoints> params;
bm::CmsdkTimer timer(bm::board::kTimer0Base, bm::board::kSysclkHz);
bm::TimerClock timer_clock(timer);
bm::CmsdkUart uart(bm::board::kUart0Base);
bm::UartSlcanPort port(uart, &timer_clock);
char cmdline[256] = {};

// Polls the UART until a complete line is waiting or `timeout_ns` of timer time has passed. Between
// polls that found nothing it spins a little without touching a peripheral: under qemu every UART
// access takes the emulator's global lock, which the thread that feeds the UART from the socket
// needs too, so polling flat out would slow the link down. (On hardware the pause is far shorter
// than a character time.)
constexpr int kIdleSpins = 256;
bool wait_for_line(std::uint64_t timeout_ns) {
  const std::uint64_t until = timer_clock.now_ns() + timeout_ns;
  for (;;) {
    const std::uint64_t before = port.rx_bytes();
    port.poll();
    if (port.frame_pending()) return true;
    if (port.link_errors().total() != 0) return false;
    if (timer_clock.now_ns() >= until) return false;
    if (port.rx_bytes() == before)
      for (int i = 0; i < kIdleSpins; ++i) asm volatile("nop");
  }
}

void print_link_errors() {
  const bm::SlcanLinkErrors& e = port.link_errors();
  print("link: errors %llu (UART RX overruns %llu, TX overruns %llu, RX ring overflows %llu, malformed lines %llu, "
        "frames refused %llu, frames not encodable %llu)\n",
        static_cast<unsigned long long>(e.total()), static_cast<unsigned long long>(e.rx_overruns),
        static_cast<unsigned long long>(e.tx_overruns), static_cast<unsigned long long>(e.rx_ring_overflows),
        static_cast<unsigned long long>(e.line_errors), static_cast<unsigned long long>(e.tx_refused),
        static_cast<unsigned long long>(e.tx_unencodable));
  if (e.line_errors != 0)
    print("link: last malformed line \"%s\": %s\n", e.last_line.data(), ff::hal::slcan::to_string(e.last_line_error));
}

// A link error ends the run: the controller cannot be trusted with a bus that loses or garbles frames.
bool link_failed(const char* where, long cycle) {
  if (port.link_errors().total() == 0) return false;
  print("freefloat-fw: ERROR: the slcan link failed (%s, cycle %ld)\n", where, cycle);
  print_link_errors();
  return true;
}


// The run's arguments from the semihosting command line: CONFIG [DURATION_S [TIMEOUT_S]].
struct RunArgs {
  const char* path = nullptr;
  double duration_s = 15.0;
  std::uint64_t timeout_ns = 0;
};

int parse_command_line(RunArgs& args) {
  if (!sh::command_line(cmdline, sizeof cmdline)) {
    print("freefloat-fw: no command line (-semihosting-config ...,arg=freefloat-fw,arg=CONFIG[,arg=DURATION_S])\n");
    return kExitBadInput;
  }
  const char* words[kMaxWords] = {};
  const int n_words = split_words(cmdline, words);
  if (n_words < 2) {
    print("freefloat-fw: usage: freefloat-fw CONFIG [DURATION_S [TIMEOUT_S]]\n");
    return kExitBadInput;
  }
  args.path = words[1];
  double timeout_s = 2.0;
  if ((n_words > 2 && !parse_seconds(words[2], args.duration_s)) ||
      (n_words > 3 && !parse_seconds(words[3], timeout_s)) || timeout_s <= 0.0) {
    print("freefloat-fw: bad duration or timeout (seconds, e.g. 15 or 2.5)\n");
    return kExitBadInput;
  }
  args.timeout_ns = static_cast<std::uint64_t>(timeout_s * 1e9);
  return kExitOk;
}

// The stored configuration into `config` and `params`; `velocity` is its input mode.
int load_config(const char* path, bool& velocity) {
  if (!config_file.open(path)) {
    print("freefloat-fw: cannot open %s\n", path);
    return kExitBadInput;
  }
  ff::app::Reader in(config_file);
  ff::app::StoredConfigHeader header;
  if (!ff::app::read_config_header(in, header)) {
    print("freefloat-fw: %s is not a stored configuration (version %u)\n", path, ff::app::kConfigVersion);
    return kExitBadInput;
  }
  if (header.joints != static_cast<std::uint32_t>(kJoints)) {
    print("freefloat-fw: %s is for %u joints; this image is built for N = %d\n", path, header.joints, kJoints);
    return kExitBadInput;
  }
  const char* error = "";
  if (!ff::app::read_config<kJoints>(in, header, config, params, error)) {
    print("freefloat-fw: %s: %s\n", path, error);
    return kExitBadInput;
  }
  config_file.close();
  velocity = header.mode == 1;
  return kExitOk;
}

// Start-up: one tick per millisecond of controller time; `t` ends at the first cycle's time.
int start_up(ff::app::Controller<kJoints>& c, std::uint64_t& t, std::uint64_t& startup_ms) {
  while (!c.operational() && !c.failed()) {
    c.startup_tick(t);
    if (t >= kStartupLimitNs) break;
    wait_for_line(kMs);
    if (link_failed("start-up", -1)) return kExitRunFailed;
    t += kMs;
  }
  if (!c.operational()) {
    char text[200];
    c.describe_failure(text, sizeof text);
    print("freefloat-fw: ERROR: CAN start-up failed after %llu ms: %s\n", static_cast<unsigned long long>(t / kMs), text);
    print_link_errors();
    return kExitRunFailed;
  }
  startup_ms = t / kMs;
  t += kMs;
  return kExitOk;
}

// The timer ticks of each stepped frame: the executive's step, the receive calls of the cycle, and
// both, apart for outer-law frames and inner-loop-only frames.
struct FrameTimings {
  TimingStats step_outer, step_inner, cycle_outer, cycle_inner, receive_outer, receive_inner;
  void add(bool outer, std::uint32_t rx_ticks, std::uint32_t step_ticks) {
    (outer ? step_outer : step_inner).add(step_ticks);
    (outer ? receive_outer : receive_inner).add(rx_ticks);
    (outer ? cycle_outer : cycle_inner).add(rx_ticks + step_ticks);
  }
  void print_all(std::uint32_t ns_per_tick) const {
    print_timing("step outer", step_outer, ns_per_tick);
    print_timing("step inner", step_inner, ns_per_tick);
    print_timing("receive outer", receive_outer, ns_per_tick);
    print_timing("receive inner", receive_inner, ns_per_tick);
    print_timing("cycle outer", cycle_outer, ns_per_tick);
    print_timing("cycle inner", cycle_inner, ns_per_tick);
  }
};

// receive() until every frame due in the cycle has arrived; `rx_ticks` is the time spent in it.
int receive_cycle(ff::app::Controller<kJoints>& c, long cycle, long k, std::uint64_t timeout_ns,
                  std::uint32_t& rx_ticks) {
  rx_ticks = 0;
  for (;;) {
    const std::uint32_t a = timer.ticks();
    const bool complete = c.receive();
    rx_ticks += timer.ticks() - a;
    if (complete) return kExitOk;
    if (link_failed("waiting for the cycle's frames", cycle)) return kExitRunFailed;
    if (!wait_for_line(timeout_ns)) {
      if (link_failed("waiting for the cycle's frames", cycle)) return kExitRunFailed;
      print("freefloat-fw: ERROR: cycle %ld (frame %ld): no frame from the simulator within %llu ms of timer time; "
            "the frames due after SYNC did not arrive\n",
            cycle, k, static_cast<unsigned long long>(timeout_ns / kMs));
      print_link_errors();
      return kExitRunFailed;
    }
  }
}

// The cycles from `t_start` until `frames` frames have run; `k` counts the stepped frames.
int run_cycles(ff::app::Controller<kJoints>& c, std::uint64_t t_start, std::uint64_t t1_ns, long frames,
               std::uint64_t timeout_ns, FrameTimings& timings, long& k) {
  for (long cycle = 0;; ++cycle) {
    c.begin_cycle(t_start + static_cast<std::uint64_t>(cycle) * t1_ns);
    std::uint32_t rx_ticks = 0;
    if (const int code = receive_cycle(c, cycle, k, timeout_ns, rx_ticks); code != kExitOk) return code;
    if (c.running() && k == frames) return kExitOk;
    const std::uint32_t a = timer.ticks();
    const ff::app::CycleOutcome outcome = c.compute();
    const std::uint32_t step_ticks = timer.ticks() - a;
    if (outcome == ff::app::CycleOutcome::kWarmupFailed) {
      char text[200];
      c.describe_failure(text, sizeof text);
      print("freefloat-fw: ERROR: %s\n", text);
      return kExitRunFailed;
    }
    if (outcome == ff::app::CycleOutcome::kStepped) {
      timings.add(c.executive().last_record().outer_step, rx_ticks, step_ticks);
      ++k;
    }
    if (link_failed("compute", cycle)) return kExitRunFailed;
  }
}

// The run's counters, the frame timings, the stack and RAM figures and the link's counters.
void print_report(const ff::app::Controller<kJoints>& c, long k, std::uint64_t startup_ms, const FrameTimings& timings) {
  const std::uint32_t ns_per_tick = 1'000'000'000u / timer.pclk_hz();
  const auto& mc = c.master().counters();
  const auto& ec = c.executive().counters();
  print("freefloat-fw: %ld frames (%llu outer), start-up %llu ms (%llu SDO transfers), %u warm-up cycles, "
        "safety mode %s at the end\n",
        k, static_cast<unsigned long long>(ec.outer_steps), static_cast<unsigned long long>(startup_ms),
        static_cast<unsigned long long>(mc.sdo_transfers), static_cast<unsigned>(c.warmup_cycles()),
        ff::fault::to_string(c.executive().mode()));
  print("freefloat-fw: master: %llu TPDOs, %llu missing, %llu navigation samples, %llu EMCY, %llu send failures, "
        "%llu commands saturated\n",
        static_cast<unsigned long long>(mc.tpdo_received), static_cast<unsigned long long>(mc.tpdo_missing),
        static_cast<unsigned long long>(mc.nav_samples), static_cast<unsigned long long>(mc.emcy_received),
        static_cast<unsigned long long>(mc.send_failures), static_cast<unsigned long long>(mc.command_saturated));
  timings.print_all(ns_per_tick);
  print("stack: high-water mark %u bytes\n", stack_used_bytes());
  print("ram: Controller<%d> %u bytes, UartSlcanPort %u bytes\n", kJoints,
        static_cast<unsigned>(sizeof(ff::app::Controller<kJoints>)), static_cast<unsigned>(sizeof(port)));
  print("link: %llu frames received, %llu sent, %llu bytes received, %llu sent, %llu other lines ignored\n",
        static_cast<unsigned long long>(port.counters().rx_frames),
        static_cast<unsigned long long>(port.counters().tx_frames), static_cast<unsigned long long>(port.rx_bytes()),
        static_cast<unsigned long long>(port.tx_bytes()), static_cast<unsigned long long>(port.ignored_lines()));
  print_link_errors();
}

int run() {
  RunArgs args;
  if (const int code = parse_command_line(args); code != kExitOk) return code;
  bool velocity = false;
  if (const int code = load_config(args.path, velocity); code != kExitOk) return code;
  const double t1 = config.executive.inner_period;
  const auto t1_ns = static_cast<std::uint64_t>(t1 * 1e9 + 0.5);
  const auto frames = static_cast<long>(args.duration_s / t1 + 0.5);
  print("freefloat-fw: %s, %s input, N = %d, %ld frames of %llu us, link timeout %llu ms\n", args.path,
        velocity ? "velocity" : "torque", kJoints, frames, static_cast<unsigned long long>(t1_ns / 1000),
        static_cast<unsigned long long>(args.timeout_ns / kMs));

  timer.start();
  uart.init(kUartBaudDiv);
  auto* c = new (controller_storage) ff::app::Controller<kJoints>(params, config, port);
  if (c->init() != ff::executive::ExecutiveStatus::kOk) {
    print("freefloat-fw: the executive refused the configuration\n");
    return kExitBadInput;
  }
  std::uint64_t t = 0, startup_ms = 0;
  if (const int code = start_up(*c, t, startup_ms); code != kExitOk) return code;
  FrameTimings timings;
  long k = 0;
  if (const int code = run_cycles(*c, t, t1_ns, frames, args.timeout_ns, timings, k); code != kExitOk) return code;
  const bool stopped = c->stop();
  const bool flushed = port.flush();
  print_report(*c, k, startup_ms, timings);
  if (!stopped || !flushed) {
    print("freefloat-fw: ERROR: the NMT stop could not be sent\n");
    return kExitRunFailed;
  }
  if (port.link_errors().total() != 0) return kExitRunFailed;
  print("freefloat-fw: PASS\n");
  return kExitOk;
}

}  // namespace

int main() {
  paint_stack();
  return run();
}
