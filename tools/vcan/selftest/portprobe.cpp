// SocketCanPort (hal/linux/socketcan_port.cpp) on vcan0: a receiving port with a filter for 0x181
// and a sending port; 0x123 and 0x181 are sent and only 0x181 may arrive. Prints what each port
// did without (SocketCanPort::without(): empty on a kernel with CAN; under qemu-user the filter is
// applied in user space). Natively in tools/vcan/selftest; cross-built statically for aarch64:
//   aarch64-linux-gnu-g++ -std=c++20 -O2 -static -I hal/include -I hal/linux/include \
//     -o portprobe-a64 tools/vcan/selftest/portprobe.cpp hal/linux/socketcan_port.cpp
//   tools/targets/aarch64_loop.sh --probe portprobe-a64
#include <cstdio>
#include "ff/hal/linux/socketcan_port.hpp"
using ff::hal::CanFilter;
using ff::hal::CanFrame;
using ff::hal::socketcan::SocketCanPort;
int main() {
  SocketCanPort rx, tx;
  const CanFilter filters[] = {CanFilter::standard(0x181)};
  if (!rx.open("vcan0", filters)) { std::printf("rx open: %s\n", rx.error().c_str()); return 1; }
  if (!tx.open("vcan0")) { std::printf("tx open: %s\n", tx.error().c_str()); return 1; }
  std::printf("rx without: '%s'\ntx without: '%s'\n", rx.without().c_str(), tx.without().c_str());
  CanFrame f;
  f.len = 2; f.data[0] = 0xAB; f.data[1] = 0xCD;
  f.id = 0x123; if (tx.send(f) != ff::hal::Status::kOk) { std::printf("send 0x123 failed\n"); return 1; }
  f.id = 0x181; if (tx.send(f) != ff::hal::Status::kOk) { std::printf("send 0x181 failed\n"); return 1; }
  int got = 0; bool ok = true;
  for (int i = 0; i < 2 && rx.wait_readable(1000); ++i) {
    CanFrame r;
    while (rx.receive(r)) {
      std::printf("received 0x%X len %u stamp %llu\n", static_cast<unsigned>(r.can_id()), r.len, static_cast<unsigned long long>(r.stamp_ns));
      ++got; if (r.can_id() != 0x181) ok = false;
    }
  }
  std::printf("%s: %d frame(s), %s\n", ok && got == 1 ? "PASS" : "FAIL", got, ok ? "only the filtered identifier" : "a frame outside the filter");
  return ok && got == 1 ? 0 : 1;
}
