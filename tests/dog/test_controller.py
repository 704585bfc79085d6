"""The on-device controller: ANN and CPG against numpy references, sensors against known poses."""

import numpy as np
import pytest

import tiphys
from dog import light
from dog.controller import IN_FEET, IN_HEIGHT, IN_LIGHT, IN_TILT, IN_WATER, N_OUT, ControllerSpec, ann_forward
from dog.cpg import CPG, CPGParams
from dog.worlds import DogWorlds


@pytest.fixture(scope="module")
def worlds():
    return DogWorlds(3)


def test_genome_length_is_reported():
    """The genome is one flat vector: (35*16 + 16) + (16*20 + 20) = 916 values for one hidden layer of 16."""
    assert ControllerSpec().genome_length == 916
    assert ControllerSpec(hidden=(8, 8)).genome_length == 35 * 8 + 8 + 8 * 8 + 8 + 8 * 20 + 20


def test_device_ann_matches_numpy(worlds):
    """For known genomes and the sensed inputs, the device ANN's outputs equal a plain numpy forward pass."""
    rng = np.random.default_rng(1)
    G = rng.normal(0, 0.5, (3, worlds.spec.genome_length))
    worlds.set_genomes(G)
    worlds.reset("stand")
    worlds.run(3)
    np.testing.assert_allclose(worlds.raw_outputs(), ann_forward(worlds.spec, G, worlds.sensors()), atol=1e-5)


def test_report_interface_reads_its_sensors_and_ties_its_outputs():
    """The report's interface: 25 inputs (light, tilt, leg joint angles) and 9 outputs, 569 genes for
    16 hidden units; on the device its raw outputs equal the numpy pass, every leg shares output 0's
    amplitude, the abductions hold the neutral splay and the stride offsets 0, and the sensors it
    does not read (feet, height, CPG phases) change nothing."""
    from dog.controller import IN_CPG, NEUTRAL_ABD_RAW, OUT_ABD, OUT_MU, OUT_OFFSET

    spec = ControllerSpec(interface="report")
    assert spec.layers == (25, 16, 9) and spec.genome_length == 25 * 16 + 16 + 16 * 9 + 9
    rng = np.random.default_rng(2)
    G = rng.normal(0, 0.5, (3, spec.genome_length))
    w = DogWorlds(3, spec)
    w.set_genomes(G)
    w.reset("stand")
    w.run(3)
    raw = w.raw_outputs()
    np.testing.assert_allclose(raw, ann_forward(spec, G, w.sensors()), atol=1e-5)
    np.testing.assert_allclose(raw[:, OUT_MU:OUT_MU + 4], raw[:, [OUT_MU]] * np.ones(4), atol=0)
    np.testing.assert_allclose(raw[:, OUT_ABD:OUT_ABD + 4], NEUTRAL_ABD_RAW * np.array([[1, -1, 1, -1]] * 3), atol=1e-6)
    np.testing.assert_allclose(raw[:, OUT_OFFSET:OUT_OFFSET + 4], 0.0, atol=0)
    s = w.sensors()
    t = s.copy()
    t[:, IN_FEET:IN_CPG + 4] += 0.7
    t[:, IN_HEIGHT] -= 0.3
    np.testing.assert_allclose(ann_forward(spec, G, t), ann_forward(spec, G, s), atol=0)
    with pytest.raises(ValueError, match="unknown controller interface"):
        ControllerSpec(interface="mujoco")


@pytest.mark.parametrize("gait", ["trot", "gallop"])
def test_device_cpg_matches_numpy_rk4(gait):
    """With fixed outputs (so fixed mu and frequencies), the device CPG follows the numpy RK4 CPG, for
    a sign-matrix gait and for gallop's rotation coupling (sum over j != i of R_ij z_j - z_i)."""
    worlds = DogWorlds(3, gait=gait)
    raw = np.zeros((3, N_OUT))
    raw[:, :4] = [[0.2, -0.3, 0.5, 0.0], [0.0] * 4, [-0.5, 0.5, -0.5, 0.5]]
    raw[:, 4], raw[:, 5] = [-0.5, 0.0, 0.3], [0.2, 0.6, -0.4]
    worlds.set_raw_outputs(raw)
    worlds.reset("stand")
    x0 = worlds.cpg_state()
    ref = CPG(3, CPGParams(gait=gait))
    ref.x, ref.y = x0[:, :4].copy(), x0[:, 4:].copy()
    u = 0.5 * (raw + 1)
    mu = 0.36 * u[:, :4]
    wst, wsw = np.pi + 5 * np.pi * u[:, 4:5], np.pi + 5 * np.pi * u[:, 5:6]
    for _ in range(100):
        worlds.control_step()
        ref.step(worlds.control_dt, mu, wst, wsw)
    np.testing.assert_allclose(worlds.cpg_state(), np.concatenate([ref.x, ref.y], axis=1), atol=1e-4)


def test_plain_sine_generator_on_the_device():
    """The ablations' sine oscillator: every leg's state lies on the circle of radius sqrt(mu) and
    turns at omega = 2 w_st w_sw / (w_st + w_sw) per second, keeping the gait's phase offsets exactly
    (no coupling dynamics); the device equals dog.cpg.sine_step."""
    w = DogWorlds(2, cpg=CPGParams(gait="trot", oscillator="sine"))
    raw = np.zeros((2, N_OUT))
    raw[:, :4] = [[0.2, -0.3, 0.5, 0.0], [-0.5, 0.5, -0.5, 0.5]]
    raw[:, 4], raw[:, 5] = [-0.5, 0.3], [0.2, -0.4]
    w.set_raw_outputs(raw)
    w.reset("stand")
    s0 = w.cpg_state()
    u = 0.5 * (raw + 1)
    mu = 0.36 * u[:, :4]
    wst, wsw = np.pi + 5 * np.pi * u[:, 4:5], np.pi + 5 * np.pi * u[:, 5:6]
    n = 50
    for _ in range(n):
        w.control_step()
    s = w.cpg_state()
    x, y = s[:, :4], s[:, 4:]
    np.testing.assert_allclose(np.hypot(x, y), np.sqrt(mu), rtol=1e-4)
    omega = 2 * wst * wsw / (wst + wsw)
    turned = np.angle(np.exp(1j * (np.arctan2(y, x) - np.arctan2(s0[:, 4:], s0[:, :4]) - omega * n * w.control_dt)))
    np.testing.assert_allclose(turned, 0.0, atol=1e-3)
    ref = CPG(2, CPGParams(gait="trot", oscillator="sine"))
    ref.x, ref.y = s0[:, :4].copy(), s0[:, 4:].copy()
    for _ in range(n):
        ref.step(w.control_dt, mu, wst, wsw)
    np.testing.assert_allclose(s, np.concatenate([ref.x, ref.y], axis=1), atol=1e-4)


def test_load_feedback_holds_loaded_legs_in_stance():
    """With full load feedback, an oscillator at the end of stance (y <= 0) whose foot is loaded never
    moves further into the swing half during a control period; without feedback it does. The device
    CPG equals the numpy one fed the same contacts in both cases."""
    violations = {}
    for fb in (0.0, 1.0):
        w = DogWorlds(1, cpg=CPGParams(gait="trot", feedback=fb))
        raw = np.zeros((1, N_OUT))
        raw[:, :4] = -0.9  # small amplitude: the dog stays standing, feet loaded
        w.set_raw_outputs(raw)
        w.reset("stand")
        ref = CPG(1, CPGParams(gait="trot", feedback=fb))
        s0 = w.cpg_state()
        ref.x, ref.y = s0[:, :4].copy(), s0[:, 4:].copy()
        y_prev, bad = s0[0, 4:], 0
        for _ in range(100):
            w.control_step()
            feet = w.sensors()[:, IN_FEET:IN_FEET + 4]
            ref.step(w.control_dt, 0.018, 3.5 * np.pi, 3.5 * np.pi, feet)
            y = w.cpg_state()[0, 4:]
            bad += int(np.sum((feet[0] == 1) & (y_prev <= 0) & (y < y_prev - 1e-6)))
            y_prev = y
        np.testing.assert_allclose(w.cpg_state(), np.concatenate([ref.x, ref.y], axis=1), atol=1e-4)
        violations[fb] = bad
    assert violations[1.0] == 0
    assert violations[0.0] > 10


def test_sensors_of_a_standing_dog(worlds):
    """Standing: upright tilt (sin theta_x = sin theta_z = 1 within 1e-3), torso height 0.23 m, four paws
    on the ground, not in water; a light 2 m ahead is at distance 2 and bearing 0, one 2 m to the left
    at bearing +90 degrees, one behind at 180 degrees."""
    worlds.set_raw_outputs(np.zeros((3, N_OUT)))
    worlds.set_lights(np.stack([light.fixed(2.0, 0.0), light.fixed(0.0, 2.0), light.fixed(-2.0, 0.0)]))
    worlds.reset("stand")
    worlds.run(2)
    s = worlds.sensors()
    assert np.allclose(s[:, IN_TILT:IN_TILT + 2], 1.0, atol=1e-3)
    assert np.allclose(s[:, IN_HEIGHT] * 0.3, 0.23, atol=0.01)
    assert np.all(s[:, IN_FEET:IN_FEET + 4] == 1.0) and np.all(s[:, IN_WATER] == 0)
    bearing = np.rad2deg(np.arctan2(s[:, IN_LIGHT + 2], s[:, IN_LIGHT + 1]))
    np.testing.assert_allclose(s[:, IN_LIGHT] * 5.0, [2.0, 2.0, 2.0], atol=0.02)
    np.testing.assert_allclose(np.abs(bearing), [0, 90, 180], atol=2.0)
    assert bearing[1] > 0  # to the left is positive
    assert s[1, IN_LIGHT + 3] > s[1, IN_LIGHT + 4]  # the left intensity is the larger one


def test_lying_on_the_right_side_is_sensed_as_rolled(worlds):
    """On its right side the roll is +90 degrees and sin theta_x (eq. 9) is near 0."""
    worlds.set_raw_outputs(np.zeros((3, N_OUT)))
    worlds.reset("lie-right")
    worlds.run(1)
    s = worlds.sensors()
    assert np.allclose(s[:, IN_TILT + 2], 1.0, atol=0.1)
    assert np.all(np.abs(s[:, IN_TILT]) < 0.15)


def test_moving_lights_follow_their_paths(worlds):
    """Line, circle and waypoint lights are where dog.light.position puts them at the current time."""
    rows = np.stack([light.line(1.0, -1.0, 0.2, 0.1), light.circle(0.0, 0.0, 1.5, 0.5, 0.3),
                     light.waypoints([(0, 0), (1, 0), (1, 1)], 0.4)])
    worlds.set_raw_outputs(np.zeros((3, N_OUT)))
    worlds.set_lights(rows)
    worlds.reset("stand")
    worlds.run(150)
    t_sensed = worlds.time - worlds.control_dt  # sensors were read at the start of the last period
    for w in range(3):
        np.testing.assert_allclose(worlds.light_positions()[w], light.position(rows[w], t_sensed), atol=1e-4)


def test_water_sensor():
    """A dog dropped in water senses that its torso is in water."""
    w = DogWorlds(1, water=tiphys.Water())
    w.set_raw_outputs(np.zeros((1, N_OUT)))
    w.reset("stand")
    q = w.sim.qpos()
    q[0, 2] = 0.0
    w.sim.set_qpos(q)
    w.run(5)
    assert w.sensors()[0, IN_WATER] == 1.0


def test_neutral_genome_stands_with_legs_splayed(worlds):
    """The neutral genome (evolution's starting mean) holds the dog on its feet for 8 s of its small
    trot: never fallen (cos roll + cos pitch >= 1.8), torso above 0.18 m, and every leg abducted
    outwards by 21 degrees (left legs positive root_x, right legs negative)."""
    from dog.controller import IN_JOINTS, OUT_ABD, neutral_genome

    g = neutral_genome(worlds.spec)
    raw = ann_forward(worlds.spec, g, np.zeros(35))
    assert np.allclose(np.rad2deg(np.deg2rad(30) * raw[OUT_ABD:OUT_ABD + 4]), [21, -21, 21, -21])
    worlds.set_genomes(np.repeat(g[None], 3, axis=0))
    worlds.reset("stand", yaw_deg=[0.0, 120.0, 240.0])
    worst_tilt, lowest = 2.0, 1.0
    for _ in range(400):
        worlds.control_step()
        s = worlds.sensors()
        worst_tilt = min(worst_tilt, float(np.min(s[:, IN_TILT] + s[:, IN_TILT + 1])))
        lowest = min(lowest, float(np.min(s[:, IN_HEIGHT] * 0.3)))
    assert worst_tilt >= 1.8 and lowest > 0.18
    root_x = s[:, IN_JOINTS:IN_JOINTS + 16:4] * 90.0
    assert np.all(np.sign(root_x) == [1, -1, 1, -1])
