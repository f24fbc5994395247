#!/usr/bin/env python3
"""Writes the seed corpus of the fuzz harnesses (tests/fuzz/corpus/<harness>/seed-*) from the
repository's own files and from the candump log of a real run.

    build/host/tools/freefloat/freefloat run sim/scenarios/paper.yaml --mode velocity \
        --bus virtual --out out/seed-run
    tests/fuzz/make_seeds.py out/seed-run/candump.log

The log's frames become the binary inputs of the CAN harnesses (the formats are those of the
harnesses' readers: tests/fuzz/fuzz_common.hpp read_frame(), and the op codes at the end of each
harness); its first lines are a seed of the candump reader. The slcan seeds are lines of every kind
written here (and, for its encoder, a few frames in fuzz_slcan.cpp's binary form). The scenario and
URDF seeds are copies of sim/scenarios, sim/robots and the description tests' data, the EDS seeds
of sim/eds, the bus node's a scripted OBC session. Inputs of fixed
findings (corpus/<harness>/regression-*) are not touched.
"""
import pathlib
import re
import shutil
import struct
import sys

ROOT = pathlib.Path(__file__).resolve().parents[2]
CORPUS = ROOT / "tests" / "fuzz" / "corpus"
LINE = re.compile(r"^\((\d+)\.(\d+)\)\s+(\S+)\s+([0-9A-Fa-f]+)#([0-9A-Fa-f]*)\s*$")


def read_log(path, limit=None):
    frames = []
    for line in pathlib.Path(path).read_text().splitlines():
        m = LINE.match(line)
        if not m:
            continue
        t_us = int(m.group(1)) * 1_000_000 + int(m.group(2))
        frames.append((t_us, int(m.group(4), 16), bytes.fromhex(m.group(5))))
        if limit and len(frames) >= limit:
            break
    return frames


def frame_bytes(can_id, data):
    """fuzz_common.hpp read_frame(): u16 id (11 bits, no flags), length, data."""
    return struct.pack("<HB", can_id & 0x7FF, len(data)) + data


def from_master(can_id):
    return can_id == 0x000 or can_id == 0x080 or 0x601 <= can_id <= 0x67F or 0x201 <= can_id <= 0x57F


def write(harness, name, data):
    d = CORPUS / harness
    d.mkdir(parents=True, exist_ok=True)
    (d / name).write_bytes(data)


def codec_seeds(frames):
    kinds = {}
    for _, can_id, data in frames:  # one frame of every COB-ID and length
        kinds.setdefault((can_id, len(data)), data)
    out = b"".join(b"\x00" + frame_bytes(i, d) for (i, _), d in sorted(kinds.items()))
    write("fuzz_canopen_codec", "seed-real-frames", out)
    # The SDO/EMCY/statusword encoders (op 0x80): node, index, sub, value, size, state, extra bits.
    enc = b""
    for node, index, sub, value, size, state in [(1, 0x6060, 0, 9, 1, 4), (32, 0x1017, 0, 100, 2, 1),
                                                 (3, 0x1A00, 1, 0x606C0020, 4, 7), (127, 0x1000, 0, 0x20192, 3, 0)]:
        enc += b"\x80" + struct.pack("<BHBIBBH", node, index, sub, value, size - 1, state, 0xFF90)
    write("fuzz_canopen_codec", "seed-encoders", enc)


def master_seeds(frames):
    """fuzz_canopen_master.cpp: head (bit 0 torque, bit 1 script off), snapshot, then ops."""
    POLL, CYCLE, READ, WRITE, BEGIN = 0x06, 0x07, 0x08, 0x09, 0x0E
    # 1. The real start-up replies, script off, from the first copy (NMT reset sent): every frame
    #    the nodes sent, a poll at every new millisecond.
    ops, last_ms = b"", None
    for t_us, can_id, data in frames:
        if from_master(can_id):
            continue
        if last_ms is not None and t_us // 1000 != last_ms:
            ops += bytes([POLL, 100])
        last_ms = t_us // 1000
        ops += b"\x00" + frame_bytes(can_id, data)
        if len(ops) > 3000:
            break
    write("fuzz_canopen_master", "seed-startup-replies", bytes([0x02, 1]) + ops + bytes([POLL, 100, READ]))
    # 2. Operational (the last copy, measurements ready): the run's cycles as they came, each one
    #    begin_cycle, the nodes' frames of that cycle, poll, read, write.
    syncs = [k for k, (_, i, _) in enumerate(frames) if i == 0x080]
    run = frames[syncs[len(syncs) // 2]:] if syncs else []
    ops, cycles = b"", 0
    for _, can_id, data in run:
        if can_id == 0x080:
            if cycles:
                ops += bytes([POLL, 100, READ, WRITE, 0x90, 0x70, 0x81])
            ops += bytes([BEGIN])
            cycles += 1
            if cycles > 24:
                break
        elif not from_master(can_id):
            ops += b"\x00" + frame_bytes(can_id, data)
    write("fuzz_canopen_master", "seed-operational-cycles", bytes([0x00, 0x00]) + ops)
    # 3. Scripted cycles with a time jump (heartbeat loss), a disable and a stop.
    write("fuzz_canopen_master", "seed-scripted",
          bytes([0x00, 0x00] + [CYCLE | 0x10, READ] * 12 + [0x0A, 0x00, 0x01, CYCLE, READ, 0x0B | 0x10, 0x0B, POLL, 0]))
    write("fuzz_canopen_master", "seed-torque-scripted", bytes([0x01, 0x00] + [CYCLE | 0x10, READ, WRITE | 0x10, 0x80, 0x81, 0x7F] * 10))


def slave_seeds(frames):
    """fuzz_drive_slave.cpp: head (bit 0 encoder velocity, bit 1 boot later), then ops."""
    ops = b""
    for _, can_id, data in frames:
        if can_id in (0x000, 0x080, 0x601, 0x201, 0x301):
            ops += b"\x00" + frame_bytes(can_id, data)
        if can_id == 0x080:
            ops += b"\x04" + struct.pack("<HHH", 785, 100, 50)  # a measurement after each SYNC
        if len(ops) > 3500:
            break
    write("fuzz_drive_slave", "seed-master-frames", b"\x00" + ops + b"\x05\xE8\x03" * 3)
    write("fuzz_drive_slave", "seed-boot-later-fault", b"\x03" + b"\x00" + frame_bytes(0x601, bytes(8)) + b"\x07" +
          b"\x06\x10\x23" + b"\x05\x10\x27")


def candump_seeds(log_path):
    lines = pathlib.Path(log_path).read_text().splitlines()[:120]
    write("fuzz_candump", "seed-real-log", ("\n".join(lines) + "\n").encode())
    write("fuzz_candump", "seed-formats", b"".join(l.encode() + b"\n" for l in [
        "(1436509053.249713) vcan0 123#DEADBEEF",
        "(1436509053.249713) vcan0 12345678#00 T",
        "(1436509053.249713) can1 701#R R",
        "(1436509053.249713) vcan0 123#R8",
        "(1436509053.249713) vcan0 123##1DEADBEEF",
        "(1436509053.249713) vcan0 20000004#0004000000000000",
        "(0000000001.000055) vcan0 080#",
        "",
        "(1.5) vcan0 1FFFFFFF##3A",
        "(1436509053.249713) vcan0 123#11.22.33.44.55.66.77.88_9",
        "(1436509053.123456789) vcan0 7FF#0102030405060708",
    ]))


def slcan_seeds():
    """fuzz_slcan.cpp: a byte stream for the slcan decoder (the same bytes also make the encoder's
    frames: control byte, u32 identifier, [flags byte,] length, size byte, data)."""
    h = "fuzz_slcan"
    frames = [
        "t1233112233", "t0800", "t7FF8DEADBEEF0001ABCD", "t7ff8deadbeef0001abcd",
        "T123456782ABCD", "T000000010", "T1FFFFFFF8F8F9FAFBFCFDFEFF",
        "r7FF8", "r7010", "R1FFFFFFF0", "R00ABCDEF4",
        "d12320102", "D000001230", "d1239" + bytes(range(12)).hex().upper(),
        "b12320102", "B100000001FF", "bFFF0", "b456F" + bytes(range(64)).hex(),
    ]
    write(h, "seed-frames", b"".join(f.encode() + b"\r" for f in frames))
    # Lawicel Z1: a 4-digit time stamp after the data (after the length digit of a remote frame).
    stamped = ["t12321122BEEF", "t1230ffff", "r12380000", "T123456782ABCD1234", "R1FFFFFFF00001",
               "d123201020A0B", "b12300000", "D1ABCDEF0F" + bytes(range(0x40, 0x80)).hex().upper() + "1234"]
    write(h, "seed-z1-stamps", b"Z1\r\r" + b"".join(f.encode() + b"\r" for f in stamped))
    write(h, "seed-crlf", b"".join(f.encode() + b"\r\n" for f in frames[:8]) + b"\r\n\r\n\nV1\r\n")
    write(h, "seed-commands", b"".join(c + b"\r" for c in [
        b"C", b"S8", b"S4", b"s011C", b"O", b"L", b"Z1", b"Z0", b"F", b"F00", b"V", b"V1013", b"N", b"NA123",
        b"z", b"Z", b"M00000000", b"mFFFFFFFF", b"N A1"]) + b"\r\x07\x07t1230\r\x07")
    write(h, "seed-bel-cuts-a-line", b"t12\x07t1230\rT1234\x07S8\x07\r")
    write(h, "seed-overlong", b"T" + b"1" * 300 + b"\rt1230\r" + b"V" * 143 + b"\rt7FF0\r" +
          b"t123\nB00x" * 40 + b"\r")
    write(h, "seed-errors", b"".join(l + b"\r" for l in [
        b"t8000", b"tFFF0", b"r8008", b"T200000000", b"RFFFFFFFF0", b"d8000",
        b"t1239000000000000000000", b"r123F", b"t123111223", b"t12311AABBCCDD", b"r1230AB",
        b"t", b"t12", b"t123", b"T1234567", b"T12345678", b"t123211", b"d1239" + b"0" * 22,
        b"t12G0", b"t123G", b"t1232 1122", b"t1231\x001", b"1230", b"#", b"V1\x01", b"V1\x7f", b"\x7f", b"t1230\x1b",
        b"\xf4\x01", b"t12\n30"]) + b"t22221234\r")
    # The encoder's frames: (control, identifier, length, size byte, data); control bit 0 extended,
    # 1 remote, 2 BRS, 3 FD, 4 ESI, 6 raw identifier and a flags byte, 7 raw length; a size byte
    # with bit 7 set is the line's length - 1 + (bits 0-1).
    enc = b""
    for ctl, can_id, length, size, data in [
            (0x00, 0x123, 3, 0x81, b"\x11\x22\x33"), (0x01, 0x1FFFFFFF, 8, 0x81, bytes(range(8))),
            (0x02, 0x7FF, 8, 0x80, b""), (0x03, 0x00ABCDEF, 4, 0x82, b""),
            (0x08, 0x123, 12, 0x81, bytes(range(12))), (0x0D, 0x1ABCDEF0, 64, 0x81, bytes(range(64))),
            (0x18, 0x456, 2, 0x83, b"\x01\x02"), (0x0A, 0x123, 0, 0x81, b""), (0x00, 0x123, 5, 0x04, b"\xAA" * 5)]:
        enc += struct.pack("<BIBB", ctl, can_id, length, size) + data
    # Raw: an error frame, a 12-bit identifier without the extended flag, classic DLC 9, FD len 13.
    for ctl, can_id, flags, length, size in [(0x40, 0x20000004, 0, 8, 0x81), (0x40, 0x800, 0, 0, 0x81),
                                             (0xC0, 0x123, 0, 9, 0x81), (0xC0, 0x123, 0x80, 13, 0x81),
                                             (0xC0, 0x80000123, 0x87, 255, 0x7F)]:
        enc += struct.pack("<BIBBB", ctl, can_id, flags, length, size) + bytes(min(length, 64))
    write(h, "seed-encoder-frames", enc)


def bus_node_seeds():
    """fuzz_bus_node.cpp: head (heartbeat ms, telemetry_every - 1), then ops: 0 frame, 1 serve,
    2 SYNC (counter), 3 publish (a sample), 4 time jump, 5 master operational, 6 boot."""
    node = 40

    def sdo(cs, index, sub, value=0):
        return b"\x00" + frame_bytes(0x600 + node, struct.pack("<BHBI", cs, index, sub, value))

    def cycles(n):
        out = b""
        for k in range(n):
            out += b"\x02" + bytes([k % 10 + 1]) + b"\x03" + bytes([1]) + struct.pack("<IBBI", 0x11, 2, 3, 7) + \
                struct.pack("<9H", 1000, 65000, 5, 10000, 0, 0, 0, 120, 30)
        return out

    start = bytes([100, 9]) + b"\x06\x05"
    reads = b"".join(sdo(0x40, i, s_) for i, s_ in [(0x1000, 0), (0x1018, 1), (0x1800, 2), (0x1A00, 1), (0x2100, 3),
                                                    (0x2003, 10), (0x6040, 0), (0x1018, 9), (0x2000, 2)])
    write("fuzz_bus_node", "seed-sdo-reads", start + reads + b"\x01" + cycles(12))
    goto = (sdo(0x23, 0x2001, 1, 0xFFFF0000) + sdo(0x23, 0x2001, 2, 1500000) + sdo(0x2B, 0x2002, 0, 250) +
            sdo(0x2B, 0x2000, 1, 7) + sdo(0x2F, 0x2000, 2, 1) + b"\x01\x00" + sdo(0x2F, 0x2000, 2, 4) + b"\x01\x03")
    rpdo = (b"\x00" + frame_bytes(0x200 + node, struct.pack("<ii", 1000, -2000)) + b"\x00" +
            frame_bytes(0x300 + node, struct.pack("<iHH", 3, 100, 8)) + b"\x01\x00")
    write("fuzz_bus_node", "seed-commands", start + goto + rpdo + cycles(20))
    nmt = b"".join(b"\x00" + frame_bytes(0, bytes([cs, n])) + b"\x01" + cycles(3)
                   for cs, n in [(0x02, node), (0x01, 0), (0x80, node), (0x82, node), (0x01, node), (0x81, 0)])
    flood = sdo(0x40, 0x1000, 0) * 20 + b"\x01"
    write("fuzz_bus_node", "seed-nmt-and-flood", start + nmt + flood + b"\x04\xFF\x00" + cycles(3))


def copy_files(harness, paths):
    for p in paths:
        shutil.copyfile(p, CORPUS / harness / f"seed-{p.parent.name}-{p.name}")


def main():
    if len(sys.argv) != 2:
        sys.exit(__doc__)
    log = sys.argv[1]
    frames = read_log(log, limit=20000)
    if not frames:
        sys.exit(f"{log}: no candump lines")
    for d in CORPUS.glob("*/seed-*"):
        d.unlink()
    codec_seeds(frames)
    master_seeds(frames)
    slave_seeds(frames)
    candump_seeds(log)
    slcan_seeds()
    bus_node_seeds()
    (CORPUS / "fuzz_scenario_loader").mkdir(parents=True, exist_ok=True)
    copy_files("fuzz_scenario_loader", sorted((ROOT / "sim" / "scenarios").glob("*.yaml")))
    (CORPUS / "fuzz_urdf_loader").mkdir(parents=True, exist_ok=True)
    copy_files("fuzz_urdf_loader", sorted((ROOT / "sim" / "robots").glob("*.urdf")) +
               sorted((ROOT / "tests" / "unit" / "description" / "data").iterdir()))
    (CORPUS / "fuzz_eds_loader").mkdir(parents=True, exist_ok=True)
    copy_files("fuzz_eds_loader", sorted((ROOT / "sim" / "eds").glob("*.eds")))
    for h in sorted(CORPUS.iterdir()):
        files = list(h.iterdir())
        print(f"{h.name}: {len(files)} files, {sum(f.stat().st_size for f in files)} bytes")


if __name__ == "__main__":
    main()
