"""Evaluation in chunks (what Ray workers do) gives the local run's numbers; Ray runs match local runs."""

import json

import numpy as np
import pytest

import tiphys
from evolution.config import EvolveConfig
from evolution.evaluate import build_evaluator
from evolution.run import evolve

SMALL = dict(task="walk", population=6, generations=2, hidden=(4,), episode_s=0.4, seed=3)


def _log(path):
    with open(path) as f:
        return [{k: v for k, v in json.loads(line).items() if k != "elapsed_s"} for line in f if line.strip()]


def test_fitness_does_not_depend_on_the_chunk(rng):
    """Worlds never interact: six genomes evaluated in one batch, in chunks of four (the last one
    padded) and of three give bit-identical fitness, which is why a Ray run reproduces a local one."""
    cfg = EvolveConfig(**SMALL)
    X = rng.normal(0.0, 0.5, (6, build_evaluator(cfg, 1).spec.genome_length))
    whole = build_evaluator(cfg, 6).evaluate(X)
    four = build_evaluator(cfg, 4)
    three = build_evaluator(cfg, 3)
    assert np.array_equal(whole, np.concatenate([four.evaluate(X[:4]), four.evaluate(X[4:])]))
    assert np.array_equal(whole, np.concatenate([three.evaluate(X[:3]), three.evaluate(X[3:])]))


@pytest.fixture(scope="module")
def ray_cluster():
    ray = pytest.importorskip("ray")
    ray.init(num_cpus=2, include_dashboard=False, log_to_driver=False, logging_level="ERROR",
             object_store_memory=100 * 2**20)
    yield ray
    ray.shutdown()


def test_ray_evolution_gives_the_local_log(tmp_path, ray_cluster):
    """Two generations of six on two Ray workers (chunks of three) write the same log and best genome
    as the same seed evaluated locally (the workers on this test run's backend, as the local run)."""
    cfg = EvolveConfig(**SMALL, arch=tiphys.runtime.backend.current_arch())
    evolve(cfg, str(tmp_path / "local"))
    evolve(cfg, str(tmp_path / "ray"), ray={"workers": 2, "threads": 1})
    assert _log(tmp_path / "ray" / "log.jsonl") == _log(tmp_path / "local" / "log.jsonl")
    a, b = np.load(tmp_path / "local" / "best.npz"), np.load(tmp_path / "ray" / "best.npz")
    assert np.array_equal(a["genome"], b["genome"])


def test_a_dead_worker_is_replaced_and_its_chunk_rerun(rng, ray_cluster):
    """Killing an actor between generations loses nothing: the next evaluation replaces it and returns
    the same fitness as before (the workers on this test run's backend, as the local evaluation: a
    config without arch gives them the driver's)."""
    from evolution.distributed import RayEvaluator

    cfg = EvolveConfig(**SMALL)
    ev = RayEvaluator(cfg, 6, workers=2, threads=1)
    X = rng.normal(0.0, 0.5, (6, build_evaluator(cfg, 1).spec.genome_length))
    first = ev.evaluate(X)
    ray_cluster.kill(ev.actors[0])
    again = ev.evaluate(X)
    ev.close()
    assert ev.replaced >= 1
    assert np.array_equal(first, again)
    assert np.array_equal(first, build_evaluator(cfg, 6).evaluate(X))
