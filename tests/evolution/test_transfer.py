"""Transfer to MuJoCo (evolution.transfer): the numpy reference of the controller computes what the
device computes on the same states, and a behaviour runs on MuJoCo's dog through it."""

import numpy as np
import pytest

from dog.controller import N_IN
from dog.kernels import DM_BODY, DM_LEG_Q, DM_PAW_G
from dog.worlds import DogWorlds, dog_index_map
from evolution.behaviours import load_behaviour
from evolution.transfer import NumpyController, run_mujoco, sensors

pytest.importorskip("mujoco")


def test_the_numpy_controller_matches_the_device_on_the_same_states():
    """Four walking dogs, 60 control periods into an episode (contacts made and broken, the CPG
    running): from each world's state, the numpy sensors equal the device's within 1e-4, and the
    numpy network and CPG give the device's servo targets and CPG state within 1e-4 rad after the
    next control period."""
    task, spec, genome = load_behaviour("walk")
    w = DogWorlds(4, spec, control_dt=task.control_dt, gait=task.gait)
    w.set_genomes(genome)
    w.set_lights(np.array([[0, 2.0, 0.5, 0.3] + [0] * 8, [0, -1.0, 1.0, 0.3] + [0] * 8] * 2, float))
    w.reset("stand", yaw_deg=[0, 90, 180, 270])
    w.run(60)
    dm = dog_index_map(w.model)
    sim = w.sim
    q, xpos, R = sim.qpos(), sim.body_pos(), sim.body_xmat()
    cpg0, lights, t = w.cpg_state(), [[0, 2.0, 0.5, 0.3] + [0] * 8, [0, -1.0, 1.0, 0.3] + [0] * 8] * 2, w.time
    paws = dm[DM_PAW_G:DM_PAW_G + 4]
    feet = np.zeros((4, 4))
    for k in range(4):
        for c in sim.contacts(k):
            for leg in range(4):
                if c["geom2"] == paws[leg] and c["body1"] == 0:
                    feet[k, leg] = 1.0
    w.control_step()
    b = dm[DM_BODY]
    for k in range(4):
        s, _ = sensors(t, lights[k], q[k], xpos[k, b], R[k, b].reshape(3, 3), feet[k], cpg0[k, 4:], dm[DM_LEG_Q:16])
        assert s.shape == (N_IN,)
        assert np.allclose(s, w.sensors()[k], atol=1e-4)
        ctl = NumpyController(spec, genome, dm, task.gait, task.control_dt)
        ctl.cpg.x, ctl.cpg.y = cpg0[k, None, :4].copy(), cpg0[k, None, 4:].copy()
        ctrl = ctl.control(s)
        assert np.allclose(ctrl, sim.ctrl()[k], atol=1e-4)
        assert np.allclose(np.concatenate([ctl.cpg.x[0], ctl.cpg.y[0]]), w.cpg_state()[k], atol=1e-4)


def test_a_behaviour_runs_in_mujoco_and_gives_outcomes():
    """The shipped walk on two named starts in MuJoCo: every outcome has the evaluator's keys, the
    dog moves (a controller drives it, the servos hold it up: it never falls through the ground),
    and a water task is refused with a one-line reason."""
    task, spec, genome = load_behaviour("walk")
    out = run_mujoco(task, spec, genome, task.evaluate[:2])
    assert len(out) == 2
    for o in out:
        assert {"success", "fell", "forward", "final_distance", "heading_change_deg"} <= set(o)
        assert o["distance"] > 0.05 and not o["diverged"]
    swim = load_behaviour("swim")
    with pytest.raises(ValueError, match="land tasks only"):
        run_mujoco(*swim, swim[0].evaluate[:1])
