"""One excitation rule (musclesim/sim/excitation.py) for a Simulation, a rollout's schedule and an
environment's action: NaN/inf refused, finite values outside [0, 1] clipped (MuJoCo's ctrlrange)."""

from __future__ import annotations

import numpy as np
import pytest

from musclesim.sim import Simulation, excitation, rollout


def test_hold_clips_finite_and_refuses_nan():
    out = np.zeros(3)
    excitation.hold([-0.5, 0.4, 1.5], out, ("a", "b", "c"))
    assert out.tolist() == [0.0, 0.4, 1.0]
    excitation.hold(0.25, out, ("a", "b", "c"))          # a scalar is every muscle's
    assert out.tolist() == [0.25] * 3
    for bad in ([0.1, np.nan, 0.2], [np.inf, 0, 0]):
        with pytest.raises(ValueError, match=r"not finite.*muscles: a, b, c"):
            excitation.hold(bad, out, ("a", "b", "c"))
    assert out.tolist() == [0.25] * 3                    # a refused value changes nothing
    with pytest.raises(ValueError, match=r"shape \(2,\); expected \(3,\)"):
        excitation.hold([0.1, 0.2], out, ("a", "b", "c"))


def test_schedule_by_the_same_rule():
    assert excitation.schedule(np.array([[-1.0, 0.5], [2.0, 1.0]])).tolist() == [[0.0, 0.5], [1.0, 1.0]]
    with pytest.raises(ValueError, match="finite"):
        excitation.schedule(np.array([[np.nan, 0.5]]))


def test_simulation_rollout_and_environment_follow_it():
    sim = Simulation.load("arm_1dof_ball", kind="hill_simple", activation=0.1)
    try:
        sim.set_excitation([1.7, -0.2])
        assert sim.excitation.tolist() == [1.0, 0.0]
        with pytest.raises(ValueError, match="not finite"):
            sim.set_excitation([np.nan, 0.1])
        a = rollout(sim, 0.002, excitation=[1.7, -0.2])
    finally:
        sim.close()
    sim = Simulation.load("arm_1dof_ball", kind="hill_simple", activation=0.1)
    try:
        b = rollout(sim, 0.002, excitation=[1.0, 0.0])   # the clipped schedule: the same run
    finally:
        sim.close()
    assert np.array_equal(a.excitation, b.excitation) and np.array_equal(a.force, b.force)
    from musclesim import envs

    env = envs.load("arm1dof", "stabilise", muscle="hill_simple", task_kwargs={"random": 0})
    try:
        env.physics.set_excitation([1.7, -0.2])
        assert env.physics.excitation().tolist() == [1.0, 0.0]
        with pytest.raises(ValueError, match="not finite"):
            env.physics.set_excitation([np.nan, 0.1])
    finally:
        env.close()


def test_a_plugin_simulation_follows_it_too():
    import musclesim  # noqa: F401 -- registers the plugins
    from musclesim.sim import PluginSimulation
    from musclesim.sim.plugin_model import load_plugin_model

    sim = PluginSimulation(load_plugin_model("arm_1dof_ball", kind="hill_simple", activation=0.1))
    sim.set_excitation([1.7, -0.2])
    assert sim.excitation.tolist() == [1.0, 0.0]
    sim.set_excitation(0.3)                              # a scalar is every muscle's
    assert sim.excitation.tolist() == [0.3, 0.3]
    with pytest.raises(ValueError, match="not finite"):
        sim.set_excitation([np.nan, 0.1])
    assert sim.excitation.tolist() == [0.3, 0.3]         # a refused value changes nothing
    with pytest.raises(ValueError, match=r"shape \(3,\); expected \(2,\)"):
        sim.set_excitation([0.1, 0.2, 0.3])
