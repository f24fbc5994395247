#!/usr/bin/env python3
"""An independent CANopen master on python-can against one drive of `freefloat-sim --standalone`.

It starts freefloat-sim with joint 2 alone (node-id 2) on a SocketCAN interface and talks to it as
any master would, with the frames built here from CiA 301/402 (none of the project's code):
NMT reset and boot-up, expedited SDO uploads and downloads with their abort codes, the heartbeat
producer measured on wall time, the CiA 402 power state machine, a TPDO configured by SDO and sent
on every SYNC, the SYNC-loss watchdog, NMT stop; and that nodes 1 and 3 stay silent throughout.

  outside_master.py --sim PATH/freefloat-sim --scenario sim/scenarios/paper.yaml [--interface vcan0]

Exits 0 when every check passed; otherwise prints the failed check and exits 1.
"""
import argparse
import os
import select
import signal
import struct
import subprocess
import sys
import time

try:
    import can
except ImportError:
    print("outside_master: python-can is missing (Debian: apt-get install python3-can)", file=sys.stderr)
    sys.exit(1)

NODE = 2
SYNC_TIMEOUT_MS = 100  # the drives' SYNC-loss timeout given to freefloat-sim
HEARTBEAT_MS = 50
SYNC_PERIOD_S = 0.010
SYNCS = 50

# CiA 402 statusword states as (mask, value).
SWITCH_ON_DISABLED = (0x004F, 0x0040)
READY_TO_SWITCH_ON = (0x006F, 0x0021)
SWITCHED_ON = (0x006F, 0x0023)
OPERATION_ENABLED = (0x006F, 0x0027)
FAULT_REACTION_ACTIVE = (0x004F, 0x000F)
FAULT = (0x004F, 0x0008)


class CheckFailed(Exception):
    pass


def check(condition, message):
    if not condition:
        raise CheckFailed(message)


class Master:
    """A minimal CANopen master: NMT, SYNC, expedited SDO client, frame waits with a deadline."""

    def __init__(self, interface):
        self.bus = can.Bus(interface="socketcan", channel=interface)
        self.seen = []  # every frame received: (arbitration_id, data)

    def send(self, can_id, data=b""):
        self.bus.send(can.Message(arbitration_id=can_id, data=bytes(data), is_extended_id=False))

    def recv(self, timeout):
        msg = self.bus.recv(timeout)
        if msg is not None and not msg.is_error_frame:
            self.seen.append((msg.arbitration_id, bytes(msg.data)))
        return msg

    def wait_for(self, match, timeout, what):
        """The first frame for which match(msg) is true, within timeout seconds, else a failure."""
        deadline = time.monotonic() + timeout
        while True:
            left = deadline - time.monotonic()
            check(left > 0, f"no {what} within {timeout:.1f} s")
            msg = self.recv(left)
            if msg is not None and not msg.is_error_frame and match(msg):
                return msg

    def silent_for(self, match, duration):
        """True if no frame matched within duration seconds."""
        deadline = time.monotonic() + duration
        while (left := deadline - time.monotonic()) > 0:
            msg = self.recv(left)
            if msg is not None and match(msg):
                return False
        return True

    def drain(self):
        while self.recv(0.0) is not None:
            pass

    def nmt(self, command, node=NODE):
        self.send(0x000, [command, node])

    def sync(self):
        self.send(0x080)

    def _sdo(self, request, index, sub, node=NODE, timeout=2.0):
        self.send(0x600 + node, request)
        return self.wait_for(
            lambda m: m.arbitration_id == 0x580 + node and len(m.data) == 8 and m.data[1:4] == request[1:4],
            timeout, f"SDO reply from node {node} for 0x{index:04X}:{sub:02X}")

    def upload(self, index, sub=0, node=NODE):
        """Expedited SDO upload: (value, size in bytes), or a failure naming the abort code."""
        reply = self._sdo(bytes([0x40, index & 0xFF, index >> 8, sub, 0, 0, 0, 0]), index, sub, node)
        cs = reply.data[0]
        check(cs != 0x80, f"upload 0x{index:04X}:{sub:02X} aborted with 0x{struct.unpack_from('<I', reply.data, 4)[0]:08X}")
        check(cs & 0xE3 == 0x43, f"upload 0x{index:04X}:{sub:02X}: not an expedited reply with size (cs 0x{cs:02X})")
        size = 4 - ((cs >> 2) & 3)
        return int.from_bytes(reply.data[4:4 + size], "little"), size

    def download(self, index, sub, value, size):
        """Expedited SDO download of `size` bytes; returns 0, or the abort code the server sent."""
        cs = {1: 0x2F, 2: 0x2B, 3: 0x27, 4: 0x23}[size]
        data = (value & 0xFFFFFFFF).to_bytes(4, "little")
        reply = self._sdo(bytes([cs, index & 0xFF, index >> 8, sub]) + data, index, sub)
        if reply.data[0] == 0x80:
            return struct.unpack_from("<I", reply.data, 4)[0]
        check(reply.data[0] == 0x60, f"download 0x{index:04X}:{sub:02X}: reply cs 0x{reply.data[0]:02X}, not 0x60")
        return 0

    def write(self, index, sub, value, size):
        code = self.download(index, sub, value, size)
        check(code == 0, f"download 0x{index:04X}:{sub:02X} = 0x{value:X} aborted with 0x{code:08X}")

    def upload_abort(self, index, sub=0):
        reply = self._sdo(bytes([0x40, index & 0xFF, index >> 8, sub, 0, 0, 0, 0]), index, sub)
        check(reply.data[0] == 0x80, f"upload of 0x{index:04X}:{sub:02X} answered (cs 0x{reply.data[0]:02X}), expected an abort")
        return struct.unpack_from("<I", reply.data, 4)[0]


def is_heartbeat(node=NODE):
    return lambda m: m.arbitration_id == 0x700 + node and len(m.data) == 1


def expect_state(master, state, name):
    sw, _ = master.upload(0x6041)
    mask, value = state
    check(sw & mask == value, f"statusword 0x{sw:04X}: not {name} (mask 0x{mask:04X}, value 0x{value:04X})")
    print(f"[ok] statusword 0x{sw:04X}: {name}")


def step_boot(m):
    m.drain()
    m.nmt(0x81)  # reset node
    m.wait_for(lambda f: is_heartbeat()(f) and f.data[0] == 0x00, 5.0, "boot-up message 0x702 [00] after NMT reset node")
    print("[ok] NMT reset node 2: boot-up 0x702 [00]")


def step_identity(m):
    device_type, size = m.upload(0x1000)
    check(size == 4 and device_type == 0x00020192, f"0x1000 device type 0x{device_type:08X} ({size} bytes), expected 0x00020192")
    count, _ = m.upload(0x1018, 0)
    check(count == 4, f"0x1018:00 = {count}, expected 4 sub-indices")
    vendor, _ = m.upload(0x1018, 1)
    product, _ = m.upload(0x1018, 2)
    revision, _ = m.upload(0x1018, 3)
    check(vendor == 0x00000F1F, f"0x1018:01 vendor-id 0x{vendor:08X}, expected 0x00000F1F")
    check(product == 0x00000402, f"0x1018:02 product code 0x{product:08X}, expected 0x00000402")
    check(revision == 0x00010000, f"0x1018:03 revision 0x{revision:08X}, expected 0x00010000")
    print(f"[ok] 0x1000 = 0x{device_type:08X}; 0x1018: vendor 0x{vendor:08X}, product 0x{product:08X}, revision 0x{revision:08X}")


def step_aborts(m):
    code = m.upload_abort(0x2000)
    check(code == 0x06020000, f"upload of the missing 0x2000: abort 0x{code:08X}, expected 0x06020000")
    code = m.download(0x1000, 0, 0x12345678, 4)
    check(code == 0x06010002, f"download to the read-only 0x1000: abort 0x{code:08X}, expected 0x06010002")
    print("[ok] aborts: missing object 0x06020000, read-only 0x06010002")


def step_mode(m):
    m.write(0x6060, 0, 9, 1)
    mode, _ = m.upload(0x6061)
    check(mode == 9, f"0x6061 modes of operation display = {mode} after 0x6060 = 9 (CSV)")
    print("[ok] 0x6060 = 9: 0x6061 = 9 (CSV)")


def step_heartbeat(m, intervals=10):
    m.write(0x1017, 0, HEARTBEAT_MS, 2)
    stamps = []
    while len(stamps) < intervals + 1:
        f = m.wait_for(is_heartbeat(), 1.0, "heartbeat 0x702")
        check(f.data[0] == 0x7F, f"heartbeat state 0x{f.data[0]:02X}, expected 0x7F (pre-operational)")
        stamps.append(f.timestamp)
    gaps = [1e3 * (b - a) for a, b in zip(stamps, stamps[1:])]
    mean = sum(gaps) / len(gaps)
    print(f"[..] heartbeat intervals (ms): {' '.join(f'{g:.1f}' for g in gaps)}")
    check(abs(mean - HEARTBEAT_MS) <= 0.2 * HEARTBEAT_MS, f"mean heartbeat interval {mean:.1f} ms, expected {HEARTBEAT_MS} ms ± 20 %")
    check(min(gaps) >= 0.5 * HEARTBEAT_MS, f"heartbeat interval {min(gaps):.1f} ms: a burst (period {HEARTBEAT_MS} ms)")
    print(f"[ok] heartbeat 0x1017 = {HEARTBEAT_MS} ms: mean {mean:.1f} ms over {len(gaps)} intervals, state 0x7F")


def step_tpdo1(m):
    """TPDO1 as a master configures it: invalid, type 1 (every SYNC), statusword + velocity actual, valid."""
    m.write(0x1800, 1, 0x80000000 | (0x180 + NODE), 4)
    m.write(0x1800, 2, 1, 1)
    m.write(0x1A00, 0, 0, 1)
    m.write(0x1A00, 1, 0x60410010, 4)
    m.write(0x1A00, 2, 0x606C0020, 4)
    m.write(0x1A00, 0, 2, 1)
    m.write(0x1800, 1, 0x180 + NODE, 4)
    print("[ok] TPDO1 0x182, type 1: statusword (16 bits) + velocity actual (32 bits)")


def step_start(m):
    m.nmt(0x01)
    f = m.wait_for(lambda x: is_heartbeat()(x) and x.data[0] != 0x7F, 1.0, "heartbeat after NMT start")
    check(f.data[0] == 0x05, f"heartbeat state 0x{f.data[0]:02X} after NMT start, expected 0x05 (operational)")
    print("[ok] NMT start: heartbeat 0x05")


def enable(m):
    expect_state(m, SWITCH_ON_DISABLED, "Switch on disabled")
    for cw, state, name in ((0x06, READY_TO_SWITCH_ON, "Ready to switch on"), (0x07, SWITCHED_ON, "Switched on"),
                            (0x0F, OPERATION_ENABLED, "Operation enabled")):
        m.write(0x6040, 0, cw, 2)
        expect_state(m, state, name)


def step_syncs(m):
    """SYNCs at a steady period; TPDO1 follows each one, with its 6 bytes, and only then."""
    m.drain()
    check(m.silent_for(lambda f: f.arbitration_id == 0x180 + NODE, 0.1), "TPDO1 sent without a SYNC")
    next_t = time.monotonic()
    for k in range(SYNCS):
        time.sleep(max(0.0, next_t - time.monotonic()))
        next_t += SYNC_PERIOD_S
        m.sync()
        f = m.wait_for(lambda x: x.arbitration_id == 0x180 + NODE, 0.5, f"TPDO1 0x182 after SYNC {k + 1}")
        check(len(f.data) == 6, f"TPDO1 after SYNC {k + 1}: {len(f.data)} bytes, expected 6")
        sw, _velocity = struct.unpack("<Hi", bytes(f.data))
        check(sw & 0x6F == 0x27, f"TPDO1 after SYNC {k + 1}: statusword 0x{sw:04X}, not Operation enabled")
    check(m.silent_for(lambda f: f.arbitration_id == 0x180 + NODE, 0.05), "a TPDO1 more than the SYNCs sent")
    print(f"[ok] {SYNCS} SYNCs every {1e3 * SYNC_PERIOD_S:.0f} ms: one TPDO1 (6 bytes, Operation enabled) after each")


def step_disable(m):
    m.write(0x6040, 0, 0x06, 2)
    expect_state(m, READY_TO_SWITCH_ON, "Ready to switch on")
    m.write(0x6040, 0, 0x00, 2)
    expect_state(m, SWITCH_ON_DISABLED, "Switch on disabled")


def step_watchdog(m):
    """Enabled, one SYNC, then none: the drive faults on wall time with EMCY 0x8100, not before the timeout."""
    enable(m)
    m.sync()
    t_sync = time.monotonic()
    m.wait_for(lambda x: x.arbitration_id == 0x180 + NODE, 0.5, "TPDO1 after the watchdog's SYNC")
    emcy = m.wait_for(lambda x: x.arbitration_id == 0x080 + NODE, 3.0, f"EMCY 0x{0x80 + NODE:03X} after SYNC loss")
    elapsed_ms = 1e3 * (time.monotonic() - t_sync)
    code = struct.unpack_from("<H", bytes(emcy.data), 0)[0]
    check(code == 0x8100, f"EMCY code 0x{code:04X}, expected 0x8100 (communication)")
    # The drive stamps the SYNC when its 1 ms poll takes it and this script stamps it when send()
    # returns; in the user-mode Linux guest the two can be a few ms apart. 10 ms of slack still
    # tells a watchdog on wall time from one that fires at once.
    check(elapsed_ms >= SYNC_TIMEOUT_MS - 10, f"SYNC-loss EMCY after {elapsed_ms:.0f} ms, well before the {SYNC_TIMEOUT_MS} ms timeout")
    print(f"[ok] SYNC loss: EMCY 0x8100 {elapsed_ms:.0f} ms after the last SYNC (timeout {SYNC_TIMEOUT_MS} ms)")
    # Fault reaction active is passed through on the way to Fault: a master reads until Fault.
    deadline = time.monotonic() + 1.0
    while True:
        sw, _ = m.upload(0x6041)
        if sw & FAULT[0] == FAULT[1]:
            break
        check(sw & FAULT_REACTION_ACTIVE[0] == FAULT_REACTION_ACTIVE[1] and time.monotonic() < deadline,
              f"statusword 0x{sw:04X} after SYNC loss: neither Fault nor (for at most 1 s) Fault reaction active")
    print(f"[ok] statusword 0x{sw:04X}: Fault")
    m.write(0x6040, 0, 0x80, 2)
    expect_state(m, SWITCH_ON_DISABLED, "Switch on disabled")


def step_stop(m):
    m.nmt(0x02)
    f = m.wait_for(lambda x: is_heartbeat()(x) and x.data[0] != 0x05, 1.0, "heartbeat after NMT stop")
    check(f.data[0] == 0x04, f"heartbeat state 0x{f.data[0]:02X} after NMT stop, expected 0x04 (stopped)")
    m.send(0x600 + NODE, [0x40, 0x00, 0x10, 0, 0, 0, 0, 0])
    check(m.silent_for(lambda x: x.arbitration_id == 0x580 + NODE, 0.3), "SDO answered in stopped")
    print("[ok] NMT stop: heartbeat 0x04, no SDO in stopped")


def step_others_silent(m):
    """Nodes 1 and 3 were not started: an SDO to node 3 gets no answer, and no frame came from either."""
    m.send(0x600 + 3, [0x40, 0x00, 0x10, 0, 0, 0, 0, 0])
    check(m.silent_for(lambda x: x.arbitration_id == 0x583, 0.3), "node 3 answered an SDO, but only node 2 runs")
    others = sorted({i for i, _ in m.seen if 0x080 < i < 0x800 and (i & 0x7F) in (1, 3)})
    check(not others, "frames from nodes 1 or 3, which were not started: " + " ".join(f"0x{i:03X}" for i in others))
    print("[ok] nodes 1 and 3 silent")


def start_simulator(args):
    r, w = os.pipe()
    cmd = [args.sim, "--standalone", args.scenario, "--bus", args.interface, "--nodes", str(NODE),
           "--sync-timeout", str(SYNC_TIMEOUT_MS), "--ready-fd", str(w)]
    print("[..] " + " ".join(cmd))
    sim = subprocess.Popen(cmd, pass_fds=(w,), stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    os.close(w)
    ready = select.select([r], [], [], 30.0)[0]
    line = os.read(r, 16) if ready else b""
    os.close(r)
    if line != b"ready\n":
        sim.kill()
        out, _ = sim.communicate()
        raise CheckFailed(f"freefloat-sim did not get ready (exit {sim.returncode}): {out.strip()}")
    return sim


def stop_simulator(sim):
    sim.send_signal(signal.SIGTERM)
    try:
        out, _ = sim.communicate(timeout=10)
    except subprocess.TimeoutExpired:
        sim.kill()
        out, _ = sim.communicate()
        raise CheckFailed("freefloat-sim did not stop within 10 s of SIGTERM")
    print(out.strip())
    check(sim.returncode == 0, f"freefloat-sim exited {sim.returncode} after SIGTERM, expected 0")
    print("[ok] freefloat-sim stopped on SIGTERM, exit 0")


def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--sim", required=True, help="the freefloat-sim executable")
    p.add_argument("--scenario", required=True, help="the scenario whose robot is emulated")
    p.add_argument("--interface", default=os.environ.get("FF_VCAN_IF", "vcan0"))
    args = p.parse_args()
    t0 = time.monotonic()
    m = Master(args.interface)
    sim = None
    try:
        sim = start_simulator(args)
        for step in (step_boot, step_identity, step_aborts, step_mode, step_heartbeat, step_tpdo1, step_start):
            step(m)
        enable(m)
        for step in (step_syncs, step_disable, step_watchdog, step_stop, step_others_silent):
            step(m)
        stop_simulator(sim)
        sim = None
    except CheckFailed as e:
        print(f"outside_master: FAILED: {e}", file=sys.stderr)
        return 1
    finally:
        if sim is not None:
            sim.kill()
            out, _ = sim.communicate()
            print("freefloat-sim output:\n" + out, file=sys.stderr)
        m.bus.shutdown()
    print(f"outside_master: all checks passed in {time.monotonic() - t0:.1f} s")
    return 0


if __name__ == "__main__":
    sys.exit(main())
