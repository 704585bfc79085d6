"""The creatures' tasks as a registry: what a start is (drawn from a distribution, by seed stream
as the dog's are: train, validation and test never share a draw), how an episode runs on a batch
of worlds, its fitness and its success.

``airship-to-goal``: the airship starts level at 1.5-3 m with any heading; a goal is placed 2-5 m
away horizontally at any bearing and at 1-4 m height; a horizontal gust of up to 0.3 m/s in a
uniform direction blows and changes every 3 s. Success: within 0.5 m of the goal for the whole of
the last 5 s of the 30 s episode (flown there and held there against the gusts). Fitness (lower
is better): the mean distance to the goal over the episode plus twice its mean over the last 5 s.

``helicopter-to-light``: the same task for the four-rotor helicopter, as the report's helicopter
flies to a light: it starts resting on the ground with any heading; the light is 1.5-4 m away at any
bearing and 1-3 m up; gusts of up to 0.5 m/s change every 3 s. Success: within 0.3 m of the light
for the whole of the last 3 s of the 15 s episode. The same fitness.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from tiphys.rotations import euler_quat

from . import airship, helicopter
from .agv_task import DriveToGoal
from .amoeba_task import SwarmToGoal
from .episodes import CreatureTask, EpisodeRunner
from .policy import MLP
from .streams import rng as _rng


@dataclass(frozen=True)
class Starts:
    """n starts: heading yaw (n,) rad, start height z0 (n,) m, goal (n, 3) world m, gusts (n, k, 3) m/s
    (the wind from k * gust_s s on)."""

    yaw: np.ndarray
    z0: np.ndarray
    goal: np.ndarray
    gusts: np.ndarray

    def __len__(self) -> int:
        return len(self.yaw)

    def goal3(self, i: int) -> np.ndarray:
        """Start i's goal as a point in the world (m), for recordings."""
        return self.goal[i]

    def row(self, i: int) -> dict:
        return {"yaw_deg": round(float(np.rad2deg(self.yaw[i])), 2), "start_height": round(float(self.z0[i]), 3),
                "goal": [round(float(x), 3) for x in self.goal[i]]}


@dataclass(frozen=True)
class FlyToGoal(CreatureTask):
    name: str = "airship-to-goal"
    creature: str = "airship"
    env: str = "air"
    summary: str = "fly to a goal at another height and bearing, and hold there against gusts"
    target: str = "goal"  # what the overlay of its videos calls the goal
    camera: str = "wide"  # the replay's default camera
    duration_s: float = 30.0
    start_height: tuple = (1.5, 3.0)
    distance: tuple = (2.0, 5.0)
    goal_height: tuple = (1.0, 4.0)
    gust: float = 0.3  # m/s at most
    gust_s: float = 3.0
    hold_s: float = 5.0
    tolerance: float = 0.5  # m
    hidden: int = 8

    def policy(self) -> MLP:
        craft = CRAFTS[self.creature]
        return MLP(craft.N_INPUTS, self.hidden, craft.N_OUTPUTS)

    def episodes(self) -> Episodes:
        return Episodes(self)

    def draw(self, n: int, seed: int = 0, stream: str = "test", generation: int | None = None) -> Starts:
        rng = _rng(stream, seed, *(() if generation is None else (generation,)))
        yaw = rng.uniform(-np.pi, np.pi, n)
        z0 = rng.uniform(*self.start_height, n)
        r, bearing = rng.uniform(*self.distance, n), rng.uniform(-np.pi, np.pi, n)
        goal = np.stack([r * np.cos(yaw + bearing), r * np.sin(yaw + bearing), rng.uniform(*self.goal_height, n)], 1)
        k = int(np.ceil(self.duration_s / self.gust_s))
        speed, way = self.gust * np.sqrt(rng.uniform(0, 1, (n, k))), rng.uniform(-np.pi, np.pi, (n, k))
        gusts = np.stack([speed * np.cos(way), speed * np.sin(way), np.zeros((n, k))], 2)
        return Starts(yaw, z0, goal, gusts)

    def success(self, m: dict) -> bool:
        return bool(not m["diverged"] and m["hold_distance"] <= self.tolerance)

    def figure(self, recs: list, out_dir: str) -> list:
        """Its flights: the top view and the height over time (renders.figures.fig_flight)."""
        from renders.figures import fig_flight

        return fig_flight(recs, out_dir)

    def describe(self, m: dict) -> str:
        """One episode's outcome in a few words."""
        return f"final_distance={m['final_distance']:.2f} m, last {self.hold_s:g} s within {m['hold_distance']:.2f} m"


# the flying creatures' modules: build(), medium(), observe(sim, goal), controls(u), CONTROL_DT
CRAFTS = {"airship": airship, "helicopter": helicopter}
HELICOPTER = FlyToGoal(name="helicopter-to-light", creature="helicopter",
                       summary="take off and fly to a light at another height and bearing, and hold there",
                       target="light", duration_s=15.0, start_height=(helicopter.start_height(),) * 2,
                       distance=(1.5, 4.0), goal_height=(1.0, 3.0), gust=0.5, hold_s=3.0, tolerance=0.3, hidden=10,
                       camera="close")
TASKS = {t.name: t for t in [FlyToGoal(), HELICOPTER, DriveToGoal(), SwarmToGoal()]}


def get_task(name: str):
    """A creature task by name: the airship's, the helicopter's, the AGV's, the swarm's (TASKS) or
    one of the dog's (evolution.tasks, through creatures.dog)."""
    if name in TASKS:
        return TASKS[name]
    from evolution.tasks import TASKS as DOG_TASKS

    from .dog import DogTask

    if name not in DOG_TASKS:
        raise ValueError(f"unknown creature task {name!r}; the creature tasks are: {', '.join(TASKS)}, and the "
                         f"dog's: {', '.join(DOG_TASKS)}")
    return DogTask(DOG_TASKS[name])


class Episodes(EpisodeRunner):
    """A flying task's episodes (the airship's, the helicopter's) for batches of genomes on drawn
    starts (creatures.episodes)."""

    def __init__(self, task):
        self.craft = CRAFTS[task.creature]
        super().__init__(task, self.craft.build(), self.craft.medium())

    def run(self, genomes: np.ndarray, starts: Starts, trace: bool = False) -> dict:
        """Every genome (G, D) on every start (S): metrics per world (G * S, genome-major): mean and
        hold-phase mean distance, the hold-phase largest distance, the final distance, whether it
        diverged; with ``trace`` also the body poses at every control period (EpisodeRunner.traced)."""
        t = self.task
        sim, params, idx = self.batch(genomes, starts)
        n = len(idx)
        q = sim.qpos()
        q[:, 2] = starts.z0[idx]
        q[:, 3:7] = np.array([euler_quat([0.0, 0.0, y]) for y in starts.yaw[idx]])
        sim.set_qpos(q)
        sim.forward()
        goal = starts.goal[idx]
        sub = int(round(self.craft.CONTROL_DT / self.model.timestep))
        steps = int(round(t.duration_s / self.craft.CONTROL_DT))
        hold = int(round(t.hold_s / self.craft.CONTROL_DT))
        per_gust = int(round(t.gust_s / self.craft.CONTROL_DT))
        dsum = np.zeros(n)
        hsum, hmax = np.zeros(n), np.zeros(n)
        path, quat = [], []
        for k in range(steps):
            if k % per_gust == 0:
                sim.set_fluid_params(current=starts.gusts[idx, k // per_gust])
            sim.set_ctrl(self.craft.controls(self.policy(params, self.craft.observe(sim, goal))))
            sim.step(sub)
            p = sim.body_pos()[:, 1]
            d = np.linalg.norm(p - goal, axis=1)
            dsum += d
            if k >= steps - hold:
                hsum += d
                hmax = np.maximum(hmax, d)
            if trace:
                path.append(sim.body_pos())
                quat.append(sim.body_quat())
        out = {"mean_distance": dsum / steps, "hold_mean": hsum / hold, "hold_distance": hmax, "final_distance": d,
               "diverged": sim.failed().astype(bool)}
        return self.traced(out, path, quat, self.craft.CONTROL_DT) if trace else out

    def score(self, m: dict) -> np.ndarray:
        """Per world: the mean distance plus twice the hold phase's."""
        return m["mean_distance"] + 2.0 * m["hold_mean"]
