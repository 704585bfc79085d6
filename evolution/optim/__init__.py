"""Optimisers with one ask/tell interface (minimisation): RCGA, PSO, CMA-ES (optional)."""

from .base import Optimizer
from .pso import PSO
from .rcga import RCGA

__all__ = ["Optimizer", "RCGA", "PSO", "make_optimizer"]


def make_optimizer(name: str, dim: int, **kw) -> Optimizer:
    """An optimiser by name: "rcga", "pso", "cma" or "openai-es"."""
    if name == "rcga":
        return RCGA(dim, **kw)
    if name == "pso":
        return PSO(dim, **kw)
    if name == "cma":
        from .cma_adapter import CMA

        return CMA(dim, **kw)
    if name == "openai-es":
        from .openai_es import OpenAIES

        return OpenAIES(dim, **kw)
    raise ValueError(f"unknown optimiser {name!r}; choose rcga, pso, cma or openai-es")
