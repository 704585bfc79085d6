"""Frozen solver options (compile-time constants are not needed: all are kernel arguments)."""

from __future__ import annotations

from dataclasses import dataclass, fields, replace


@dataclass(frozen=True)
class SolverOptions:
    """Constraint-solver settings. Lengths in metres, angles in radians.

    iterations: projected Gauss-Seidel sweeps per step, at most.
    tolerance: the sweeps stop early once no row's velocity changed by more than this in a sweep
        (m/s at contacts, rad/s at joint limits); 0 stops only when a sweep changed nothing at all,
        which gives exactly the numbers of running every sweep.
    erp: fraction of a penetration (beyond ``slop``) removed per step (Baumgarte).
    slop: penetration (m, or rad at joint limits) left uncorrected, so resting contact does not jitter.
    margin: contacts are created when closer than this (speculative contacts).
    angle_margin: the same for joint limits.
    warmstart: scale of last step's impulses used as the starting guess (0 disables).
    max_contacts: capacity of active contacts per world (None: all candidates, at most 64).
    max_speed: a world whose generalized velocity exceeds this is marked failed and frozen.
    max_push: fastest push-out of an overlap (m/s at contacts, rad/s at joint limits).
    sweeps: fixed-point sweeps that make the step symplectic (1 gives a plain explicit treatment of
        centrifugal and Coriolis forces, whose energy error drifts; 2 keeps it bounded: a third
        moves a chaotic double pendulum's state after 0.5 s by 3e-5 (the second by 3e-3) and its
        10 s energy error by less than 1e-5 of its energy scale; see tests/tiphys/test_dynamics.py).
    """

    iterations: int = 30
    tolerance: float = 0.0
    erp: float = 0.2
    slop: float = 2e-4
    margin: float = 0.01
    angle_margin: float = 0.1
    warmstart: float = 1.0
    max_contacts: int | None = None
    max_speed: float = 1e3
    max_push: float = 1.0
    sweeps: int = 2

    def __post_init__(self):
        for f in fields(self):
            v = getattr(self, f.name)
            if v is None:
                continue
            if not (v == v) or v < 0:
                raise ValueError(f"SolverOptions.{f.name} must be a non-negative number, got {v!r}")
        if self.iterations < 1 or self.sweeps < 1:
            raise ValueError("SolverOptions.iterations and sweeps must be at least 1")

    def with_(self, **kw) -> SolverOptions:
        known = {f.name for f in fields(self)}
        bad = sorted(set(kw) - known)
        if bad:
            raise TypeError(f"unknown solver option(s) {bad}; known: {sorted(known)}")
        return replace(self, **kw)
