"""The runtime: everything tiphys does around Taichi rather than physics, behind one interface.

Starting a backend and what it offers (``backend``: init, ensure_init, current_arch, real_dtype,
world_spread), host memory shared with the CPU's ndarrays (``hostmem``: new, from_numpy, to_numpy,
fill), kernels launched on bound arrays (``BoundKernel``), and the workarounds these need: Taichi's
frontend patches (``frontend``, ``frontend_ops``), LLVM's options on the CPU (``llvm_options``) and
the Vulkan device limits Taichi does not check (``vulkan_caps``). The physics modules, the dog and
the laboratory import from here only.
"""

from . import backend, hostmem
from .backend import current_arch, ensure_init, init, real_dtype, world_spread
from .launch import BoundKernel

__all__ = ["backend", "hostmem", "BoundKernel", "init", "ensure_init", "current_arch", "real_dtype", "world_spread"]
