// Probes, one by one, every socket call that hal/linux/socketcan_port.cpp makes on a CAN interface,
// and prints one line per call: "probe <what>: ok" or "probe <what>: FAILED <errno text>". Then it
// exchanges frames between two sockets with the calls that worked, and checks what arrives (payload,
// the kernel time stamp in the control message, the source address, the receive filter).
//
// Built for the host and, statically, for aarch64 (tools/targets/aarch64_loop.sh --probe), to see
// what a program under qemu-user gets from the kernel's AF_CAN: qemu translates each system call
// and each socket option it knows, and refuses the others.
//
//   canprobe [IFNAME]   exit 0: every call and check passed
//                       exit 3: frames went across, but some socket options were refused (listed)
//                       exit 1: frames did not go across; exit 2: no CAN at all
#include <linux/can.h>
#include <linux/can/error.h>
#include <linux/can/raw.h>
#include <net/if.h>
#include <poll.h>
#include <sys/ioctl.h>
#include <sys/socket.h>
#include <sys/uio.h>
#include <unistd.h>

#include <cerrno>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <ctime>

namespace {

int failures = 0;       // calls or checks that failed
int exchange_failures = 0;  // of them, those that stop frames from going across

bool report(const char* what, bool ok, int e, bool essential = false) {
  if (ok) {
    std::printf("probe %-54s ok\n", what);
  } else {
    std::printf("probe %-54s FAILED %s (errno %d)\n", what, std::strerror(e), e);
    ++failures;
    if (essential) ++exchange_failures;
  }
  std::fflush(stdout);
  return ok;
}

bool set_int(int fd, int level, int name, int value, const char* what) {
  const int r = setsockopt(fd, level, name, &value, sizeof value);
  return report(what, r == 0, errno);
}

struct Sock {
  int fd = -1;
  bool filter = false, fd_frames = false, timestamps = false;
};

Sock open_socket(const char* ifname, int& ifindex, int& mtu, bool with_filter) {
  Sock s;
  s.fd = socket(PF_CAN, SOCK_RAW | SOCK_NONBLOCK | SOCK_CLOEXEC, CAN_RAW);
  if (!report("socket(PF_CAN, SOCK_RAW|NONBLOCK|CLOEXEC, CAN_RAW)", s.fd >= 0, errno, true)) return s;
  ifreq ifr{};
  std::strncpy(ifr.ifr_name, ifname, IFNAMSIZ - 1);
  if (!report("ioctl(SIOCGIFINDEX)", ioctl(s.fd, SIOCGIFINDEX, &ifr) == 0, errno, true)) return s;
  ifindex = ifr.ifr_ifindex;
  report("ioctl(SIOCGIFMTU)", ioctl(s.fd, SIOCGIFMTU, &ifr) == 0, errno);
  mtu = ifr.ifr_mtu;
  report("ioctl(SIOCGIFFLAGS)", ioctl(s.fd, SIOCGIFFLAGS, &ifr) == 0 && (ifr.ifr_flags & IFF_UP) != 0, errno);
  if (with_filter) {
    // Two filters as the firmware sets them (exact standard identifiers): 0x181 and 0x281.
    can_filter f[2] = {{0x181, CAN_SFF_MASK | CAN_EFF_FLAG | CAN_RTR_FLAG}, {0x281, CAN_SFF_MASK | CAN_EFF_FLAG | CAN_RTR_FLAG}};
    s.filter = report("setsockopt(SOL_CAN_RAW, CAN_RAW_FILTER)", setsockopt(s.fd, SOL_CAN_RAW, CAN_RAW_FILTER, f, sizeof f) == 0,
                      errno);
  }
  const can_err_mask_t mask = CAN_ERR_TX_TIMEOUT | CAN_ERR_BUSOFF | CAN_ERR_CRTL;
  report("setsockopt(SOL_CAN_RAW, CAN_RAW_ERR_FILTER)", setsockopt(s.fd, SOL_CAN_RAW, CAN_RAW_ERR_FILTER, &mask, sizeof mask) == 0,
         errno);
  set_int(s.fd, SOL_CAN_RAW, CAN_RAW_LOOPBACK, 1, "setsockopt(SOL_CAN_RAW, CAN_RAW_LOOPBACK)");
  set_int(s.fd, SOL_CAN_RAW, CAN_RAW_RECV_OWN_MSGS, 0, "setsockopt(SOL_CAN_RAW, CAN_RAW_RECV_OWN_MSGS)");
  if (mtu == static_cast<int>(CANFD_MTU))
    s.fd_frames = set_int(s.fd, SOL_CAN_RAW, CAN_RAW_FD_FRAMES, 1, "setsockopt(SOL_CAN_RAW, CAN_RAW_FD_FRAMES)");
  s.timestamps = set_int(s.fd, SOL_SOCKET, SO_TIMESTAMPNS, 1, "setsockopt(SOL_SOCKET, SO_TIMESTAMPNS)");
  set_int(s.fd, SOL_SOCKET, SO_RXQ_OVFL, 1, "setsockopt(SOL_SOCKET, SO_RXQ_OVFL)");
  set_int(s.fd, SOL_SOCKET, SO_RCVBUF, 1 << 18, "setsockopt(SOL_SOCKET, SO_RCVBUF)");
  set_int(s.fd, SOL_SOCKET, SO_SNDBUF, 1 << 16, "setsockopt(SOL_SOCKET, SO_SNDBUF)");
  sockaddr_can addr{};
  addr.can_family = AF_CAN;
  addr.can_ifindex = ifindex;
  report("bind(sockaddr_can)", bind(s.fd, reinterpret_cast<const sockaddr*>(&addr), sizeof addr) == 0, errno, true);
  sockaddr_can back{};
  socklen_t len = sizeof back;
  const bool named = getsockname(s.fd, reinterpret_cast<sockaddr*>(&back), &len) == 0;
  report("getsockname: AF_CAN and the interface index", named && back.can_family == AF_CAN && back.can_ifindex == ifindex,
         named ? EINVAL : errno);
  return s;
}

// Receives one frame (waits up to 2 s); checks its identifier and the control messages.
bool receive(const Sock& s, canid_t want, int ifindex, bool want_stamp, const char* what) {
  pollfd p{s.fd, POLLIN, 0};
  if (!report(what, poll(&p, 1, 2000) == 1, ETIMEDOUT, true)) return false;
  canfd_frame cf{};
  iovec iov{&cf, sizeof cf};
  alignas(cmsghdr) char control[CMSG_SPACE(sizeof(timespec)) + CMSG_SPACE(sizeof(std::uint32_t)) + 64];
  sockaddr_can from{};
  msghdr msg{};
  msg.msg_name = &from;
  msg.msg_namelen = sizeof from;
  msg.msg_iov = &iov;
  msg.msg_iovlen = 1;
  msg.msg_control = control;
  msg.msg_controllen = sizeof control;
  const ssize_t n = recvmsg(s.fd, &msg, MSG_DONTWAIT);
  if (!report("recvmsg", n > 0, errno, true)) return false;
  std::printf("      %zd bytes, id 0x%X, len %u, data[0] 0x%02X\n", n, cf.can_id, cf.len, cf.data[0]);
  report("recvmsg: the identifier sent", cf.can_id == want, EINVAL, true);
  // The kernel fills the address up to can_ifindex (8 bytes), not the whole sockaddr_can.
  report("recvmsg: source address AF_CAN and the interface index",
         msg.msg_namelen >= 8 && from.can_family == AF_CAN && from.can_ifindex == ifindex, EINVAL);
  bool stamp = false, ovfl = false;
  for (cmsghdr* c = CMSG_FIRSTHDR(&msg); c != nullptr; c = CMSG_NXTHDR(&msg, c)) {
    if (c->cmsg_level != SOL_SOCKET) continue;
    if (c->cmsg_type == SCM_TIMESTAMPNS && c->cmsg_len >= CMSG_LEN(sizeof(timespec))) {
      timespec ts{};
      std::memcpy(&ts, CMSG_DATA(c), sizeof ts);
      timespec now{};
      clock_gettime(CLOCK_REALTIME, &now);
      const double age = static_cast<double>(now.tv_sec - ts.tv_sec) + 1e-9 * static_cast<double>(now.tv_nsec - ts.tv_nsec);
      stamp = age >= 0.0 && age < 10.0;
      std::printf("      SCM_TIMESTAMPNS %lld.%09ld (%.6f s old)\n", static_cast<long long>(ts.tv_sec), ts.tv_nsec, age);
    } else if (c->cmsg_type == SO_RXQ_OVFL) {
      ovfl = true;
    }
  }
  if (want_stamp) report("recvmsg: SCM_TIMESTAMPNS control message, a plausible time", stamp, EINVAL);
  // The kernel adds the drop count only once a frame has been dropped.
  std::printf("      SO_RXQ_OVFL control message %s\n", ovfl ? "present" : "absent (none is sent before a drop)");
  return true;
}

}  // namespace

int main(int argc, char** argv) {
  const char* ifname = argc > 1 ? argv[1] : "vcan0";
  int probe = socket(PF_CAN, SOCK_RAW, CAN_RAW);
  if (probe < 0) {
    std::printf("probe socket(PF_CAN): FAILED %s: no CAN here\n", std::strerror(errno));
    return 2;
  }
  close(probe);
  int ifindex = 0, mtu = 0;
  std::printf("-- receiver (with a filter for 0x181 and 0x281)\n");
  const Sock rx = open_socket(ifname, ifindex, mtu, true);
  std::printf("-- sender\n");
  const Sock tx = open_socket(ifname, ifindex, mtu, false);
  std::printf("-- %s: index %d, mtu %d\n", ifname, ifindex, mtu);
  if (rx.fd < 0 || tx.fd < 0) return 1;

  can_frame f{};
  f.can_id = 0x181;
  f.len = 8;
  for (int i = 0; i < 8; ++i) f.data[i] = static_cast<__u8>(0x10 + i);
  report("send(classic frame 0x181)", send(tx.fd, &f, sizeof f, MSG_DONTWAIT | MSG_NOSIGNAL) == sizeof f, errno, true);
  receive(rx, 0x181, ifindex, rx.timestamps, "poll: the classic frame arrives");

  // sendto with an explicit address (the kernel takes the interface from it).
  sockaddr_can to{};
  to.can_family = AF_CAN;
  to.can_ifindex = ifindex;
  f.can_id = 0x281;
  report("sendto(sockaddr_can, frame 0x281)",
         sendto(tx.fd, &f, sizeof f, MSG_DONTWAIT, reinterpret_cast<const sockaddr*>(&to), sizeof to) == sizeof f, errno);
  receive(rx, 0x281, ifindex, rx.timestamps, "poll: the frame sent with sendto arrives");

  // 0x123 is outside the receiver's filter: with the kernel's filter only 0x181 after it arrives;
  // without it (refused) both arrive, and a filter in user space has to drop 0x123.
  f.can_id = 0x123;
  send(tx.fd, &f, sizeof f, MSG_DONTWAIT);
  f.can_id = 0x181;
  send(tx.fd, &f, sizeof f, MSG_DONTWAIT);
  if (rx.filter) {
    receive(rx, 0x181, ifindex, rx.timestamps, "filter: only the frame it passes arrives");
  } else {
    std::printf("-- the kernel filter was refused: every frame arrives (0x123, then 0x181)\n");
    receive(rx, 0x123, ifindex, rx.timestamps, "no filter: the frame outside it arrives too");
    receive(rx, 0x181, ifindex, rx.timestamps, "no filter: then the frame inside it");
  }
  if (rx.fd_frames && tx.fd_frames) {
    canfd_frame ff{};
    ff.can_id = 0x281;
    ff.len = 64;
    ff.flags = CANFD_BRS;
    for (int i = 0; i < 64; ++i) ff.data[i] = static_cast<__u8>(i);
    report("send(CAN FD frame, 64 bytes)", send(tx.fd, &ff, sizeof ff, MSG_DONTWAIT) == sizeof ff, errno, true);
    receive(rx, 0x281, ifindex, rx.timestamps, "poll: the CAN FD frame arrives");
  }
  std::printf("canprobe: %d call(s) or check(s) failed; frames %s\n", failures,
              exchange_failures == 0 ? "went across" : "did NOT go across");
  if (exchange_failures != 0) return 1;
  return failures == 0 ? 0 : 3;
}
