#!/usr/bin/env python3
"""Compares two candump -L logs of the same run frame by frame: the processor-in-the-loop run's
(tools/targets/pil.sh: freefloat-sim's log of the slcan link to the emulated M7) with the host
virtual-bus run's (freefloat run --bus virtual). Time stamps and interface names differ by
construction and are ignored; identifiers, lengths and payloads are compared.

Equal: the two frame sequences are identical. Otherwise every difference is counted:
  - the logs are cut into cycles at each SYNC (0x080; the frames before the first one are the
    start-up), and within a cycle the k-th frame of an identifier in A is paired with the k-th of
    the same identifier in B;
  - a pair whose payloads differ is decoded by the freefloat CAN profile
    (hal/canopen/include/ff/hal/canopen/profile.hpp) and each object that differs is counted, with
    the largest difference in quanta of the object's unit (README "Units": RPDO target velocity in
    10 nrad/s, target torque in 0.1 N·m, position in 2^20 counts a turn, ...);
  - frames without a partner are counted per identifier as only in A / only in B;
  - cycles with the same frames in another order are counted apart.

usage: compare_candump.py A B [--json OUT] [--label-a NAME] [--label-b NAME]
Exit status: 0 equal sequences, 1 different, 2 unreadable input.
"""
import argparse
import collections
import json
import re
import struct
import sys

SYNC = 0x080
NAV_NODE = 32
LINE = re.compile(r"^\((\d+\.\d+)\)\s+(\S+)\s+([0-9A-Fa-f]{3,8})(##?|#R)([0-9A-Fa-f]*)\s*$")

# Objects of each frame kind: (name, byte offset, struct format, unit of one quantum).
TPDO1 = [("velocity actual 0x606C", 0, "<i", "10 nrad/s"), ("statusword 0x6041", 4, "<H", "bit pattern")]
TPDO2 = [("position actual 0x6064", 0, "<i", "2^-20 turn (5.99 urad)"), ("torque actual 0x6077", 4, "<h", "0.1 N·m")]
RPDO1_VELOCITY = [("RPDO target velocity 0x60FF", 0, "<i", "10 nrad/s")]
RPDO1_TORQUE = [("RPDO target torque 0x6071", 0, "<h", "0.1 N·m")]
RPDO2 = [("RPDO controlword 0x6040", 0, "<H", "bit pattern")]
NAV = {
    0: [("nav position x", 0, "<i", "um"), ("nav position y", 4, "<i", "um")],
    1: [("nav position z", 0, "<i", "um"), ("nav attitude qx", 4, "<i", "2^-31")],
    2: [("nav attitude qy", 0, "<i", "2^-31"), ("nav attitude qz", 4, "<i", "2^-31")],
    3: [("nav angular velocity x", 0, "<h", "1e-5 rad/s"), ("nav angular velocity y", 2, "<h", "1e-5 rad/s"),
        ("nav angular velocity z", 4, "<h", "1e-5 rad/s"), ("nav sample counter", 6, "<B", "1"),
        ("nav flags", 7, "<B", "bit pattern")],
    4: [("nav linear velocity x", 0, "<h", "1e-5 m/s"), ("nav linear velocity y", 2, "<h", "1e-5 m/s"),
        ("nav linear velocity z", 4, "<h", "1e-5 m/s"), ("nav sample counter", 6, "<B", "1")],
}


def nav_frame(can_id):
    for i, base in enumerate((0x180, 0x280, 0x380, 0x480)):
        if can_id == base + NAV_NODE:
            return i
    return 4 if can_id == 0x180 + NAV_NODE + 1 else None


def kind(can_id, length):
    """(kind name for reports, objects or None)."""
    if can_id == SYNC:
        return "SYNC 0x080", [("SYNC counter", 0, "<B", "1")] if length == 1 else None
    if can_id == 0x000:
        return "NMT 0x000", None
    n = nav_frame(can_id)
    if n is not None:
        return f"navigation frame {n} 0x{can_id:03X}", NAV[n]
    fn, node = can_id & 0x780, can_id & 0x07F
    if fn == 0x080:
        return f"EMCY node {node}", None
    if fn == 0x180:
        return f"TPDO1 node {node}", TPDO1
    if fn == 0x280:
        return f"TPDO2 node {node}", TPDO2
    if fn == 0x200:
        return f"RPDO1 node {node}", RPDO1_VELOCITY if length == 4 else RPDO1_TORQUE if length == 2 else None
    if fn == 0x300:
        return f"RPDO2 node {node}", RPDO2
    if fn == 0x580:
        return f"SDO reply node {node}", None
    if fn == 0x600:
        return f"SDO request node {node}", None
    if fn == 0x700:
        return f"heartbeat node {node}", None
    return f"id 0x{can_id:03X}", None


def is_control(kind_name):
    """The frames of the control loop: SYNC, PDOs, navigation (not NMT, SDO, heartbeat, EMCY)."""
    return kind_name.startswith(("SYNC", "TPDO", "RPDO", "navigation"))


def read_log(path):
    frames = []
    with open(path) as f:
        for number, line in enumerate(f, 1):
            if not line.strip():
                continue
            m = LINE.match(line.strip())
            if not m:
                raise ValueError(f"{path}:{number}: not a candump -L line: {line.strip()!r}")
            can_id = int(m.group(3), 16)
            sep, data = m.group(4), m.group(5)
            if sep == "##":  # CAN FD: one flags digit, then the data
                data = data[1:]
            remote = sep == "#R"
            frames.append((can_id, remote, bytes.fromhex(data) if not remote else b""))
    return frames


def cycles(frames):
    """Cut at every SYNC: [start-up frames, cycle 1 (starting with its SYNC), ...]."""
    out = [[]]
    for f in frames:
        if f[0] == SYNC:
            out.append([])
        out[-1].append(f)
    return out


def values(objects, data):
    vals = {}
    for name, off, fmt, unit in objects:
        size = struct.calcsize(fmt)
        if off + size <= len(data):
            vals[name] = (struct.unpack_from(fmt, data, off)[0], unit)
    return vals


def compare(a, b):
    report = {"frames_a": len(a), "frames_b": len(b), "equal": a == b}
    if a == b:
        return report
    ca, cb = cycles(a), cycles(b)
    report["cycles_a"], report["cycles_b"] = len(ca) - 1, len(cb) - 1
    objects = collections.OrderedDict()   # name -> {count, max_quanta, unit, first_cycle}
    raw = collections.Counter()           # kind -> frames with a different payload and no decoded object
    only_a, only_b = collections.Counter(), collections.Counter()
    reordered = 0
    first_difference = None
    for ci in range(max(len(ca), len(cb))):
        xa = ca[ci] if ci < len(ca) else []
        xb = cb[ci] if ci < len(cb) else []
        if xa == xb:
            continue
        if first_difference is None:
            first_difference = ci
        if sorted(xa) == sorted(xb):
            reordered += 1
            continue
        by_a, by_b = collections.defaultdict(list), collections.defaultdict(list)
        for f in xa:
            by_a[f[0]].append(f)
        for f in xb:
            by_b[f[0]].append(f)
        for can_id in sorted(set(by_a) | set(by_b)):
            fa, fb = by_a.get(can_id, []), by_b.get(can_id, [])
            for k in range(max(len(fa), len(fb))):
                if k >= len(fb):
                    only_a[kind(can_id, len(fa[k][2]))[0]] += 1
                    continue
                if k >= len(fa):
                    only_b[kind(can_id, len(fb[k][2]))[0]] += 1
                    continue
                if fa[k] == fb[k]:
                    continue
                name, objs = kind(can_id, len(fa[k][2]))
                if objs is None or len(fa[k][2]) != len(fb[k][2]) or fa[k][1] != fb[k][1]:
                    raw[name] += 1
                    continue
                va, vb = values(objs, fa[k][2]), values(objs, fb[k][2])
                for obj, (x, unit) in va.items():
                    y = vb[obj][0]
                    if x == y:
                        continue
                    o = objects.setdefault(obj, {"count": 0, "max_quanta": 0, "unit": unit, "first_cycle": ci})
                    o["count"] += 1
                    o["max_quanta"] = max(o["max_quanta"], abs(x - y))
    control_unpaired = sum(n for k, n in list(only_a.items()) + list(only_b.items()) if is_control(k))
    report["control_payloads_equal"] = not objects and not any(is_control(k) for k in raw)
    report["control_frames_unpaired"] = control_unpaired
    report.update({"first_different_cycle": first_difference, "reordered_cycles": reordered,
                   "objects": objects, "raw_payload_differences": dict(raw),
                   "only_in_a": dict(only_a), "only_in_b": dict(only_b)})
    return report


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("a")
    ap.add_argument("b")
    ap.add_argument("--json")
    ap.add_argument("--label-a", default="A")
    ap.add_argument("--label-b", default="B")
    x = ap.parse_args()
    try:
        a, b = read_log(x.a), read_log(x.b)
    except (OSError, ValueError) as e:
        print(f"compare_candump: {e}")
        return 2
    r = compare(a, b)
    r["a"], r["b"] = x.a, x.b
    print(f"candump comparison: {x.label_a} {x.a}: {r['frames_a']} frames; {x.label_b} {x.b}: {r['frames_b']} frames")
    if r["equal"]:
        print("candump comparison: EQUAL: the same frame sequence (identifiers, lengths and payloads)")
    else:
        print(f"candump comparison: DIFFERENT: {r['cycles_a']} / {r['cycles_b']} SYNC cycles, first difference in "
              f"cycle {r['first_different_cycle']} (0 = start-up); {r['reordered_cycles']} cycles with the same frames "
              f"in another order")
        print(f"candump comparison: control frames (SYNC, PDOs, navigation): payloads "
              f"{'EQUAL in every pair' if r['control_payloads_equal'] else 'DIFFERENT'}, "
              f"{r['control_frames_unpaired']} without a partner")
        for name, o in r["objects"].items():
            print(f"  {name}: {o['count']} frames differ, max |difference| {o['max_quanta']} x {o['unit']} "
                  f"(first in cycle {o['first_cycle']})")
        for name, n in sorted(r["raw_payload_differences"].items()):
            print(f"  {name}: {n} frames with another payload")
        for name, n in sorted(r["only_in_a"].items()):
            print(f"  {name}: {n} frames only in {x.label_a}")
        for name, n in sorted(r["only_in_b"].items()):
            print(f"  {name}: {n} frames only in {x.label_b}")
    if x.json:
        with open(x.json, "w") as f:
            json.dump(r, f, indent=1)
    return 0 if r["equal"] else 1


if __name__ == "__main__":
    sys.exit(main())
