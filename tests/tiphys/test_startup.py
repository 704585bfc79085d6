"""What a process loads before its first step: only what its model needs."""

from .child import run_python

SCRIPT = """
import sys, warnings
import tiphys
from dog.build import build_dog
with warnings.catch_warnings():
    warnings.simplefilter("ignore")
    build_dog(ground=True)
print(sorted(m for m in ("trimesh", "scipy") if m in sys.modules))
"""


def test_a_model_of_primitives_on_land_needs_no_mesh_library():
    """Building the dog (capsules and an ellipsoid, analytic mass properties) imports neither trimesh
    nor scipy: together they took longer to import than Taichi (0.42 s of a 0.64 s import here)."""
    assert run_python(SCRIPT) == "[]"


def test_taichi_keeps_a_gigabyte_of_compiled_kernels():
    """The offline cache's cap is raised from Taichi's 100 MB (about 25 step kernels) to 1 GB, so a
    warm step kernel is not dropped by Taichi's cleaning and compiled again for a minute."""
    code = ("import tiphys\nfrom taichi.lang import impl\ntiphys.init('cpu', threads=1)\n"
            "print(impl.current_cfg().offline_cache_max_size_of_files)\n")
    assert int(run_python(code)) == 1 << 30
