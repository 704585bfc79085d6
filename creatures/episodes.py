"""What every creature task's episode runner shares: a model built once, one Simulator per batch
size (kept and refilled while the batch size stays the same, every generation of a run), the
fitness per genome with diverged worlds as NaN, and one genome's outcomes on every start. A task's
runner adds ``run(genomes, starts, trace=False)`` (metrics per world, genome-major) and
``score(metrics)`` (per world, lower is better)."""

from __future__ import annotations

import numpy as np

import tiphys


class CreatureTask:
    """What a creature task's protocol gives by default (creatures.tasks): evolution starts from
    zero weights, and a run's file holds the network's size besides its genome and task."""

    def initial_genome(self) -> np.ndarray:
        return np.zeros(self.policy().genome_length)

    def file_fields(self) -> dict:
        return {"hidden": self.hidden}

    def from_file(self, path: str) -> tuple:
        """(task, genome) of a run's best.npz, checked against this task's network."""
        with np.load(path) as d:
            if int(d["hidden"]) != self.hidden:
                raise ValueError(f"{path}: a network of {int(d['hidden'])} hidden units; {self.name} uses "
                                 f"{self.hidden}")
            return self, np.asarray(d["genome"], float)


class EpisodeRunner:
    def __init__(self, task, model: tiphys.Model, medium=None):
        self.task, self.model, self.medium = task, model, medium
        self.sim = None
        self.policy = task.policy()

    def _simulator(self, n: int) -> tiphys.Simulator:
        if self.sim is None or self.sim.n_worlds != n:
            self.sim = tiphys.Simulator(self.model, n, water=self.medium)
        return self.sim

    def batch(self, genomes: np.ndarray, starts, per_world: int = 1) -> tuple:
        """(sim, params, idx) for every genome (G, D) on every start (S): the Simulator of G * S
        worlds (genome-major), reset; the network parameters of each world's genome, repeated for
        its ``per_world`` controllers (one row per controller, world-major); each world's start."""
        G, S = len(genomes), len(starts)
        sim = self._simulator(G * S)
        params = self.policy.unpack(np.repeat(np.asarray(genomes, float), S * per_world, axis=0))
        sim.reset()
        return sim, params, np.tile(np.arange(S), G)

    @staticmethod
    def traced(out: dict, path: list, quat: list, control_dt: float) -> dict:
        """``out`` with the poses recorded at every control period: "body_pos" (steps, n_worlds,
        nbody, 3), "body_quat" (steps, n_worlds, nbody, 4) and "t" (steps,)."""
        out["body_pos"], out["body_quat"] = np.array(path), np.array(quat)
        out["t"] = control_dt * np.arange(1, len(path) + 1)
        return out

    def measured_bodies(self) -> tuple:
        """The bodies whose distance to the goal a video's overlay gives (the farthest of them): the
        creature's root body."""
        return (1,)

    def run(self, genomes: np.ndarray, starts, trace: bool = False) -> dict:
        raise NotImplementedError

    def score(self, m: dict) -> np.ndarray:
        raise NotImplementedError

    def fitness(self, genomes: np.ndarray, starts) -> np.ndarray:
        """(G,) the mean over the starts of the task's score; NaN if a world diverged."""
        m = self.run(genomes, starts)
        f = np.asarray(self.score(m), float).reshape(len(genomes), len(starts))
        f[m["diverged"].reshape(f.shape)] = np.nan
        return f.mean(axis=1)

    def outcomes(self, genome: np.ndarray, starts) -> list:
        """One genome on every start: each start's metrics and success."""
        m = self.run(np.asarray(genome, float)[None], starts)
        rows = []
        for i in range(len(starts)):
            r = {k: (bool(v[i]) if k == "diverged" else float(v[i])) for k, v in m.items()}
            rows.append({"start": starts.row(i), **r, "success": self.task.success(r)})
        return rows
