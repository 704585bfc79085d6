"""Taichi runtime set-up: one place that picks the backend and the float precision.

Never called at import time. ``init`` is idempotent: a second call with the same settings is a
no-op; a call with different settings restarts Taichi (arrays of earlier simulators become
invalid, which is Taichi's rule, not ours).
"""

from __future__ import annotations

import ctypes
import os
import sys
import warnings

import taichi as ti

from . import frontend, frontend_ops, llvm_options, vulkan_caps

frontend.install()  # at import, before any kernel module: their decorators are part of the cost
frontend_ops.install()

_ARCHS = ("cpu", "gpu", "cuda", "vulkan")
# tests set this to compare the host views and bound launches (hostmem, launch) with Taichi's own calls
fast_paths_disabled = False
_state: dict = {"key": None, "arch": None, "real": None, "epoch": 0}


# Taichi's offline cache holds 100 MB by default and, once over, drops the least recently used
# quarter: a step kernel is about 4 MB (one per model size class, with and without water), and the
# development machine's cache reached the cap; a dropped step kernel costs a minute or more of
# compilation at the next start. Entries are found the same way whatever the cap.
CACHE_BYTES = 1 << 30


# the driver libraries, by the names Taichi's own loaders open (and those of other systems)
_LIBRARIES = {"cuda": ("libcuda.so", "libcuda.so.1", "nvcuda.dll"), "vulkan": vulkan_caps.LOADER_NAMES}


def _driver_present(name: str) -> bool:
    """Whether the system has the library a backend needs: the CUDA driver (libcuda) or a Vulkan
    loader (libvulkan). Without it Taichi's probe fails, and the process then sometimes died with
    a segmentation fault at exit, after a normal end (native teardown): 2-3 of 30 runs here after
    the Vulkan probe, 1 of 60 after the CUDA one alone. On other systems than Linux Taichi is left
    to probe."""
    if not sys.platform.startswith("linux"):
        return True
    return vulkan_caps.open_library(_LIBRARIES[name]) is not None


def _try_init(arch, **kw) -> bool:
    try:
        ti.init(arch=arch, enable_fallback=False, **kw)
        return True
    except Exception:  # noqa: BLE001 - Taichi raises RuntimeError or its own types
        return False


STEP_BUFFERS = 20  # the most storage buffers any of tiphys.stages' kernels binds (tests/tiphys/test_stages.py)


def step_buffers() -> int:
    """Storage buffers a step binds to one kernel on Vulkan, where Taichi gives each ndarray argument
    one: the most any of tiphys.stages' kernels takes (Vulkan steps with those; the fused
    pipeline.kernel_step would take 59)."""
    return STEP_BUFFERS


def vulkan_problem(gpu: bool, devs: list | None = None) -> str | None:
    """Why the Vulkan device Taichi would use cannot run tiphys (``devs``: vulkan_caps.devices()), or
    None; None too where the loader lists no device (Taichi then decides)."""
    dev = vulkan_caps.taichi_choice(vulkan_caps.devices() if devs is None else devs)
    return None if dev is None else _device_problem(dev, gpu)


def _device_problem(dev, gpu: bool) -> str | None:
    """Why tiphys cannot use Vulkan device ``dev``, or None. Taichi itself does not check its
    storage-buffer limit and computes wrong numbers or crashes past it (vulkan_caps). For ``gpu``
    (any GPU, else the CPU), a CPU implementation of Vulkan (Mesa's llvmpipe) is refused as well:
    tiphys's own CPU backend is the faster CPU."""
    need = step_buffers()
    if dev.storage_buffers < need:
        return (f"Vulkan device {dev.name!r} binds at most {dev.storage_buffers} storage buffers per kernel "
                f"and tiphys's step kernels need {need} (Taichi does not check: past the limit it computes "
                f"wrong numbers or crashes); use cuda or cpu")
    if gpu and dev.kind == "cpu":
        return f"the Vulkan device Taichi would use, {dev.name!r}, is a CPU implementation"
    return None


def cuda_devices() -> list[str]:
    """Names of the CUDA devices the driver lists (libcuda, through ctypes: Taichi not started), or
    [] where there is no driver, no device or any failure."""
    cu = vulkan_caps.open_library(_LIBRARIES["cuda"])
    if cu is None:
        return []
    try:
        n = ctypes.c_int(0)
        if cu.cuInit(0) != 0 or cu.cuDeviceGetCount(ctypes.byref(n)) != 0:
            return []
        names = []
        for i in range(n.value):
            dev, buf = ctypes.c_int(0), ctypes.create_string_buffer(256)
            if cu.cuDeviceGet(ctypes.byref(dev), i) == 0 and cu.cuDeviceGetName(buf, 256, dev) == 0:
                names.append(buf.value.decode(errors="replace"))
        return names
    except (AttributeError, OSError):
        return []


def devices_report(gpu: bool = True) -> dict:
    """What ``init("gpu")`` (``gpu``, else ``init("vulkan")``) has to choose from, without starting
    Taichi: the CUDA devices, the Vulkan devices (each with its storage-buffer limit and, for the one
    Taichi would use, why tiphys would pass it over, or None) and a step's need (``dogevo backends``)."""
    vk = vulkan_caps.devices()
    pick = vulkan_caps.taichi_choice(vk)
    return {"cuda": {"driver": _driver_present("cuda"), "devices": cuda_devices()},
            "vulkan": {"loader": _driver_present("vulkan"),
                       "devices": [dict(vars(d), taichi_would_use=d is pick,
                                        problem=_device_problem(d, gpu) if d is pick else None)
                                   for d in vk]},
            "step_kernel_storage_buffers": step_buffers()}


def init(arch: str = "cpu", precision: str = "f32", threads: int | None = None,
         debug: bool = False, quiet: bool = True) -> str:
    """Start Taichi on ``arch`` ("cpu", "gpu", "cuda", "vulkan") and return the arch in use.

    "gpu" means CUDA, else Vulkan, else the CPU with a one-line warning. It never passes
    ``ti.gpu`` itself: on a machine without a GPU it probes OpenGL through EGL and crashes.
    A Vulkan device that cannot run the step kernel (vulkan_problem) is passed over by "gpu", and
    makes "vulkan" raise a one-line RuntimeError. ``threads`` caps the CPU thread pool (default:
    all cores). ``precision`` is "f32" or "f64".
    """
    if arch not in _ARCHS:
        raise ValueError(f"tiphys.init: unknown arch {arch!r}; choose one of {', '.join(_ARCHS)}")
    if precision not in ("f32", "f64"):
        raise ValueError(f"tiphys.init: precision must be 'f32' or 'f64', not {precision!r}")
    key = (arch, precision, threads, debug)
    if _state["key"] == key:
        return _state["arch"]
    real = ti.f32 if precision == "f32" else ti.f64
    # ti.init otherwise starts a thread that posts the Taichi version, the platform and a machine id
    # to taichi.graphics, and on a machine without internet retries in every process (its date is
    # written only on an answer), importing urllib and ssl under the GIL while the kernels load
    os.environ.setdefault("TI_SKIP_VERSION_CHECK", "ON")
    kw = dict(default_fp=real, debug=debug, offline_cache=True, offline_cache_max_size_of_files=CACHE_BYTES,
              log_level=ti.WARN if quiet else ti.INFO)
    cpu_kw = dict(kw, cpu_max_num_threads=threads or os.cpu_count() or 1)
    used = None
    if arch == "cpu":
        ti.init(arch=ti.cpu, **cpu_kw)
        used = "cpu"
    else:
        order = {"gpu": [("cuda", ti.cuda), ("vulkan", ti.vulkan)],
                 "cuda": [("cuda", ti.cuda)], "vulkan": [("vulkan", ti.vulkan)]}[arch]
        reasons = []
        for name, a in order:
            if not _driver_present(name):
                continue  # cannot work, and Taichi's failed probe can crash the interpreter at exit
            if name == "vulkan":
                problem = vulkan_problem(gpu=arch == "gpu")
                if problem is not None:
                    if arch == "vulkan":
                        raise RuntimeError(f"tiphys.init('vulkan'): {problem}")
                    reasons.append(problem)
                    continue
            if _try_init(a, **kw):
                used = name
                break
        if used is None:
            why = f" ({'; '.join(reasons)})" if reasons else ""
            warnings.warn(f"tiphys.init: no {arch} backend available{why}; running on the CPU", stacklevel=2)
            ti.init(arch=ti.cpu, **cpu_kw)
            used = "cpu"
    # before any kernel compiles: the CPU's machine code without Loop Strength Reduction (llvm_options)
    llvm_options.apply(used)
    _state.update(key=key, arch=used, real=real, epoch=_state["epoch"] + 1)
    return used


def epoch() -> int:
    """How many times Taichi was started: arrays made before the last start are gone."""
    return _state["epoch"]


def check_alive(made_at: int, what: str) -> None:
    """Raise a clear error where ``what`` was built before Taichi was started again (``init`` with
    other settings): its arrays were freed with the earlier runtime, and touching them would
    crash the interpreter."""
    if made_at != _state["epoch"]:
        raise RuntimeError(f"{what} was made before tiphys.init started Taichi again (now {_state['key'][:2]}) "
                           "and is gone with the earlier runtime: build the Simulator (or what holds it) again")


def is_initialized() -> bool:
    return _state["key"] is not None


def ensure_init() -> None:
    """Initialise on the CPU with defaults if the user has not called ``init``."""
    if not is_initialized():
        init("cpu")


def real_dtype():
    """The Taichi float type chosen at ``init`` (f32 or f64)."""
    ensure_init()
    return _state["real"]


def current_arch() -> str | None:
    """The backend Taichi runs on ("cpu", "cuda", "vulkan"), None before ``init``."""
    return _state["arch"]


def requested_arch() -> str | None:
    """The ``arch`` the running backend was asked for ("gpu" may have become any of them)."""
    return _state["key"][0] if _state["key"] else None


def world_spread(n_worlds: int) -> int:
    """How many loop iterations a kernel's world loop gives each world, so that Taichi's CPU
    backend, which hands out a top-level loop in blocks of up to 512 iterations, runs a population
    of a few hundred worlds on every core (a loop ``for t in range(n_worlds * spread)`` whose every
    ``spread``-th iteration does world ``t // spread``: at least 4096 iterations). 1 on a GPU,
    whose threads are not handed out that way."""
    return max(1, -(-4096 // int(n_worlds))) if current_arch() == "cpu" else 1
