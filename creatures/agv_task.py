"""``agv-to-goal``: the AGV (creatures.agv) starts anywhere in its room, at least 0.45 m clear of
the walls and the pillar, with any heading; a goal is placed as freely, 1.5-3.5 m away (often
behind the pillar); each start draws a speed limit of 0.25-0.5 m/s, which the controller reads and
which scales its wheels' speeds (creatures.agv).
Success: within 0.3 m of the goal at some time in the 20 s, without ever touching a wall (the chassis'
footprint 1 cm from one counts) and never faster than 1.1 x the limit. Fitness (lower is better):
the mean distance to the goal over the episode plus twice the closest it came, plus 10 x the
fraction of the time touching a wall, plus 10 x the top speed's excess over the limit (over the
limit): the success is judged on the closest approach and the top speed, and a first fitness of
mean distance and mean excess speed evolved a vehicle that sped past the goal.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from tiphys.rotations import euler_quat

from . import agv
from .episodes import CreatureTask, EpisodeRunner
from .policy import MLP
from .streams import rng


@dataclass(frozen=True)
class AGVStarts:
    """n starts: position xy (n, 2) m, heading yaw (n,) rad, goal (n, 2) m, speed limit (n,) m/s."""

    xy: np.ndarray
    yaw: np.ndarray
    goal: np.ndarray
    limit: np.ndarray

    def __len__(self) -> int:
        return len(self.yaw)

    def goal3(self, i: int) -> np.ndarray:
        return np.array([self.goal[i, 0], self.goal[i, 1], 0.05])

    def row(self, i: int) -> dict:
        return {"xy": [round(float(x), 3) for x in self.xy[i]], "yaw_deg": round(float(np.rad2deg(self.yaw[i])), 2),
                "goal": [round(float(x), 3) for x in self.goal[i]], "speed_limit": round(float(self.limit[i]), 3)}


def clearance(xy: np.ndarray) -> np.ndarray:
    """(n,) the distance (m) from points (n, 2) to the nearest wall's footprint (0 inside one)."""
    W = agv.WALLS
    dx = np.maximum(np.maximum(W[None, :, 0] - xy[:, None, 0], xy[:, None, 0] - W[None, :, 2]), 0.0)
    dy = np.maximum(np.maximum(W[None, :, 1] - xy[:, None, 1], xy[:, None, 1] - W[None, :, 3]), 0.0)
    return np.hypot(dx, dy).min(axis=1)


@dataclass(frozen=True)
class DriveToGoal(CreatureTask):
    name: str = "agv-to-goal"
    creature: str = "agv"
    env: str = "room"
    summary: str = "drive to a goal across a room with a pillar, never touching a wall, under a speed limit"
    target: str = "goal"  # what the overlay of its videos calls the goal
    camera: str = "wide"  # the replay's default camera
    duration_s: float = 20.0
    clear: float = 0.45  # m: starts and goals this far from every wall
    distance: tuple = (1.5, 3.5)
    speed_limit: tuple = (0.25, 0.5)
    tolerance: float = 0.3  # m
    overspeed: float = 1.1  # success allows this factor over the limit
    hidden: int = 8

    def policy(self) -> MLP:
        return MLP(agv.N_INPUTS, self.hidden, agv.N_OUTPUTS)

    def episodes(self) -> AGVEpisodes:
        return AGVEpisodes(self)

    def draw(self, n: int, seed: int = 0, stream: str = "test", generation: int | None = None) -> AGVStarts:
        """n starts by rejection: places clear of the walls, goals at the drawn distance and clear too."""
        g = rng(stream, seed, *(() if generation is None else (generation,)))
        xy, goal = np.zeros((n, 2)), np.zeros((n, 2))
        lim = agv.ROOM - self.clear
        for i in range(n):
            while True:
                p = g.uniform(-lim, lim, 2)
                r, a = g.uniform(*self.distance), g.uniform(-np.pi, np.pi)
                q = p + r * np.array([np.cos(a), np.sin(a)])
                if clearance(np.array([p, q])).min() >= self.clear and np.all(np.abs(q) <= lim):
                    xy[i], goal[i] = p, q
                    break
        return AGVStarts(xy, g.uniform(-np.pi, np.pi, n), goal, g.uniform(*self.speed_limit, n))

    def success(self, m: dict) -> bool:
        return bool(not m["diverged"] and m["closest"] <= self.tolerance and m["touched"] == 0
                    and m["top_speed_ratio"] <= self.overspeed)

    def figure(self, recs: list, out_dir: str) -> list:
        """Its paths in the room and its speed against each start's limit (renders.figures.fig_drive)."""
        from renders.figures import fig_drive

        return fig_drive(recs, agv.WALLS, out_dir)

    def describe(self, m: dict) -> str:
        """One episode's outcome in a few words."""
        return (f"closest={m['closest']:.2f} m, touching {100 * m['touched']:.0f}% of the time, top speed "
                f"{m['top_speed_ratio']:.2f} x the limit")


class AGVEpisodes(EpisodeRunner):
    """The AGV task's episodes for batches of genomes on drawn starts (creatures.episodes)."""

    def __init__(self, task: DriveToGoal):
        super().__init__(task, agv.build())

    def run(self, genomes: np.ndarray, starts: AGVStarts, trace: bool = False) -> dict:
        """Every genome (G, D) on every start (S): metrics per world (G * S, genome-major): mean,
        closest and final distance to the goal, the fraction of control periods touching a wall
        (``touched``), the mean and largest speed over the limit, whether it diverged; with
        ``trace`` also the body poses at every control period (EpisodeRunner.traced)."""
        sim, params, idx = self.batch(genomes, starts)
        n = len(idx)
        q = sim.qpos()
        q[:, 0:2] = starts.xy[idx]
        q[:, 3:7] = np.array([euler_quat([0.0, 0.0, y]) for y in starts.yaw[idx]])
        sim.set_qpos(q)
        sim.forward()
        goal, limit = starts.goal[idx], starts.limit[idx]
        sub = int(round(agv.CONTROL_DT / self.model.timestep))
        steps = int(round(self.task.duration_s / agv.CONTROL_DT))
        dsum, closest = np.zeros(n), np.full(n, np.inf)
        touched, over, top = np.zeros(n), np.zeros(n), np.zeros(n)
        path, quat = [], []
        for _ in range(steps):
            sim.set_ctrl(agv.wheel_speeds(self.policy(params, agv.observe(sim, goal, limit)), limit))
            sim.step(sub)
            p, R = sim.body_pos()[:, 1], sim.body_xmat()[:, 1]
            d = np.linalg.norm(p[:, :2] - goal, axis=1)
            dsum += d
            closest = np.minimum(closest, d)
            touched += agv.touching(p, R)
            ratio = np.linalg.norm(sim.body_velocity()[:, 1, 3:5], axis=1) / limit
            over += np.maximum(ratio - 1.0, 0.0)
            top = np.maximum(top, ratio)
            if trace:
                path.append(sim.body_pos())
                quat.append(sim.body_quat())
        out = {"mean_distance": dsum / steps, "closest": closest, "final_distance": d, "touched": touched / steps,
               "overspeed": over / steps, "top_speed_ratio": top, "diverged": sim.failed().astype(bool)}
        return self.traced(out, path, quat, agv.CONTROL_DT) if trace else out

    def score(self, m: dict) -> np.ndarray:
        """Per world: mean distance + 2 x closest + 10 x touching + 10 x the top speed's excess over the limit."""
        return (m["mean_distance"] + 2.0 * m["closest"] + 10.0 * m["touched"]
                + 10.0 * np.maximum(m["top_speed_ratio"] - 1.0, 0.0))
