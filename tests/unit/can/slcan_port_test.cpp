// SlcanPort (hal/linux) over the links it meets: a pty pair (posix_openpt; the port opens the slave
// by path, as it would a USB adapter's tty), a Unix-domain stream socket pair (adopted) and a
// listening Unix socket (opened by path, as qemu's -serial unix:PATH,server). Frames both ways,
// malformed lines, a full output, peer hang-ups, bad specs, and adapter set-up against scripted
// fake adapters.
#include <gtest/gtest.h>

#include <fcntl.h>
#include <poll.h>
#include <sys/socket.h>
#include <sys/stat.h>
#include <sys/un.h>
#include <termios.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <chrono>
#include <cstdlib>
#include <cstring>
#include <ctime>
#include <filesystem>
#include <functional>
#include <string>
#include <thread>
#include <vector>

#include "ff/hal/linux/slcan_port.hpp"

namespace ff::hal::slcan {
namespace {

using Clock = std::chrono::steady_clock;

std::uint64_t monotonic_ns() {
  timespec ts{};
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<std::uint64_t>(ts.tv_sec) * 1'000'000'000ull + static_cast<std::uint64_t>(ts.tv_nsec);
}

long ms_since(Clock::time_point t0) {
  return static_cast<long>(std::chrono::duration_cast<std::chrono::milliseconds>(Clock::now() - t0).count());
}

void write_all(int fd, const std::string& s) {
  std::size_t done = 0;
  while (done < s.size()) {
    const ssize_t n = ::write(fd, s.data() + done, s.size() - done);
    if (n < 0 && (errno == EINTR || errno == EAGAIN)) {
      pollfd p{fd, POLLOUT, 0};
      ::poll(&p, 1, 100);
      continue;
    }
    ASSERT_GT(n, 0) << std::strerror(errno);
    done += static_cast<std::size_t>(n);
  }
}

// Reads from `fd` until `count` '\r'-terminated lines have arrived or `timeout_ms` passed.
std::vector<std::string> read_lines(int fd, std::size_t count, int timeout_ms = 2000) {
  std::vector<std::string> lines;
  std::string partial;
  const auto t0 = Clock::now();
  while (lines.size() < count && ms_since(t0) < timeout_ms) {
    pollfd p{fd, POLLIN, 0};
    if (::poll(&p, 1, 20) <= 0) continue;
    char buf[4096];
    const ssize_t n = ::read(fd, buf, sizeof buf);
    if (n <= 0) continue;
    for (ssize_t i = 0; i < n; ++i) {
      if (buf[i] == '\r') {
        lines.push_back(partial);
        partial.clear();
      } else {
        partial.push_back(buf[i]);
      }
    }
  }
  return lines;
}

CanFrame frame(std::uint32_t id, std::initializer_list<std::uint8_t> data, std::uint8_t flags = 0) {
  CanFrame f;
  f.id = id;
  f.flags = flags;
  f.len = static_cast<std::uint8_t>(data.size());
  std::size_t i = 0;
  for (const std::uint8_t b : data) f.data[i++] = b;
  return f;
}

// A fresh pty: the master stays with the test, the slave's path goes to the port.
struct Pty {
  Pty() {
    master = ::posix_openpt(O_RDWR | O_NOCTTY);
    if (master < 0 || ::grantpt(master) != 0 || ::unlockpt(master) != 0) return;
    const char* name = ::ptsname(master);
    if (name != nullptr) slave_path = name;
    ::fcntl(master, F_SETFL, ::fcntl(master, F_GETFL, 0) | O_NONBLOCK);
  }
  ~Pty() { close_master(); }
  Pty(const Pty&) = delete;
  Pty& operator=(const Pty&) = delete;
  void close_master() {
    if (master >= 0) ::close(master);
    master = -1;
  }
  int master = -1;
  std::string slave_path;
};

// A temporary directory for socket paths, removed with what is in it.
struct TempDir {
  TempDir() {
    char tmpl[] = "/tmp/ff_slcan_XXXXXX";
    const char* d = ::mkdtemp(tmpl);
    if (d != nullptr) path = d;
  }
  ~TempDir() {
    std::error_code ec;
    if (!path.empty()) std::filesystem::remove_all(path, ec);
  }
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;
  std::string path;
};

int listen_unix(const std::string& path) {
  const int s = ::socket(AF_UNIX, SOCK_STREAM, 0);
  sockaddr_un addr{};
  addr.sun_family = AF_UNIX;
  std::strncpy(addr.sun_path, path.c_str(), sizeof(addr.sun_path) - 1);
  if (::bind(s, reinterpret_cast<const sockaddr*>(&addr), sizeof(addr)) != 0 || ::listen(s, 4) != 0) {
    ::close(s);
    return -1;
  }
  return s;
}

// ---------------------------------------------------------------- over a pty

struct SlcanPty : ::testing::Test {
  void SetUp() override {
    ASSERT_GE(pty.master, 0) << "posix_openpt: " << std::strerror(errno);
    ASSERT_FALSE(pty.slave_path.empty());
    ASSERT_TRUE(port.open(pty.slave_path)) << port.error();
  }
  Pty pty;
  SlcanPort port;
};

TEST_F(SlcanPty, OpensRaw8N1AtTheDefaultRate) {
  EXPECT_TRUE(port.is_open());
  EXPECT_FALSE(port.closed());
  EXPECT_EQ(port.link(), SlcanPort::Link::kTerminal);
  EXPECT_EQ(port.path(), pty.slave_path);
  EXPECT_EQ(port.baud(), 115200u);
  termios t{};
  ASSERT_EQ(tcgetattr(port.fd(), &t), 0);
  EXPECT_EQ(cfgetospeed(&t), static_cast<speed_t>(B115200));
  EXPECT_EQ(t.c_cflag & CSIZE, static_cast<tcflag_t>(CS8));
  EXPECT_EQ(t.c_cflag & (PARENB | CSTOPB | CRTSCTS), 0u);
  EXPECT_EQ(t.c_lflag & (ICANON | ECHO | ISIG), 0u);
  EXPECT_EQ(t.c_iflag & (IXON | IXOFF | ICRNL), 0u);
  EXPECT_EQ(t.c_oflag & OPOST, 0u);
  EXPECT_NE(fcntl(port.fd(), F_GETFL, 0) & O_NONBLOCK, 0);
  EXPECT_EQ(port.state(), BusState::kErrorActive);
}

TEST_F(SlcanPty, BaudSuffix) {
  ASSERT_TRUE(port.open(pty.slave_path + "@1000000")) << port.error();
  EXPECT_EQ(port.baud(), 1000000u);
  EXPECT_EQ(port.path(), pty.slave_path);
  termios t{};
  ASSERT_EQ(tcgetattr(port.fd(), &t), 0);
  EXPECT_EQ(cfgetospeed(&t), static_cast<speed_t>(B1000000));
  EXPECT_EQ(cfgetispeed(&t), static_cast<speed_t>(B1000000));
  for (const char* bad : {"@123", "@", "@fast", "@115200x"}) {
    EXPECT_FALSE(port.open(pty.slave_path + bad)) << bad;
    EXPECT_NE(port.error().find("bad baud rate"), std::string::npos) << port.error();
    EXPECT_NE(port.error().find(pty.slave_path), std::string::npos) << port.error();
    EXPECT_FALSE(port.is_open());
  }
}

TEST_F(SlcanPty, FramesBothWays) {
  ASSERT_EQ(port.send(frame(0x123, {0x11, 0x22, 0x33})), Status::kOk);
  ASSERT_EQ(port.send(frame(0x1ABCDEF0 | CanFrame::kExtendedFlag, {})), Status::kOk);
  ASSERT_EQ(port.send(frame(0x080, {0x07})), Status::kOk);
  EXPECT_EQ(port.counters().tx_frames, 3u);
  const std::vector<std::string> lines = read_lines(pty.master, 3);
  ASSERT_EQ(lines.size(), 3u);
  EXPECT_EQ(lines[0], "t1233112233");
  EXPECT_EQ(lines[1], "T1ABCDEF00");
  EXPECT_EQ(lines[2], "t080107");
  EXPECT_EQ(port.tx_pending(), 0u);

  CanFrame f;
  EXPECT_FALSE(port.receive(f));
  EXPECT_FALSE(port.wait_readable(0));
  const std::uint64_t before = monotonic_ns();
  write_all(pty.master, "t1816AABBCCDDEEFF\rt7000\r");
  ASSERT_TRUE(port.wait_readable(2000));
  const std::uint64_t after = monotonic_ns();
  ASSERT_TRUE(port.receive(f));
  EXPECT_EQ(f.id, 0x181u);
  ASSERT_EQ(f.len, 6);
  EXPECT_EQ(f.data[0], 0xAA);
  EXPECT_EQ(f.data[5], 0xFF);
  EXPECT_GE(f.stamp_ns, before);
  EXPECT_LE(f.stamp_ns, after);
  // The second line came in the same read: queued, so readable at once.
  EXPECT_TRUE(port.wait_readable(0));
  ASSERT_TRUE(port.receive(f));
  EXPECT_EQ(f.id, 0x700u);
  EXPECT_EQ(f.len, 0);
  EXPECT_FALSE(port.receive(f));
  EXPECT_EQ(port.counters().rx_frames, 2u);
  EXPECT_EQ(port.line_errors(), 0u);
}

TEST_F(SlcanPty, PartialLinesAcrossReads) {
  write_all(pty.master, "t12");
  EXPECT_FALSE(port.wait_readable(50));  // no complete line yet
  CanFrame f;
  EXPECT_FALSE(port.receive(f));
  write_all(pty.master, "31AB\r\n");
  ASSERT_TRUE(port.wait_readable(2000));
  ASSERT_TRUE(port.receive(f));
  EXPECT_EQ(f.id, 0x123u);
  EXPECT_EQ(f.data[0], 0xAB);
}

TEST_F(SlcanPty, MalformedLineIsReportedAndTheNextFrameArrives) {
  write_all(pty.master, "t8000\rt1230\r");
  ASSERT_TRUE(port.wait_readable(2000));
  CanFrame f;
  ASSERT_TRUE(port.receive(f));
  EXPECT_EQ(f.id, 0x123u);
  EXPECT_EQ(port.line_errors(), 1u);
  EXPECT_EQ(port.counters().error_frames, 1u);
  EXPECT_EQ(port.last_line_error_kind(), Error::kBadIdentifier);
  EXPECT_EQ(port.last_line_error(), "bad identifier: 't8000'");
  // Control characters are shown escaped.
  write_all(pty.master, "t12\x01\x30\rt1240\r");
  ASSERT_TRUE(port.wait_readable(2000));
  ASSERT_TRUE(port.receive(f));
  EXPECT_EQ(f.id, 0x124u);
  EXPECT_EQ(port.line_errors(), 2u);
  EXPECT_EQ(port.last_line_error(), "bad character: 't12\\x010'");
}

TEST_F(SlcanPty, FullOutputIsRefusedNotBlockedAndDeliveredLater) {
  SlcanOptions o;
  o.tx_buffer_bytes = 512;
  ASSERT_TRUE(port.open(pty.slave_path, o)) << port.error();
  // Nobody reads the master: the pty fills, then the port's buffer, then sends are refused.
  int accepted = 0;
  const auto t0 = Clock::now();
  for (int i = 0; i < 200000 && port.counters().tx_would_block == 0; ++i) {
    CanFrame f = frame(0x200, {0, 0, 0, 0, 0, 0, 0, 0});
    f.data[0] = static_cast<std::uint8_t>(accepted >> 24);
    f.data[1] = static_cast<std::uint8_t>(accepted >> 16);
    f.data[2] = static_cast<std::uint8_t>(accepted >> 8);
    f.data[3] = static_cast<std::uint8_t>(accepted);
    if (port.send(f) == Status::kOk) ++accepted;
  }
  EXPECT_LT(ms_since(t0), 5000) << "send() blocked";
  ASSERT_EQ(port.counters().tx_would_block, 1u);
  EXPECT_GT(port.tx_pending(), 512u - kMaxLine);
  EXPECT_EQ(port.counters().tx_frames, static_cast<std::uint64_t>(accepted));
  // Drain the master while flushing: every accepted frame arrives, in order, whole.
  std::vector<std::string> lines;
  std::string partial;
  const auto t1 = Clock::now();
  while (lines.size() < static_cast<std::size_t>(accepted) && ms_since(t1) < 10000) {
    port.flush();
    char buf[4096];
    const ssize_t n = ::read(pty.master, buf, sizeof buf);
    for (ssize_t i = 0; i < n; ++i) {
      if (buf[i] == '\r') {
        lines.push_back(partial);
        partial.clear();
      } else {
        partial.push_back(buf[i]);
      }
    }
  }
  ASSERT_EQ(lines.size(), static_cast<std::size_t>(accepted));
  EXPECT_EQ(port.tx_pending(), 0u);
  for (int i = 0; i < accepted; ++i) {
    char expect[32];
    std::snprintf(expect, sizeof expect, "t2008%08X00000000", static_cast<unsigned>(i));
    ASSERT_EQ(lines[static_cast<std::size_t>(i)], expect) << "line " << i;
  }
  EXPECT_EQ(port.send(frame(0x201, {})), Status::kOk);
}

TEST_F(SlcanPty, UnrepresentableFramesAreRefused) {
  CanFrame error_frame = frame(CanFrame::kErrorFlag | 0x40, {0, 0, 0, 0, 0, 0, 0, 0});
  EXPECT_EQ(port.send(error_frame), Status::kBusError);
  CanFrame nine = frame(0x123, {1, 2, 3, 4, 5, 6, 7, 8});
  nine.len = 9;
  EXPECT_EQ(port.send(nine), Status::kBusError);
  EXPECT_EQ(port.tx_errors(), 2u);
  EXPECT_EQ(port.counters().tx_frames, 0u);
  EXPECT_EQ(port.counters().tx_would_block, 0u);
}

TEST_F(SlcanPty, MasterClosingIsAHangUp) {
  write_all(pty.master, "t1230\r");
  ASSERT_TRUE(port.wait_readable(2000));
  pty.close_master();
  const auto t0 = Clock::now();
  CanFrame f;
  ASSERT_TRUE(port.receive(f));  // decoded before the hang-up: still delivered
  EXPECT_FALSE(port.wait_readable(5000));
  EXPECT_LT(ms_since(t0), 1000) << "the hang-up took the whole timeout";
  EXPECT_TRUE(port.closed());
  EXPECT_FALSE(port.is_open());
  EXPECT_NE(port.error().find(pty.slave_path), std::string::npos) << port.error();
  EXPECT_NE(port.error().find("hung up"), std::string::npos) << port.error();
  EXPECT_EQ(port.state(), BusState::kBusOff);
  EXPECT_EQ(port.counters().bus_off, 1u);
  EXPECT_EQ(port.send(frame(0x123, {})), Status::kBusError);
  EXPECT_FALSE(port.receive(f));
  EXPECT_FALSE(port.wait_readable(1000));
}

TEST_F(SlcanPty, HangUpSeenByReceiveToo) {
  pty.close_master();
  CanFrame f;
  for (int i = 0; i < 10 && !port.closed(); ++i) EXPECT_FALSE(port.receive(f));
  EXPECT_TRUE(port.closed());
  EXPECT_NE(port.error().find(pty.slave_path), std::string::npos) << port.error();
}

// ---------------------------------------------------------------- over Unix-domain sockets

struct SlcanSocketPair : ::testing::Test {
  void SetUp() override {
    ASSERT_EQ(socketpair(AF_UNIX, SOCK_STREAM, 0, fds), 0) << std::strerror(errno);
    ASSERT_TRUE(port.adopt(fds[0], "pair0")) << port.error();
    fds[0] = -1;  // the port owns it
  }
  void TearDown() override { close_peer(); }
  void close_peer() {
    if (fds[1] >= 0) ::close(fds[1]);
    fds[1] = -1;
  }
  int fds[2] = {-1, -1};
  SlcanPort port;
};

TEST_F(SlcanSocketPair, FramesBothWays) {
  EXPECT_EQ(port.link(), SlcanPort::Link::kSocket);
  const std::uint8_t fd_flags = CanFrame::kFdFlag | CanFrame::kBrsFlag;
  ASSERT_EQ(port.send(frame(0x7FF | CanFrame::kRemoteFlag, {})), Status::kOk);
  CanFrame fd12 = frame(0x321, {0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11}, fd_flags);
  ASSERT_EQ(port.send(fd12), Status::kOk);
  const std::vector<std::string> lines = read_lines(fds[1], 2);
  ASSERT_EQ(lines.size(), 2u);
  EXPECT_EQ(lines[0], "r7FF0");
  EXPECT_EQ(lines[1], "b3219000102030405060708090A0B");

  write_all(fds[1], "R1FFFFFFF8\r\nd1230\r");
  ASSERT_TRUE(port.wait_readable(2000));
  CanFrame f;
  ASSERT_TRUE(port.receive(f));
  EXPECT_EQ(f.id, 0x1FFFFFFFu | CanFrame::kExtendedFlag | CanFrame::kRemoteFlag);
  EXPECT_EQ(f.len, 8);
  ASSERT_TRUE(port.receive(f));
  EXPECT_EQ(f.id, 0x123u);
  EXPECT_EQ(f.flags, CanFrame::kFdFlag);
  EXPECT_FALSE(port.receive(f));
}

TEST_F(SlcanSocketPair, MalformedLineThenFrame) {
  write_all(fds[1], "t123" + std::string(400, '0') + "\rt1231FF\r");
  ASSERT_TRUE(port.wait_readable(2000));
  CanFrame f;
  ASSERT_TRUE(port.receive(f));
  EXPECT_EQ(f.id, 0x123u);
  EXPECT_EQ(f.data[0], 0xFF);
  EXPECT_EQ(port.line_errors(), 1u);
  EXPECT_EQ(port.last_line_error_kind(), Error::kTooLong);
  EXPECT_EQ(port.last_line_error().rfind("line too long: 't1230000", 0), 0u) << port.last_line_error();
  EXPECT_NE(port.last_line_error().find("..."), std::string::npos) << port.last_line_error();
}

TEST_F(SlcanSocketPair, AnswersOutsideSetUp) {
  write_all(fds[1], "\rz\r\x07t1230\r");
  ASSERT_TRUE(port.wait_readable(2000));
  CanFrame f;
  ASSERT_TRUE(port.receive(f));
  EXPECT_EQ(port.nacks(), 1u);
  EXPECT_EQ(port.line_errors(), 0u);
}

TEST_F(SlcanSocketPair, PeerEofIsAHangUp) {
  close_peer();
  const auto t0 = Clock::now();
  EXPECT_FALSE(port.wait_readable(5000));
  EXPECT_LT(ms_since(t0), 1000);
  EXPECT_TRUE(port.closed());
  EXPECT_NE(port.error().find("pair0"), std::string::npos) << port.error();
  EXPECT_NE(port.error().find("end of file"), std::string::npos) << port.error();
  EXPECT_EQ(port.send(frame(0x123, {})), Status::kBusError);
}

TEST_F(SlcanSocketPair, PeerResetIsAHangUp) {
  // The peer closes with our line unread in its queue: the kernel resets the connection.
  ASSERT_EQ(port.send(frame(0x123, {1})), Status::kOk);
  pollfd p{fds[1], POLLIN, 0};
  ASSERT_EQ(::poll(&p, 1, 1000), 1);
  close_peer();
  EXPECT_FALSE(port.wait_readable(5000));
  EXPECT_TRUE(port.closed());
  EXPECT_EQ(port.last_errno(), ECONNRESET) << port.error();
  EXPECT_NE(port.error().find(std::strerror(ECONNRESET)), std::string::npos) << port.error();
}

TEST_F(SlcanSocketPair, WritingToAClosedPeerNeitherKillsNorHangs) {
  close_peer();
  // No SIGPIPE (the test would die), and the hang-up shows within a few sends.
  Status last = Status::kOk;
  for (int i = 0; i < 100 && !port.closed(); ++i) last = port.send(frame(0x123, {1, 2}));
  EXPECT_TRUE(port.closed());
  EXPECT_EQ(last, Status::kBusError);
  EXPECT_EQ(port.last_errno(), EPIPE) << port.error();
}

TEST(SlcanSocket, ConnectsToAListeningSocketByPath) {
  TempDir dir;
  ASSERT_FALSE(dir.path.empty());
  const std::string path = dir.path + "/uart.sock";
  const int listener = listen_unix(path);
  ASSERT_GE(listener, 0) << std::strerror(errno);
  SlcanPort port;
  ASSERT_TRUE(port.open(path)) << port.error();
  EXPECT_EQ(port.link(), SlcanPort::Link::kSocket);
  const int peer = ::accept(listener, nullptr, nullptr);
  ASSERT_GE(peer, 0);
  ASSERT_EQ(port.send(frame(0x601, {0x40, 0x00, 0x10, 0x00, 0, 0, 0, 0})), Status::kOk);
  const std::vector<std::string> lines = read_lines(peer, 1);
  ASSERT_EQ(lines.size(), 1u);
  EXPECT_EQ(lines[0], "t60184000100000000000");
  write_all(peer, "t58184300100001910000\r");
  ASSERT_TRUE(port.wait_readable(2000));
  CanFrame f;
  ASSERT_TRUE(port.receive(f));
  EXPECT_EQ(f.id, 0x581u);
  EXPECT_EQ(f.data[0], 0x43);
  ::close(peer);
  EXPECT_FALSE(port.wait_readable(2000));
  EXPECT_TRUE(port.closed());
  EXPECT_NE(port.error().find(path), std::string::npos);
  ::close(listener);
}

TEST(SlcanSocket, WaitsForASocketThatAppearsLater) {
  TempDir dir;
  const std::string path = dir.path + "/late.sock";
  std::atomic<int> listener{-1};
  std::thread server([&] {
    std::this_thread::sleep_for(std::chrono::milliseconds(150));
    listener = listen_unix(path);
  });
  SlcanPort port;
  SlcanOptions o;
  o.connect_timeout_ms = 5000;
  const auto t0 = Clock::now();
  const bool ok = port.open(path, o);
  const long waited = ms_since(t0);
  server.join();
  ASSERT_TRUE(ok) << port.error();
  EXPECT_GE(waited, 100);
  EXPECT_LT(waited, 4000);
  ASSERT_GE(listener.load(), 0);
  ::close(listener.load());
}

TEST(SlcanSocket, RetriesARefusedConnectionThenGivesUp) {
  // A socket file nobody listens on (a stale one of an earlier run).
  TempDir dir;
  const std::string path = dir.path + "/stale.sock";
  const int s = listen_unix(path);
  ASSERT_GE(s, 0);
  ::close(s);
  SlcanPort port;
  SlcanOptions o;
  o.connect_timeout_ms = 120;
  const auto t0 = Clock::now();
  EXPECT_FALSE(port.open(path, o));
  EXPECT_GE(ms_since(t0), 100);
  EXPECT_NE(port.error().find(path), std::string::npos) << port.error();
  EXPECT_NE(port.error().find(std::strerror(ECONNREFUSED)), std::string::npos) << port.error();
}

// ---------------------------------------------------------------- bad specs

TEST(SlcanOpen, BadSpecsSayWhat) {
  SlcanPort port;
  SlcanOptions quick;
  quick.connect_timeout_ms = 50;
  EXPECT_FALSE(port.open("", quick));
  EXPECT_NE(port.error().find("no device path"), std::string::npos) << port.error();
  EXPECT_FALSE(port.open("@115200", quick));
  EXPECT_NE(port.error().find("no device path"), std::string::npos) << port.error();

  TempDir dir;
  const std::string missing = dir.path + "/nothing-here";
  auto t0 = Clock::now();
  EXPECT_FALSE(port.open(missing, quick));
  EXPECT_GE(ms_since(t0), 40);  // waited for it to appear
  EXPECT_EQ(port.last_errno(), ENOENT);
  EXPECT_NE(port.error().find("'" + missing + "'"), std::string::npos) << port.error();
  EXPECT_NE(port.error().find(std::strerror(ENOENT)), std::string::npos) << port.error();

  // A missing directory cannot fill in: no waiting.
  SlcanOptions slow;
  slow.connect_timeout_ms = 5000;
  t0 = Clock::now();
  EXPECT_FALSE(port.open(dir.path + "/no-dir/uart.sock", slow));
  EXPECT_LT(ms_since(t0), 1000);
  EXPECT_EQ(port.last_errno(), ENOENT);

  const std::string file = dir.path + "/plain";
  std::FILE* fp = std::fopen(file.c_str(), "w");
  ASSERT_NE(fp, nullptr);
  std::fclose(fp);
  EXPECT_FALSE(port.open(file, quick));
  EXPECT_NE(port.error().find("neither a character device"), std::string::npos) << port.error();
  EXPECT_NE(port.error().find(file), std::string::npos) << port.error();

  EXPECT_FALSE(port.open("/dev/null", quick));  // a character device, but not a terminal
  EXPECT_NE(port.error().find("not a terminal"), std::string::npos) << port.error();
  EXPECT_FALSE(port.is_open());
  CanFrame f;
  EXPECT_EQ(port.send(f), Status::kBusError);
  EXPECT_FALSE(port.receive(f));
  EXPECT_FALSE(port.wait_readable(0));
}

// ---------------------------------------------------------------- adapter set-up

// A scripted adapter on `fd`: collects each command line and answers it with answer(command).
class FakeAdapter {
 public:
  FakeAdapter(int fd, std::function<std::string(const std::string&)> answer) : fd_(fd), answer_(std::move(answer)) {
    thread_ = std::thread([this] { run(); });
  }
  ~FakeAdapter() { stop(); }
  FakeAdapter(const FakeAdapter&) = delete;
  FakeAdapter& operator=(const FakeAdapter&) = delete;
  void stop() {
    stop_ = true;
    if (thread_.joinable()) thread_.join();
  }
  std::vector<std::string> commands() {
    stop();
    return commands_;
  }

 private:
  void run() {
    std::string partial;
    while (!stop_) {
      pollfd p{fd_, POLLIN, 0};
      if (::poll(&p, 1, 10) <= 0) continue;
      char buf[256];
      const ssize_t n = ::read(fd_, buf, sizeof buf);
      if (n <= 0) {  // a pty master reads EIO until the slave is open
        std::this_thread::sleep_for(std::chrono::milliseconds(1));
        continue;
      }
      for (ssize_t i = 0; i < n; ++i) {
        if (buf[i] != '\r') {
          partial.push_back(buf[i]);
          continue;
        }
        commands_.push_back(partial);
        const std::string a = answer_(partial);
        if (!a.empty() && ::write(fd_, a.data(), a.size()) != static_cast<ssize_t>(a.size())) return;
        partial.clear();
      }
    }
  }

  int fd_;
  std::function<std::string(const std::string&)> answer_;
  std::atomic<bool> stop_{false};
  std::vector<std::string> commands_;
  std::thread thread_;
};

TEST(SlcanAdapter, SetUpOverAPtyAgainstAnAdapterThatSaysOk) {
  Pty pty;
  ASSERT_GE(pty.master, 0);
  FakeAdapter adapter(pty.master, [](const std::string&) { return std::string("\r"); });
  SlcanPort port;
  SlcanOptions o;
  o.adapter_setup = true;
  ASSERT_TRUE(port.open(pty.slave_path + "@921600", o)) << port.error();
  const std::vector<std::string> got = adapter.commands();
  ASSERT_EQ(got.size(), 3u);
  EXPECT_EQ(got[0], "C");
  EXPECT_EQ(got[1], "S8");
  EXPECT_EQ(got[2], "O");
  // The channel is open: frames flow.
  write_all(pty.master, "t7051" "05\r");
  ASSERT_TRUE(port.wait_readable(2000));
  CanFrame f;
  ASSERT_TRUE(port.receive(f));
  EXPECT_EQ(f.id, 0x705u);
}

TEST(SlcanAdapter, AdapterThatAnswersBel) {
  int fds[2];
  ASSERT_EQ(socketpair(AF_UNIX, SOCK_STREAM, 0, fds), 0);
  FakeAdapter adapter(fds[1], [](const std::string&) { return std::string("\x07"); });
  SlcanPort port;
  SlcanOptions o;
  o.adapter_setup = true;
  EXPECT_FALSE(port.adopt(fds[0], "fake-usb", o));
  // BEL to C is what an adapter with a closed channel says; BEL to S8 is a refusal.
  EXPECT_EQ(port.error(), "slcan adapter on 'fake-usb' refused 'S8' (answered BEL)");
  EXPECT_FALSE(port.is_open());
  const std::vector<std::string> got = adapter.commands();
  ASSERT_EQ(got.size(), 2u);
  EXPECT_EQ(got[1], "S8");
  ::close(fds[1]);
}

TEST(SlcanAdapter, AdapterThatRefusesToOpen) {
  int fds[2];
  ASSERT_EQ(socketpair(AF_UNIX, SOCK_STREAM, 0, fds), 0);
  FakeAdapter adapter(fds[1], [](const std::string& c) { return std::string(c == "O" ? "\x07" : "\r"); });
  SlcanPort port;
  SlcanOptions o;
  o.adapter_setup = true;
  o.bitrate_code = '6';
  EXPECT_FALSE(port.adopt(fds[0], "fake-usb", o));
  EXPECT_EQ(port.error(), "slcan adapter on 'fake-usb' refused 'O' (answered BEL)");
  const std::vector<std::string> got = adapter.commands();
  ASSERT_EQ(got.size(), 3u);
  EXPECT_EQ(got[1], "S6");
  ::close(fds[1]);
}

TEST(SlcanAdapter, SilentAdapterTimesOut) {
  int fds[2];
  ASSERT_EQ(socketpair(AF_UNIX, SOCK_STREAM, 0, fds), 0);
  SlcanPort port;
  SlcanOptions o;
  o.adapter_setup = true;
  o.answer_timeout_ms = 100;
  const auto t0 = Clock::now();
  EXPECT_FALSE(port.adopt(fds[0], "mute", o));
  const long waited = ms_since(t0);
  EXPECT_GE(waited, 90);
  EXPECT_LT(waited, 2000);
  EXPECT_NE(port.error().find("no answer to 'C' within 100 ms"), std::string::npos) << port.error();
  ::close(fds[1]);
}

TEST(SlcanAdapter, UnexpectedAnswerIsNamed) {
  int fds[2];
  ASSERT_EQ(socketpair(AF_UNIX, SOCK_STREAM, 0, fds), 0);
  FakeAdapter adapter(fds[1], [](const std::string& c) { return std::string(c == "S8" ? "V1013\r" : "\r"); });
  SlcanPort port;
  SlcanOptions o;
  o.adapter_setup = true;
  EXPECT_FALSE(port.adopt(fds[0], "odd", o));
  EXPECT_NE(port.error().find("answered 'V1013' to 'S8'"), std::string::npos) << port.error();
  adapter.stop();
  ::close(fds[1]);
}

}  // namespace
}  // namespace ff::hal::slcan
