"""LLVM code-generation options for Taichi's CPU backend: start-up without Loop Strength Reduction.

Taichi's offline cache keeps a kernel's optimised LLVM IR, and every process has LLVM generate
machine code from it again at the kernel's first launch: 2.4-4 s of the 5 s start-up for the
dog's step kernel, one function of 34k IR lines. A fifth to a quarter of that is Loop Strength
Reduction (LSR), a code-generation pass that rewrites a loop's address and induction-variable
arithmetic (``llc -O3 -time-passes`` on the cached IR: 0.55 of 2.5 s for the land step, 0.95 of
3.7 s for the water one). It never touches floating-point operations, so the numbers are the same
bit for bit without it, and the step ran as fast without it (docs/performance.md, "LLVM without
Loop Strength Reduction").

Taichi offers no way to pass LLVM options, and its core library exports no LLVM symbol, but its
symbol table names LLVM's C entry point ``LLVMParseCommandLineOptions``: ``apply`` finds it there
(ELF, Linux), checks that the code at that address is the code the file holds under that name,
and calls it. Anywhere that does not hold (another platform, a stripped or other Taichi build) it
does nothing: the options only make start-up faster. ``TIPHYS_LLVM_OPTIONS`` (space-separated
LLVM options, "" for none) replaces the default, e.g. for an A/B of start-up times; LLVM ignores
an option name it does not know, silently.
"""

from __future__ import annotations

import ctypes
import functools
import mmap
import os
import struct
import sys

import numpy as np

# the options for the CPU backend (LLVM's options are the process's: a later start on CUDA, whose
# code generation is LLVM's too, gets LLVM's defaults back)
CPU_OPTIONS = ("-disable-lsr",)
ENV = "TIPHYS_LLVM_OPTIONS"

_ELF_SYM = np.dtype([("name", "<u4"), ("info", "u1"), ("other", "u1"), ("shndx", "<u2"),
                     ("value", "<u8"), ("size", "<u8")])
_in_effect = [()]  # the options tiphys has set in this process


def _core_library() -> str | None:
    mod = sys.modules.get("taichi._lib.core.taichi_python")
    return getattr(mod, "__file__", None)


def _elf_symbols(path: str, names: tuple) -> dict:
    """{name: (value, the first 32 bytes of its code)} for those of the FUNC symbols ``names`` that
    the ELF file's .symtab holds."""
    found = {}
    with open(path, "rb") as f, mmap.mmap(f.fileno(), 0, access=mmap.ACCESS_READ) as mm:
        if mm[:4] != b"\x7fELF" or mm[4] != 2 or mm[5] != 1:  # 64-bit, little-endian
            return found
        shoff, = struct.unpack_from("<Q", mm, 0x28)
        shentsize, shnum = struct.unpack_from("<HH", mm, 0x3A)
        secs = [struct.unpack_from("<IIQQQQIIQQ", mm, shoff + i * shentsize) for i in range(shnum)]
        for sec in secs:
            if sec[1] != 2:  # SHT_SYMTAB
                continue
            strtab = secs[sec[6]]
            syms = np.frombuffer(mm[sec[4]:sec[4] + sec[5]], dtype=_ELF_SYM)
            for name in names:
                at = mm.find(b"\0" + name.encode() + b"\0", strtab[4], strtab[4] + strtab[5])
                if at < 0:
                    continue
                for i in np.flatnonzero(syms["name"] == at + 1 - strtab[4]):
                    info, shndx, value = int(syms["info"][i]), int(syms["shndx"][i]), int(syms["value"][i])
                    if info & 0xF == 2 and 0 < shndx < len(secs):  # STT_FUNC, defined in a section
                        code = secs[shndx]
                        off = code[4] + value - code[3]
                        found[name] = (value, mm[off:off + 32])
    return found


@functools.cache
def _parser():
    """LLVMParseCommandLineOptions in Taichi's loaded core library, as (function, None), or (None,
    why it cannot be called); looked up once per process."""
    path = _core_library()
    if path is None or not sys.platform.startswith("linux"):
        return None, "not Linux, or Taichi's core library not loaded"
    anchor, target = "PyInit_taichi_python", "LLVMParseCommandLineOptions"
    try:
        syms = _elf_symbols(path, (anchor, target))
        if anchor not in syms or target not in syms:
            return None, f"{os.path.basename(path)}'s symbol table does not name {target}"
        lib = ctypes.CDLL(path)  # the library already loaded: the same handle
        addr = ctypes.cast(getattr(lib, anchor), ctypes.c_void_p).value - syms[anchor][0] + syms[target][0]
        if ctypes.string_at(addr, 32) != syms[target][1]:
            return None, f"the code at {target}'s address is not the file's"
    except (OSError, ValueError, struct.error, AttributeError) as e:
        return None, f"{os.path.basename(path)}: {e}"
    proto = ctypes.CFUNCTYPE(None, ctypes.c_int, ctypes.POINTER(ctypes.c_char_p), ctypes.c_char_p)
    return proto(addr), None


def apply(arch: str) -> tuple:
    """Set the LLVM options for a Taichi started on ``arch`` ("cpu": CPU_OPTIONS or $TIPHYS_LLVM_OPTIONS;
    any other: LLVM's defaults again) before its kernels compile; returns the options now in effect
    (() where they cannot be set: see ``why_not``)."""
    parse = _parser()[0]
    if parse is None:
        return ()
    want = tuple(os.environ.get(ENV, " ".join(CPU_OPTIONS)).split()) if arch == "cpu" else ()
    if want != _in_effect[0]:
        # a flag set earlier back to LLVM's default ("-disable-lsr=false"); valued options stay
        args = [o + "=false" for o in _in_effect[0] if "=" not in o] + list(want)
        argv = (ctypes.c_char_p * (len(args) + 1))(b"tiphys", *[o.encode() for o in args])
        parse(len(args) + 1, argv, b"")
        _in_effect[0] = want
    return want


def in_effect() -> tuple:
    """The LLVM options tiphys has set in this process."""
    return _in_effect[0]


def why_not() -> str | None:
    """Why the options cannot be set in this process (None where they can)."""
    return _parser()[1]
