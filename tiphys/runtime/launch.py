"""Launch a Taichi kernel on fixed arrays without Taichi re-checking them at every call.

Taichi 1.7's Python side re-derives a kernel's template key and re-sets every argument at each
call: about 8 µs per ndarray argument, 0.45 ms for the step's 55, as much as the physics of
several dozen worlds for one step. A population steps the same arrays for its whole life (they
are allocated once), so :class:`BoundKernel` builds the launch context once and, per call, only
rewrites the leading scalar arguments (a step count, the time) before handing it to Taichi's
launcher. On the CPU backend the context passes each ndarray as its host address (as Taichi
passes a numpy array), which its launcher uses as it is, so one context serves every launch; a
context holding ndarrays themselves cannot be launched twice (the launcher rewrites their entries
into addresses), and building one anew costs about 0.12 ms for the step's arguments. The compiled
kernel and the memory it reads and writes are the same, so the results are bit-identical to a
plain call (tests/tiphys/test_launch.py). Where Taichi's internals are not the ones this was
written against, and on a GPU (its tests pass on Vulkan), it falls back to the plain call.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence

import taichi as ti

from . import backend, hostmem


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
        # the oldest runtime its arrays belong to (hostmem.new): launching on freed arrays would crash
        self._epoch = min([backend.epoch()] + [e for e in map(hostmem.made_at, self._args) if e is not None])
        self._what = f"an array bound to {getattr(kernel, '__name__', 'a kernel')}"
        self._fixed = _fixed_positions(kernel)

    @classmethod
    def by_name(cls, kernel: Callable, named: dict) -> BoundKernel:
        """``kernel`` bound to ``named[p]`` for each of its parameters ``p``, in order: a kernel of
        many arrays is bound from one table of them, never from a positional list."""
        missing = [p for p in parameters(kernel) if p not in named]
        if missing:
            raise KeyError(f"BoundKernel.by_name: nothing named {', '.join(missing)} for "
                           f"{getattr(kernel, '__name__', 'a kernel')}")
        return cls(kernel, [named[p] for p in parameters(kernel)])

    def __call__(self, *scalars) -> None:
        backend.check_alive(self._epoch, self._what)
        args = self._args
        for i in range(len(scalars)):
            if i in self._fixed and not (scalars[i] is args[i] or scalars[i] == args[i]):
                raise ValueError(f"BoundKernel: argument {i} of {getattr(self._kernel, '__name__', 'a kernel')} "
                                 "changed; only the leading scalars may")
        args[:len(scalars)] = scalars
        if self._fast is None:
            self._kernel(*args)  # the first call compiles (or loads) through Taichi's own path
            self._fast = False if backend.fast_paths_disabled else _bind(self._kernel, args)
        elif self._fast is False or backend.fast_paths_disabled:
            self._kernel(*args)
        else:
            self._fast(args, len(scalars))


def parameters(kernel) -> list[str]:
    """The names of a Taichi kernel's parameters, in order."""
    return [a.name for a in kernel._primal.arguments]


def ndarray_parameters(kernel) -> int:
    """How many ndarrays a Taichi kernel takes (on Vulkan, the storage buffers bound to it)."""
    return sum(isinstance(a.annotation, ti.types.ndarray_type.NdarrayType) for a in kernel._primal.arguments)


def _bind(kernel, args):
    """A launcher ``f(args, n)`` for ``kernel`` with ``args``' ndarrays (the first n of ``args`` just
    replaced), or False where unsupported.

    The per-argument type checks and the template-key derivation of Taichi's own call are what it
    skips. The ndarrays go into one context as their host addresses (hostmem.data_pointer), and a
    launch only sets the scalars into it; where an address is not to be had, each launch makes a
    new context with the ndarrays themselves.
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
        slot = 0
        for i, (arg, v) in enumerate(zip(primal.arguments, args)):
            anno = arg.annotation
            if isinstance(anno, template):
                continue  # compiled into the kernel
            if id(anno) in primitive_types.real_type_ids:
                floats.append((i, (slot,)))
            elif id(anno) in primitive_types.integer_type_ids:
                ints.append((i, (slot,)))
            elif isinstance(v, Ndarray) and v.grad is None:
                arrays.append(((slot,), v))
            else:
                return False
            slot += 1
        if slot > 64:
            return False
    except Exception:  # noqa: BLE001 -- any surprise in Taichi's internals: use the plain call
        return False

    def set_scalars(ctx, a):
        for i, index in floats:
            ctx.set_arg_float(index, float(a[i]))
        for i, index in ints:
            ctx.set_arg_int(index, int(a[i]))

    pointers = [hostmem.data_pointer(v) for _, v in arrays]
    if all(p is not None for p in pointers):
        ctx = t_kernel.make_launch_context()
        for (index, v), p in zip(arrays, pointers):
            ctx.set_arg_external_array_with_shape(index, p, v.arr.element_size() * v.arr.nelement(),
                                                  list(v.shape), 0)

        def launch(a, n):
            set_scalars(ctx, a)
            prog.launch_kernel(compiled, ctx)

        return launch

    def launch_anew(a, n):
        fresh = t_kernel.make_launch_context()
        set_scalars(fresh, a)
        for index, v in arrays:
            fresh.set_arg_ndarray(index, v.arr)
        prog.launch_kernel(compiled, fresh)

    return launch_anew


def _fixed_positions(kernel) -> set:
    """The positions of ``kernel``'s arguments that are not scalars (templates, arrays): a binding's
    call may not change them, on any backend. Empty where Taichi's internals are not the 1.7 ones."""
    try:
        from taichi.types import primitive_types

        scalar = set(primitive_types.real_type_ids) | set(primitive_types.integer_type_ids)
        return {i for i, arg in enumerate(kernel._primal.arguments) if id(arg.annotation) not in scalar}
    except Exception:  # noqa: BLE001 -- other internals: the call is Taichi's own, which checks types
        return set()


__all__ = ["BoundKernel"]
