"""The MJCF loader: the same file gives MuJoCo's model, and bad files give a clear error with the line."""

import numpy as np
import pytest
import trimesh

import tiphys
from tiphys import MJCFError

FULL = """<mujoco model="full">
  <compiler angle="degree" meshdir="."/>
  <option timestep="0.004" gravity="0 0 -9.8"/>
  <default>
    <geom density="900" friction="0.7"/>
    <joint damping="0.1"/>
    <default class="leg">
      <geom type="capsule" size="0.02"/>
      <joint type="hinge" range="-40 60" armature="0.01"/>
    </default>
  </default>
  <asset><mesh name="tet" file="tet.stl"/></asset>
  <worldbody>
    <geom name="floor" type="plane" size="5 5 0.1"/>
    <light pos="0 0 3"/>
    <body name="torso" pos="0 0 0.4" euler="0 0 30">
      <freejoint name="root"/>
      <geom type="box" size="0.2 0.1 0.05"/>
      <geom type="mesh" mesh="tet" pos="0.2 0 0"/>
      <site name="s" pos="0 0 0"/>
      <body name="leg" childclass="leg" pos="0.15 0 -0.05">
        <joint name="hip_x" axis="1 0 0"/>
        <joint name="hip_z" axis="0 0 1"/>
        <geom fromto="0 0 0 0 0 -0.15"/>
        <body name="shin" pos="0 0 -0.15" quat="1 0 0 0">
          <joint name="knee" axis="0 1 0" range="-100 10"/>
          <geom type="cylinder" fromto="0 0 0 0 0 -0.12" size="0.015"/>
          <geom type="ellipsoid" size="0.03 0.02 0.01" pos="0 0 -0.13"/>
          <geom type="sphere" size="0.02" pos="0 0 -0.14" mass="0.05"/>
        </body>
      </body>
      <body name="ball" pos="-0.2 0 0">
        <joint type="ball"/>
        <inertial pos="0 0 0.01" mass="0.3" diaginertia="0.001 0.002 0.003"/>
      </body>
    </body>
  </worldbody>
  <actuator>
    <position name="a_hip_x" joint="hip_x" kp="20" kv="0.5" ctrlrange="-0.5 0.5" forcerange="-3 3"/>
    <motor name="a_knee" joint="knee" gear="2" ctrlrange="-1 1"/>
  </actuator>
  <keyframe><key name="crouch" qpos="0 0 0.3 1 0 0 0 0.1 0.2 -0.5 1 0 0 0" ctrl="0.1 0"/></keyframe>
</mujoco>
"""


@pytest.fixture
def full_xml(tmp_path):
    trimesh.creation.cone(radius=0.03, height=0.05, sections=12).export(tmp_path / "tet.stl")
    p = tmp_path / "full.xml"
    p.write_text(FULL)
    return p


def test_same_file_same_model_as_mujoco(full_xml):
    """Bodies, masses, inertias, joints, ranges, dof addresses, actuators and keyframes loaded by tiphys
    equal MuJoCo's for a file using defaults, childclass, fromto, meshes, inertial, ball and free joints."""
    mujoco = pytest.importorskip("mujoco")
    mm = mujoco.MjModel.from_xml_path(str(full_xml))
    m = tiphys.load_mjcf(str(full_xml))
    assert (m.nbody, m.njnt, m.nq, m.nv, m.nu) == (mm.nbody, mm.njnt, mm.nq, mm.nv, mm.nu)
    np.testing.assert_allclose(m.body_mass, mm.body_mass, rtol=1e-6)
    np.testing.assert_array_equal(m.body_parent[1:], mm.body_parentid[1:])
    np.testing.assert_array_equal(m.jnt_type, mm.jnt_type)
    np.testing.assert_array_equal(m.jnt_qposadr, mm.jnt_qposadr)
    np.testing.assert_array_equal(m.jnt_dofadr, mm.jnt_dofadr)
    np.testing.assert_allclose(m.jnt_range, mm.jnt_range, atol=1e-12)
    np.testing.assert_allclose(m.dof_damping, mm.dof_damping)
    np.testing.assert_allclose(m.dof_armature, mm.dof_armature)
    for b in range(1, m.nbody):  # principal moments of inertia (MuJoCo stores them diagonalised)
        np.testing.assert_allclose(np.sort(np.linalg.eigvalsh(m.body_inertia[b])), np.sort(mm.body_inertia[b]),
                                   rtol=1e-5, atol=1e-12)
    assert m.timestep == mm.opt.timestep
    np.testing.assert_allclose(m.keyframe("crouch")["qpos"], mm.key_qpos[0])
    np.testing.assert_allclose(m.act_kp, [20.0, 0.0])
    np.testing.assert_allclose(m.act_gear, mm.actuator_gear[:, 0])
    np.testing.assert_allclose(m.act_forcerange[0], mm.actuator_forcerange[0])


def test_same_file_same_kinematics_as_mujoco(full_xml):
    """For the keyframe pose, body positions and orientations equal MuJoCo's forward kinematics."""
    mujoco = pytest.importorskip("mujoco")
    mm = mujoco.MjModel.from_xml_path(str(full_xml))
    md = mujoco.MjData(mm)
    mujoco.mj_resetDataKeyframe(mm, md, 0)
    md.qpos[10:14] = [0.9, 0.1, 0.3, 0.2]
    mujoco.mj_forward(mm, md)
    sim = tiphys.Simulator(tiphys.load_mjcf(str(full_xml)), 1)
    sim.set_qpos(md.qpos)
    np.testing.assert_allclose(sim.body_pos()[0], md.xpos, atol=1e-5)
    q = sim.body_quat()[0] * np.sign(sim.body_quat()[0, :, :1]) * np.sign(md.xquat[:, :1])
    np.testing.assert_allclose(q, md.xquat, atol=1e-5)
    np.testing.assert_allclose(sim.body_com()[0], md.xipos, atol=1e-5)


@pytest.mark.parametrize("body,needle,line", [
    ("<body><joint type='hinge' stiffness='5'/></body>", "stiffness", 3),
    ("<body>\n<geom type='sphere' size='0.1' solref='0.02 1'/></body>", "solref", 4),
    ("<body><geom type='hfield'/></body>", "hfield", 3),
    ("<body><weld/></body>", "weld", 3),
    ("<body><geom type='sphere' size='abc'/></body>", "not a list of numbers", 3),
    ("<body><geom type='box' size='0.1'/></body>", "3 size values", 3),
    ("<body><joint type='hinge' range='10 -10'/><geom size='0.1'/></body>", "range", 3),
    ("<body><geom size='0.1'/>", "malformed XML", 4),
])
def test_malformed_mjcf_names_problem_and_line(body, needle, line):
    """Unsupported attributes and elements, bad numbers and broken XML raise MJCFError 'file:line: ...'."""
    xml = f"<mujoco>\n<worldbody>\n{body}\n</worldbody>\n</mujoco>"
    with pytest.raises(MJCFError) as e:
        tiphys.load_mjcf(xml)
    msg = str(e.value)
    assert needle in msg
    assert msg.startswith(f"<string>:{line}:")
    assert "\n" not in msg


def test_a_keyframe_of_the_wrong_size_names_its_line():
    """A keyframe whose qpos does not fit the model is refused at the line of its <key>."""
    xml = ("<mujoco>\n<worldbody><body><freejoint/><geom type='sphere' size='0.1'/></body></worldbody>\n"
           "<keyframe>\n<key name='k' qpos='1 2 3'/>\n</keyframe>\n</mujoco>")
    with pytest.raises(MJCFError, match=r"^<string>:4: keyframe 'k': qpos has 3 values, the model needs 7$"):
        tiphys.load_mjcf(xml)


def test_missing_mesh_file_is_named(tmp_path):
    """A mesh asset whose file does not exist gives an error naming the file."""
    p = tmp_path / "m.xml"
    p.write_text("<mujoco><asset><mesh file='nope.stl'/></asset><worldbody/></mujoco>")
    with pytest.raises(MJCFError, match="nope.stl not found"):
        tiphys.load_mjcf(str(p))


def test_open_mesh_is_refused(tmp_path):
    """A mesh that is not closed cannot give a volume or a mass: clear error naming the geom."""
    box = trimesh.creation.box()
    open_mesh = trimesh.Trimesh(box.vertices, box.faces[:-2])
    open_mesh.export(tmp_path / "open.stl")
    p = tmp_path / "m.xml"
    p.write_text("<mujoco><asset><mesh file='open.stl'/></asset><worldbody><body><freejoint/>"
                 "<geom name='shell' type='mesh' mesh='open'/></body></worldbody></mujoco>")
    with pytest.raises(MJCFError, match="not closed"):
        tiphys.load_mjcf(str(p))
