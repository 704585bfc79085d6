"""Read and write the CPU backend's ndarrays from numpy without launching a Taichi kernel.

Taichi 1.7's ``Ndarray.to_numpy``, ``from_numpy`` and ``fill`` each launch a kernel: 150-250 µs
here, mostly a parallel loop's thread wake-up, for arrays of a few dozen numbers. A simulator of
a few worlds driven from Python (``set_ctrl``, ``step``, ``qpos`` every control period: a replay,
``dogevo eval``, a user's own controller) spent more time in them than in its physics. On the
CPU backend an ndarray is host memory and a kernel has finished when its launch returns, so a
numpy view of that memory, taken once, reads and writes the same bytes in about a microsecond.
Elements are stored innermost (Taichi's AOS layout), so the view's shape is the ndarray's
``total_shape``. On a GPU, and wherever Taichi's internals are not the 1.7 ones this was written
against, the functions below use Taichi's own calls.

Arrays made with :func:`new` remember how many times Taichi had been started (backend.epoch):
after ``tiphys.init`` starts it again they are freed, and every access through this module, and
every launch of a BoundKernel on them, raises a one-line error instead of crashing the interpreter.
"""

from __future__ import annotations

import ctypes

import numpy as np
import taichi as ti

from . import backend

_NP = {ti.f32: np.float32, ti.f64: np.float64, ti.i32: np.int32, ti.i64: np.int64, ti.u32: np.uint32}


def new(dtype, shape):
    """``ti.ndarray(dtype, shape)``, stamped with the Taichi runtime it belongs to."""
    nd = ti.ndarray(dtype, shape)
    nd._tiphys_host_view = (backend.epoch(), False)
    return nd


def made_at(nd) -> int | None:
    """The runtime (backend.epoch) an array made with :func:`new` belongs to, else None."""
    return getattr(nd, "_tiphys_host_view", (None, False))[0]


def check(nd) -> None:
    """Raise where ``nd`` belongs to a Taichi runtime started before the current one."""
    born = made_at(nd)
    if born is not None:
        backend.check_alive(born, "an array")


def data_pointer(nd) -> int | None:
    """The host address of a CPU ndarray's data, or None (a GPU, other internals)."""
    try:
        from taichi.lang import impl

        if impl.current_cfg().arch not in (ti.x64, ti.arm64):
            return None
        return int(impl.get_runtime().prog.get_ndarray_data_ptr_as_int(nd.arr)) or None
    except Exception:  # noqa: BLE001 -- any surprise in Taichi's internals: use its own calls
        return None


def view(nd) -> np.ndarray | None:
    """A numpy array on the same memory as ndarray ``nd`` (shape ``total_shape``), or None where
    only Taichi's own calls can reach it. Kept on the ndarray, so it lives exactly as long."""
    check(nd)
    if backend.fast_paths_disabled:
        return None
    v = getattr(nd, "_tiphys_host_view", (None, False))[1]
    if v is False:
        v, ptr, dtype = None, data_pointer(nd), _NP.get(nd.dtype)
        if ptr is not None and dtype is not None:
            shape = tuple(nd.arr.total_shape())
            nbytes = nd.arr.element_size() * nd.arr.nelement()
            if nbytes == int(np.prod(shape)) * np.dtype(dtype).itemsize:
                v = np.frombuffer((ctypes.c_char * nbytes).from_address(ptr), dtype=dtype).reshape(shape)
        try:
            nd._tiphys_host_view = (backend.epoch(), v)
        except AttributeError:
            return v
    return v


def to_numpy(nd) -> np.ndarray:
    """A copy of ``nd``'s contents (what ``nd.to_numpy()`` returns)."""
    v = view(nd)
    return nd.to_numpy() if v is None else v.copy()


def from_numpy(nd, a) -> None:
    """Set ``nd`` to ``a``, which must have its full shape (as ``nd.from_numpy`` asks)."""
    v = view(nd)
    a = np.asarray(a)
    shape = tuple(nd.shape) + tuple(nd.element_shape or ()) if v is None else v.shape
    if a.shape != shape:  # the same words on every backend
        raise ValueError(f"from_numpy: expected shape {shape}, got {a.shape}")
    if v is None:
        nd.from_numpy(np.ascontiguousarray(a, dtype=_NP.get(nd.dtype)))
    else:
        v[...] = a


def fill(nd, value) -> None:
    """Set every element of ``nd`` to ``value``."""
    v = view(nd)
    if v is None:
        nd.fill(value)
    else:
        v.fill(value)


__all__ = ["check", "data_pointer", "fill", "from_numpy", "made_at", "new", "to_numpy", "view"]
