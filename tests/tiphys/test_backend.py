"""Backend selection: gpu falls back cleanly, bad names are refused, init is idempotent."""

import pytest

import tiphys

from .child import run_python


def test_gpu_request_falls_back_to_cpu_with_one_warning_line():
    """`init("gpu")` tries CUDA then Vulkan and, on a machine with neither, warns once and runs on the CPU
    (never probing OpenGL through ti.gpu, which crashes there)."""
    code = ("import warnings, tiphys\n"
            "with warnings.catch_warnings(record=True) as w:\n"
            "    warnings.simplefilter('always')\n"
            "    arch = tiphys.init('gpu')\n"
            "print(arch, len([x for x in w if 'no gpu backend' in str(x.message)]))\n")
    arch, nwarn = run_python(code).split()[-2:]
    assert arch in ("cpu", "cuda", "vulkan")
    assert (arch == "cpu") == (nwarn == "1")


def test_gpu_backends_are_not_probed_without_their_driver():
    """With neither libcuda nor libvulkan on the system, init("gpu") never asks Taichi for CUDA or
    Vulkan (a failed probe made some of those processes crash at exit) and runs on the CPU."""
    code = ("import warnings, tiphys.runtime.backend as b\n"
            "tried = []\n"
            "real = b._try_init\n"
            "b._try_init = lambda arch, **kw: tried.append(str(arch)) or real(arch, **kw)\n"
            "b._driver_present = lambda name: False\n"
            "with warnings.catch_warnings():\n"
            "    warnings.simplefilter('ignore')\n"
            "    arch = b.init('gpu')\n"
            "print(arch, len(tried))\n")
    assert run_python(code).split()[-2:] == ["cpu", "0"]


def test_unknown_arch_and_precision_are_refused():
    """An unknown backend or precision is a ValueError naming the choices."""
    with pytest.raises(ValueError, match="cpu, gpu, cuda, vulkan"):
        tiphys.init("tpu")
    with pytest.raises(ValueError, match="f32"):
        tiphys.init("cpu", precision="f16")


def test_init_twice_with_the_same_settings_is_a_no_op(pytestconfig, taichi_runtime):
    """Calling init again with the settings in use returns the same arch and keeps the runtime."""
    assert tiphys.init(pytestconfig.getoption("--arch")) == taichi_runtime


def test_init_sends_nothing_unless_asked():
    """Taichi's version check (a thread that posts the version, platform and a machine id to
    taichi.graphics at every ti.init) stays off after tiphys.init, unless the user turned it on."""
    code = ("import threading, os, tiphys\n"
            "os.environ.pop('TI_SKIP_VERSION_CHECK', None)\n"
            "started = []\n"
            "real = threading.Thread.start\n"
            "threading.Thread.start = lambda self: started.append(self.name) or real(self)\n"
            "tiphys.init('cpu')\n"
            "print(os.environ['TI_SKIP_VERSION_CHECK'], sum('check_version' in n for n in started))\n")
    assert run_python(code).split()[-2:] == ["ON", "0"]
