"""Typed, frozen configuration of an evolution run, loaded from TOML (unknown keys are errors)."""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, fields, replace

import tomllib


class ConfigError(ValueError):
    pass


ARCHS = ("cpu", "gpu", "cuda", "vulkan")
OPTIMIZERS = ("rcga", "pso", "cma", "openai-es")


@dataclass(frozen=True)
class EvolveConfig:
    task: str = "stand-up"
    population: int = 64
    generations: int = 50
    seed: int = 0
    # tiphys backend: "cpu", "gpu" (CUDA, else Vulkan), "cuda", "vulkan"; unset = the one tiphys
    # already runs on, else the CPU (evolution.run.evolve; Ray workers start the same one)
    arch: str | None = None
    optimizer: str = "rcga"  # rcga, pso, cma, openai-es
    crossover: str = "arex"
    generation_model: str = "jgg"
    mutation: str = "none"  # none, gaussian, polynomial
    mutation_rate: float | None = None  # per gene; unset = 1 / genome length
    mutation_sigma: float = 0.1  # Gaussian mutation's deviation, as a fraction of the gene range
    cma_diagonal: bool = False  # optimizer = "cma": separable CMA-ES (diagonal covariance), for long genomes
    hidden: tuple = (16,)
    # the network's interface (dog.controller.INTERFACES): "extended" (every sensor in, per-leg
    # amplitudes, abductions and stride offsets out) or "report" (the report's: light, tilt and leg
    # joint angles in, one amplitude out)
    interface: str = "extended"
    bound: float = 3.0  # genes in [-bound, bound]
    sigma0: float = 0.15  # initial spread around the starting genome (0.3: most of the first population falls)
    # starting genome: "neutral" (dog.controller.neutral_genome), "zero", or a behaviour to start from
    # (a run directory, a best.npz, or a shipped name) with the same hidden layers
    init: str = "neutral"
    # the starting genome's output layer (its weights and biases) times this (1 = as it is): below 1 a
    # saturated network's outputs come off their limits, where small steps change them again
    init_output_scale: float = 1.0
    episode_s: float | None = None  # episode length override (s); unset = the task's (for smoke runs)
    # the episode length (s) of the selection on validation starts and of the early stop's checks;
    # unset = the training one (``episode_s``, else the task's): a task judged on longer episodes
    # than it trains on can select on the length it is judged on
    select_episode_s: float | None = None
    # F1 shaping: weight of the tilt terms (1 = the report's F1), see fitness.py; unset = the task's default
    f1_tilt_weight: float | None = None
    # F1 shaping: added per step while the dog stands by eqs. 8-9 (0 = the report's F1), see fitness.py
    f1_stood_bonus: float = 0.0
    # ... weighted 2 t / T over the episode (mean 1), so that standing at the end (eq. 9's test) counts most
    f1_stood_ramp: bool = False
    # ... and only while the torso turns slower than this (rad/s; 0 = any): standing still, not rocking through
    f1_calm_spin: float = 0.0
    # ... and only while the dog stands by stricter thresholds than eqs. 8-9 (tilt sum, torso height in m;
    # 0 = the equations' 1.8 and 0.14): a dog that leans at eq. 9's margin earns no bonus
    f1_bonus_tilt: float = 0.0
    f1_bonus_height: float = 0.0
    # ... and times 1 - f1_bonus_posture x the network's target outputs' mean square distance from the
    # neutral posture's (0 there, 1 at their farthest limits; 0 = off): standing in the outputs' corners
    # earns less than standing in the neutral posture
    f1_bonus_posture: float = 0.0
    # F3 shaping: added per step with the head under water (0 = the report's F3); unset = the task's
    f3_head_penalty: float | None = None
    # training starts: 0 = the task's named training conditions; N = N starts drawn afresh every
    # generation from the task's distribution (train stream, keyed by seed and generation), the same
    # for every individual of the generation (evolution.starts)
    # physics timestep of the evolution's worlds (s); behaviours are measured at the nominal 2 ms
    # (and refined 1 ms) whatever they were evolved at
    timestep: float = 0.002
    train_starts: int = 0
    # selection: 0 = the best fitness seen; N = at the end, the best of each of the last
    # ``candidates`` generations (and the best seen) run on N validation starts, the most
    # successful (then the fittest there) is best.npz
    validation_starts: int = 0
    candidates: int = 8
    # stopping early: every ``stop_every`` generations the candidates so far are selected on the
    # validation starts (as at the end), and the run stops once the one chosen succeeds on at least
    # ``stop_success`` of them and of as many others drawn for the check (0 = off: the whole budget);
    # never on the starts results are reported on
    stop_success: float = 0.0
    stop_every: int = 5
    # racing (evolution/racing.py): every genome runs the first ``race_starts`` of a generation's
    # ``train_starts`` (0 = off: all of them), and only the best ``race_keep`` share of the generation
    # by that mean runs the rest; the others are ranked behind them on what they ran
    race_starts: int = 0
    race_keep: float = 0.5
    # the postures training starts are drawn from, each equally likely (repeat one to weigh it); empty =
    # the task's own. Validation and held-out starts always keep the task's: a curriculum, not a new task
    train_postures: tuple = ()
    # evaluation: a world fallen this long (s) is decided and no longer simulated, its fitness
    # accumulating at the pose it lies in (0 = off; land tasks that start standing only)
    pause_down_s: float = 0.0
    # an actuator study: the dog's servos (every gain and torque limit) this many times its own, in
    # training, selection and the run's measurements (best.npz records it); 1 = the dog's own body
    motor_strength: float = 1.0
    # the CPG's load feedback (dog/cpg.py: a loaded leg is held in stance), 0 (off: the report's CPG)
    # to 1; the behaviour is replayed with it (best.npz records it)
    cpg_feedback: float = 0.0

    def __post_init__(self):
        for f in fields(self):
            v = getattr(self, f.name)
            if isinstance(v, float) and not math.isfinite(v):
                raise ConfigError(f"{f.name} must be a finite number, not {v}")
        if self.population < 4 or self.generations < 1:
            raise ConfigError("population must be at least 4 and generations at least 1")
        if self.bound <= 0 or self.sigma0 <= 0:
            raise ConfigError("bound and sigma0 must be positive")
        if not 0 < self.timestep <= 0.01:
            raise ConfigError(f"timestep must be in (0, 0.01] s, not {self.timestep}")
        if not (0 <= self.f1_bonus_tilt <= 2 and self.f1_bonus_height >= 0):
            raise ConfigError(f"f1_bonus_tilt must be in [0, 2] and f1_bonus_height >= 0 (0: eqs. 8-9's own), "
                              f"not {self.f1_bonus_tilt} and {self.f1_bonus_height}")
        if self.select_episode_s is not None and not self.select_episode_s > 0:
            raise ConfigError(f"select_episode_s must be positive (unset: the training episode), "
                              f"not {self.select_episode_s}")
        if not 0 < self.init_output_scale <= 2:
            raise ConfigError(f"init_output_scale must be in (0, 2] (1: the genome as it is), "
                              f"not {self.init_output_scale}")
        if not 0 <= self.f1_bonus_posture <= 1:
            raise ConfigError(f"f1_bonus_posture must be in [0, 1] (0: off), not {self.f1_bonus_posture}")
        if not 0 < self.motor_strength <= 4:
            raise ConfigError(f"motor_strength must be in (0, 4] (1: the dog's own servos), not {self.motor_strength}")
        if not 0 <= self.cpg_feedback <= 1:
            raise ConfigError(f"cpg_feedback must be in [0, 1] (0: off), not {self.cpg_feedback}")
        from dog.controller import INTERFACES
        from dog.postures import POSTURES

        if self.interface not in INTERFACES:
            raise ConfigError(f"interface must be one of {', '.join(INTERFACES)}, not {self.interface!r}")
        if self.pause_down_s < 0:
            raise ConfigError(f"pause_down_s must be 0 (off) or positive, got {self.pause_down_s}")
        if self.train_starts < 0 or self.validation_starts < 0 or self.candidates < 1:
            raise ConfigError("train_starts and validation_starts must be >= 0 and candidates >= 1")
        if not 0 <= self.stop_success <= 1 or self.stop_every < 1:
            raise ConfigError(f"stop_success must be in [0, 1] (0: off) and stop_every >= 1, not "
                              f"{self.stop_success} and {self.stop_every}")
        if self.stop_success and not self.validation_starts:
            raise ConfigError("stop_success needs validation_starts: the early stop selects on validation starts")
        if self.race_starts and not 0 < self.race_starts < self.train_starts:
            raise ConfigError(f"race_starts must be 0 (off) or between 1 and train_starts - 1 "
                              f"({self.train_starts - 1}), not {self.race_starts}")
        if not 0 < self.race_keep < 1:
            raise ConfigError(f"race_keep must be in (0, 1) (the share that runs every start), not {self.race_keep}")
        if self.optimizer not in OPTIMIZERS:
            raise ConfigError(f"optimizer must be one of {', '.join(OPTIMIZERS)}, not {self.optimizer!r}")

        bad = [p for p in self.train_postures if p not in POSTURES]
        if bad:
            raise ConfigError(f"train_postures: unknown posture(s) {', '.join(map(repr, bad))}; known: "
                              f"{', '.join(POSTURES)}")
        if self.arch is not None and self.arch not in ARCHS:
            raise ConfigError(f"arch must be one of {', '.join(ARCHS)}, not {self.arch!r}")

    @property
    def controller(self):
        """The run's dog.controller.ControllerSpec (hidden layers and interface)."""
        from dog.controller import ControllerSpec

        return ControllerSpec(hidden=tuple(self.hidden), interface=self.interface)

    def to_toml(self) -> str:
        lines = []
        for k, v in asdict(self).items():
            if v is None:
                continue
            if isinstance(v, bool):
                lines.append(f"{k} = {'true' if v else 'false'}")
            elif isinstance(v, str):
                lines.append(f'{k} = "{v}"')
            elif isinstance(v, (tuple, list)):
                items = (f'"{x}"' if isinstance(x, str) else str(x) for x in v)
                lines.append(f"{k} = [{', '.join(items)}]")
            else:
                lines.append(f"{k} = {v}")
        return "\n".join(lines) + "\n"


def load_config(path: str | None, **overrides) -> EvolveConfig:
    """Defaults, then the task's recipe (evolution.recipes), then the TOML file, then the non-None
    overrides (command-line options)."""
    data = {}
    if path:
        try:
            with open(path, "rb") as f:
                data = tomllib.load(f)
        except FileNotFoundError:
            raise ConfigError(f"{path}: file not found") from None
        except tomllib.TOMLDecodeError as e:
            raise ConfigError(f"{path}: malformed TOML ({e})") from None
        known = {f.name for f in fields(EvolveConfig)}
        for k in data:
            if k not in known:
                raise ConfigError(f"{path}: unknown key {k!r}; known keys: {', '.join(sorted(known))}")
    data.update({k: v for k, v in overrides.items() if v is not None})
    from .recipes import recipe

    rec = recipe(data.get("task", EvolveConfig.task))
    if not data.get("validation_starts", rec.get("validation_starts", 0)) and "stop_success" not in data:
        rec.pop("stop_success", None)  # the recipe's early stop selects on validation starts: off with them
    data = {**rec, **data}  # the task's recipe under what was given
    if "hidden" in data:
        data["hidden"] = tuple(int(h) for h in data["hidden"])
    if "train_postures" in data:
        if isinstance(data["train_postures"], str) or not all(isinstance(p, str) for p in data["train_postures"]):
            raise ConfigError(f"{path or 'config'}: train_postures must be a list of posture names")
        data["train_postures"] = tuple(data["train_postures"])
    try:
        cfg = replace(EvolveConfig(), **data)
    except (TypeError, ConfigError) as e:
        raise ConfigError(f"{path or 'config'}: {e}") from None
    if cfg.f1_tilt_weight is None or cfg.f3_head_penalty is None:  # the task's defaults: config.toml says what ran
        from .tasks import get_task

        try:
            task = get_task(cfg.task)
        except ValueError as e:
            raise ConfigError(f"{path or 'config'}: {e}") from None
        if cfg.f1_tilt_weight is None:
            cfg = replace(cfg, f1_tilt_weight=task.f1_tilt_weight)
        if cfg.f3_head_penalty is None:
            cfg = replace(cfg, f3_head_penalty=task.f3_head_penalty)
    return cfg


def resume_config(out: str, path: str | None = None, **overrides) -> EvolveConfig:
    """The configuration a resumed run continues with: its own ``out/config.toml``; options given
    again (a TOML file's keys, then the non-None ``overrides``) must agree with it, except
    ``generations``, which may extend the run. A contradiction is a ConfigError naming both values."""
    import os

    saved_path = os.path.join(out, "config.toml")
    if not os.path.exists(saved_path):
        raise ConfigError(f"{saved_path}: not found (nothing to resume in {out})")
    saved = load_config(saved_path)
    given = {}
    if path:
        asked = load_config(path)
        with open(path, "rb") as f:
            given.update({k: getattr(asked, k) for k in tomllib.load(f)})
    given.update({k: v for k, v in overrides.items() if v is not None})
    if "hidden" in given:
        given["hidden"] = tuple(int(h) for h in given["hidden"])
    for k, v in given.items():
        if k != "generations" and v != getattr(saved, k):
            raise ConfigError(f"{saved_path} has {k} = {getattr(saved, k)!r}; resuming with {k} = {v!r} contradicts "
                              f"it (leave the option out to continue the run as configured)")
    return replace(saved, generations=int(given.get("generations", saved.generations)))
