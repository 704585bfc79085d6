"""Vulkan devices that cannot bind the step kernel's arrays are refused with a reason, never run.

Taichi 1.7 gives each ndarray argument of a kernel its own storage buffer and does not check the
device's limit on them: past it, a kernel silently leaves arrays unwritten or crashes the driver
(measured on Mesa's llvmpipe, limit 32; tiphys's fused step kernel takes 59, so Vulkan steps with
one kernel per stage, at most 20: tests/tiphys/test_stages.py). The checks that need a Vulkan
device skip where there is none (CI); the rest run on made-up device lists.
"""

import struct

import pytest

from tiphys.runtime import backend, vulkan_caps
from tiphys.runtime.vulkan_caps import VulkanDevice

from .child import run_python


def _device(index=0, name="gpu", kind="discrete", buffers=1 << 20, api_minor=3, wide=True):
    return VulkanDevice(index=index, name=name, kind=kind, api_minor=api_minor, wide_lines=wide,
                        storage_buffers=buffers, bound_sets=32)


def test_properties_are_read_at_the_offsets_of_the_vulkan_headers():
    """VkPhysicalDeviceProperties laid out as the Vulkan 1.0 headers define it (five uint32, a
    256-byte name, a 16-byte UUID, then the limits 8-aligned at 296, whose storage-buffer limit
    follows eleven uint32, padding to 8, two uint64 and three uint32) reads back field by field."""
    props = bytearray(824)
    struct.pack_into("<5I", props, 0, (1 << 22) | (3 << 12) | 239, 1, 0x10DE, 0x2330, 2)
    props[20:20 + 9] = b"Some GPU\0"
    struct.pack_into("<11I4x2Q4I", props, 296, *range(100, 111), 1, 2, 8, 16, 15, 4096)
    feats = bytearray(220)
    struct.pack_into("<I", feats, 4 * 15, 1)
    d = vulkan_caps.parse_properties(3, bytes(props), bytes(feats))
    assert (d.index, d.name, d.kind, d.api_minor, d.wide_lines) == (3, "Some GPU", "discrete", 3, True)
    assert (d.bound_sets, d.storage_buffers) == (8, 4096)


def test_the_device_is_the_one_taichi_would_pick():
    """TI_VISIBLE_DEVICE where it names a device, else the highest of Taichi's scores (discrete
    over integrated over a CPU implementation), the first of equals."""
    cpu, igpu, dgpu = _device(0, "cpu", "cpu"), _device(1, "igpu", "integrated"), _device(2, "dgpu")
    assert vulkan_caps.taichi_choice([cpu, igpu, dgpu], visible="") is dgpu
    assert vulkan_caps.taichi_choice([cpu, igpu], visible="") is igpu
    assert vulkan_caps.taichi_choice([cpu, igpu, dgpu], visible="0") is cpu
    assert vulkan_caps.taichi_choice([cpu, igpu], visible="7") is igpu  # not a device: Taichi's own choice
    assert vulkan_caps.taichi_choice([dgpu, _device(3, "twin")], visible="") is dgpu
    assert vulkan_caps.taichi_choice([], visible="") is None


def test_a_device_below_the_step_kernels_need_is_refused_with_its_numbers():
    """A device whose limit is under the step kernel's need is refused, naming the device, its
    limit and the need; for "gpu" a CPU implementation is refused too; a desktop GPU is accepted,
    and with no device listed Taichi decides."""
    need = backend.step_buffers()
    why = backend.vulkan_problem(gpu=False, devs=[_device(name="Tiny GPU", kind="integrated", buffers=16)])
    assert "'Tiny GPU'" in why and "at most 16 storage buffers" in why and f"need {need}" in why
    assert backend.vulkan_problem(gpu=False, devs=[_device(name="llvmpipe", kind="cpu", buffers=32)]) is None
    assert backend.vulkan_problem(gpu=False, devs=[_device(buffers=need)]) is None
    assert "CPU implementation" in backend.vulkan_problem(gpu=True, devs=[_device(kind="cpu", buffers=1 << 20)])
    assert backend.vulkan_problem(gpu=False, devs=[_device(kind="cpu", buffers=1 << 20)]) is None
    assert backend.vulkan_problem(gpu=True, devs=[_device(buffers=4294967295)]) is None
    assert backend.vulkan_problem(gpu=True, devs=[]) is None


_FAKE = ("import warnings, tiphys.runtime.backend as b\n"
         "from tiphys.runtime.vulkan_caps import VulkanDevice\n"
         "tried = []\n"
         "real = b._try_init\n"
         "b._try_init = lambda arch, **kw: tried.append(str(arch)) or real(arch, **kw)\n"
         "b._driver_present = lambda name: name == 'vulkan'\n"
         "b.vulkan_caps.devices = lambda: [VulkanDevice(0, 'Tiny GPU', 'integrated', 3, True, 16, 4)]\n")


def test_init_vulkan_on_such_a_device_raises_one_line_and_never_starts_taichi_there():
    """init("vulkan") with only a device of too few buffers raises a one-line RuntimeError naming
    it, before Taichi is asked for Vulkan."""
    code = _FAKE + ("try:\n"
                    "    b.init('vulkan')\n"
                    "except RuntimeError as e:\n"
                    "    print(len(tried), '\\n' in str(e), 'Tiny GPU' in str(e) and 'at most 16' in str(e))\n")
    assert run_python(code).split() == ["0", "False", "True"]


def test_init_gpu_on_such_a_device_falls_back_to_the_cpu_saying_why():
    """init("gpu") with only such a device runs on the CPU, with one warning that says why."""
    code = _FAKE + ("with warnings.catch_warnings(record=True) as w:\n"
                    "    warnings.simplefilter('always')\n"
                    "    arch = b.init('gpu')\n"
                    "msgs = [str(x.message) for x in w if 'no gpu backend' in str(x.message)]\n"
                    "print(arch, len(tried), len(msgs), 'Tiny GPU' in msgs[0])\n")
    assert run_python(code).split() == ["cpu", "0", "1", "True"]


def test_the_loaders_devices_have_at_least_the_specs_minimum_limits():
    """On a system with Vulkan, every device listed reports at least the Vulkan specification's
    minimum limits (4 descriptor sets, 4 storage buffers per stage): the offsets read real fields."""
    devs = vulkan_caps.devices()
    if not devs:
        pytest.skip("no Vulkan device on this system")
    for d in devs:
        assert d.bound_sets >= 4 and d.storage_buffers >= 4 and d.name, d


def test_taichi_silently_drops_the_ndarray_past_the_devices_limit(tmp_path):
    """Why the check exists: on a device with a small limit, a Taichi kernel writing `limit`
    ndarrays writes them all, and one writing `limit + 1` leaves the last unwritten without an
    error (run in a fresh process: past the limit the driver may also crash)."""
    dev = vulkan_caps.taichi_choice(vulkan_caps.devices())
    if dev is None or dev.storage_buffers > 64:
        pytest.skip("needs a Vulkan device with a small storage-buffer limit (Mesa's llvmpipe: 32)")
    n = dev.storage_buffers
    for count, expect in ((n, "True"), (n + 1, "False")):
        mod = tmp_path / f"many{count}.py"
        args = ", ".join(f"a{i}: ti.types.ndarray()" for i in range(count))
        body = "\n".join(f"        a{i}[j] = {i + 1}.0" for i in range(count))
        mod.write_text(f"import taichi as ti\n\n@ti.kernel\ndef k({args}):\n    for j in range(4):\n{body}\n")
        code = (f"import sys; sys.path.insert(0, {str(tmp_path)!r}); import taichi as ti\n"
                "ti.init(arch=ti.vulkan, log_level=ti.ERROR)\n"
                f"from many{count} import k\n"
                f"arrs = [ti.ndarray(ti.f32, 4) for _ in range({count})]\n"
                "k(*arrs); ti.sync()\n"
                f"print(all((arrs[i].to_numpy() == i + 1).all() for i in range({count})))\n")
        assert run_python(code) == expect
