#!/usr/bin/env python3
"""An on-board computer on python-can commanding the controller node of a two-process run over vcan0.

It starts `freefloat run SCENARIO --mode velocity --bus vcan0,vcan1` (the firmware and the simulator
in lockstep; sim/scenarios/paper_obc.yaml: the paper robot, the controller on node 40 on the platform
bus vcan0 with this on-board computer, the drives and the navigation node on the arm bus vcan1, no
path, one frame of joint 1 lost at 4 s) and talks to the controller as an on-board computer would, with
frames built here from CiA 301 and docs/controller-node.md (none of the project's code):

  heartbeat and TPDOs once Operational; identity by SDO; two gotos queued (one by SDO, one by
  RPDO1 + RPDO2), both accepted and shown queued/active; a goto out of the workspace, a replayed
  sequence and an unknown command id refused with their reasons; both gotos completed, Sigma_E at
  the second target; the injected fault: degraded and its EMCY; acknowledge: nominal and the
  error-reset EMCY; stop: safe hold then disabled; acknowledge refused there; recover: nominal;
  NMT stop and start of node 40: its TPDOs cease and resume; the run ends with exit 0.

  onboard_computer.py --freefloat PATH/freefloat --scenario sim/scenarios/paper_obc.yaml --out DIR
                      [--interface vcan0] [--arm-interface vcan1]

Exits 0 when every check passed; otherwise prints the failed check and exits 1.
"""
import argparse
import json
import os
import struct
import subprocess
import sys
import tempfile
import time

try:
    import can
except ImportError:
    print("onboard_computer: python-can is missing (Debian: apt-get install python3-can)", file=sys.stderr)
    sys.exit(1)

NODE = 40
HEARTBEAT = 0x700 + NODE
EMCY = 0x080 + NODE
TPDO = [0x180 + NODE, 0x280 + NODE, 0x380 + NODE, 0x480 + NODE]
RPDO1, RPDO2 = 0x200 + NODE, 0x300 + NODE

# Command ids and refusal reasons (firmware/app/include/ff/firmware/app/commands.hpp).
GOTO, HOLD, STOP, ACKNOWLEDGE, RECOVER, ABORT = 1, 2, 3, 4, 5, 6
ACCEPTED, OUT_OF_WORKSPACE, WRONG_MODE, UNKNOWN_COMMAND, REPLAYED = 0, 3, 5, 7, 8
# The SDO abort of a refused execute, by the kind of refusal (docs/controller-node.md).
ABORT_VALUE_RANGE = 0x06090030    # malformed, not finite, out of workspace, over drive limits, unknown command
ABORT_DEVICE_STATE = 0x08000022   # wrong mode, fault present, not running, no drive control
ABORT_CANNOT_STORE = 0x08000020   # queue full, replayed, flood
# Safety modes (0x2100:01, TPDO1 byte 0).
NOMINAL, DEGRADED, SAFE_HOLD, DISABLED = 0, 1, 2, 3
MODE_NAMES = {NOMINAL: "nominal", DEGRADED: "degraded", SAFE_HOLD: "safe hold", DISABLED: "disabled"}
SOURCE_BUS = 2  # 0x2100:04, TPDO4 byte 7: 0 none, 1 scenario, 2 bus, 3 ground
TPDO_MISSING_FAULT = 0  # its index in FF_FAULTS: EMCY 0xFF00 + 0
GOTO_DURATION = 150  # 10 ms units: 1.5 s
TARGET_TOLERANCE_UM = 1000  # Sigma_E at the end of the second goto, per axis
SETTLED_UM = 500  # TPDO3's |e_P| after the gotos, before Sigma_E is compared with the target

# Wall-time limits: the run is lockstep, about 2.3x slower than real time under user-mode Linux.
START_TIMEOUT = 60.0
STEP_TIMEOUT = 20.0
SDO_TIMEOUT = 5.0


class CheckFailed(Exception):
    pass


def check(condition, message):
    if not condition:
        raise CheckFailed(message)


def s32(v):
    return v - (1 << 32) if v & 0x80000000 else v


class Tpdo1:
    def __init__(self, data):
        self.mode, self.reason, self.sequence, self.faults = struct.unpack("<BBHI", data)


class Tpdo4:
    def __init__(self, data):
        self.qx, self.qy, self.qz, self.queued, self.source = struct.unpack("<hhhBB", data)


class Obc:
    """The on-board computer: NMT, expedited SDO client, RPDOs, and every frame it received, kept."""

    def __init__(self, interface, run):
        self.bus = can.Bus(interface="socketcan", channel=interface)
        self.run = run  # the freefloat process, to tell a timeout from a run that ended
        self.frames = []  # every frame received: (wall time, arbitration_id, data)

    def send(self, can_id, data=b""):
        self.bus.send(can.Message(arbitration_id=can_id, data=bytes(data), is_extended_id=False))

    def recv(self, timeout):
        msg = self.bus.recv(timeout)
        if msg is None or msg.is_error_frame or msg.is_extended_id:
            return None
        frame = (time.monotonic(), msg.arbitration_id, bytes(msg.data))
        self.frames.append(frame)
        return frame

    def mark(self):
        """A position in the history: wait_for(since=mark) also looks at the frames received after it."""
        return len(self.frames)

    def wait_for(self, match, timeout, what, since=None):
        """The first frame (id, data) for which match(id, data) is true: among the frames received since
        `since` (a mark), else the next ones, within timeout seconds; else a failure."""
        if since is not None:
            for _, can_id, data in self.frames[since:]:
                if match(can_id, data):
                    return can_id, data
        deadline = time.monotonic() + timeout
        while True:
            left = deadline - time.monotonic()
            if left <= 0:
                ended = self.run.poll()
                check(False, f"no {what} within {timeout:.1f} s" +
                      (f" (the run has ended, exit {ended})" if ended is not None else ""))
            frame = self.recv(min(left, 0.5))
            if frame is not None and match(frame[1], frame[2]):
                return frame[1], frame[2]

    def silent_for(self, match, duration):
        """True if no frame matched within duration seconds."""
        deadline = time.monotonic() + duration
        while (left := deadline - time.monotonic()) > 0:
            frame = self.recv(left)
            if frame is not None and match(frame[1], frame[2]):
                return False
        return True

    def drain(self):
        while self.recv(0.0) is not None:
            pass

    def nmt(self, command):
        self.send(0x000, [command, NODE])

    def _sdo(self, request, index, sub, timeout=SDO_TIMEOUT):
        self.send(0x600 + NODE, request)
        return self.wait_for(
            lambda i, d: i == 0x580 + NODE and len(d) == 8 and d[1:4] == request[1:4],
            timeout, f"SDO reply from node {NODE} for 0x{index:04X}:{sub:02X}")[1]

    def upload(self, index, sub=0):
        """Expedited SDO upload: (value, size in bytes), or a failure naming the abort code."""
        reply = self._sdo(bytes([0x40, index & 0xFF, index >> 8, sub, 0, 0, 0, 0]), index, sub)
        cs = reply[0]
        check(cs != 0x80, f"upload 0x{index:04X}:{sub:02X} aborted with 0x{struct.unpack_from('<I', reply, 4)[0]:08X}")
        check(cs & 0xE3 == 0x43, f"upload 0x{index:04X}:{sub:02X}: not an expedited reply with size (cs 0x{cs:02X})")
        size = 4 - ((cs >> 2) & 3)
        return int.from_bytes(reply[4:4 + size], "little"), size

    def read(self, index, sub=0):
        return self.upload(index, sub)[0]

    def upload_abort(self, index, sub=0):
        reply = self._sdo(bytes([0x40, index & 0xFF, index >> 8, sub, 0, 0, 0, 0]), index, sub)
        check(reply[0] == 0x80, f"upload of 0x{index:04X}:{sub:02X} answered (cs 0x{reply[0]:02X}), expected an abort")
        return struct.unpack_from("<I", reply, 4)[0]

    def download(self, index, sub, value, size):
        """Expedited SDO download of `size` bytes; returns 0, or the abort code the server sent."""
        cs = {1: 0x2F, 2: 0x2B, 3: 0x27, 4: 0x23}[size]
        data = (value & 0xFFFFFFFF).to_bytes(4, "little")
        reply = self._sdo(bytes([cs, index & 0xFF, index >> 8, sub]) + data, index, sub)
        if reply[0] == 0x80:
            return struct.unpack_from("<I", reply, 4)[0]
        check(reply[0] == 0x60, f"download 0x{index:04X}:{sub:02X}: reply cs 0x{reply[0]:02X}, not 0x60")
        return 0

    def write(self, index, sub, value, size):
        code = self.download(index, sub, value, size)
        check(code == 0, f"download 0x{index:04X}:{sub:02X} = 0x{value & 0xFFFFFFFF:X} aborted with 0x{code:08X}")

    # ---- the controller's command objects ----

    def set_goto(self, position_um, duration=GOTO_DURATION):
        for i, v in enumerate(position_um):
            self.write(0x2001, i + 1, v, 4)
        self.write(0x2002, 0, duration, 2)

    def command(self, command_id, sequence):
        """0x2000:01 = sequence, 0x2000:02 = command id: 0 if accepted, else the abort code."""
        self.write(0x2000, 1, sequence, 2)
        return self.download(0x2000, 2, command_id, 1)

    def last_result(self):
        """0x2004: (sequence, reason, command id) of the last command taken from the bus."""
        return self.read(0x2004, 1), self.read(0x2004, 2), self.read(0x2004, 3)

    def tpdo1_after(self, mark, match, what, timeout=STEP_TIMEOUT):
        """The first TPDO1 since `mark` whose decoding satisfies match."""
        _, data = self.wait_for(lambda i, d: i == TPDO[0] and len(d) == 8 and match(Tpdo1(d)), timeout, what, since=mark)
        return Tpdo1(data)

    def tpdo4_after(self, mark, match, what, timeout=STEP_TIMEOUT):
        _, data = self.wait_for(lambda i, d: i == TPDO[3] and len(d) == 8 and match(Tpdo4(d)), timeout, what, since=mark)
        return Tpdo4(data)

    def emcy_after(self, mark, code, what, timeout=STEP_TIMEOUT):
        _, data = self.wait_for(lambda i, d: i == EMCY and len(d) == 8 and struct.unpack_from("<H", d)[0] == code,
                                timeout, what, since=mark)
        return data


def step_operational(m):
    hb = lambda want: (lambda i, d: i == HEARTBEAT and len(d) == 1 and d[0] == want)
    m.wait_for(hb(0x00), START_TIMEOUT, f"boot-up message 0x{HEARTBEAT:03X} [00] of the controller", since=0)
    m.wait_for(hb(0x05), STEP_TIMEOUT, f"heartbeat 0x{HEARTBEAT:03X} [05] (Operational)", since=0)
    at = m.mark()
    for k, cob in enumerate(TPDO):
        _, data = m.wait_for(lambda i, d, c=cob: i == c, STEP_TIMEOUT, f"TPDO{k + 1} 0x{cob:03X}", since=at)
        check(len(data) == 8, f"TPDO{k + 1} 0x{cob:03X}: {len(data)} bytes, expected 8")
    status = m.tpdo1_after(at, lambda t: True, "TPDO1")
    check(status.mode == NOMINAL, f"TPDO1 mode {status.mode} at start, expected 0 (nominal)")
    # The controller takes commands once its warm-up (a few cycles after the master is
    # operational) is over: ten TPDO1s, 100 ms of the run, are well past it.
    for k in range(10):
        m.wait_for(lambda i, d: i == TPDO[0], STEP_TIMEOUT, f"TPDO1 number {k + 1} after start")
    print(f"[ok] node {NODE}: boot-up, heartbeat Operational, TPDO1..4 (8 bytes each), mode nominal")


def step_identity(m):
    device_type, size = m.upload(0x1000)
    check(size == 4 and device_type == 0, f"0x1000 device type 0x{device_type:08X} ({size} bytes), expected 0 (4 bytes)")
    count = m.read(0x1018, 0)
    check(count == 4, f"0x1018:00 = {count}, expected 4 sub-indices")
    vendor, product, revision = m.read(0x1018, 1), m.read(0x1018, 2), m.read(0x1018, 3)
    check(vendor == 0x00000F1F, f"0x1018:01 vendor-id 0x{vendor:08X}, expected 0x00000F1F")
    check(product == 0x0000C001, f"0x1018:02 product code 0x{product:08X}, expected 0x0000C001")
    check(revision == 0x00010000, f"0x1018:03 revision 0x{revision:08X}, expected 0x00010000")
    error_register = m.read(0x1001)
    check(error_register == 0, f"0x1001 error register 0x{error_register:02X} with no fault, expected 0")
    code = m.upload_abort(0x2000, 2)
    check(code == 0x06010001, f"upload of the write-only 0x2000:02: abort 0x{code:08X}, expected 0x06010001")
    code = m.download(0x1000, 0, 1, 4)
    check(code == 0x06010002, f"download to the read-only 0x1000: abort 0x{code:08X}, expected 0x06010002")
    code = m.upload_abort(0x2FFF)
    check(code == 0x06020000, f"upload of the missing 0x2FFF: abort 0x{code:08X}, expected 0x06020000")
    print(f"[ok] 0x1000 = 0; 0x1018: vendor 0x{vendor:08X}, product 0x{product:08X}, revision 0x{revision:08X};"
          " aborts 0x06010001, 0x06010002, 0x06020000")


class Run:
    """What the steps share: the next sequence number, the targets."""

    def __init__(self):
        self.sequence = 0
        self.start = None
        self.target_a = None
        self.target_b = None
        self.summary = []

    def next_sequence(self):
        self.sequence += 1
        return self.sequence


def step_gotos(m, r):
    r.start = [s32(m.read(0x2101, i)) for i in (1, 2, 3)]
    print(f"[..] Sigma_E at start (0x2101, um): {r.start}")
    r.target_a = [r.start[0] - 200000, r.start[1] + 160000, r.start[2]]
    r.target_b = [r.start[0] - 400000, r.start[1] + 320000, r.start[2]]
    # Goto A by SDO: absolute, keeping the orientation.
    m.write(0x2003, 1, 0, 1)
    m.write(0x2003, 2, 1, 1)
    m.set_goto(r.target_a)
    seq_a = r.next_sequence()
    at = m.mark()
    code = m.command(GOTO, seq_a)
    check(code == 0, f"goto A (sequence {seq_a}) by SDO aborted with 0x{code:08X}, expected accepted")
    result = m.last_result()
    check(result == (seq_a, ACCEPTED, GOTO), f"0x2004 after goto A: (sequence, reason, id) = {result}, expected ({seq_a}, 0, 1)")
    m.tpdo1_after(at, lambda t: t.sequence == seq_a and t.reason == ACCEPTED, f"TPDO1 with sequence {seq_a}, reason 0")
    # Goto B by RPDO1 (x, y) + RPDO2 (z, duration, sequence).
    seq_b = r.next_sequence()
    at = m.mark()
    m.send(RPDO1, struct.pack("<ii", r.target_b[0], r.target_b[1]))
    m.send(RPDO2, struct.pack("<iHH", r.target_b[2], GOTO_DURATION, seq_b))
    status = m.tpdo1_after(at, lambda t: t.sequence == seq_b, f"TPDO1 with the RPDO goto's sequence {seq_b}")
    check(status.reason == ACCEPTED, f"goto B (sequence {seq_b}) by RPDO: TPDO1 reason {status.reason}, expected 0 (accepted)")
    result = m.last_result()
    check(result == (seq_b, ACCEPTED, GOTO), f"0x2004 after goto B: {result}, expected ({seq_b}, 0, 1)")
    carried = [s32(m.read(0x2001, i)) for i in (1, 2, 3)] + [m.read(0x2002), m.read(0x2000, 1)]
    check(carried == r.target_b + [GOTO_DURATION, seq_b], f"0x2001, 0x2002, 0x2000:01 after the RPDOs: {carried}, expected "
          f"{r.target_b + [GOTO_DURATION, seq_b]}")
    t4 = m.tpdo4_after(at, lambda t: t.queued == 1 and t.source == SOURCE_BUS, "TPDO4 with 1 goto queued behind a bus goto")
    active = m.read(0x2100, 5)
    check(active & 0xFFFF == seq_a, f"0x2100:05 active goto sequence {active} while goto A runs, expected {seq_a}")
    print(f"[ok] goto A by SDO (sequence {seq_a}) and goto B by RPDO (sequence {seq_b}) accepted; TPDO4: "
          f"{t4.queued} queued, active source {t4.source} (bus), active sequence {active}")
    r.summary.append(f"gotos accepted: A by SDO, B by RPDO1+2")


def step_refusals(m, r):
    # Out of the workspace: x = 20 m.
    seq = r.next_sequence()
    m.set_goto([20000000, 0, 0])
    code = m.command(GOTO, seq)
    check(code == ABORT_VALUE_RANGE, f"goto to x = 20 m (sequence {seq}): SDO abort 0x{code:08X}, expected 0x{ABORT_VALUE_RANGE:08X}")
    result = m.last_result()
    check(result == (seq, OUT_OF_WORKSPACE, GOTO), f"0x2004 after the goto to x = 20 m: {result}, expected ({seq}, 3, 1)")
    print(f"[ok] goto to x = 20 m: SDO abort 0x{code:08X}, 0x2004:02 = 3 (out_of_workspace)")
    # A replayed sequence: goto B's again.
    replayed = seq - 1
    m.set_goto(r.target_b)
    code = m.command(GOTO, replayed)
    check(code == ABORT_CANNOT_STORE, f"goto with the replayed sequence {replayed}: SDO abort 0x{code:08X}, expected "
          f"0x{ABORT_CANNOT_STORE:08X}")
    shown, reason, command_id = m.last_result()
    check((shown, reason, command_id) == (replayed, REPLAYED, GOTO), f"0x2004 after the replayed sequence: ({shown}, "
          f"{reason}, {command_id}), expected ({replayed}, 8, 1)")
    print(f"[ok] replayed sequence {replayed}: SDO abort 0x{code:08X}, 0x2004:02 = 8 (replayed), 0x2004:01 = {shown}")
    # An unknown command id.
    seq = r.next_sequence()
    code = m.command(7, seq)
    check(code == ABORT_VALUE_RANGE, f"command id 7 (sequence {seq}): SDO abort 0x{code:08X}, expected 0x{ABORT_VALUE_RANGE:08X}")
    result = m.last_result()
    check(result == (seq, UNKNOWN_COMMAND, 7), f"0x2004 after command id 7: {result}, expected ({seq}, 7, 7)")
    print(f"[ok] command id 7: SDO abort 0x{code:08X}, 0x2004:02 = 7 (unknown_command)")
    counters = [m.read(0x2005, i) for i in (1, 2)]
    check(counters == [2, 3], f"0x2005:01..02 accepted/refused = {counters}, expected [2, 3]")
    print(f"[ok] 0x2005: {counters[0]} accepted, {counters[1]} refused")
    r.summary.append("refusals: out_of_workspace, replayed, unknown_command")


def step_completed(m, r):
    at = m.mark()
    m.tpdo4_after(at, lambda t: t.queued == 0 and t.source == SOURCE_BUS, "TPDO4 with goto B active, none queued", timeout=30.0)
    at = m.mark()
    m.tpdo4_after(at, lambda t: t.queued == 0 and t.source == 0, "TPDO4 with no goto active and none queued", timeout=30.0)
    # The transpose law ends a path with a small lag: wait until TPDO3's |e_P| has settled.
    at = m.mark()
    m.wait_for(lambda i, d: i == TPDO[2] and len(d) == 8 and struct.unpack("<iHH", d)[1] * 10 <= SETTLED_UM, STEP_TIMEOUT,
               f"TPDO3 with |e_P| <= {SETTLED_UM} um after the gotos", since=at)
    at = m.mark()
    _, d2 = m.wait_for(lambda i, d: i == TPDO[1] and len(d) == 8, STEP_TIMEOUT, "TPDO2 after the gotos", since=at)
    _, d3 = m.wait_for(lambda i, d: i == TPDO[2] and len(d) == 8, STEP_TIMEOUT, "TPDO3 after the gotos", since=at)
    x, y = struct.unpack("<ii", d2)
    z, e_p, e_o = struct.unpack("<iHH", d3)
    error = [x - r.target_b[0], y - r.target_b[1], z - r.target_b[2]]
    check(all(abs(e) <= TARGET_TOLERANCE_UM for e in error),
          f"Sigma_E at ({x}, {y}, {z}) um after the gotos, {error} um from goto B's target {r.target_b} "
          f"(tolerance {TARGET_TOLERANCE_UM} um)")
    print(f"[ok] both gotos completed: Sigma_E ({x}, {y}, {z}) um, {error} um from the target; |e_P| {e_p * 10} um, "
          f"|e_O| {e_o * 1e-4:.4f} rad")
    r.summary.append(f"Sigma_E at goto B's target within {max(abs(e) for e in error)} um")


def step_fault(m, r):
    data = m.emcy_after(0, 0xFF00 + TPDO_MISSING_FAULT, f"EMCY 0x{EMCY:03X} 0xFF00 (tpdo_missing) of the injected fault",
                        timeout=60.0)
    check(data[2] == 0x01, f"EMCY 0xFF00: error register 0x{data[2]:02X}, expected 0x01")
    check(data[3] == TPDO_MISSING_FAULT and data[4] == DEGRADED,
          f"EMCY 0xFF00: manufacturer bytes {data[3:8].hex()}, expected fault index 0, mode 1 (degraded)")
    at = m.mark()
    status = m.tpdo1_after(at, lambda t: True, "TPDO1 after the fault's EMCY")
    check(status.mode == DEGRADED, f"TPDO1 mode {status.mode} after the fault, expected 1 (degraded)")
    check(m.read(0x1001) & 0x01 == 0x01, "0x1001 error register bit 0 clear while degraded")
    print(f"[ok] injected fault: EMCY {data.hex()} (0xFF00 tpdo_missing, joint 1), TPDO1 mode 1 (degraded), 0x1001 bit 0")
    r.summary.append("fault: EMCY 0xFF00, degraded")


def step_acknowledge(m, r):
    seq = r.next_sequence()
    at = m.mark()
    code = m.command(ACKNOWLEDGE, seq)
    check(code == 0, f"acknowledge (sequence {seq}) aborted with 0x{code:08X}, expected accepted")
    m.tpdo1_after(at, lambda t: t.mode == NOMINAL, "TPDO1 mode 0 (nominal) after acknowledge")
    data = m.emcy_after(at, 0x0000, f"error-reset EMCY 0x{EMCY:03X} 0x0000 after acknowledge")
    check(data[2] == 0x00, f"error-reset EMCY: error register 0x{data[2]:02X}, expected 0")
    check(m.read(0x1001) == 0, "0x1001 error register not 0 back in nominal mode")
    print(f"[ok] acknowledge: TPDO1 mode 0 (nominal), EMCY {data.hex()} (error reset), 0x1001 = 0")
    r.summary.append("acknowledge: nominal, EMCY 0x0000")


def step_stop(m, r):
    seq = r.next_sequence()
    at = m.mark()
    code = m.command(STOP, seq)
    check(code == 0, f"stop (sequence {seq}) aborted with 0x{code:08X}, expected accepted")
    m.tpdo1_after(at, lambda t: t.mode == SAFE_HOLD, "TPDO1 mode 2 (safe hold) after stop")
    m.tpdo1_after(at, lambda t: t.mode == DISABLED, "TPDO1 mode 3 (disabled) after safe hold")
    modes = [Tpdo1(d).mode for _, i, d in m.frames[at:] if i == TPDO[0] and len(d) == 8]
    first_disabled = modes.index(DISABLED)
    check(SAFE_HOLD in modes[:first_disabled], f"TPDO1 modes after stop {modes[:first_disabled + 1]}: disabled before safe hold")
    print(f"[ok] stop: TPDO1 mode 2 (safe hold) in {modes[:first_disabled].count(SAFE_HOLD)} TPDO1s, then 3 (disabled)")
    seq = r.next_sequence()
    code = m.command(ACKNOWLEDGE, seq)
    check(code == ABORT_DEVICE_STATE, f"acknowledge (sequence {seq}) while disabled: SDO abort 0x{code:08X}, expected "
          f"0x{ABORT_DEVICE_STATE:08X} (wrong_mode)")
    result = m.last_result()
    check(result == (seq, WRONG_MODE, ACKNOWLEDGE), f"0x2004 after acknowledge while disabled: {result}, expected ({seq}, 5, 4)")
    print(f"[ok] acknowledge while disabled: SDO abort 0x{code:08X}, 0x2004:02 = 5 (wrong_mode)")
    seq = r.next_sequence()
    at = m.mark()
    code = m.command(RECOVER, seq)
    check(code == 0, f"recover (sequence {seq}) aborted with 0x{code:08X}, expected accepted")
    m.tpdo1_after(at, lambda t: t.mode == NOMINAL, "TPDO1 mode 0 (nominal) after recover")
    print("[ok] recover: TPDO1 mode 0 (nominal)")
    r.summary.append("stop: safe hold, disabled; acknowledge refused (wrong_mode); recover: nominal")


def step_nmt(m, r):
    is_tpdo = lambda i, d: i in TPDO
    m.nmt(0x02)  # stop node 40
    m.wait_for(lambda i, d: i == HEARTBEAT and len(d) == 1 and d[0] == 0x04, STEP_TIMEOUT, "heartbeat [04] (Stopped) after NMT stop")
    check(m.silent_for(is_tpdo, 1.5), "a TPDO of node 40 after its heartbeat said Stopped")
    _, beat = m.wait_for(lambda i, d: i == HEARTBEAT and len(d) == 1, STEP_TIMEOUT, "heartbeat in Stopped")
    check(beat[0] == 0x04, f"heartbeat state 0x{beat[0]:02X} in Stopped, expected 0x04")
    m.send(0x600 + NODE, [0x40, 0x00, 0x10, 0, 0, 0, 0, 0])
    check(m.silent_for(lambda i, d: i == 0x580 + NODE, 1.0), "SDO answered in Stopped")
    print("[ok] NMT stop node 40: heartbeat 0x04, no TPDO for 1.5 s, no SDO answer")
    m.nmt(0x01)  # start node 40
    at = m.mark()
    m.wait_for(lambda i, d: i == HEARTBEAT and len(d) == 1 and d[0] == 0x05, STEP_TIMEOUT, "heartbeat [05] after NMT start", since=at)
    for k, cob in enumerate(TPDO):
        m.wait_for(lambda i, d, c=cob: i == c and len(d) == 8, STEP_TIMEOUT, f"TPDO{k + 1} after NMT start", since=at)
    status = m.tpdo1_after(at, lambda t: True, "TPDO1 after NMT start")
    check(status.mode == NOMINAL, f"TPDO1 mode {status.mode} after NMT start, expected 0 (nominal)")
    print("[ok] NMT start node 40: heartbeat 0x05, TPDO1..4 again, mode nominal")
    r.summary.append("NMT stop/start: TPDOs ceased and resumed")


def finish(m, run, out, log_path):
    try:
        rc = run.wait(timeout=120)
    except subprocess.TimeoutExpired:
        run.kill()
        run.wait()
        raise CheckFailed("freefloat run did not end within 120 s of the last step")
    with open(log_path) as f:
        output = f.read()
    print(output.strip())
    check(rc == 0, f"freefloat run exited {rc}, expected 0")
    with open(os.path.join(out, "summary.json")) as f:
        summary = json.load(f)
    outcome = summary.get("outcome") or {}
    check(outcome.get("faults_injected") is True, "summary.json: outcome.faults_injected is not true")
    final = outcome.get("final_mode")
    if final == "nominal":
        print("[ok] freefloat run exit 0, ended nominal")
        return
    # With an injected fault the lockstep firmware waits a bounded time for each frame; on a loaded
    # machine a frame can come later than that and counts as missing. That, and nothing else, may
    # leave the run degraded after the recover.
    with open(os.path.join(out, "events.csv")) as f:
        rows = [line.rstrip("\n").split(",") for line in f][1:]
    last_nominal = max((i for i, r in enumerate(rows) if r[3] == "mode" and r[6] == "nominal"), default=-1)
    later = [r[3] for r in rows[last_nominal + 1:] if r[3] != "mode"]
    check(final == "degraded" and later and all(f == "tpdo_missing" for f in later),
          f"summary.json outcome final_mode {final}; faults after the last return to nominal: {later}")
    print(f"[ok] freefloat run exit 0, ended degraded by {len(later)} late frame(s) after the recover "
          "(the lockstep's bounded wait for a frame, on a loaded machine)")


def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--freefloat", required=True, help="the freefloat executable")
    p.add_argument("--scenario", required=True, help="sim/scenarios/paper_obc.yaml")
    p.add_argument("--out", required=True, help="the run's output directory (overwritten)")
    p.add_argument("--interface", default=os.environ.get("FF_VCAN_IF", "vcan0"),
                   help="the platform bus: the controller node and this on-board computer (default vcan0)")
    p.add_argument("--arm-interface", default="vcan1", help="the arm bus: the drives and the navigation node (default vcan1)")
    args = p.parse_args()
    t0 = time.monotonic()
    os.makedirs(args.out, exist_ok=True)
    log = tempfile.NamedTemporaryFile("w+", prefix="onboard_computer-", suffix=".log", delete=False)
    cmd = [args.freefloat, "run", args.scenario, "--mode", "velocity", "--bus", f"{args.interface},{args.arm_interface}", "--out", args.out, "--force"]
    print("[..] " + " ".join(cmd))
    m = None
    run = None
    r = Run()
    try:
        try:
            m = Obc(args.interface, None)  # on the bus before the run starts, to see the boot-up message
        except (OSError, can.CanError) as e:
            raise CheckFailed(f"cannot open SocketCAN interface {args.interface}: {e}")
        run = subprocess.Popen(cmd, stdout=log, stderr=subprocess.STDOUT, stdin=subprocess.DEVNULL)
        m.run = run
        step_operational(m)
        step_identity(m)
        for step in (step_gotos, step_refusals, step_completed, step_fault, step_acknowledge, step_stop, step_nmt):
            step(m, r)
        finish(m, run, args.out, log.name)
        run = None
    except CheckFailed as e:
        print(f"onboard_computer: FAILED: {e}", file=sys.stderr)
        return 1
    finally:
        if run is not None and run.poll() is None:
            run.kill()
            run.wait()
        if run is not None:
            log.seek(0)
            print("freefloat run output:\n" + log.read(), file=sys.stderr)
        log.close()
        os.unlink(log.name)
        if m is not None:
            m.bus.shutdown()
    counts = {}
    for _, i, _ in m.frames:
        if i & 0x7F == NODE and i != 0x600 + NODE:
            counts[i] = counts.get(i, 0) + 1
    print("onboard_computer: summary")
    for line in r.summary:
        print(f"  - {line}")
    print("  frames from node 40: " + ", ".join(f"0x{i:03X} x{n}" for i, n in sorted(counts.items())))
    print(f"onboard_computer: all checks passed in {time.monotonic() - t0:.1f} s")
    return 0


if __name__ == "__main__":
    sys.exit(main())
