"""tiphys.runtime.launch.BoundKernel: a kernel launched on bound arrays gives what Taichi's own call gives."""

import numpy as np
import pytest
import taichi as ti

import tiphys
from dog.build import build_dog
from tiphys.runtime import backend, hostmem
from tiphys.runtime.launch import BoundKernel


@ti.kernel
def kernel_axpy(n: int, x: float, k: ti.template(), a: ti.types.ndarray(), b: ti.types.ndarray()):
    for i in range(a.shape[0]):
        a[i] = a[i] + n * x * k + b[i]


def _arrays():
    a, b = ti.ndarray(ti.f32, (5,)), ti.ndarray(ti.f32, (5,))
    a.fill(0.0)
    b.from_numpy(np.arange(5, dtype=np.float32))
    return a, b


def test_bound_kernel_matches_the_plain_call(taichi_runtime):
    """Changing the leading scalars through the binding gives, call after call, the values the plain
    call gives with the same arguments (one launch context, holding the arrays' addresses, serves
    every call), also over many calls."""
    a, b = _arrays()
    bound = BoundKernel(kernel_axpy, (1, 0.5, 2, a, b))
    a2, b2 = _arrays()
    for n, x in ((1, 0.5), (2, 0.5), (3, -1.25), (0, 7.0)) + tuple((k % 5, 0.01 * k) for k in range(500)):
        bound(n, x)
        kernel_axpy(n, x, 2, a2, b2)
        np.testing.assert_array_equal(a.to_numpy(), a2.to_numpy())
    assert callable(bound._fast) == (taichi_runtime == "cpu"), "the fast path is the CPU backend's"


def test_bound_kernel_refuses_to_change_a_fixed_argument():
    """Only the leading scalars may change: a template value or an array given in their place is
    refused with a clear error instead of being silently ignored."""
    a, b = _arrays()
    bound = BoundKernel(kernel_axpy, (1, 0.5, 2, a, b))
    bound(1, 0.5)
    bound(1, 0.5)
    with pytest.raises(ValueError, match="argument 2"):
        bound(1, 0.5, 3)


def _dog_run():
    m = build_dog()
    sim = tiphys.Simulator(m, 4, iterations=10)
    rng = np.random.default_rng(3)
    q0 = np.tile(np.asarray(m.keyframe("stand")["qpos"], float), (4, 1))
    q0[:, 7:] += rng.normal(0.0, 0.05, q0[:, 7:].shape)
    sim.set_qpos(q0)
    for k in range(20):
        sim.set_ctrl(0.6 * np.sin(2 * np.pi * 2.0 * k * 10 * m.timestep + np.arange(m.nu)))
        sim.step(10)
    return np.concatenate([sim.qpos(), sim.qvel()], axis=1)


def test_simulator_step_is_bit_identical_with_and_without_the_binding(monkeypatch):
    """200 steps of four dogs with contacts: the bound launch of the step gives the same qpos and
    qvel, bit for bit, as Taichi's own call path."""
    bound = _dog_run()
    monkeypatch.setattr(backend, "fast_paths_disabled", True)
    plain = _dog_run()
    np.testing.assert_array_equal(bound, plain)


def test_without_array_addresses_each_launch_takes_a_new_context(monkeypatch, taichi_runtime):
    """Where Taichi gives no data address for an array (other internals than 1.7's), the binding
    builds a context per launch with the ndarrays themselves, and still gives the plain call's
    values."""
    monkeypatch.setattr(hostmem, "data_pointer", lambda nd: None)
    a, b = _arrays()
    a2, b2 = _arrays()
    bound = BoundKernel(kernel_axpy, (1, 0.5, 2, a, b))
    for n, x in ((1, 0.5), (2, -1.0), (3, 0.25)):
        bound(n, x)
        kernel_axpy(n, x, 2, a2, b2)
        np.testing.assert_array_equal(a.to_numpy(), a2.to_numpy())
    if taichi_runtime == "cpu":
        assert bound._fast.__name__ == "launch_anew"
