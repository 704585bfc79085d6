"""`dogevo backends`: what --arch gpu would run on, told from what init itself does."""

import json
import os
import subprocess
import sys

from tiphys.runtime import backend

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))


def _backends(*args):
    return subprocess.run([sys.executable, "-m", "evolution.cli", "backends", *args], cwd=ROOT,
                          capture_output=True, text=True, timeout=300)


def test_backends_json_says_where_gpu_runs_and_why():
    """`dogevo backends --json` is one JSON object whose arch in use is the one `tiphys.init("gpu")`
    picks in that process; on the CPU, with the reason; the Vulkan device Taichi would use is
    marked, and is passed over exactly when its limit is under the step kernel's need or it is a
    CPU implementation."""
    r = _backends("--json")
    assert r.returncode == 0, r.stderr
    rep = json.loads(r.stdout)
    assert rep["arch"] == "gpu" and rep["runs_on"] in ("cpu", "cuda", "vulkan")
    assert rep["step_kernel_storage_buffers"] == backend.step_buffers()
    if rep["runs_on"] == "cpu":
        assert "no gpu backend available" in rep["why"]
    picked = [d for d in rep["vulkan"]["devices"] if d["taichi_would_use"]]
    assert len(picked) == (1 if rep["vulkan"]["devices"] else 0)
    for d in picked:
        bad = d["storage_buffers"] < rep["step_kernel_storage_buffers"] or d["kind"] == "cpu"
        assert (d["problem"] is not None) == bad
        if bad and not rep["cuda"]["devices"]:
            assert rep["runs_on"] == "cpu" and d["name"] in rep["why"]


def test_backends_on_the_cpu_runs_on_the_cpu():
    """`dogevo backends --arch cpu` runs on the CPU with no reason to give, and exits 0."""
    r = _backends("--arch", "cpu")
    assert r.returncode == 0, r.stderr
    assert r.stdout.strip().splitlines()[-1] == "--arch cpu runs on: cpu"


def test_backends_tells_the_llvm_options_of_the_cpu():
    """`dogevo backends --arch cpu --json` reports the LLVM options tiphys set for the CPU's code
    generation: on Linux with the pinned Taichi, LLVM without Loop Strength Reduction."""
    r = _backends("--arch", "cpu", "--json")
    assert r.returncode == 0, r.stderr
    llvm = json.loads(r.stdout)["llvm_options"]
    if sys.platform.startswith("linux") and "TIPHYS_LLVM_OPTIONS" not in os.environ:
        assert llvm == {"in_effect": ["-disable-lsr"], "why_not": None}


def test_backends_for_vulkan_pass_over_a_device_only_for_its_limit():
    """`dogevo backends --arch vulkan --json`: the Vulkan device Taichi would use is passed over
    exactly when it binds fewer storage buffers than a step needs (a CPU implementation is fine
    when Vulkan is asked for by name); the arch in use is Vulkan, or the CPU with the reason."""
    r = _backends("--arch", "vulkan", "--json")
    rep = json.loads(r.stdout)
    picked = [d for d in rep["vulkan"]["devices"] if d["taichi_would_use"]]
    for d in picked:
        assert (d["problem"] is not None) == (d["storage_buffers"] < rep["step_kernel_storage_buffers"])
    if picked and picked[0]["problem"] is None:
        assert (r.returncode, rep["runs_on"]) == (0, "vulkan")
    else:
        assert rep["runs_on"] in ("cpu", None) and rep["why"], rep
