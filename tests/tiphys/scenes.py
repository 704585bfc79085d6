"""Small models shared by the engine tests."""

import os

import numpy as np

import tiphys
from tiphys.rotations import axis_angle_quat

CHAIN_XML = """
<mujoco model="chain">
  <compiler angle="degree"/>
  <option timestep="0.0005" gravity="0 0 -9.81"/>
  <worldbody>
    <body name="l1" pos="0 0 2">
      <joint name="j1" type="hinge" axis="0 1 0"/>
      <geom type="capsule" fromto="0 0 0 0.4 0 0" size="0.04" density="1000"/>
      <body name="l2" pos="0.4 0 0">
        <joint name="j2" type="hinge" axis="0 1 0"/>
        <geom type="capsule" fromto="0 0 0 0.3 0 0" size="0.03" density="1000"/>
        <body name="l3" pos="0.3 0 0">
          <joint name="j3" type="hinge" axis="0 0.6 0.8"/>
          <geom type="box" size="0.1 0.03 0.02" pos="0.1 0 0" density="800"/>
        </body>
      </body>
    </body>
  </worldbody>
</mujoco>
"""


def box_on_plane(mu: float, angle_deg: float, half=0.1, density=500.0):
    """A free box resting on a plane tilted by ``angle_deg`` about the world y axis."""
    b = tiphys.ModelBuilder(timestep=0.002)
    q = axis_angle_quat([0, 1, 0], np.deg2rad(angle_deg))
    b.add_ground(friction=mu, quat=q)
    box = b.add_body(pos=(0, 0, 0), quat=q)
    b.add_free_joint(box)
    b.add_geom(box, "box", size=(half, half, half), density=density, friction=mu)
    m = b.finalize()
    R = tiphys.rotations.quat_to_mat(q)
    qpos = np.concatenate([R @ np.array([0, 0, half]), q])
    return m, qpos


def kinetic_potential(sim, world=0):
    """Kinetic and potential energy of every world from body velocities (for energy checks)."""
    m = sim.model
    v = sim.body_velocity()[world]
    com = sim.body_com()[world]
    R = sim.body_xmat()[world]
    ke = pe = 0.0
    for b in range(1, m.nbody):
        w, vc = v[b, :3], v[b, 3:]
        I = R[b] @ m.body_inertia[b] @ R[b].T
        ke += 0.5 * m.body_mass[b] * vc @ vc + 0.5 * w @ I @ w
        pe += -m.body_mass[b] * (m.gravity @ com[b])
    return ke, pe


QUADRUPED = os.path.join(os.path.dirname(tiphys.__file__), "assets", "quadruped.xml")


def random_quadruped_state(sim, seed, z):
    """Put world 0 of a quadruped simulator in a random pose with its root near height ``z`` (m),
    some 2 m from the origin, with random joint angles within their ranges and random velocities
    (N(0, 1.5) per dof): across a surface at about that height, dry, wet and cut triangles occur."""
    rng = np.random.default_rng(seed)
    model = sim.model
    q = sim.qpos()
    q[0, :3] = (2.0 * rng.standard_normal(), 2.0 * rng.standard_normal(), z + 0.05 * rng.standard_normal())
    quat = rng.standard_normal(4)
    q[0, 3:7] = quat / np.linalg.norm(quat)
    lo, hi = model.jnt_range[1:, 0], model.jnt_range[1:, 1]
    q[0, 7:] = rng.uniform(np.maximum(lo, -1.0), np.minimum(hi, 1.0))
    sim.set_qpos(q)
    sim.set_qvel(rng.normal(0.0, 1.5, sim.qvel().shape))


def fluid_drag(A, n, xc, om, v0, u, rho, cd, cf, lin):
    """The fluid law's drag force and its moment about the origin on a flat part of area A, unit
    normal n, centroid xc, of a body turning at om whose origin point moves at v0, in a fluid of
    velocity u (tiphys/water.py, float64, world frame)."""
    v = v0 + np.cross(om, xc) - u
    vn = v @ n
    F = -lin * A * v - (0.5 * rho * cd * A * vn * vn * n if vn > 0 else 0.0)
    vt = v - vn * n
    F = F - 0.5 * rho * cf * A * np.linalg.norm(vt) * vt
    return F, np.cross(xc, F)
