"""Compiled kernels, loaded the cheap way when possible.

`python -m gcs.aot` (run by make setup) builds an extension module per kernel
group with numba's ahead-of-time compiler; importing it costs milliseconds, where
importing numba and initialising LLVM to load the JIT cache costs about 0.5 s, most
of a cold `gcs plan`. Each extension carries the hash of the kernel sources it was
built from and of the CPU it was built for: a stale one (sources edited since, or
another CPU) is ignored, and so is a missing one; the numba JIT versions (cached)
are used then.
"""

from __future__ import annotations

import functools
import hashlib
import importlib
import os
import sys
from pathlib import Path
from types import SimpleNamespace



# group -> (JIT module, {exported name: (function in the module, numba signature)})
GROUPS = {
    "tsp": ("gcs.planning.tsp_kernels", {
        "tour_cost": ("tour_cost", "f8(i8[::1], f8[:, ::1])"),
        "held_karp": ("_held_karp", "Tuple((i8[::1], f8))(f8[:, ::1], i8[::1], b1)"),
        "thesis_ga": ("_thesis_ga", "Tuple((i8[::1], f8, i8))(f8[:, ::1], i8[::1], i8, i8, f8, f8, i8, i8)"),
        "ils": ("_ils", "Tuple((i8[::1], f8))(f8[:, ::1], i8[::1], i8, i8, i8, i8, i8, i8, f8, f8, i8, f8, f8)"),
        "ils_penalised": ("_ils_penalised",
                          "Tuple((i8[::1], f8))(f8[:, ::1], i8[::1], i8, i8, i8, i8, i8, i8, f8, f8, i8, f8, f8)"),
    }),
    "flatness": ("gcs.flatness_kernel", {
        "flat_kernel": ("flat_kernel", "Tuple((f8[:, :, ::1], f8[:, ::1], f8[:, ::1], f8[:, ::1], f8[:, ::1], "
                                       "f8[:, ::1], f8[::1], f8[::1], f8[:, ::1], f8[:, ::1], b1[:, ::1], b1))"
                                       "(f8[:, :, :], f8[:, :], f8, f8, f8[::1], f8, f8[:, ::1], f8, f8, f8, f8, f8, "
                                       "f8, f8, i8)"),
    }),
    "routes": ("gcs.planning.route_kernels", {
        "routes_from_points": ("routes_from_points", "Tuple((f8[:, ::1], i8[:, ::1], b1[::1]))(f8[:, ::1], i8[::1])"),
        "visibility_lengths": ("visibility_lengths", "f8[:, ::1](f8[:, ::1], f8[:, ::1], f8[:, ::1])"),
    }),
}


def module_name(group: str) -> str:
    return f"_aot_{group}"


DEPENDS = {"flatness": ("gcs.flatness_flags", "gcs.model.rotor_maps"),
           "tsp": ("gcs.planning.alpha_nearness", "gcs.planning.tsp_settings", "gcs.planning.indexed_heap"),
           "routes": ("gcs.planning.indexed_heap",)}  # modules a kernel compiles in


@functools.cache
def cpu_key() -> str:
    """The instruction-set flags of this machine's CPU (the first `flags` line of
    Linux's /proc/cpuinfo), "" where they cannot be read. The AOT build compiles for the
    host CPU when they can (`python -m gcs.aot`): the flatness kernel ran 12 % faster
    than with the generic x86-64 target, the same numbers bit for bit; the key is in
    `source_hash`, so an extension built on another CPU is stale, never run."""
    try:
        with open("/proc/cpuinfo", "rb") as f:
            for line in f:
                if line.startswith(b"flags"):
                    return hashlib.sha256(line).hexdigest()[:16]
    except OSError:
        pass
    return ""


def source_hash(group: str) -> int:
    """63-bit hash of the kernel module's source, the modules it compiles in, its
    entry in this table, and `cpu_key()`."""
    mod, exports = GROUPS[group]
    root = Path(__file__).resolve().parent.parent
    h = hashlib.sha256(repr(sorted(exports.items())).encode())
    h.update(cpu_key().encode())
    for name in (mod, *DEPENDS.get(group, ())):
        h.update((root / (name.replace(".", "/") + ".py")).read_bytes())
    return int(h.hexdigest()[:15], 16)


def load(group: str):
    """The group's kernels: the ahead-of-time extension when present and built from
    the current sources, else the numba JIT functions (always with GCS_NO_AOT=1)."""
    if os.environ.get("GCS_NO_AOT") == "1":
        return jit(group)
    try:
        aot = importlib.import_module(f"gcs.{module_name(group)}")
        if aot.source_hash() == source_hash(group):
            keep_freed_memory()
            return aot
        print(f"gcs: {module_name(group)} is stale (kernel sources or CPU changed): using numba JIT; "
              "rebuild with `python -m gcs.aot`", file=sys.stderr)
    except ImportError:
        pass
    return jit(group)


M_TOP_PAD = -2  # glibc mallopt parameter (malloc.h)
TOP_PAD_BYTES = 64 << 20


@functools.cache  # once per process
def keep_freed_memory() -> None:
    """Lets glibc keep 64 MB of freed heap instead of returning it to the OS at every
    free. A kernel call allocates its outputs (3 MB for 10 000 flatness samples); with
    the default pad the heap was trimmed after each call and the next page-faulted it
    all back: `gcs bench flatness` took 2.5 ms in an AOT process against 1.4 ms under
    JIT (where numba's own allocations happen to hold the heap up). Untouched padding
    costs address space, not memory. Nothing to do off glibc."""
    import ctypes
    import ctypes.util

    try:
        libc = ctypes.CDLL(ctypes.util.find_library("c") or "libc.so.6")
        libc.mallopt(M_TOP_PAD, TOP_PAD_BYTES)
    except (OSError, AttributeError):
        pass


def jit(group: str):
    """The numba JIT versions of the group's kernels, under their exported names."""
    mod_name, exports = GROUPS[group]
    mod = importlib.import_module(mod_name)
    return SimpleNamespace(**{name: getattr(mod, fn) for name, (fn, _) in exports.items()})
