"""tiphys: a batched articulated rigid-body engine written as Taichi kernels.

    import tiphys
    tiphys.init("cpu")
    model = tiphys.load_mjcf("robot.xml")
    sim = tiphys.Simulator(model, n_worlds=256)
    sim.step(500)
"""

from .builder import ModelBuilder, ModelError
from .config import SolverOptions
from .mjcf import MJCFError, load_mjcf
from .model import Model
from .runtime.backend import init
from .simulator import Simulator
from .water import Water, air

__all__ = ["init", "load_mjcf", "MJCFError", "ModelBuilder", "ModelError", "Model", "Simulator", "SolverOptions",
           "Water", "air"]
