// freefloat-sim on an slcan serial line (`--bus slcan:PATH`): the test plays the firmware's part
// of a lockstep run over a Unix-domain socket it listens on (as qemu's UART would be) and over a
// pty, with an SlcanPort of its own: NMT reset and the nodes' boot-ups, an SDO upload answered
// before and after a malformed line, a SYNC, NMT stop; the simulator's --candump log of it all at
// lockstep time; a peer hang-up; and the bad specs.
#include <gtest/gtest.h>

#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <sys/socket.h>
#include <sys/un.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <string>
#include <thread>
#include <vector>

#include "ff/hal/canopen/profile.hpp"
#include "ff/hal/canopen/protocol.hpp"
#include "ff/hal/linux/slcan_port.hpp"
#include "ff/hal/log/candump.hpp"

namespace ff::hal::slcan {
namespace {

namespace co = hal::canopen;
namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

constexpr std::uint64_t kMs = 1'000'000;

long ms_since(Clock::time_point t0) {
  return static_cast<long>(std::chrono::duration_cast<std::chrono::milliseconds>(Clock::now() - t0).count());
}

struct TempDir {
  TempDir() {
    char tmpl[] = "/tmp/ff_slcan_sim_XXXXXX";
    const char* d = ::mkdtemp(tmpl);
    if (d != nullptr) path = d;
  }
  ~TempDir() {
    std::error_code ec;
    if (!path.empty()) fs::remove_all(path, ec);
  }
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;
  std::string path;
};

// freefloat-sim as a child process, its stderr collected.
class Sim {
 public:
  explicit Sim(const std::vector<std::string>& args) {
    int err[2];
    if (::pipe(err) != 0) return;
    pid_ = ::fork();
    if (pid_ == 0) {
      ::dup2(err[1], 2);
      ::close(err[0]);
      ::close(err[1]);
      std::vector<char*> argv;
      std::string exe = FF_SIM_EXE;
      argv.push_back(exe.data());
      std::vector<std::string> copy = args;
      for (std::string& a : copy) argv.push_back(a.data());
      argv.push_back(nullptr);
      ::execv(exe.c_str(), argv.data());
      ::_exit(127);
    }
    ::close(err[1]);
    err_fd_ = err[0];
    ::fcntl(err_fd_, F_SETFL, O_NONBLOCK);
  }
  ~Sim() {
    if (pid_ > 0 && !exited_) {
      ::kill(pid_, SIGKILL);
      ::waitpid(pid_, nullptr, 0);
    }
    if (err_fd_ >= 0) ::close(err_fd_);
  }
  Sim(const Sim&) = delete;
  Sim& operator=(const Sim&) = delete;

  // The exit code, or -1 if it has not exited within timeout_ms (then it is killed).
  int wait(int timeout_ms) {
    const auto t0 = Clock::now();
    while (ms_since(t0) < timeout_ms) {
      int status = 0;
      drain_stderr();
      if (::waitpid(pid_, &status, WNOHANG) == pid_) {
        exited_ = true;
        drain_stderr();
        return WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
    }
    return -1;
  }
  const std::string& stderr_text() {
    drain_stderr();
    return stderr_;
  }
  [[nodiscard]] bool started() const { return pid_ > 0; }

 private:
  void drain_stderr() {
    char buf[1024];
    ssize_t n = 0;
    while (err_fd_ >= 0 && (n = ::read(err_fd_, buf, sizeof buf)) > 0) stderr_.append(buf, static_cast<std::size_t>(n));
  }
  pid_t pid_ = -1;
  int err_fd_ = -1;
  bool exited_ = false;
  std::string stderr_;
};

std::vector<std::string> sim_args(const std::string& bus, const std::string& out, const std::string& candump = "") {
  std::vector<std::string> a{FF_SCENARIO, "--mode", "velocity", "--bus", bus, "--out", out, "--timeout", "10"};
  if (!candump.empty()) {
    a.emplace_back("--candump");
    a.push_back(candump);
  }
  return a;
}

int listen_unix(const std::string& path) {
  const int s = ::socket(AF_UNIX, SOCK_STREAM, 0);
  sockaddr_un addr{};
  addr.sun_family = AF_UNIX;
  std::strncpy(addr.sun_path, path.c_str(), sizeof(addr.sun_path) - 1);
  if (::bind(s, reinterpret_cast<const sockaddr*>(&addr), sizeof(addr)) != 0 || ::listen(s, 1) != 0) {
    ::close(s);
    return -1;
  }
  return s;
}

int accept_within(int listener, int timeout_ms) {
  pollfd p{listener, POLLIN, 0};
  if (::poll(&p, 1, timeout_ms) != 1) return -1;
  return ::accept(listener, nullptr, nullptr);
}

CanFrame frame(std::uint32_t id, std::initializer_list<std::uint8_t> data) {
  CanFrame f;
  f.id = id;
  f.len = static_cast<std::uint8_t>(data.size());
  std::size_t i = 0;
  for (const std::uint8_t b : data) f.data[i++] = b;
  return f;
}

// Frames until `count` have arrived or `timeout_ms` has passed.
std::vector<CanFrame> collect(SlcanPort& port, std::size_t count, int timeout_ms) {
  std::vector<CanFrame> got;
  const auto t0 = Clock::now();
  while (got.size() < count && ms_since(t0) < timeout_ms) {
    if (!port.wait_readable(20)) continue;
    CanFrame f;
    while (port.receive(f)) got.push_back(f);
  }
  return got;
}

bool has_boot_ups(const std::vector<CanFrame>& frames) {
  for (const std::uint8_t node : {std::uint8_t{1}, std::uint8_t{2}, std::uint8_t{3}, co::kNavNode}) {
    bool seen = false;
    for (const CanFrame& f : frames) seen = seen || (f.id == co::heartbeat_id(node) && f.len == 1 && f.data[0] == 0x00);
    if (!seen) return false;
  }
  return true;
}

const CanFrame kResetCommunication = frame(co::kNmtId, {0x82, 0x00});
const CanFrame kStopAll = frame(co::kNmtId, {0x02, 0x00});
const CanFrame kSync = frame(co::kSyncId, {0x01});
const CanFrame kReadDeviceType = frame(co::sdo_rx_id(1), {0x40, 0x00, 0x10, 0x00, 0, 0, 0, 0});

void expect_device_type_answer(const std::vector<CanFrame>& got) {
  ASSERT_EQ(got.size(), 1u);
  EXPECT_EQ(got[0].id, co::sdo_tx_id(1));
  ASSERT_EQ(got[0].len, 8);
  EXPECT_EQ(got[0].data[0], 0x43);  // expedited upload, 4 bytes
  EXPECT_EQ(got[0].data[1], 0x00);
  EXPECT_EQ(got[0].data[2], 0x10);
  EXPECT_EQ(got[0].data[3], 0x00);
  EXPECT_EQ(got[0].data[4] | got[0].data[5] << 8, 0x0192);  // CiA 402
}

TEST(SimOverSlcan, LockstepExchangeOverAUnixSocketWithCandump) {
  TempDir dir;
  ASSERT_FALSE(dir.path.empty());
  const std::string sock = dir.path + "/uart.sock";
  const int listener = listen_unix(sock);
  ASSERT_GE(listener, 0) << std::strerror(errno);
  Sim sim(sim_args("slcan:" + sock, dir.path + "/out", dir.path + "/candump.log"));
  ASSERT_TRUE(sim.started());
  const int fd = accept_within(listener, 10000);
  ::close(listener);
  ASSERT_GE(fd, 0) << "freefloat-sim never connected: " << sim.stderr_text();
  SlcanPort fw;
  ASSERT_TRUE(fw.adopt(fd, "firmware")) << fw.error();

  // Power-on boot-ups, then the boot-ups after NMT reset communication.
  EXPECT_TRUE(has_boot_ups(collect(fw, 4, 5000))) << sim.stderr_text();
  ASSERT_EQ(fw.send(kResetCommunication), Status::kOk);
  EXPECT_TRUE(has_boot_ups(collect(fw, 4, 5000)));
  // An SDO upload of the device type, then a malformed line and the same upload: still answered.
  ASSERT_EQ(fw.send(kReadDeviceType), Status::kOk);
  expect_device_type_answer(collect(fw, 1, 5000));
  ASSERT_EQ(fw.tx_pending(), 0u);
  const char garbage[] = "t8000\rT12\r";
  ASSERT_EQ(::write(fw.fd(), garbage, sizeof garbage - 1), static_cast<ssize_t>(sizeof garbage - 1));
  ASSERT_EQ(fw.send(kReadDeviceType), Status::kOk);
  expect_device_type_answer(collect(fw, 1, 5000));
  // An RPDO1 for node 5, which no emulator serves: over SocketCAN the kernel's filters would drop
  // it; here the simulator's own filter must, or it would take it for the run's first RPDO1.
  ASSERT_EQ(fw.send(frame(co::rpdo_id(1, 5), {1, 2, 3, 4})), Status::kOk);
  // One SYNC (the nodes are pre-operational: no PDOs), then NMT stop ends the run.
  ASSERT_EQ(fw.send(kSync), Status::kOk);
  ASSERT_EQ(fw.send(kStopAll), Status::kOk);
  ASSERT_EQ(sim.wait(20000), 0) << sim.stderr_text();
  std::FILE* csv = std::fopen((dir.path + "/out/log.csv").c_str(), "r");
  ASSERT_NE(csv, nullptr);
  int csv_lines = 0;
  for (int c = std::fgetc(csv); c != EOF; c = std::fgetc(csv)) csv_lines += c == '\n' ? 1 : 0;
  std::fclose(csv);
  EXPECT_EQ(csv_lines, 1) << "the run's frame 0 began: the frame for node 5 reached the nodes' logic";
  EXPECT_TRUE(fs::exists(dir.path + "/out/summary.json"));
  EXPECT_EQ(fw.line_errors(), 0u);

  std::vector<log::CandumpRecord> recs;
  std::string error;
  ASSERT_TRUE(log::read_candump(dir.path + "/candump.log", recs, error)) << error;
  // Sent: 4 boot-ups twice, 2 SDO answers; received: reset, 2 uploads, node 5's RPDO (logged: it
  // came over the link), SYNC, stop. The malformed lines are no frames.
  ASSERT_EQ(recs.size(), 8u + 2u + 6u);
  EXPECT_EQ(recs[13].frame.id, co::rpdo_id(1, 5));
  std::uint64_t last = 0;
  int boot_ups = 0, uploads = 0, answers = 0;
  std::uint64_t sync_t = 0, stop_t = 0, upload_t = 0;
  for (const log::CandumpRecord& r : recs) {
    EXPECT_EQ(r.interface_name, "slcan0");
    EXPECT_GE(r.time_ns, last) << "time went back at line " << r.line;
    last = r.time_ns;
    EXPECT_EQ(r.time_ns % kMs, 0u) << "not on the simulator's 1 ms grid, line " << r.line;
    const std::uint32_t id = r.frame.can_id();
    if (id == co::heartbeat_id(1) || id == co::heartbeat_id(2) || id == co::heartbeat_id(3) || id == co::heartbeat_id(co::kNavNode)) ++boot_ups;
    if (id == co::sdo_rx_id(1)) {
      ++uploads;
      upload_t = r.time_ns;
    }
    if (id == co::sdo_tx_id(1)) {
      ++answers;
      EXPECT_EQ(r.time_ns, upload_t) << "an answer is sent at the time of its request's batch";
    }
    if (id == co::kSyncId) sync_t = r.time_ns;
    if (id == co::kNmtId && r.frame.data[0] == 0x02) stop_t = r.time_ns;
  }
  EXPECT_EQ(boot_ups, 8);
  EXPECT_EQ(uploads, 2);
  EXPECT_EQ(answers, 2);
  EXPECT_EQ(recs.front().time_ns, 0u);  // the power-on boot-ups at the plant's time 0
  EXPECT_EQ(recs[4].frame.id, co::kNmtId);  // the NMT reset, then its boot-ups
  EXPECT_EQ(recs[4].frame.data[0], 0x82);
  EXPECT_EQ(recs[5].time_ns, recs[4].time_ns);
  ASSERT_GT(sync_t, 0u);
  EXPECT_EQ(stop_t, sync_t + kMs) << "one lockstep cycle after the SYNC";
}

TEST(SimOverSlcan, OverAPty) {
  const int master = ::posix_openpt(O_RDWR | O_NOCTTY);
  ASSERT_GE(master, 0);
  ASSERT_EQ(::grantpt(master), 0);
  ASSERT_EQ(::unlockpt(master), 0);
  const std::string slave = ::ptsname(master);
  // Hold the slave open too, so that the master does not read EIO before the simulator opens it.
  const int hold = ::open(slave.c_str(), O_RDWR | O_NOCTTY);
  ASSERT_GE(hold, 0);
  TempDir dir;
  Sim sim(sim_args("slcan:" + slave + "@1000000", dir.path + "/out"));
  SlcanPort fw;
  ASSERT_TRUE(fw.adopt(master, "pty-master")) << fw.error();
  EXPECT_TRUE(has_boot_ups(collect(fw, 4, 5000))) << sim.stderr_text();
  ASSERT_EQ(fw.send(kReadDeviceType), Status::kOk);
  expect_device_type_answer(collect(fw, 1, 5000));
  ASSERT_EQ(fw.send(kSync), Status::kOk);
  ASSERT_EQ(fw.send(kStopAll), Status::kOk);
  EXPECT_EQ(sim.wait(20000), 0) << sim.stderr_text();
  ::close(hold);
}

TEST(SimOverSlcan, PeerHangUpEndsTheRunAtOnce) {
  TempDir dir;
  const std::string sock = dir.path + "/uart.sock";
  const int listener = listen_unix(sock);
  ASSERT_GE(listener, 0);
  Sim sim(sim_args("slcan:" + sock, dir.path + "/out"));
  const int fd = accept_within(listener, 10000);
  ::close(listener);
  ASSERT_GE(fd, 0) << sim.stderr_text();
  SlcanPort fw;
  ASSERT_TRUE(fw.adopt(fd, "firmware")) << fw.error();
  ASSERT_TRUE(has_boot_ups(collect(fw, 4, 5000)));
  fw.close();  // the firmware goes away
  const auto t0 = Clock::now();
  EXPECT_EQ(sim.wait(8000), 1) << sim.stderr_text();
  EXPECT_LT(ms_since(t0), 5000) << "waited for --timeout instead of seeing the hang-up";
  EXPECT_NE(sim.stderr_text().find("hung up"), std::string::npos) << sim.stderr_text();
  EXPECT_NE(sim.stderr_text().find(sock), std::string::npos) << sim.stderr_text();
}

TEST(SimOverSlcan, BadSpecsAreExitCode2NamingThem) {
  TempDir dir;
  {
    Sim sim(sim_args("slcan:", dir.path + "/out"));
    EXPECT_EQ(sim.wait(10000), 2);
    EXPECT_NE(sim.stderr_text().find("--bus slcan:"), std::string::npos) << sim.stderr_text();
    EXPECT_NE(sim.stderr_text().find("no device path"), std::string::npos) << sim.stderr_text();
  }
  {
    const std::string missing = dir.path + "/no-such-dir/uart.sock";
    const auto t0 = Clock::now();
    Sim sim(sim_args("slcan:" + missing, dir.path + "/out"));
    EXPECT_EQ(sim.wait(10000), 2);
    EXPECT_LT(ms_since(t0), 1500);  // a missing directory is not waited for
    EXPECT_NE(sim.stderr_text().find("'" + missing + "'"), std::string::npos) << sim.stderr_text();
  }
  {
    const std::string absent = dir.path + "/absent.sock";
    Sim sim(sim_args("slcan:" + absent, dir.path + "/out"));
    EXPECT_EQ(sim.wait(10000), 2);
    EXPECT_NE(sim.stderr_text().find("'" + absent + "'"), std::string::npos) << sim.stderr_text();
    EXPECT_NE(sim.stderr_text().find(std::strerror(ENOENT)), std::string::npos) << sim.stderr_text();
  }
  {
    Sim sim(sim_args("slcan:/dev/null@9600", dir.path + "/out"));
    EXPECT_EQ(sim.wait(10000), 2);
    EXPECT_NE(sim.stderr_text().find("not a terminal"), std::string::npos) << sim.stderr_text();
  }
  {
    Sim sim(sim_args("slcan:/dev/null@12345", dir.path + "/out"));
    EXPECT_EQ(sim.wait(10000), 2);
    EXPECT_NE(sim.stderr_text().find("bad baud rate '12345'"), std::string::npos) << sim.stderr_text();
  }
}

}  // namespace
}  // namespace ff::hal::slcan
