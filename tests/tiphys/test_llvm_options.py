"""LLVM without Loop Strength Reduction on the CPU: found in Taichi's library, the same numbers."""

import hashlib
import os
import sys

import numpy as np
import pytest

import tiphys
from tiphys.runtime import llvm_options

from .child import run_python

pytestmark = pytest.mark.skipif(not sys.platform.startswith("linux"), reason="the options are set on Linux")


@pytest.fixture(autouse=True)
def on_the_cpu(taichi_runtime):
    if taichi_runtime != "cpu":
        pytest.skip("the options are set for the CPU backend")


@pytest.fixture
def default_options():
    if os.environ.get(llvm_options.ENV) is not None:
        pytest.skip(f"{llvm_options.ENV} is set")


def trajectory_hash() -> str:
    """sha256 of the dog's final qpos and qvel after 300 steps on land and 150 in water (8 worlds,
    every servo driven by a sinusoid of its own phase: contacts, joint limits, cut triangles)."""
    from dog.build import build_dog

    model = build_dog(ground=True)
    h = hashlib.sha256()
    for water, n in ((None, 300), (tiphys.Water(level=0.2), 150)):
        sim = tiphys.Simulator(model, 8, iterations=10, water=water)
        t = np.arange(n) * model.timestep
        phase = np.linspace(0, np.pi, model.nu)
        for k in range(0, n, 10):
            sim.set_ctrl(np.tile(0.6 * np.sin(2 * np.pi * 1.5 * t[k] + phase), (8, 1)))
            sim.step(10)
        h.update(np.ascontiguousarray(sim.qpos()).tobytes())
        h.update(np.ascontiguousarray(sim.qvel()).tobytes())
    return h.hexdigest()


def test_the_option_reaches_llvm_in_taichis_library(default_options):
    """Taichi's core library names LLVMParseCommandLineOptions in its symbol table, the code at that
    address in the process is the file's, and tiphys.init('cpu') set the option through it (a Taichi
    build without the symbol would only lose the faster start-up: this test is what tells)."""
    assert llvm_options.why_not() is None
    assert llvm_options.in_effect() == llvm_options.CPU_OPTIONS == ("-disable-lsr",)


def test_another_backend_gets_llvms_defaults_back(default_options):
    """LLVM's options belong to the process: a start on another backend (CUDA's PTX is LLVM's code
    generation too) undoes the CPU's flags, and a start on the CPU sets them again."""
    try:
        assert llvm_options.apply("cuda") == () == llvm_options.in_effect()
    finally:
        assert llvm_options.apply("cpu") == llvm_options.CPU_OPTIONS == llvm_options.in_effect()


def test_elf_lookup_finds_functions_and_refuses_other_files(tmp_path):
    """The symbol reader finds a function's address and code in an ELF file, and nothing in a file
    that is not one."""
    core = sys.modules["taichi._lib.core.taichi_python"].__file__
    syms = llvm_options._elf_symbols(core, ("LLVMParseCommandLineOptions", "no_such_symbol_here"))
    assert list(syms) == ["LLVMParseCommandLineOptions"]
    value, code = syms["LLVMParseCommandLineOptions"]
    assert value > 0 and len(code) == 32
    other = tmp_path / "not-elf.so"
    other.write_bytes(b"#!/bin/sh\n" * 20)
    assert llvm_options._elf_symbols(str(other), ("main",)) == {}


def test_trajectories_are_bit_for_bit_those_of_llvms_default_code_generation():
    """Loop Strength Reduction rewrites only a loop's address and counter arithmetic, never a float
    operation: the dog's land and water trajectories are the same bits with it (a fresh process with
    TIPHYS_LLVM_OPTIONS empty: LLVM's default passes) and without it (this process)."""
    here = trajectory_hash()
    code = ("import tiphys\ntiphys.init('cpu')\nassert tiphys.runtime.llvm_options.in_effect() == ()\n"
            "from tests.tiphys.test_llvm_options import trajectory_hash\nprint(trajectory_hash())\n")
    assert run_python(code, env={llvm_options.ENV: ""}) == here
