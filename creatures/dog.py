"""The dog as a creature: every dog task (evolution.tasks) through the creature protocol
(creatures.tasks), so that ``creatures.run``'s evolve, measure and recordings take the dog as they
take the airship, the helicopter, the AGV and the swarm.

Its episodes are the dog's own: a start is one drawn by ``evolution.starts.draw`` from the task's
distribution, the batch runs in the dog's Evaluator (the CPG and the network in the step's
kernels), and the fitness (the task's own, without a recipe's shaping) and the success are the
task's. Measured through this protocol the dog gives the numbers ``dogevo eval`` gives.

    task = get_task("stand")                      # creatures.tasks: a DogTask
    rows = task.episodes().outcomes(genome, task.draw(64, seed=0, stream="test"))
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from dog import light
from dog.controller import ControllerSpec, neutral_genome
from evolution import tasks as dog_tasks
from evolution.evaluate import Evaluator
from evolution.measure import describe_start
from evolution.replay import collect_worlds
from evolution.starts import draw

from .episodes import CreatureTask, EpisodeRunner

# the outcome's numbers every world reports (evolution.evaluate.outcome); None (never stood) is NaN
METRICS = ("fitness", "final_distance", "min_distance", "mean_distance", "distance", "forward",
           "heading_change_deg", "afloat", "time_to_stand_s", "stood_fraction", "fell", "stood", "success")


@dataclass(frozen=True)
class DogStarts:
    """n drawn starts of a dog task: ``conds`` (evolution.starts.Condition, n)."""

    conds: tuple

    def __len__(self) -> int:
        return len(self.conds)

    def goal3(self, i: int) -> np.ndarray:
        """Start i's light at time 0, in the world (m)."""
        c = self.conds[i]
        return light.position(dog_tasks.world_light(c.light, c.yaw_deg), 0.0)

    def row(self, i: int) -> dict:
        return describe_start(self.conds[i])


@dataclass(frozen=True)
class DogTask(CreatureTask):
    """A dog task (``task``) and the controller it is evolved or measured with (``spec``)."""

    task: dog_tasks.Task
    spec: ControllerSpec = field(default_factory=ControllerSpec)
    creature: str = "dog"
    target: str = "light"
    camera: str = "follow"

    @property
    def name(self) -> str:
        return self.task.name

    @property
    def env(self) -> str:
        return self.task.env

    @property
    def summary(self) -> str:
        return self.task.summary

    @property
    def duration_s(self) -> float:
        return self.task.duration_s

    @property
    def hidden(self) -> tuple:
        return self.spec.hidden

    def policy(self) -> ControllerSpec:
        return self.spec

    def initial_genome(self) -> np.ndarray:
        """The neutral genome: its targets hold the standing posture (dog.controller)."""
        return neutral_genome(self.spec)

    def file_fields(self) -> dict:
        """What a dog behaviour file holds besides its genome and task (evolution.behaviours)."""
        return {"hidden": np.asarray(self.spec.hidden), "interface": self.spec.interface, "gait": self.task.gait,
                "control_dt": self.task.control_dt, "cpg_feedback": self.task.cpg_feedback,
                "motor_strength": self.task.starts.servo_strength}

    def from_file(self, path: str) -> tuple:
        """(task, genome) of a dog behaviour file: the task with the file's controller and body."""
        from evolution.behaviours import load_behaviour

        task, spec, genome = load_behaviour(path)
        return DogTask(task, spec), genome

    def episodes(self) -> DogEpisodes:
        return DogEpisodes(self)

    def draw(self, n: int, seed: int = 0, stream: str = "test", generation: int | None = None) -> DogStarts:
        return DogStarts(draw(self.task, n, seed, stream, generation))

    def success(self, m: dict) -> bool:
        return bool(m["success"]) and not m["diverged"]

    def figure(self, recs: list, out_dir: str) -> list:
        """The torso's and the light's paths, top view (renders.figures.fig_trajectories)."""
        from renders.figures import fig_trajectories

        return fig_trajectories(recs, out_dir)

    def describe(self, m: dict) -> str:
        return (f"fitness={m['fitness']:.4g}, final_distance={m['final_distance']:.2f} m, "
                f"forward={m['forward']:.2f} m, fell={bool(m['fell'])}")


class DogEpisodes(EpisodeRunner):
    """A dog task's episodes for batches of genomes on drawn starts: one Evaluator per batch shape,
    built once and refilled with each batch's starts."""

    def __init__(self, task: DogTask):
        self.task, self.policy = task, task.spec
        self.evaluator = None

    @property
    def model(self):
        """The dog's model, as the last batch ran it."""
        if self.evaluator is None:
            raise RuntimeError("DogEpisodes.model: no batch has run yet")
        return self.evaluator.worlds.model

    def _evaluator(self, n_genomes: int, starts: DogStarts) -> Evaluator:
        ev = self.evaluator
        if ev is None or ev.max_individuals != n_genomes or ev.n_cond != len(starts):
            ev = self.evaluator = Evaluator(self.task.task, n_genomes, self.task.spec, conditions=starts.conds)
        else:
            ev.set_conditions(starts.conds)
        return ev

    def run(self, genomes: np.ndarray, starts: DogStarts, trace: bool = False) -> dict:
        """Every genome (G, D) on every start (S): the outcome's metrics per world (G * S,
        genome-major; METRICS and "diverged"); with ``trace`` also the bodies' poses and the light's
        position at every control period ("body_pos", "body_quat", "light_pos", "t")."""
        G = np.asarray(genomes, float)
        ev = self._evaluator(len(G), starts)
        n = len(G) * len(starts)
        frames, keep = collect_worlds(ev, n) if trace else (None, None)
        rows = ev.outcomes(G, on_step=keep)
        out = {k: np.array([np.nan if r[k] is None else float(r[k]) for r in rows]) for k in METRICS}
        out["diverged"] = np.array([r["diverged"] for r in rows])
        if trace:
            recs = frames()
            out.update({k: np.stack([r[k] for r in recs], axis=1) for k in ("body_pos", "body_quat", "light_pos")})
            out["t"], out["water_level"] = recs[0]["t"], recs[0]["water_level"]
        return out

    def fitness(self, genomes: np.ndarray, starts: DogStarts) -> np.ndarray:
        """(G,) the Evaluator's own: the mean over the starts, NaN where a world diverged (no
        outcome metrics are computed)."""
        G = np.asarray(genomes, float)
        return self._evaluator(len(G), starts).evaluate(G)

    def score(self, m: dict) -> np.ndarray:
        """Per world: the task's fitness in minimisation form (evolution.fitness)."""
        return m["fitness"]

    def measured_bodies(self) -> tuple:
        """The torso's front, whose distance to the light the tasks measure."""
        return (self.model.body("torso_front"),)
