"""Taichi kernels of the tiphys step. Entry kernels are ``kernel_*``; the functions they compose
are ``func_*``. All containers are ndarrays passed as arguments (compiled once per dtype, not
once per array), the world index is the outer parallel loop."""
