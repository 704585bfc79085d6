"""The evaluator's pausing of decided worlds: worlds that are never paused are evaluated bit for bit
as without pausing; a paused one is a dog that fell and stays down, whose fitness is nearly what
simulating it to the end gives."""

from dataclasses import replace

import numpy as np

from evolution.behaviours import load_behaviour
from evolution.evaluate import Evaluator
from evolution.kernels import A_FELL, A_FIT
from evolution.starts import draw
from evolution.tasks import get_task


def test_pausing_fallen_worlds_changes_only_theirs_and_little():
    """Walk genomes spread widely around the shipped one on 4 drawn starts (4 s episodes), with and
    without pausing worlds fallen for 1 s: some worlds are paused and some not; the rows of those
    never paused are identical; every paused world fell in the full simulation too, and its F2 is
    within 1% of the full one (measured: at most 0.3%; a dog down for 1 s stays down and pays the
    fall penalty to the end either way); the steps counted as simulated leave out the paused worlds'
    periods after their pause, each having been simulated for at least the 1 s it lay down; a task that
    starts lying never pauses (its dog may yet get up)."""
    task, spec, g = load_behaviour("walk")
    task = replace(task, duration_s=4.0)
    G = g + 0.3 * np.random.default_rng(3).standard_normal((6, len(g)))
    conds = draw(task, 4, 0, "train", 0)
    full = Evaluator(task, len(G), spec, conditions=conds)
    paused = Evaluator(task, len(G), spec, conditions=conds, pause_down_s=1.0)
    a_full, a_paused = full.run(G), paused.run(G)
    p = paused.worlds.sim.paused()
    assert 0 < p.sum() < len(p) and not paused.worlds.sim.failed().any()
    assert np.array_equal(a_full[~p], a_paused[~p])
    assert np.all(a_full[p, A_FELL] > 0)
    rel = np.abs(a_paused[p, A_FIT] - a_full[p, A_FIT]) / np.abs(a_full[p, A_FIT])
    assert rel.max() < 0.01, rel
    ppc, n_control, W = full.worlds.physics_per_control, full.n_control, full.worlds.n_worlds
    assert full.steps_done == ppc * n_control * W
    least = ppc * (n_control * (W - p.sum()) + p.sum() * round(1.0 / task.control_dt))
    assert least < paused.steps_done < full.steps_done
    up = get_task("stand-up")
    assert Evaluator(up, 1, spec, conditions=draw(up, 2, 0, "train", 0), pause_down_s=0.5).pausing() == 0.0
    assert paused.pausing() == 1.0
