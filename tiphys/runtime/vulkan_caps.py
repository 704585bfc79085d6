"""What the system's Vulkan devices can bind, asked of the Vulkan loader itself (ctypes, no Taichi).

Taichi 1.7 binds every ndarray argument of a kernel as a storage buffer of its own and does not
check the device's limit on them (``maxPerStageDescriptorStorageBuffers``). Past the limit it
neither refuses nor warns: on Mesa's llvmpipe (a CPU Vulkan, limit 32) a kernel writing 32
ndarrays ran right, one writing 33 left the 33rd unwritten (a silent wrong answer), and one of 40
crashed the interpreter in the driver. tiphys's fused step kernel takes 59 ndarrays, so on Vulkan
it steps with one kernel per stage (tiphys/stages.py), each of at most 20. Desktop drivers allow
millions (NVIDIA, AMD's RADV), llvmpipe 32 and MoltenVK 31; ``tiphys.init`` asks here first and
refuses a device under 20 with a one-line reason (backend.py). The device is the one Taichi would
take: ``TI_VISIBLE_DEVICE`` if set, else the best of its score
(taichi/rhi/vulkan/vulkan_device_creator.cpp, ``get_device_score``).
"""

from __future__ import annotations

import ctypes
import os
from dataclasses import dataclass

KINDS = ("other", "integrated", "discrete", "virtual", "cpu")  # VkPhysicalDeviceType 0..4

# byte offsets in VkPhysicalDeviceProperties (Vulkan 1.0 headers, any 64-bit ABI): five uint32,
# deviceName[256], pipelineCacheUUID[16], then VkPhysicalDeviceLimits at 296 (8-aligned: it holds
# VkDeviceSize members), whose maxPerStageDescriptorStorageBuffers is at +76 (eleven uint32, two
# VkDeviceSize, then maxBoundDescriptorSets and the samplers' and uniform buffers' limits)
_API, _TYPE, _NAME, _LIMITS = 0, 16, 20, 296
_MAX_BOUND_SETS, _MAX_STORAGE_BUFFERS = _LIMITS + 64, _LIMITS + 76
_PROPS_BYTES = 4096  # the struct is 824 bytes; room to spare
_WIDE_LINES = 15  # index of wideLines among VkPhysicalDeviceFeatures' VkBool32 members


@dataclass(frozen=True)
class VulkanDevice:
    """One physical device as the loader lists it; ``index`` is its place in that list (what
    ``TI_VISIBLE_DEVICE`` counts)."""

    index: int
    name: str
    kind: str
    api_minor: int
    wide_lines: bool
    storage_buffers: int  # maxPerStageDescriptorStorageBuffers
    bound_sets: int  # maxBoundDescriptorSets: a sanity check on the offsets (the spec's minimum is 4)

    def score(self) -> int:
        """Taichi's preference among devices (a compute queue assumed: every device here has one)."""
        return (1000 + 100 * self.wide_lines + 500 * (self.kind == "integrated") + 1000 * (self.kind == "discrete")
                + 100 * self.api_minor)


class _InstanceCreateInfo(ctypes.Structure):
    _fields_ = [("sType", ctypes.c_uint32), ("pNext", ctypes.c_void_p), ("flags", ctypes.c_uint32),
                ("pApplicationInfo", ctypes.c_void_p), ("enabledLayerCount", ctypes.c_uint32),
                ("ppEnabledLayerNames", ctypes.c_void_p), ("enabledExtensionCount", ctypes.c_uint32),
                ("ppEnabledExtensionNames", ctypes.c_void_p)]


LOADER_NAMES = ("libvulkan.so.1", "libvulkan.so", "libvulkan.1.dylib", "vulkan-1.dll")  # Taichi's loader's, and others'


def open_library(names):
    """The first of the shared libraries ``names`` that opens (ctypes), or None."""
    for name in names:
        try:
            return ctypes.CDLL(name)
        except OSError:
            pass
    return None


def parse_properties(index: int, props: bytes, features: bytes) -> VulkanDevice:
    """A VulkanDevice from the raw bytes of VkPhysicalDeviceProperties and VkPhysicalDeviceFeatures."""
    def u32(off):
        return int.from_bytes(props[off:off + 4], "little")

    kind = u32(_TYPE)
    return VulkanDevice(index=index, name=props[_NAME:_NAME + 256].split(b"\0", 1)[0].decode(errors="replace"),
                        kind=KINDS[kind] if kind < len(KINDS) else "other", api_minor=(u32(_API) >> 12) & 0x3FF,
                        wide_lines=int.from_bytes(features[4 * _WIDE_LINES:4 * _WIDE_LINES + 4], "little") != 0,
                        storage_buffers=u32(_MAX_STORAGE_BUFFERS), bound_sets=u32(_MAX_BOUND_SETS))


def devices() -> list[VulkanDevice]:
    """Every Vulkan physical device, or [] where there is no loader, no device or any failure."""
    vk = open_library(LOADER_NAMES)
    if vk is None:
        return []
    try:
        vk.vkCreateInstance.restype = ctypes.c_int32
        vk.vkEnumeratePhysicalDevices.restype = ctypes.c_int32
        info = _InstanceCreateInfo(sType=1)  # VK_STRUCTURE_TYPE_INSTANCE_CREATE_INFO
        inst = ctypes.c_void_p()
        if vk.vkCreateInstance(ctypes.byref(info), None, ctypes.byref(inst)) != 0:
            return []
        try:
            n = ctypes.c_uint32(0)
            if vk.vkEnumeratePhysicalDevices(inst, ctypes.byref(n), None) != 0 or n.value == 0:
                return []
            handles = (ctypes.c_void_p * n.value)()
            if vk.vkEnumeratePhysicalDevices(inst, ctypes.byref(n), handles) not in (0, 5):  # 5: VK_INCOMPLETE
                return []
            out = []
            for i in range(n.value):
                props = ctypes.create_string_buffer(_PROPS_BYTES)
                feats = ctypes.create_string_buffer(1024)
                vk.vkGetPhysicalDeviceProperties(ctypes.c_void_p(handles[i]), props)
                vk.vkGetPhysicalDeviceFeatures(ctypes.c_void_p(handles[i]), feats)
                out.append(parse_properties(i, props.raw, feats.raw))
            return out
        finally:
            vk.vkDestroyInstance(inst, None)
    except (AttributeError, OSError, ValueError):
        return []


def taichi_choice(devs: list[VulkanDevice], visible: str | None = None) -> VulkanDevice | None:
    """The device Taichi 1.7 would run on: ``TI_VISIBLE_DEVICE`` (``visible``) where it names one,
    else the first of the highest score."""
    if visible is None:
        visible = os.environ.get("TI_VISIBLE_DEVICE")
    if visible:
        try:
            i = int(visible)
        except ValueError:
            i = -1
        if 0 <= i < len(devs):
            return devs[i]
    best = None
    for d in devs:
        if best is None or d.score() > best.score():
            best = d
    return best


__all__ = ["LOADER_NAMES", "VulkanDevice", "devices", "open_library", "parse_properties", "taichi_choice"]
