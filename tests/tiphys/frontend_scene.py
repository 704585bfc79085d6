"""Small kernels compiled with or without tiphys's frontend changes (used by test_frontend).

Usage: python -m tests.tiphys.frontend_scene plain|frontend|ops oscillate|matrix

``plain`` is Taichi's own frontend: tiphys.runtime.frontend and tiphys.runtime.frontend_ops are loaded from their
files, not through ``import tiphys`` (which installs both). ``frontend`` installs tiphys.runtime.frontend,
``ops`` both. Prints the kernel's results as hexadecimal floats, exact to the bit.
"""

import importlib.util
import sys
from pathlib import Path

import numpy as np
import taichi as ti

TIPHYS = Path(__file__).resolve().parents[2] / "tiphys" / "runtime"


def load(name):
    spec = importlib.util.spec_from_file_location(f"_scene_{name}", TIPHYS / f"{name}.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


if __name__ == "__main__":  # before the kernels below are decorated: the frontend patches decorators
    if sys.argv[1] in ("frontend", "ops"):
        load("frontend").install()
    if sys.argv[1] == "ops":
        load("frontend_ops").install()


@ti.func
def func_spring(x, v, k):
    return v - 0.01 * k * x


@ti.kernel
def kernel_oscillate(x: ti.types.ndarray(), v: ti.types.ndarray(), n: int):
    for i in range(x.shape[0]):
        for _ in range(n):
            v[i] = func_spring(x[i], v[i], 1.0 + i)
            x[i] = x[i] + 0.01 * v[i]


@ti.func
def func_rotate(R, a):
    return R @ a, R.transpose() @ a, (R @ R.transpose()) @ a


@ti.kernel
def kernel_matrix(a: ti.types.ndarray(), b: ti.types.ndarray(), out: ti.types.ndarray()):
    """Every operation tiphys.runtime.frontend_ops builds itself, on rows of a and b (n, 9)."""
    for i in range(a.shape[0]):
        R = ti.Matrix([[a[i, 3 * r + c] for c in ti.static(range(3))] for r in ti.static(range(3))])
        u = ti.Vector([b[i, 0], b[i, 1], b[i, 2]])
        v = ti.Vector([b[i, 3], b[i, 4], b[i, 5]])
        q = ti.Vector([b[i, 5], b[i, 6], b[i, 7], b[i, 8]])
        r1, r2, r3 = func_rotate(R, u)
        c = u.cross(v)
        outs = [u.dot(v), q.dot(q), u.norm(), q.norm(), v.norm_sqr(), q.sum(), u.normalized()[1],
                (u - v).normalized()[2], c[0], c[1], c[2], r1[0], r2[1], r3[2], (R @ v).cross(u)[0],
                (R @ R)[1, 2], R.transpose()[0, 1]]
        for k in ti.static(range(len(outs))):
            out[i, k] = outs[k]


if __name__ == "__main__":
    ti.init(arch=ti.cpu, offline_cache=True, log_level=ti.WARN)
    if sys.argv[2] == "oscillate":
        x, v = np.linspace(0.1, 1.0, 8).astype(np.float32), np.zeros(8, np.float32)
        kernel_oscillate(x, v, 1000)
        result = np.concatenate([x, v])
    else:
        rng = np.random.default_rng(1)
        a, b = rng.standard_normal((16, 9)).astype(np.float32), rng.standard_normal((16, 9)).astype(np.float32)
        result = np.zeros((16, 17), np.float32)
        kernel_matrix(a, b, result)
    print(" ".join(float(r).hex() for r in result.ravel()))
