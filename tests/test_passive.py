"""The passive joint torque of [T] eq. 2.45 has one owner (musclesim/sim/passive.py): the native
dispatcher's compiled torque equals passive.torque at arbitrary poses, passive.stiffness is its
derivative, and the stability bound's passive stiffness is passive.stiffness of the bound rows."""

from __future__ import annotations

import math

import mujoco
import numpy as np
import pytest

from musclesim.sim import Simulation, passive


def test_closed_form_at_the_ends_of_the_range():
    s = passive.scale(10.0, 18.0)
    assert passive.torque(math.pi / 2, s, 18.0, math.pi / 2) == pytest.approx(-10.0, rel=1e-12)
    assert passive.torque(-math.pi / 2, s, 18.0, math.pi / 2) == pytest.approx(10.0, rel=1e-12)
    assert passive.torque(0.0, s, 18.0, math.pi / 2) == 0.0


@pytest.mark.parametrize("dev", [-0.9, -0.2, -1e-3, 1e-3, 0.3, 1.1])
def test_stiffness_is_minus_the_derivative(dev):
    s, shape, rng = passive.scale(10.0, 18.0), 18.0, math.pi / 2
    h = 1e-6
    fd = -(passive.torque(dev + h, s, shape, rng) - passive.torque(dev - h, s, shape, rng)) / (2 * h)
    assert passive.stiffness(dev, s, shape, rng) == pytest.approx(fd, rel=1e-6)


def test_native_torque_is_passive_torque():
    """The callback writes eq. 2.45 into the passive actuators at every mj_forward: at random poses
    of the 2-DoF arm (one row sums two joint angles) it equals passive.torque of the bound rows."""
    sim = Simulation.load("arm_2dof_ball", kind="hill_simple", activation=0.1)
    try:
        rows = sim.muscles.joint_passive
        assert rows.shape == (2, passive.WIDTH)
        rng = np.random.default_rng(3)
        for _ in range(5):
            sim.data.qpos[:] = sim.data.qpos + rng.uniform(-0.4, 0.4, sim.data.qpos.shape)
            mujoco.mj_forward(sim.model, sim.data)
            for row in rows:
                dev = passive.angle(row, sim.data.qpos) - row[passive.REST]
                want = passive.torque(dev, passive.scale(row[passive.T_MAX], row[passive.SHAPE]), row[passive.SHAPE],
                                      row[passive.RANGE])
                assert sim.data.ctrl[int(row[passive.ACT])] == want  # the same expression: the same bits
    finally:
        sim.close()
