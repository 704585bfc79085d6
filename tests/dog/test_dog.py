"""The report's dog: its numbers, its joint table, its MJCF, and that its servos and shape work."""

import subprocess
import sys
import warnings

import numpy as np
import pytest

import tiphys
from dog.build import build_dog
from dog.spec import AXES, DENSITY, JOINT_TABLE, TOTAL_HEIGHT, TOTAL_LENGTH, TOTAL_MASS
from tiphys.fk import model_extent


@pytest.fixture(scope="module")
def dog():
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return build_dog()


def _part(jname):
    if jname.startswith(("neck", "torso")):
        return jname.split("_")[0]
    leg, seg, _ = jname.split("_")
    if seg == "root":
        return "leg_root"
    return ("front_" if leg.endswith("f") else "hind_") + seg


def test_size_mass_and_density_are_the_report_s(dog):
    """4.9 kg at a uniform 970 kg/m^3; 560 mm long and 365 mm tall standing (within 5 mm)."""
    assert dog.total_mass == pytest.approx(TOTAL_MASS, rel=1e-6)
    assert np.allclose(dog.body_mass[1:] / np.array([dog.geom_volume[dog.geom_body == b].sum()
                                                     for b in range(1, dog.nbody)]), DENSITY)
    q = dog.keyframe("stand")["qpos"]
    length = model_extent(dog, q, (1, 0, 0)) + model_extent(dog, q, (-1, 0, 0))
    assert length == pytest.approx(TOTAL_LENGTH, abs=0.005)
    assert model_extent(dog, q, (0, 0, 1)) == pytest.approx(TOTAL_HEIGHT, abs=0.005)
    assert model_extent(dog, q, (0, 0, -1)) == pytest.approx(0.0, abs=1e-3)  # standing on the ground


def test_joint_table(dog):
    """22 hinges, each with the table's axis and range, and a position servo on every one."""
    hinges = [j for j in range(dog.njnt) if dog.jnt_type[j] == 3]
    assert len(hinges) == 22 and dog.nu == 22
    seen = set()
    for j in hinges:
        name = dog.jnt_names[j]
        part, ax = _part(name), name.split("_")[-1]
        lo, hi = JOINT_TABLE[part][ax]
        np.testing.assert_allclose(np.rad2deg(dog.jnt_range[j]), (lo, hi), atol=1e-9)
        np.testing.assert_allclose(dog.jnt_axis[j], AXES[ax])
        seen.add((part, ax))
    assert seen == {(p, a) for p, axes in JOINT_TABLE.items() for a in axes}
    assert sorted(dog.jnt_names[dog.act_jnt[u]] for u in range(dog.nu)) == sorted(dog.jnt_names[j] for j in hinges)


def test_postures_are_within_limits_and_distinct(dog):
    """Every named posture respects the joint table and the four differ."""
    keys = {k: dog.keyframe(k)["qpos"] for k in ("stand", "lie-right", "prone", "splits")}
    for q in keys.values():
        for j in range(1, dog.njnt):
            v = q[dog.jnt_qposadr[j]]
            assert dog.jnt_range[j, 0] - 1e-9 <= v <= dog.jnt_range[j, 1] + 1e-9
    flat = [np.round(q[7:], 6).tobytes() + np.round(q[3:7], 6).tobytes() for q in keys.values()]
    assert len(set(flat)) == 4


def test_export_mjcf_loads_in_mujoco_and_tiphys(tmp_path, dog):
    """`dogevo export-mjcf DIR` writes DIR/dog.xml; MuJoCo loads it with the same total mass (1e-6),
    joint ranges and posture keyframes, and tiphys loads the same model back."""
    mujoco = pytest.importorskip("mujoco")
    r = subprocess.run([sys.executable, "-m", "evolution.cli", "export-mjcf", str(tmp_path)], capture_output=True,
                       text=True, timeout=300)
    assert r.returncode == 0, r.stderr
    path = tmp_path / "dog.xml"
    mm = mujoco.MjModel.from_xml_path(str(path))
    assert mm.body_mass.sum() == pytest.approx(dog.total_mass, rel=1e-6)
    np.testing.assert_allclose(mm.jnt_range, dog.jnt_range, atol=1e-9)
    assert [mm.key(i).name for i in range(mm.nkey)] == list(dog.keyframes)
    np.testing.assert_allclose(mm.key_qpos[0], dog.keyframe("stand")["qpos"], atol=1e-9)
    assert mm.nu == 22
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        back = tiphys.load_mjcf(str(path))
    np.testing.assert_allclose(back.body_mass, dog.body_mass, rtol=1e-9)
    np.testing.assert_allclose(back.jnt_range, dog.jnt_range, atol=1e-9)


def test_standing_posture_is_held_for_ten_seconds(dog):
    """Held by its servos alone, the standing dog stays up for 10 s: torso height within 1 cm, tilt < 5 deg."""
    sim = tiphys.Simulator(dog, 1)
    sim.set_keyframe("stand")
    z0 = sim.qpos()[0, 2]
    sim.step(5000)
    R = sim.body_xmat()[0, 1]
    assert not sim.failed()[0]
    assert abs(sim.qpos()[0, 2] - z0) < 0.01
    assert np.rad2deg(np.arccos(R[2, 2])) < 5.0


def test_lie_right_rests_on_its_side(dog):
    """From `lie-right` the dog settles on its right side: its left side (body +y) stays up, it is still."""
    sim = tiphys.Simulator(dog, 1)
    sim.set_keyframe("lie-right")
    sim.step(1500)
    R = sim.body_xmat()[0, 1]
    assert R[2, 1] > 0.9
    assert np.abs(sim.qvel()[0]).max() < 0.01


def test_floats_with_submerged_fraction_097():
    """In water the dog (970 kg/m^3) floats with 0.97 +- 0.01 of its volume submerged (mean over 2 s)."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        dog = build_dog(ground=False)
    sim = tiphys.Simulator(dog, 1, water=tiphys.Water(linear=50.0))
    sim.set_keyframe("stand")
    q = sim.qpos()
    q[0, 2] = 0.0
    sim.set_qpos(q)
    sim.step(3000)
    fr = []
    for _ in range(20):
        sim.step(50)
        fr.append((sim.submerged_fraction()[0] * sim.body_volume).sum() / sim.body_volume.sum())
    assert np.mean(fr) == pytest.approx(0.97, abs=0.01)
