"""Ablations: grids are parsed strictly, variants share a batch without mixing, physics switches
change what they should, and the outputs are written."""

import csv
from dataclasses import replace

import numpy as np
import pytest

from dog.controller import ControllerSpec, neutral_genome
from evolution import ablate as A
from evolution.config import EvolveConfig
from evolution.run import make_optimizer_for
from evolution.tasks import get_task

SPEC = ControllerSpec(hidden=(4,))


def _short(name, seconds):
    return replace(get_task(name), duration_s=seconds)


@pytest.mark.parametrize("spec, message", [
    (["wind=1"], "unknown switch 'wind'"), (["buoyancy=maybe"], "'maybe' is not on or off"),
    (["drag=-1"], "'-1' is not a number >= 0"), (["gait=gallop,canter"], "'canter' is not one of"),
    (["oscillator=van-der-pol"], "'van-der-pol' is not one of hopf, sine"),
    (["limits=wide"], "'wide' is not on, off or a number"), ([], "at least one --grid")])
def test_bad_grids_are_one_line_errors(spec, message):
    """Unknown switches and values are refused with a message that names them."""
    with pytest.raises(A.AblationError, match=message):
        A.parse_grid(spec)


def test_limits_and_oscillator_values_parse():
    """limits takes on, off or a widening factor; oscillator names the Hopf CPG or the sine generator."""
    assert A.parse_grid(["limits=on,off,2", "oscillator=hopf,sine"]) == [
        ("limits", [1.0, 0.0, 2.0]), ("oscillator", ["hopf", "sine"])]


def test_a_cell_in_a_mixed_batch_equals_the_cell_alone():
    """Worlds of other variants in the same batch change nothing: ground friction 1 evaluated next to
    friction 0.3 gives the same numbers as evaluated alone."""
    task, g = _short("walk", 1.0), neutral_genome(SPEC)
    mixed = A.ablate_behaviour(task, SPEC, g, A.parse_grid(["ground_friction=0.3,1"]))
    alone = A.ablate_behaviour(task, SPEC, g, A.parse_grid(["ground_friction=1"]))
    one = [r for r in mixed if r["ground_friction"] == 1.0]
    assert one == alone
    assert [r["distance"] for r in mixed if r["ground_friction"] == 0.3] != [r["distance"] for r in one]


def test_without_buoyancy_the_dog_sinks():
    """In water, buoyancy off sinks the dog (its head breaks the surface in under 10% of an 8 s
    episode) while with buoyancy it bobs up and floats with its head out most of the time."""
    task, g = _short("swim", 8.0), neutral_genome(SPEC)
    rows = A.ablate_behaviour(task, SPEC, g, A.parse_grid(["buoyancy=on,off"]))
    on = [r["afloat"] for r in rows if r["buoyancy"] == 1.0]
    off = [r["afloat"] for r in rows if r["buoyancy"] == 0.0]
    assert min(on) > 0.5 and max(off) < 0.1


def test_evolve_mode_writes_csv_md_and_figure(tmp_path):
    """--evolve at toy size: one optimiser per cell and seed, rows with the best fitness, and the
    three outputs (CSV with one row per cell, seed and evaluation condition)."""
    task = _short("walk", 0.4)
    grid = A.parse_grid(["motor_strength=0.5,1"])
    cfg = EvolveConfig(task="walk", population=4, generations=1, hidden=SPEC.hidden)
    rows = A.ablate_evolve(task, SPEC, grid, 2, 4, 1, lambda k: make_optimizer_for(replace(cfg, seed=k),
                                                                                    SPEC.genome_length))
    assert len(rows) == 2 * 2 * len(task.evaluate) and all(np.isfinite(r["best_fitness"]) for r in rows)
    A.write_outputs(str(tmp_path), task, grid, rows, "evolved afresh", "walk")
    with open(tmp_path / "ablation.csv") as f:
        assert len(list(csv.DictReader(f))) == len(rows)
    md = (tmp_path / "ablation.md").read_text()
    assert "motor_strength=0.5" in md and "±" in md and (tmp_path / "ablation.png").stat().st_size > 1000


def test_drawn_starts_are_shared_by_every_cell_and_success_has_a_wilson_interval():
    """With --starts 3 every cell runs the same three drawn starts (the identity cell reproduces
    the plain evaluation of those starts exactly), and the summary's success interval is the
    Wilson interval of the cell's successes."""
    from evolution.measure import measure_behaviour
    from evolution.starts import wilson

    task, spec = get_task("walk"), ControllerSpec(hidden=(4,))
    genome = neutral_genome(spec)
    grid = A.parse_grid(["motor_strength=1,0.5"])
    rows = A.ablate_behaviour(task, spec, genome, grid, seeds=1, starts=3)
    assert len(rows) == 6
    plain = measure_behaviour((task, spec, genome), 3, seed=0)
    same = [r for r in rows if r["motor_strength"] == 1.0]
    assert [r["final_distance"] for r in same] == [o["final_distance"] for o in plain["outcomes"]]
    for s in A.summarise(rows, grid, "forward"):
        k = sum(r["success"] for r in rows if r["motor_strength"] == s["motor_strength"])
        assert s["success_ci"] == list(wilson(k, 3))
