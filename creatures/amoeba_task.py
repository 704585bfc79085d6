"""``amoebas-to-goal``: the report's slime-mould swarm (creatures.amoeba). The six cells start
scattered in a patch behind the fence that crosses the middle of the field: the patch's centre is
drawn 1.6-2.2 m behind the fence's line and up to 0.8 m either side of its middle, each cell within
0.45 m of it (none touching another) with any heading. The goal is drawn as freely on the far side,
1.6-2.2 m beyond the line: the fence (2 m long) stands between the swarm and its goal, and the cells
must go round it.
Success: every cell within 0.4 m of the goal throughout the last 5 s of the 40 s episode (the
swarm there together). Fitness (lower is better): the cells' mean distance to the goal over the
episode plus twice the farthest cell's distance over the last 5 s.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from . import amoeba
from .episodes import CreatureTask, EpisodeRunner
from .policy import MLP
from .streams import rng


@dataclass(frozen=True)
class SwarmStarts:
    """n starts: the cells' positions (n, N_CELLS, 2) m and headings (n, N_CELLS) rad, the goal (n, 2) m."""

    xy: np.ndarray
    yaw: np.ndarray
    goal: np.ndarray

    def __len__(self) -> int:
        return len(self.yaw)

    def goal3(self, i: int) -> np.ndarray:
        return np.array([self.goal[i, 0], self.goal[i, 1], amoeba.RADIUS])

    def row(self, i: int) -> dict:
        return {"centre": [round(float(x), 3) for x in self.xy[i].mean(axis=0)],
                "goal": [round(float(x), 3) for x in self.goal[i]]}


@dataclass(frozen=True)
class SwarmToGoal(CreatureTask):
    name: str = "amoebas-to-goal"
    creature: str = "amoeba"
    env: str = "field"
    summary: str = "a swarm of six cells crawls round a fence to a goal, and gathers there"
    target: str = "goal"  # what the overlay of its videos calls the goal
    camera: str = "top"  # the replay's default camera
    duration_s: float = 40.0
    behind: tuple = (1.6, 2.2)  # m: the patch's and the goal's distances from the fence's line
    across: float = 0.8  # m: how far either side of the fence's middle
    patch: float = 0.45  # m: the cells' largest distance from the patch's centre
    hold_s: float = 5.0
    tolerance: float = 0.4  # m
    hidden: int = 8

    def policy(self) -> MLP:
        return MLP(amoeba.N_INPUTS, self.hidden, amoeba.N_OUTPUTS)

    def episodes(self) -> SwarmEpisodes:
        return SwarmEpisodes(self)

    def draw(self, n: int, seed: int = 0, stream: str = "test", generation: int | None = None) -> SwarmStarts:
        """n starts; the cells by rejection, at least 3 cm apart."""
        g = rng(stream, seed, *(() if generation is None else (generation,)))
        centre = np.stack([g.uniform(-self.across, self.across, n), -g.uniform(*self.behind, n)], axis=1)
        goal = np.stack([g.uniform(-self.across, self.across, n), g.uniform(*self.behind, n)], axis=1)
        xy = np.zeros((n, amoeba.N_CELLS, 2))
        for i in range(n):
            k = 0
            while k < amoeba.N_CELLS:
                r, a = self.patch * np.sqrt(g.uniform()), g.uniform(-np.pi, np.pi)
                p = centre[i] + r * np.array([np.cos(a), np.sin(a)])
                if np.all(np.linalg.norm(xy[i, :k] - p, axis=1) >= 2 * amoeba.RADIUS + 0.03):
                    xy[i, k] = p
                    k += 1
        return SwarmStarts(xy, g.uniform(-np.pi, np.pi, (n, amoeba.N_CELLS)), goal)

    def success(self, m: dict) -> bool:
        return bool(not m["diverged"] and m["hold_distance"] <= self.tolerance)

    def figure(self, recs: list, out_dir: str) -> list:
        """The cells' paths round the fence (renders.figures.fig_swarm)."""
        from renders.figures import fig_swarm

        return fig_swarm(recs, [amoeba.FENCE], out_dir)

    def describe(self, m: dict) -> str:
        """One episode's outcome in a few words."""
        return (f"farthest cell {m['final_distance']:.2f} m from the goal at the end, within "
                f"{m['hold_distance']:.2f} m over the last {self.hold_s:g} s")


class SwarmEpisodes(EpisodeRunner):
    """The swarm task's episodes for batches of genomes on drawn starts (creatures.episodes)."""

    def __init__(self, task: SwarmToGoal):
        super().__init__(task, amoeba.build())

    def measured_bodies(self) -> tuple:
        """Every cell: the overlay gives the farthest one's distance, as the success does."""
        return tuple(self.model.body(f"cell{k}") for k in range(amoeba.N_CELLS))

    def run(self, genomes: np.ndarray, starts: SwarmStarts, trace: bool = False) -> dict:
        """Every genome (G, D) on every start (S), one swarm per world: metrics per world (G * S,
        genome-major): the cells' mean distance to the goal, the farthest cell's mean and largest
        distance over the hold phase, its final distance, whether the world diverged; with ``trace``
        also the body poses at every control period (EpisodeRunner.traced)."""
        t, n_cells = self.task, amoeba.N_CELLS
        sim, params, idx = self.batch(genomes, starts, per_world=n_cells)
        n = len(idx)
        q = np.concatenate([starts.xy[idx], starts.yaw[idx][..., None]], axis=-1).reshape(n, -1)
        sim.set_qpos(q)
        goal = starts.goal[idx]
        sub = int(round(amoeba.CONTROL_DT / self.model.timestep))
        steps = int(round(t.duration_s / amoeba.CONTROL_DT))
        hold = int(round(t.hold_s / amoeba.CONTROL_DT))
        dsum, hsum, hmax = np.zeros(n), np.zeros(n), np.zeros(n)
        path, quat = [], []
        state = amoeba.cell_state(sim)
        for k in range(steps):
            sim.set_ctrl(amoeba.controls(self.policy(params, amoeba.observe(sim, goal, state))))
            sim.step(sub)
            state = amoeba.cell_state(sim)  # read once a period: for the distances and the next inputs
            d = np.linalg.norm(state[0] - goal[:, None, :], axis=-1)  # (n, n_cells)
            dsum += d.mean(axis=1)
            far = d.max(axis=1)
            if k >= steps - hold:
                hsum += far
                hmax = np.maximum(hmax, far)
            if trace:
                path.append(sim.body_pos())
                quat.append(sim.body_quat())
        out = {"mean_distance": dsum / steps, "hold_mean": hsum / hold, "hold_distance": hmax, "final_distance": far,
               "diverged": sim.failed().astype(bool)}
        return self.traced(out, path, quat, amoeba.CONTROL_DT) if trace else out

    def score(self, m: dict) -> np.ndarray:
        """Per world: the cells' mean distance plus twice the farthest one's over the hold phase."""
        return m["mean_distance"] + 2.0 * m["hold_mean"]
