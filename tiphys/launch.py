"""Launch a Taichi kernel on fixed arrays without Taichi re-checking them at every call.

Taichi 1.7's Python side re-derives a kernel's template key and re-sets every argument at each
call: about 8 µs per ndarray argument, 0.45 ms for the step's 55, as much as the physics of
several dozen worlds for one step. A population steps the same arrays for its whole life (they
are allocated once), so :class:`BoundKernel` builds the launch context once and, per call, only
rewrites the leading scalar arguments (a step count, the time) before handing it to Taichi's
launcher. The compiled kernel and the arguments are the same, so the results are bit-identical
to a plain call (tests/tiphys/test_launch.py). Where Taichi's internals are not the ones this was
written against, and on a GPU (not checked there yet), it falls back to the plain call.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence

import taichi as ti

_DISABLED = False  # set by tests to compare against Taichi's own call path


class BoundKernel:
    """``kernel`` bound to ``args``; ``bound(*scalars)`` replaces the first ``len(scalars)`` of them.

    The leading arguments that may change must be scalars (``int`` or ``float`` annotations);
    every other argument is fixed for the life of the binding (the same ndarray objects, whose
    contents may of course change between calls).
    """

    def __init__(self, kernel: Callable, args: Sequence):
        self._kernel = kernel
        self._args = list(args)
        self._fast = None

    def __call__(self, *scalars) -> None:
        args = self._args
        args[:len(scalars)] = scalars
        if self._fast is None:
            self._kernel(*args)  # the first call compiles (or loads) through Taichi's own path
            self._fast = False if _DISABLED else _bind(self._kernel, args)
        elif self._fast is False or _DISABLED:
            self._kernel(*args)
        else:
            self._fast(args, len(scalars))


def _bind(kernel, args):
    """A launcher ``f(args, n)`` for ``kernel`` with ``args``' ndarrays (the first n of ``args`` just
    replaced), or False where unsupported.

    A launch context cannot be reused (the CPU launcher rewrites its array entries), so each
    launch makes a new one and sets the arguments straight into it: the per-argument type checks
    and the template-key derivation of Taichi's own call are what it skips.
    """
    try:
        from taichi.lang import impl
        from taichi.lang._ndarray import Ndarray
        from taichi.lang.kernel_impl import template
        from taichi.types import primitive_types

        if impl.current_cfg().arch not in (ti.x64, ti.arm64):
            return False  # checked on the CPU backend only; a GPU takes Taichi's own path
        primal = kernel._primal
        key = primal.ensure_compiled(*args)
        t_kernel = primal.compiled_kernels[key]
        prog = impl.get_runtime().prog
        compiled = prog.compile_kernel(prog.config(), prog.get_device_caps(), t_kernel)
        floats, ints, arrays = [], [], []
        fixed = {}
        slot = 0
        for i, (arg, v) in enumerate(zip(primal.arguments, args)):
            anno = arg.annotation
            if isinstance(anno, template):
                fixed[i] = v  # compiled into the kernel
                continue
            if id(anno) in primitive_types.real_type_ids:
                floats.append((i, (slot,)))
            elif id(anno) in primitive_types.integer_type_ids:
                ints.append((i, (slot,)))
            elif isinstance(v, Ndarray) and v.grad is None:
                arrays.append(((slot,), v.arr))
                fixed[i] = v
            else:
                return False
            slot += 1
        if slot > 64:
            return False
    except Exception:  # noqa: BLE001 -- any surprise in Taichi's internals: use the plain call
        return False

    def launch(a, n):
        for i in range(n):
            if i in fixed and not (a[i] is fixed[i] or a[i] == fixed[i]):
                raise ValueError(f"BoundKernel: argument {i} of {primal.func.__name__} changed; "
                                 "only the leading scalars may")
        ctx = t_kernel.make_launch_context()
        for i, index in floats:
            ctx.set_arg_float(index, float(a[i]))
        for i, index in ints:
            ctx.set_arg_int(index, int(a[i]))
        for index, arr in arrays:
            ctx.set_arg_ndarray(index, arr)
        prog.launch_kernel(compiled, ctx)

    return launch


__all__ = ["BoundKernel"]
