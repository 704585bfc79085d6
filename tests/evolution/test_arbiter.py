"""The evolved arbiter: a network chooses behaviours on the device exactly as the equivalent rule
would, and its evolution is logged, checkpointed and resumable."""

import json

import numpy as np
import pytest

from evolution.composition.arbiter import evolve_arbiter
from evolution.composition.arbiter_net import ArbiterSpec, load_arbiter, save_arbiter
from evolution.composition.compose import Composer, CompositionError
from evolution.composition.kernels import ARB_IN, Q_TIME
from tests.evolution.test_compose import _comp

TRAIN = """
[[train]]
yaw_deg = 45.0
light = [1.0, 1.5]
"""


def _time_switch_arbiter(duration):
    """Weights that score 'bold' (behaviour 1) above 'calm' exactly when time > 0.51 s."""
    spec = ArbiterSpec(2)
    g = np.zeros(spec.genome_length)
    H = spec.hidden
    g[0 * ARB_IN + Q_TIME] = 50.0  # hidden unit 0 sees time / duration
    g[H * ARB_IN + 0] = -50.0 * 0.51 / duration
    o2 = H * ARB_IN + H
    g[o2 + 1 * H + 0] = 1.0  # bold's score is that unit; calm's is 0
    return spec, g


def test_a_network_arbiter_reproduces_the_rule_it_encodes(tmp_path):
    """An arbiter whose weights encode 'time > 0.51 s -> bold' gives the same behaviour sequence and
    bit-identical servo targets as the rule 'time > 0.5' on a 0.02 s control grid (same dwell, same
    blend: only the choosing differs)."""
    comp = _comp(tmp_path, 0.3)
    spec, g = _time_switch_arbiter(comp.duration_s)
    save_arbiter(tmp_path / "arb.npz", spec, g)
    from dataclasses import replace

    ruled, netted = Composer(comp), Composer(replace(comp, arbiter=str(tmp_path / "arb.npz")))
    a, b = [], []
    out_r = ruled.run(on_step=lambda ev: a.append(ev.worlds.sim.ctrl()))
    out_n = netted.run(on_step=lambda ev: b.append(ev.worlds.sim.ctrl()))
    assert [o["behaviours"] for o in out_r] == [o["behaviours"] for o in out_n] == [[["calm", 0.0], ["bold", 0.52]]] * 2
    assert np.array_equal(np.array(a), np.array(b))
    assert load_arbiter(str(tmp_path / "arb.npz"))[0] == spec


def test_arbiter_evolution_resumes_exactly_and_needs_train_conditions(tmp_path):
    """Two generations in one go and one generation then --resume give the same log and the same
    best arbiter; the summary's success is measured on the evaluation conditions; a composition
    without [[train]] is refused with a one-line error."""
    comp = _comp(tmp_path, 0.3, TRAIN)
    with pytest.raises(CompositionError, match="train"):
        evolve_arbiter(_comp(tmp_path, 0.2), str(tmp_path / "x"), population=8, generations=1)
    s2 = evolve_arbiter(comp, str(tmp_path / "a"), population=8, generations=2, seed=3)
    evolve_arbiter(comp, str(tmp_path / "b"), population=8, generations=1, seed=3)
    evolve_arbiter(comp, str(tmp_path / "b"), population=8, generations=2, seed=3, resume=True)
    log = [(tmp_path / d / "log.jsonl").read_text().splitlines() for d in "ab"]
    assert len(log[0]) == 2
    strip = [[{k: v for k, v in json.loads(ln).items() if k != "elapsed_s"} for ln in lg] for lg in log]
    assert strip[0] == strip[1]
    assert np.array_equal(load_arbiter(str(tmp_path / "a"))[1], load_arbiter(str(tmp_path / "b"))[1])
    assert len(s2["evaluation_conditions"]) == 2
    assert s2["success_rate"] == np.mean([o["success"] for o in s2["evaluation_conditions"]])
