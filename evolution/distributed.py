"""Evaluate each generation on Ray workers (``dogevo evolve ... --ray [ADDRESS]``).

The optimiser stays on the driver; a generation's genomes are cut into chunks of ``chunk`` rows and
evaluated by actors, each of which owns one Taichi runtime and one Evaluator allocated once at
``chunk`` individuals and reused for every generation. Worlds never interact, so an individual's
fitness does not depend on which chunk it lands in: the same seed gives the same log as a local run
(tests/evolution/test_distributed.py). An actor that dies is replaced and its chunk is run again.

``ray`` is an optional extra: ``pip install -e '.[ray]'``.
"""

from __future__ import annotations

import math

import numpy as np

from .arch import on_backend
from .config import ConfigError, EvolveConfig
from .evaluate import build_evaluator


class RayUnavailable(RuntimeError):
    pass


def _ray():
    try:
        import ray
    except ImportError:
        raise RayUnavailable("--ray needs the optional extra: pip install -e '.[ray]'") from None
    return ray


class _Worker:
    """One Ray actor: a Taichi runtime and an Evaluator for up to ``chunk`` genomes."""

    def __init__(self, cfg_fields: dict, chunk: int, threads: int):
        import tiphys

        cfg = EvolveConfig(**cfg_fields)
        tiphys.init(cfg.arch, threads=threads)
        self.evaluator = build_evaluator(cfg, chunk)

    def evaluate(self, genomes, generation=None):
        before = self.evaluator.steps_done
        fit = self.evaluator.evaluate(genomes, generation)
        return fit, self.evaluator.steps_done - before

    def ping(self):
        return True

    def shutdown(self):
        """End the Taichi runtime cleanly: that is when Taichi writes its offline cache, so the next
        worker on this node loads the kernels instead of compiling them (about a minute)."""
        import taichi as ti

        ti.reset()
        return True


class RayEvaluator:
    """Drop-in for Evaluator.evaluate on a Ray cluster.

    ``address``: None or "" starts (or joins) a local cluster, "auto" joins the running one, else
    "ray://HOST:PORT" or "HOST:PORT". ``workers``: number of actors (default: the cluster's CPUs
    divided by ``threads``); ``chunk``: genomes per task (default: the batch split evenly); ``gpus``:
    GPUs each actor reserves (with ``arch = "gpu"``, e.g. 1, or 0.5 to put two actors on one card).
    """

    def __init__(self, cfg: EvolveConfig, batch: int, address: str | None = None, workers: int | None = None,
                 threads: int = 1, chunk: int | None = None, max_retries: int = 3, gpus: float = 0.0):
        if cfg.race_starts:
            raise ConfigError("race_starts: racing ranks a whole generation at once, so it runs without --ray")
        cfg = on_backend(cfg)  # the actors start the driver's backend where the config names none
        ray = self.ray = _ray()
        if not ray.is_initialized():
            ray.init(address=address or None, include_dashboard=False, log_to_driver=False,
                     logging_level="ERROR")
        cpus = int(ray.cluster_resources().get("CPU", 1))
        self.n_workers = max(1, workers or cpus // max(threads, 1))
        self.chunk = int(chunk or math.ceil(batch / self.n_workers))
        self.threads = int(threads)
        self.max_retries = int(max_retries)
        self.cfg_fields = {k: getattr(cfg, k) for k in cfg.__dataclass_fields__}
        self._actor_cls = ray.remote(num_cpus=self.threads, num_gpus=float(gpus))(_Worker)
        self.actors = [self._new_actor() for _ in range(self.n_workers)]
        ray.get([a.ping.remote() for a in self.actors])
        self.steps_done = 0
        self.replaced = 0

    def _new_actor(self):
        return self._actor_cls.remote(self.cfg_fields, self.chunk, self.threads)

    def evaluate(self, genomes, generation: int | None = None) -> np.ndarray:
        """(n,) fitness in the minimisation form, as Evaluator.evaluate (each actor draws the same
        training starts for ``generation``), computed chunk by chunk."""
        ray = self.ray
        G = np.asarray(genomes, float)
        chunks = [G[i: i + self.chunk] for i in range(0, len(G), self.chunk)]
        results = [None] * len(chunks)
        todo = list(range(len(chunks)))
        tries = dict.fromkeys(todo, 0)
        free = list(range(self.n_workers))
        running = {}
        while todo or running:
            while todo and free:
                k, w = todo.pop(0), free.pop(0)
                running[self.actors[w].evaluate.remote(chunks[k], generation)] = (k, w)
            done, _ = ray.wait(list(running), num_returns=1)
            ref = done[0]
            k, w = running.pop(ref)
            try:
                results[k], steps = ray.get(ref)
                self.steps_done += steps
            except (ray.exceptions.RayActorError, ray.exceptions.WorkerCrashedError) as e:
                tries[k] += 1
                if tries[k] > self.max_retries:
                    raise RuntimeError(f"ray: chunk {k} failed {tries[k]} times; last error: {e}") from None
                self.actors[w] = self._new_actor()  # a fresh runtime in place of the dead one
                self.replaced += 1
                todo.insert(0, k)
            free.append(w)
        return np.concatenate(results)

    def close(self):
        """Stop the actors (after a clean Taichi shutdown, which saves the kernel cache)."""
        ray = self.ray
        try:
            ray.get([a.shutdown.remote() for a in self.actors], timeout=120)
        except Exception:  # noqa: BLE001 - a dead or hung actor is killed below all the same
            pass
        for a in self.actors:
            ray.kill(a)
        self.actors = []
