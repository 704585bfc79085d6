"""tiphys.frontend: Taichi's frontend made cheaper without changing what it compiles."""

import os
import subprocess
import sys
from pathlib import Path

import pytest
import taichi as ti

from tiphys import frontend

ROOT = Path(__file__).resolve().parents[2]


def _run(mode, cache):
    env = dict(os.environ, TI_OFFLINE_CACHE_FILE_PATH=str(cache))
    r = subprocess.run([sys.executable, "-m", "tests.tiphys.frontend_scene", mode], cwd=ROOT, env=env,
                       capture_output=True, text=True, timeout=300, check=True)
    return r.stdout.strip().splitlines()[-1]


def test_same_kernel_with_and_without_the_frontend_changes(tmp_path):
    """A kernel compiled by the plain frontend and by the patched one gives the same numbers to the
    last bit, and the patched process finds the plain one's cached kernel: the offline cache holds
    no more files after it (the IR, which keys the cache, is unchanged)."""
    plain = _run("plain", tmp_path)
    files = sorted(p.name for p in tmp_path.rglob("*") if p.is_file())
    patched = _run("patched", tmp_path)
    assert patched == plain
    assert sorted(p.name for p in tmp_path.rglob("*") if p.is_file() and p.suffix == ".tic") == \
        [f for f in files if f.endswith(".tic")]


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
