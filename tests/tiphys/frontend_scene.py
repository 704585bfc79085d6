"""A small kernel compiled with or without tiphys.frontend (used by test_frontend).

Usage: python -m tests.tiphys.frontend_scene patched|plain
"""

import sys

import numpy as np
import taichi as ti

from tiphys import frontend


@ti.func
def func_spring(x, v, k):
    return v - 0.01 * k * x


@ti.kernel
def kernel_oscillate(x: ti.types.ndarray(), v: ti.types.ndarray(), n: int):
    for i in range(x.shape[0]):
        for _ in range(n):
            v[i] = func_spring(x[i], v[i], 1.0 + i)
            x[i] = x[i] + 0.01 * v[i]


if __name__ == "__main__":
    if sys.argv[1] == "patched":
        frontend.install()
    ti.init(arch=ti.cpu, offline_cache=True, log_level=ti.WARN)
    x, v = np.linspace(0.1, 1.0, 8).astype(np.float32), np.zeros(8, np.float32)
    kernel_oscillate(x, v, 1000)
    print(" ".join(f"{a:.9e}" for a in np.concatenate([x, v])))
