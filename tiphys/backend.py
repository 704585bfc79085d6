"""Taichi runtime set-up: one place that picks the backend and the float precision.

Never called at import time. ``init`` is idempotent: a second call with the same settings is a
no-op; a call with different settings restarts Taichi (arrays of earlier simulators become
invalid, which is Taichi's rule, not ours).
"""

from __future__ import annotations

import os
import warnings

import taichi as ti

from . import frontend

frontend.install()  # at import, before any kernel module: their decorators are part of the cost

_ARCHS = ("cpu", "gpu", "cuda", "vulkan")
_state: dict = {"key": None, "arch": None, "real": None}


def _try_init(arch, **kw) -> bool:
    try:
        ti.init(arch=arch, enable_fallback=False, **kw)
        return True
    except Exception:  # noqa: BLE001 - Taichi raises RuntimeError or its own types
        return False


def init(arch: str = "cpu", precision: str = "f32", threads: int | None = None,
         debug: bool = False, quiet: bool = True) -> str:
    """Start Taichi on ``arch`` ("cpu", "gpu", "cuda", "vulkan") and return the arch in use.

    "gpu" means CUDA, else Vulkan, else the CPU with a one-line warning. We never pass
    ``ti.gpu`` itself: on a machine without a GPU it probes OpenGL through EGL and crashes.
    ``threads`` caps the CPU thread pool (default: all cores). ``precision`` is "f32" or "f64".
    """
    if arch not in _ARCHS:
        raise ValueError(f"tiphys.init: unknown arch {arch!r}; choose one of {', '.join(_ARCHS)}")
    if precision not in ("f32", "f64"):
        raise ValueError(f"tiphys.init: precision must be 'f32' or 'f64', not {precision!r}")
    key = (arch, precision, threads, debug)
    if _state["key"] == key:
        return _state["arch"]
    real = ti.f32 if precision == "f32" else ti.f64
    kw = dict(default_fp=real, debug=debug, offline_cache=True,
              log_level=ti.WARN if quiet else ti.INFO)
    cpu_kw = dict(kw, cpu_max_num_threads=threads or os.cpu_count() or 1)
    used = None
    if arch == "cpu":
        ti.init(arch=ti.cpu, **cpu_kw)
        used = "cpu"
    else:
        order = {"gpu": [("cuda", ti.cuda), ("vulkan", ti.vulkan)],
                 "cuda": [("cuda", ti.cuda)], "vulkan": [("vulkan", ti.vulkan)]}[arch]
        for name, a in order:
            if _try_init(a, **kw):
                used = name
                break
        if used is None:
            warnings.warn(f"tiphys.init: no {arch} backend available; running on the CPU", stacklevel=2)
            ti.init(arch=ti.cpu, **cpu_kw)
            used = "cpu"
    _state.update(key=key, arch=used, real=real)
    return used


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
    return _state["arch"]
