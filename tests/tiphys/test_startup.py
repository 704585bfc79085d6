"""What a process loads before its first step: only what its model needs."""

import subprocess
import sys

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
    out = subprocess.run([sys.executable, "-c", SCRIPT], capture_output=True, text=True, check=True)
    assert out.stdout.strip().splitlines()[-1] == "[]"
