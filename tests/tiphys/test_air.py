"""Air as a fluid (tiphys.air): buoyancy and drag from the water's per-triangle law, against
analytic results."""

import numpy as np
import pytest

import tiphys


def test_air_buoys_a_body_by_the_weight_of_the_air_it_displaces():
    """In air (tiphys.air), a 1 m sphere wholly in it feels rho_air g V upward within 0.1%, at 1 m
    and at 20 m (the depth below the medium's top does not matter), and nothing above the top."""
    R = 0.5
    b = tiphys.ModelBuilder(timestep=0.002)
    for z in (1.0, 20.0, 150.0):
        body = b.add_body(pos=(4 * z, 0, z))
        b.add_free_joint(body)
        b.add_geom(body, "sphere", size=(R,), density=0.2)
    m = b.finalize()
    sim = tiphys.Simulator(m, 1, water=tiphys.air(top=100.0, resolution=2))
    sim.forward()
    sim.step(1)
    F = sim.fluid_force()[0]
    V = 4 / 3 * np.pi * R ** 3
    want = 1.204 * 9.81 * V
    assert F[1, 2] == pytest.approx(want, rel=1e-3) and F[2, 2] == pytest.approx(want, rel=1e-3)
    assert abs(F[3, 2]) < 1e-9


def test_a_helium_balloon_at_neutral_weight_hovers_and_a_lighter_one_rises_to_terminal_speed():
    """A sphere whose mass is that of the air it displaces hovers (within 1 mm over 2 s); one of
    half that mass rises and reaches the terminal speed where drag balances the net lift,
    v = sqrt(2 (rho V - m) g / (rho cd_sphere A)) with the law's sphere coefficient cd / 2 = 0.5,
    within 5% after 20 s."""
    R, rho = 0.5, 1.204
    V, A = 4 / 3 * np.pi * R ** 3, np.pi * R ** 2
    b = tiphys.ModelBuilder(timestep=0.002)
    for k, frac in enumerate((1.0, 0.5)):
        body = b.add_body(pos=(3.0 * k, 0, 2.0))
        b.add_free_joint(body)
        b.add_geom(body, "sphere", size=(R,), density=frac * rho)
    m = b.finalize()
    sim = tiphys.Simulator(m, 1, water=tiphys.air(top=1000.0, resolution=2))
    sim.step(1000)
    assert abs(sim.body_pos()[0, 1, 2] - 2.0) < 1e-3
    sim.step(9000)
    v = sim.qvel()[0, 8]
    want = np.sqrt(2 * (rho * V - 0.5 * rho * V) * 9.81 / (rho * 0.5 * A))
    assert v == pytest.approx(want, rel=0.05)
