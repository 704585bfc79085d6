"""The step as one kernel per stage (tiphys/stages.py, what Vulkan runs) does the fused kernel's
arithmetic, and each of its kernels binds few enough arrays for small Vulkan devices."""

import json
import os
import subprocess
import sys

from tiphys import stages
from tiphys.pipeline import kernel_step
from tiphys.runtime import backend

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))


def test_the_stage_kernels_step_bit_for_bit_as_the_fused_kernel():
    """Compiled without fast math (each operation rounded as written), the stage kernels and the
    fused kernel give bit-identical states (qpos, qvel, submerged fractions, actuator forces) after
    60 steps of 4 dogs standing in water up to the trunk: ground contacts, cut triangles, buoyancy,
    drag, motors and joint limits go through the same arithmetic in the same order. (With fast
    math LLVM rounds a few operations differently in the two: the CPU backend keeps the fused one.)
    ``Simulator.compile()`` leaves every state array as it was, on either path."""
    r = subprocess.run([sys.executable, "-m", "tests.tiphys.stages_scene"], cwd=ROOT, capture_output=True,
                       text=True, timeout=900)
    assert r.returncode == 0, r.stderr[-2000:]
    out = json.loads(r.stdout.strip().splitlines()[-1])
    assert out["failed"] == 0 and out["contacts"] >= 1 and out["cut"] > 0 and out["moved"] > 0.01, out
    assert out["identical"] and out["compile_kept_state"], out


def test_every_stage_kernel_binds_fewer_buffers_than_small_vulkan_devices_allow():
    """Taichi binds one Vulkan storage buffer per ndarray argument: the fused kernel's 59 exceed
    llvmpipe's 32 and MoltenVK's 31; every stage kernel takes at most 20, which is what the device
    check (backend.step_buffers) compares with a device's limit."""
    assert stages.buffers(kernel_step) == 59
    assert backend.step_buffers() == max(stages.buffers(k) for k in stages.STEP) == 20


def _stage_calls(module, kernel: str) -> list:
    """The func_* calls in ``kernel``'s body, in source order (read from the module's file)."""
    import ast

    with open(module.__file__, encoding="utf-8") as f:
        tree = ast.parse(f.read())
    fn = next(n for n in tree.body if isinstance(n, ast.FunctionDef) and n.name == kernel)
    calls = [n for n in ast.walk(fn) if isinstance(n, ast.Call) and isinstance(n.func, ast.Name)
             and n.func.id.startswith("func_")]
    return [n.func.id for n in sorted(calls, key=lambda n: (n.lineno, n.col_offset))]


def test_the_stage_list_is_one():
    """stages.STEP is the step's one list of stages: the fused kernel calls the same func_* stages,
    each once, in the same order as the stage kernels taken in STEP's order."""
    from tiphys import pipeline

    fused = _stage_calls(pipeline, "kernel_step")
    staged = [c for k in stages.STEP for c in _stage_calls(stages, k.__name__)]
    assert fused == staged and len(set(fused)) == len(fused) and len(fused) >= 10
