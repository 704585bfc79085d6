"""tiphys.runtime.hostmem: numpy views of the CPU backend's ndarrays read and write what Taichi's own calls do."""

import numpy as np
import pytest
import taichi as ti

from tiphys.runtime import backend, hostmem


@ti.kernel
def kernel_scale(k: float, a: ti.types.ndarray(), v: ti.types.ndarray(), m: ti.types.ndarray()):
    for i in range(a.shape[0]):
        a[i, 1] = k * a[i, 1]
        v[i] = k * v[i]
        m[i] = k * m[i]


def _arrays():
    return (ti.ndarray(ti.f32, (4, 3)), ti.Vector.ndarray(3, ti.f32, (4,)), ti.Matrix.ndarray(2, 3, ti.f32, (4,)),
            ti.ndarray(ti.i32, (5,)))


def test_views_read_and_write_what_taichi_reads_and_writes(taichi_runtime):
    """Values written through a view are what Taichi's to_numpy returns, values Taichi writes are
    what the view returns, element axes innermost (vector and matrix ndarrays), for every dtype
    (on a GPU the same functions go through Taichi's own calls)."""
    a, v, m, i = _arrays()
    rng = np.random.default_rng(0)
    for nd in (a, v, m):
        x = rng.normal(size=tuple(nd.arr.total_shape())).astype(np.float32)
        hostmem.from_numpy(nd, x)
        np.testing.assert_array_equal(nd.to_numpy(), x)
        y = rng.normal(size=x.shape).astype(np.float32)
        nd.from_numpy(y)
        np.testing.assert_array_equal(hostmem.to_numpy(nd), y)
    hostmem.from_numpy(i, np.arange(5, dtype=np.int32) - 2)
    np.testing.assert_array_equal(i.to_numpy(), np.arange(5) - 2)
    hostmem.fill(i, 7)
    np.testing.assert_array_equal(i.to_numpy(), np.full(5, 7))
    assert (hostmem.view(a) is not None) == (taichi_runtime == "cpu"), "views on the CPU backend only"


def test_a_kernel_has_finished_when_its_launch_returns():
    """A kernel's writes are in the view as soon as the launch returns (the CPU backend is
    synchronous), and a copy taken before the launch is not changed by it."""
    a, v, m, _ = _arrays()
    for nd in (a, v, m):
        hostmem.from_numpy(nd, np.ones(tuple(nd.arr.total_shape()), np.float32))
    before = hostmem.to_numpy(a)
    kernel_scale(3.0, a, v, m)
    np.testing.assert_array_equal(hostmem.to_numpy(a)[:, 1], np.full(4, 3.0))
    np.testing.assert_array_equal(hostmem.to_numpy(a)[:, 0], np.ones(4))
    np.testing.assert_array_equal(hostmem.to_numpy(v), np.full((4, 3), 3.0))
    np.testing.assert_array_equal(hostmem.to_numpy(m), np.full((4, 2, 3), 3.0))
    np.testing.assert_array_equal(before, np.ones((4, 3)))


def test_a_wrong_shape_is_refused_not_broadcast():
    """Writing an array of another shape raises, as Taichi's from_numpy does, instead of being
    broadcast over the ndarray."""
    a, *_ = _arrays()
    with pytest.raises(ValueError, match=r"expected shape \(4, 3\)"):
        hostmem.from_numpy(a, np.ones(3, np.float32))


def test_disabled_views_fall_back_to_taichi(monkeypatch):
    """With the fast paths off (as tests compare against Taichi's own calls) the same functions
    give the same values through Taichi."""
    monkeypatch.setattr(backend, "fast_paths_disabled", True)
    a, *_ = _arrays()
    assert hostmem.view(a) is None
    x = np.arange(12, dtype=np.float32).reshape(4, 3)
    hostmem.from_numpy(a, x)
    np.testing.assert_array_equal(hostmem.to_numpy(a), x)


REINIT = """
import numpy as np
import tiphys
from dog.build import build_dog
tiphys.init("cpu")
sim = tiphys.Simulator(build_dog(), 2, iterations=10)
sim.step(2)
q = sim.qpos()
fresh = tiphys.Simulator(build_dog(), 2, iterations=10)  # never stepped: bound after the restart
tiphys.init("cpu", precision="f64")
for call in (lambda: sim.step(1), sim.qpos, lambda: sim.set_ctrl(np.zeros(sim.model.nu)), lambda: fresh.step(1)):
    try:
        call()
        print("no error")
    except RuntimeError as e:
        print("RuntimeError:", e)
"""


def test_a_simulator_from_before_taichi_restarted_raises_instead_of_crashing():
    """After tiphys.init starts Taichi again (other precision), the arrays of a simulator built
    before are freed: stepping, reading or writing it raises a clear error naming the cause, where
    it used to crash the interpreter (a segmentation fault), also for one first stepped after."""
    import subprocess
    import sys

    r = subprocess.run([sys.executable, "-c", REINIT], capture_output=True, text=True, timeout=600)
    assert r.returncode == 0, r.stderr[-2000:]
    lines = [ln for ln in r.stdout.splitlines() if ln.startswith(("RuntimeError", "no error"))]
    assert len(lines) == 4 and all("tiphys.init started Taichi again" in ln for ln in lines), r.stdout
