"""Tuning a behaviour inside its composition: candidate genomes of one behaviour run side by side,
each exactly as the composition would run with that genome in place, and the tuning run is logged,
checkpointed, resumable and writes a behaviour file the composition can name."""

import json
from dataclasses import replace

import numpy as np
import pytest

from evolution.behaviours import load_behaviour
from evolution.composition.compose import Composer, CompositionError
from evolution.composition.tune import evolve_behaviour
from tests.evolution.test_arbiter import TRAIN
from tests.evolution.test_compose import _comp


def _mean_fitness(outcomes):
    return float(np.mean([o["fitness"] for o in outcomes]))


def test_each_candidate_runs_as_the_composition_with_its_genome_in_place(tmp_path):
    """Three candidates for 'bold' in one batch: the one equal to bold's own genome scores exactly
    the untuned composition, the one equal to calm's genome exactly the composition whose 'bold'
    file is calm's; candidates do not affect one another (the third, bold again, equals the first)."""
    comp = _comp(tmp_path, 0.3)
    bold = np.load(tmp_path / "bold.npz")["genome"]
    calm = np.load(tmp_path / "calm.npz")["genome"]
    tuner = Composer(comp, candidates=3, evolving="bold")
    f = tuner.fitness(np.array([bold, calm, bold]))
    as_is = _mean_fitness(Composer(comp).run())
    all_calm = replace(comp, behaviours=(("calm", str(tmp_path / "calm.npz")), ("bold", str(tmp_path / "calm.npz"))))
    calm_only = _mean_fitness(Composer(all_calm).run())
    assert f[0] == pytest.approx(as_is, rel=1e-6) and f[2] == f[0]
    assert f[1] == pytest.approx(calm_only, rel=1e-6) and abs(f[1] - f[0]) > 1.0


def test_tuning_resumes_exactly_and_writes_a_behaviour_file(tmp_path):
    """Two generations in one go and one then --resume give the same log and the same best genome;
    best.npz is a behaviour of the tuned behaviour's task; the summary measures the evaluation
    conditions with it in place; unknown behaviours and missing [[train]] are one-line errors."""
    comp = _comp(tmp_path, 0.3, TRAIN)
    with pytest.raises(CompositionError, match="train"):
        evolve_behaviour(_comp(tmp_path, 0.2), "bold", str(tmp_path / "x"), population=8, generations=1)
    with pytest.raises(CompositionError, match="no behaviour 'fast'"):
        evolve_behaviour(comp, "fast", str(tmp_path / "x"), population=8, generations=1)
    s2 = evolve_behaviour(comp, "bold", str(tmp_path / "a"), population=8, generations=2, seed=3)
    evolve_behaviour(comp, "bold", str(tmp_path / "b"), population=8, generations=1, seed=3)
    evolve_behaviour(comp, "bold", str(tmp_path / "b"), population=8, generations=2, seed=3, resume=True)
    log = [(tmp_path / d / "log.jsonl").read_text().splitlines() for d in "ab"]
    strip = [[{k: v for k, v in json.loads(ln).items() if k != "elapsed_s"} for ln in lg] for lg in log]
    assert len(strip[0]) == 2 and strip[0] == strip[1]
    task, _, ga = load_behaviour(str(tmp_path / "a"))
    assert task.name == "walk-to-light" and np.array_equal(ga, load_behaviour(str(tmp_path / "b"))[2])
    assert s2["behaviour"] == "bold" and len(s2["evaluation_conditions"]) == 2
    assert s2["success_rate"] == np.mean([o["success"] for o in s2["evaluation_conditions"]])


def test_a_staged_recipe_runs_each_stage_from_the_one_before(tmp_path):
    """A recipe with ``then`` stages: stage 1 from the recipe's start, stage 2 from stage 1's best
    (with its own stood_bonus, and on drawn starts of its own where stage 1 trains on the [[train]]
    conditions), the last stage's best copied to the run directory; the same run with --resume
    after it finished changes nothing; a stage's unknown optimiser or negative bonus is a one-line
    error."""
    from evolution.composition.compose import load_composition
    from evolution.composition.tune import tune_recipe

    _comp(tmp_path, 0.3, TRAIN + '\n[tuned.bold]\nfrom = "bold.npz"\npopulation = 4\ngenerations = 1\nseed = 2\n'
          'then = [ { generations = 1, seed = 3, sigma0 = 0.05, stood_bonus = 50.0, train_starts = 2, '
          'validation_starts = 2 } ]\n')
    comp = load_composition(str(tmp_path / "c0.3.toml"))
    (r,) = comp.tuned
    assert [(st.generations, st.seed, st.sigma0, st.stood_bonus) for st in r.stages()] == [(1, 2, 0.1, None),
                                                                                         (1, 3, 0.05, 50.0)]
    out = tmp_path / "run"
    s = tune_recipe(comp, r, str(out))
    s1 = json.loads((out / "stage-1" / "summary.json").read_text())
    s2 = json.loads((out / "stage-2" / "summary.json").read_text())
    assert s1["started_from"] == str(tmp_path / "bold.npz") and s2["started_from"] == str(out / "stage-1" / "best.npz")
    assert s1["train_starts"] == 0 and "validation" not in s1
    assert s2["train_starts"] == 2 and s2["validation"]["starts"] == 2
    assert r.stage_options(r.stages()[1]) == {"optimizer": "rcga", "train_starts": 2, "validation_starts": 2}
    assert np.array_equal(load_behaviour(str(out))[2], load_behaviour(str(out / "stage-2"))[2])
    assert s["stages"] == 2 and s["generations_all_stages"] == 2 and s["best_fitness"] == s2["best_fitness"]
    before = (out / "best.npz").read_bytes()
    tune_recipe(comp, r, str(out), resume=True)
    assert (out / "best.npz").read_bytes() == before
    one = r.first_stages(1)  # dogevo tune --stages 1: the first stage alone
    assert one.stages() == r.stages()[:1] and r.first_stages(2) == r
    with pytest.raises(CompositionError, match=r"\[tuned\.bold\] has 2 stage\(s\): --stages must be 1 to 2, not 3"):
        r.first_stages(3)
    with pytest.raises(CompositionError, match=r"then\[0\] optimizer = 'pso': \"rcga\" or \"cma\""):
        _comp(tmp_path, 0.2, '[tuned.bold]\nfrom = "walk"\nthen = [ { optimizer = "pso" } ]\n')
    with pytest.raises(CompositionError, match=r"then\[0\] success_bonus = -1.0: a number >= 0"):
        _comp(tmp_path, 0.2, '[tuned.bold]\nfrom = "walk"\nthen = [ { success_bonus = -1.0 } ]\n')
    with pytest.raises(CompositionError, match=r"then\[0\] speed = 2"):
        _comp(tmp_path, 0.2, '[tuned.bold]\nfrom = "walk"\nthen = [ { speed = 2 } ]\n')


def test_a_tuning_recipe_is_read_from_the_composition_file(tmp_path):
    """[tuned.NAME] keeps how a behaviour was tuned (for dogevo reproduce): its keys are typed, the
    behaviour must be one of the composition's, and a mistake is a one-line error naming the file."""
    comp = _comp(tmp_path, 0.3, '[tuned.bold]\nfrom = "walk"\ngenerations = 7\nsigma0 = 0.2\n')
    (r,) = comp.tuned
    assert (r.behaviour, r.start, r.population, r.generations, r.seed, r.sigma0) == ("bold", "walk", 32, 7, 0, 0.2)
    with pytest.raises(CompositionError, match=r"c0\.2\.toml: \[tuned\.bold\] generations = 'many'"):
        _comp(tmp_path, 0.2, '[tuned.bold]\nfrom = "walk"\ngenerations = "many"\n')
    with pytest.raises(CompositionError, match=r"\[tuned\.fast\] is not one of the behaviours"):
        _comp(tmp_path, 0.2, '[tuned.fast]\nfrom = "walk"\n')
    with pytest.raises(CompositionError, match="needs from"):
        _comp(tmp_path, 0.2, '[tuned.bold]\ngenerations = 3\n')


def test_tune_command_errors_are_one_line(tmp_path):
    """`dogevo tune` with a behaviour the composition does not have, or zero generations, is one
    line on stderr naming the problem and exit status 2, before any simulation."""
    import os
    import subprocess
    import sys

    root = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
    for args, message in ((["water", "fast"], "no behaviour 'fast' to tune"),
                          (["land-to-light", "walk-to-light", "--generations", "0"], "at least one generation")):
        r = subprocess.run([sys.executable, "-m", "evolution.cli", "tune", *args, "--out", str(tmp_path / "x")],
                           cwd=root, capture_output=True, text=True, timeout=300)
        assert r.returncode == 2 and message in r.stderr and "Traceback" not in r.stderr
        assert not (tmp_path / "x").exists()


@pytest.mark.parametrize("optimizer", ["rcga", "cma"])
def test_tuning_on_drawn_starts_redraws_selects_on_validation_and_resumes_exactly(tmp_path, optimizer):
    """With train_starts, every generation trains on its own draw of the training stream (no [[train]]
    needed); with validation_starts, best.npz is the kept candidate that does best on validation
    starts, and the choice is reported; a run stopped after one generation and resumed gives the
    same log, candidates and best genome as one run straight through, with either optimiser (CMA-ES
    keeps its means as candidates too)."""
    from evolution.composition.compose import Composer as C
    from evolution.starts import draw

    comp = _comp(tmp_path, 0.3)
    seen = []
    set_conditions = C.set_conditions

    def spy(self, conds):
        seen.append(tuple(conds))
        set_conditions(self, conds)

    C.set_conditions = spy
    try:
        kw = dict(population=4, seed=1, train_starts=3, validation_starts=4, candidates=2, optimizer=optimizer)
        a = evolve_behaviour(comp, "bold", str(tmp_path / "a"), generations=2, **kw)
    finally:
        C.set_conditions = set_conditions
    assert seen == [draw(comp.task(), 3, 1, "train", g) for g in (0, 1)] and seen[0] != seen[1]
    evolve_behaviour(comp, "bold", str(tmp_path / "b"), generations=1, **kw)
    b = evolve_behaviour(comp, "bold", str(tmp_path / "b"), generations=2, resume=True, **kw)
    log = [[{k: v for k, v in json.loads(ln).items() if k != "elapsed_s"}
            for ln in (tmp_path / d / "log.jsonl").read_text().splitlines()] for d in "ab"]
    assert len(log[0]) == 2 and log[0] == log[1]
    assert np.array_equal(load_behaviour(str(tmp_path / "a"))[2], load_behaviour(str(tmp_path / "b"))[2])
    v = a["validation"]
    assert v["starts"] == 4 and len(v["candidates"]) == (3 if optimizer == "rcga" else 5) and v == b["validation"]
    best = max(v["candidates"], key=lambda c: (c["success_rate"], -c["fitness"]))
    assert v["chosen"] == best["what"] and v["success_rate"] == best["success_rate"]
