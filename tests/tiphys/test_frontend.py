"""tiphys.runtime.frontend: Taichi's frontend made cheaper without changing what it compiles."""

import os
import re
import subprocess
import sys
from collections import Counter
from pathlib import Path

import pytest
import taichi as ti
from taichi.lang.exception import TaichiCompilationError

from tiphys.runtime import frontend, frontend_ops

ROOT = Path(__file__).resolve().parents[2]


def _run(mode, kernel, cache):
    env = dict(os.environ, TI_OFFLINE_CACHE_FILE_PATH=str(cache))
    r = subprocess.run([sys.executable, "-m", "tests.tiphys.frontend_scene", mode, kernel], cwd=ROOT, env=env,
                       capture_output=True, text=True, timeout=300, check=True)
    return r.stdout.strip().splitlines()[-1]


def _instructions(cache, kernel):
    """The opcodes of the LLVM IR that Taichi's offline cache keeps for ``kernel``, counted (None
    where the cache does not hold it as text)."""
    for path in cache.rglob("*.tic"):
        data = path.read_bytes()
        if kernel.encode() in data and b"; ModuleID" in data:
            ir = data[data.index(b"; ModuleID"):].decode("utf-8", "replace")
            return Counter(re.findall(r"= (?:tail )?([a-z]+) ", ir))
    return None


def test_same_kernel_with_and_without_the_frontend_changes(tmp_path):
    """A kernel compiled by Taichi's own frontend and by tiphys.runtime.frontend gives the same numbers to
    the last bit, and the patched process finds the plain one's cached kernel: the offline cache
    holds no more files after it (the IR, which keys the cache, is unchanged)."""
    plain = _run("plain", "oscillate", tmp_path)
    files = sorted(p.name for p in tmp_path.rglob("*.tic"))
    patched = _run("frontend", "oscillate", tmp_path)
    assert patched == plain
    assert sorted(p.name for p in tmp_path.rglob("*.tic")) == files


def test_matrix_operations_built_directly_compile_to_the_same_code(tmp_path):
    """Matrix products, cross and dot products, norms, normalisation, transposes and sums built by
    tiphys.runtime.frontend_ops give the numbers of Taichi's inlined versions to the last bit, and LLVM
    gets the same instructions (the order of some loads differs)."""
    plain = _run("plain", "matrix", tmp_path / "plain")
    ops = _run("ops", "matrix", tmp_path / "ops")
    assert ops == plain
    assert len(plain.split()) == 16 * 17
    a, b = _instructions(tmp_path / "plain", "kernel_matrix"), _instructions(tmp_path / "ops", "kernel_matrix")
    if a is not None:
        assert b == a and a["fmul"] > 0


def test_matrix_operations_outside_kernels_are_taichis():
    """Outside a kernel (Python scope) the operations are Taichi's own, errors included."""
    assert frontend_ops.install()
    u, v = ti.Vector([1.0, 2.0, 3.0]), ti.Vector([4.0, 5.0, 6.0])
    assert list(u.cross(v)) == [-3.0, 6.0, -3.0] and u.dot(v) == 32.0
    assert ti.Vector([1.0, 2.0]).cross(ti.Vector([3.0, 4.0])) == -2.0
    assert list(ti.Matrix([[1.0, 2.0], [3.0, 4.0]]) @ ti.Vector([1.0, 1.0])) == [3.0, 7.0]
    with pytest.raises(TaichiCompilationError, match="shapes to be the same"):
        u.cross(ti.Vector([1.0, 2.0]))


@ti.func
def func_broken(x):
    return x + undefined_name  # noqa: F821 - the compile error this test wants


@ti.kernel
def kernel_broken() -> ti.f32:
    return func_broken(1.0)


def test_compile_errors_still_name_the_file_line_and_source():
    """With the frontend installed a compile error still says where: this file, the line of the
    offending expression, and its source text."""
    assert frontend.install()
    with pytest.raises(Exception) as err:
        kernel_broken()
    msg = str(err.value)
    assert "test_frontend.py" in msg and "undefined_name" in msg
    line = next(i for i, s in enumerate(Path(__file__).read_text().splitlines(), 1) if "x + undefined_name" in s)
    assert f"line {line}" in msg


@ti.data_oriented
class _Counter:
    @ti.kernel
    def kernel_method(self) -> ti.i32:
        return 1

    @ti.func
    def func_method(self):
        return 2


def test_methods_and_functions_are_told_apart_as_taichi_does():
    """The decorators' class test (replaced at import) still finds a kernel or func defined in a
    class body, and a module-level one outside it: Taichi compiles the two differently (self)."""
    assert frontend.install()
    assert _Counter.kernel_method._primal.classkernel
    assert _Counter.func_method.func.classfunc
    assert not kernel_broken._primal.classkernel and not func_broken.func.classfunc
    assert _Counter().kernel_method() == 1
