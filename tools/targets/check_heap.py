#!/usr/bin/env python3
"""No heap, no exceptions, no unwinder in a bare-metal image, from its symbol table.

Fails if the image defines or references any allocator (malloc family, sbrk, picolibc's
nano-malloc), operator new/new[], operator delete/delete[], the exception runtime
(__cxa_allocate_exception, __cxa_throw, __cxa_begin_catch, personality routines, std::terminate)
or the unwinder (_Unwind_*, __gnu_unwind_*, __aeabi_unwind_cpp_pr*). No exception: not even a
trap that stops the image is accepted. The hal/ interfaces have protected non-virtual destructors,
so no vtable holds a deleting destructor (the one thing that referenced operator delete), and no
firmware code path reaches an allocator.

usage: check_heap.py ELF [ELF...] [--nm arm-none-eabi-nm]
"""
import argparse
import re
import subprocess
import sys

FORBIDDEN = [
    (r"^(malloc|calloc|realloc|free|memalign|aligned_alloc|posix_memalign|valloc|pvalloc|reallocarray)$", "allocator"),
    (r"^(_?sbrk|_sbrk_r|__heap_start|__heap_end|__malloc_.*|_malloc_r|_free_r|_calloc_r|_realloc_r|__nano_.*)$", "allocator"),
    (r"^_Zn[wa]", "operator new"),
    (r"^_Zd[la]", "operator delete"),
    (r"^__cxa_(allocate_exception|free_exception|throw|rethrow|begin_catch|end_catch|get_exception_ptr|call_unexpected)$",
     "exceptions"),
    (r"^__gxx_personality", "exceptions"),
    (r"^(_Unwind_|__gnu_unwind|__aeabi_unwind_cpp_pr|__gnu_Unwind|___Unwind_|__unw_)", "unwinder"),
    (r"^_ZSt9terminatev$|^_ZN10__cxxabiv1", "exception runtime"),
]


def check(nm, elf):
    syms = subprocess.run([nm, elf], check=True, capture_output=True, text=True).stdout.splitlines()
    names = {}
    for line in syms:
        parts = line.split()
        if len(parts) >= 2:
            names[parts[-1]] = parts[-2]  # name -> type letter (U = undefined reference)
    bad = []
    for name, kind in sorted(names.items()):
        for pat, what in FORBIDDEN:
            if re.search(pat, name):
                bad.append(f"{name} ({what}, nm type {kind})")
                break
    print(f"heap check: {elf}: {len(names)} symbols")
    for b in bad:
        print(f"  FORBIDDEN: {b}")
    print("heap check: " + ("OK: no allocator, no operator new/delete, no exceptions, no unwinder" if not bad else "FAILED"))
    return not bad


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("elf", nargs="+")
    ap.add_argument("--nm", default="arm-none-eabi-nm")
    a = ap.parse_args()
    ok = True
    for elf in a.elf:
        ok = check(a.nm, elf) and ok
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
