#!/usr/bin/env python3
"""Worst-case stack depth of the bare-metal image along its call graph.

Sources, in order of preference:
  - the compiler's own call graph with stack usage (-fcallgraph-info=su, one .ci file per object,
    which holds -fstack-usage's numbers): exact per-function frames and the calls left after
    inlining, for everything the project compiles (firmware/, hal/, the replay harness);
  - for what the project does not compile (picolibc's libm and string functions, libgcc), the
    linked image's disassembly: the frame from the prologue (push, vpush, sub sp) and the callees
    from bl/b instructions.
Indirect calls (the executive calling the hal:: interfaces, the master calling its CanPort) go to
the deepest of the functions that can be behind them in this image (INDIRECT_TARGETS). Recursion
would make the bound infinite: it is reported and fails the check.

usage: stack_usage.py BUILD_DIR ELF [--joints N] [--budget BYTES] [--objdump arm-none-eabi-objdump] [--json OUT]
"""
import argparse
import glob
import json
import os
import re
import subprocess
import sys

# Roots by (label, mangled-name pattern); {n} is the joint count (--joints). A root that is not in
# the image is reported as such (the replay image has no Controller, the controller image no replay).
ROOT_TEMPLATES = [
    ("Executive<{n}>::step()", r"^_ZN2ff9executive9ExecutiveILi{n}EE4stepEv$"),
    ("CanopenMaster<{n}>::poll()", r"^_ZN2ff7canopen13CanopenMasterILi{n}EE4pollEy$"),
    ("CanopenMaster<{n}>::begin_cycle()", r"^_ZN2ff7canopen13CanopenMasterILi{n}EE11begin_cycleEy$"),
    ("Controller<{n}>::compute()", r"^_ZN2ff3app10ControllerILi{n}EE7computeEv$"),
    ("Controller<{n}>::receive()", r"^_ZN2ff3app10ControllerILi{n}EE7receiveEv$"),
    ("main (whole image)", r"^main$"),
]
# Indirect calls: by the caller's (demangled) name, the virtual functions that can be behind them
# in these images. The master calls its hal::CanPort (the replay's port, the UART's slcan port);
# the executive (and the controller around it) its hal::JointIo, hal::Navigation, hal::DriveControl,
# hal::LinkMonitor (all the master) and hal::Clock; the slcan port its clock; the stored
# configuration's reader and the images' harnesses their ByteSource and StepTimer.
_PORTS = r"^ff::(replay::ReplayPort|hal::baremetal::UartSlcanPort)::(send|receive|state|counters)\("
_CLOCKS = r"^ff::(replay::ManualClock|app::CycleClock|hal::baremetal::TimerClock)::now_ns\("
_SOURCES = r"^\(anonymous namespace\)::(SemihostFile::read|TimerSource::ticks)\("
# The caller patterns match the caller's qualified name only (qualified_name(): no return type, no
# parameters), so that a parameter type does not decide which list applies.
INDIRECT_TEMPLATES = [
    (r"^ff::canopen::", [_PORTS]),
    (r"^ff::(executive::|app::Controller<)",
     [r"^ff::canopen::CanopenMaster<{n}>::(read|write|joint_count|request|link_health)\(", _CLOCKS]),
    (r"^ff::app::", [_SOURCES]),
    (r"^ff::hal::baremetal::", [_CLOCKS]),
    (r"^(ff::replay::|main$|\(anonymous namespace\))", [_SOURCES, _PORTS, _CLOCKS]),
]


def qualified_name(demangled):
    """'bool ff::app::read_config<7>(ff::app::Reader&, ...)' -> 'ff::app::read_config<7>'."""
    text = demangled.replace("(anonymous namespace)", "\0anon\0")
    depth, start, end = 0, 0, len(text)
    for i, c in enumerate(text):
        if c == "<":
            depth += 1
        elif c == ">":
            depth -= 1
        elif depth == 0 and c == " ":
            start = i + 1
        elif depth == 0 and c == "(":
            end = i
            break
    return text[start:end].replace("\0anon\0", "(anonymous namespace)")


def instantiate(n):
    roots = [(label.format(n=n), pat.format(n=n)) for label, pat in ROOT_TEMPLATES]
    indirect = [(who, [t.replace("{n}", str(n)) for t in targets]) for who, targets in INDIRECT_TEMPLATES]
    return roots, indirect


NODE = re.compile(r'node: \{ title: "([^"]+)" label: "((?:[^"\\]|\\.)*)"')
EDGE = re.compile(r'edge: \{ sourcename: "([^"]+)" targetname: "([^"]+)"')
SU = re.compile(r"\\n(\d+) bytes \((static|dynamic|dynamic,bounded)\)")


def norm(title):
    # "path/file.cpp:_ZN..." (comdat and local functions) -> "_ZN..."
    return title.rsplit(":", 1)[-1] if ":" in title else title


def linked_ci_filter(build_dir, elf):
    """From the image's linker map (ELF minus .elf, plus .map, as tools/targets/images links it):
    a predicate that keeps the .ci files of the objects and libraries the image loaded, so that
    the other images of the same build (each with its own main) do not mix into its call graph.
    None (keep all) if there is no map."""
    map_path = re.sub(r"\.elf$", "", elf) + ".map"
    if not os.path.exists(map_path):
        return None
    objects, libraries = set(), set()
    with open(map_path) as f:
        for line in f:
            m = re.match(r"^LOAD (\S+)$", line.strip())
            if not m:
                continue
            p = m.group(1)
            if p.endswith(".obj") and not os.path.isabs(p):
                objects.add(os.path.normpath(os.path.join(build_dir, p[:-4] + ".ci")))
            elif (lib := re.match(r"^(?:.*/)?lib([^/]+)\.a$", p)) and not os.path.isabs(p):
                libraries.add(lib.group(1))

    def keep(path):
        if os.path.normpath(path) in objects:
            return True
        m = re.search(r"/CMakeFiles/([^/]+)\.dir/", path)
        return bool(m) and m.group(1) in libraries
    return keep


def load_ci(build_dir, keep=None):
    frames, callees, unbounded = {}, {}, set()
    for path in glob.glob(os.path.join(build_dir, "**", "*.ci"), recursive=True):
        if keep is not None and not keep(path):
            continue
        if "CompilerId" in path:
            continue
        with open(path, encoding="utf-8", errors="replace") as f:
            text = f.read()
        for title, label in NODE.findall(text):
            m = SU.search(label)
            if not m:
                continue
            name = norm(title)
            frames[name] = max(frames.get(name, 0), int(m.group(1)))
            if m.group(2) == "dynamic":
                unbounded.add(name)
        for src, dst in EDGE.findall(text):
            callees.setdefault(norm(src), set()).add(norm(dst))
    return frames, callees, unbounded


def load_disassembly(objdump, elf):
    out = subprocess.run([objdump, "-d", "--no-show-raw-insn", elf], check=True, capture_output=True, text=True).stdout
    funcs, cur = {}, None
    head = re.compile(r"^[0-9a-f]+ <([^>]+)>:$")
    call = re.compile(r"\t(bl|b|b\.w|blx)\s+[0-9a-f]+ <([^>+]+)(\+0x[0-9a-f]+)?>")
    push = re.compile(r"\t(push|stmdb)(\.w)?\s+(sp!, )?\{([^}]*)\}")
    vpush = re.compile(r"\tvpush\s+\{([^}]*)\}")
    subsp = re.compile(r"\tsub(\.w|w)?\s+sp, (sp, )?#(\d+)")
    for line in out.splitlines():
        m = head.match(line)
        if m:
            cur = m.group(1)
            funcs[cur] = {"frame": 0, "callees": set(), "n": 0}
            continue
        if cur is None or not line.strip():
            continue
        fn = funcs[cur]
        fn["n"] += 1
        if fn["n"] <= 12:  # prologue
            if (p := push.search(line)):
                regs = 0
                for r in p.group(4).split(","):
                    r = r.strip()
                    if "-" in r:
                        a, b = r.split("-")
                        regs += int(b.strip()[1:]) - int(a.strip()[1:]) + 1
                    elif r:
                        regs += 1
                fn["frame"] += 4 * regs
            elif (p := vpush.search(line)):
                regs = 0
                for r in p.group(1).split(","):
                    r = r.strip()
                    if "-" in r:
                        a, b = r.split("-")
                        regs += int(b.strip()[1:]) - int(a.strip()[1:]) + 1
                    elif r:
                        regs += 1
                fn["frame"] += 8 * regs if "d" in p.group(1) else 4 * regs
            elif (p := subsp.search(line)):
                fn["frame"] += int(p.group(3))
        if (c := call.search(line)) and c.group(2) != cur:
            fn["callees"].add(c.group(2))
    return funcs


def demangle(names):
    names = list(names)
    if not names:
        return {}
    out = subprocess.run(["c++filt"], input="\n".join(names), capture_output=True, text=True).stdout.splitlines()
    return dict(zip(names, out))


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("build_dir")
    ap.add_argument("elf")
    ap.add_argument("--objdump", default="arm-none-eabi-objdump")
    ap.add_argument("--budget", type=int, default=0, help="fail if a root needs more (bytes)")
    ap.add_argument("--joints", type=int, default=3, help="N of the image's templates (default 3)")
    ap.add_argument("--json")
    a = ap.parse_args()

    ROOTS, INDIRECT_TARGETS = instantiate(a.joints)
    frames, callees, unbounded = load_ci(a.build_dir, linked_ci_filter(a.build_dir, a.elf))
    dis = load_disassembly(a.objdump, a.elf)
    linked = set(dis)
    dm = demangle(set(frames) | set(callees) | linked)
    def indirect_targets(caller):
        name = qualified_name(dm.get(caller, caller))
        for who, targets in INDIRECT_TARGETS:
            if re.search(who, name):
                return sorted(n for n in linked if any(re.search(p, dm.get(n, n)) for p in targets))
        unresolved.add(name)
        return []
    unresolved = set()

    memo, source, recursion = {}, {}, []

    def depth(fn, stack):
        if fn in memo:
            return memo[fn]
        if fn in stack:
            recursion.append(" -> ".join(dm.get(s, s) for s in stack[stack.index(fn):] + [fn]))
            return 0
        stack.append(fn)
        if fn.startswith("__indirect_call@"):
            own, calls, how = 0, indirect_targets(fn.split("@", 1)[1]), "indirect"
        elif fn in frames:
            own, how = frames[fn], "su"
            calls = sorted(c if c != "__indirect_call" else "__indirect_call@" + fn for c in callees.get(fn, ()))
            # Calls the compiler turned into library calls after the call graph (memcpy...) are in
            # the disassembly only.
            if fn in dis:
                calls = sorted(set(calls) | dis[fn]["callees"])
        elif fn in dis:
            own, calls, how = dis[fn]["frame"], sorted(dis[fn]["callees"]), "disassembly"
        else:
            own, calls, how = 0, [], "not linked"
        best, best_path = 0, []
        for c in calls:
            if c == fn:
                continue
            d = depth(c, stack)
            if d > best:
                best, best_path = d, [c]
        stack.pop()
        memo[fn] = own + best
        source[fn] = (own, how, best_path[0] if best_path else None)
        return memo[fn]

    report, ok = [], True
    print("| root | worst-case stack [bytes] | deepest path (frame bytes) |")
    print("|---|---:|---|")
    for label, pat in ROOTS:
        roots = [n for n in linked | set(frames) if re.search(pat, n)]
        if not roots:
            print(f"| {label} | (not in the image) | |")
            continue
        root = max(roots, key=lambda n: depth(n, []))
        total = depth(root, [])
        path, n = [], root
        while n is not None:
            own, how, nxt = source[n]
            shown = "(indirect)" if n.startswith("__indirect_call@") else dm.get(n, n).replace("(anonymous namespace)::", "").split("(")[0]
            shown = re.sub(r"Eigen::Matrix<double, (\d+), (\d+), 0, \d+, \d+>", r"Matrix\1x\2", shown)
            if how != "indirect":
                path.append(f"{shown} {own}{'' if how == 'su' else ' [' + how + ']'}")
            n = nxt
        print(f"| {label} | {total} | {' → '.join(path)} |")
        report.append({"root": label, "bytes": total, "path": path})
        if a.budget and total > a.budget:
            ok = False
    dyn = sorted(dm.get(n, n) for n in unbounded if n in memo)
    if dyn:
        print("dynamic (unbounded) frames on the paths: " + "; ".join(dyn))
        ok = False
    if unresolved:
        print("indirect calls with no known targets (counted as 0): " + "; ".join(sorted(unresolved)))
        ok = False
    if recursion:
        print("recursion (no bound): " + "; ".join(sorted(set(recursion))))
        ok = False
    if a.json:
        with open(a.json, "w") as f:
            json.dump({"roots": report, "budget": a.budget, "recursion": recursion, "dynamic": dyn}, f, indent=1)
    if a.budget:
        print(f"stack budget {a.budget} bytes: {'OK' if ok else 'EXCEEDED'}")
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
