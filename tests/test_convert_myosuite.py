"""MyoSuite's models (the myo-sim package, installed as data by scripts/_env.sh) converted by
musclesim.convert: the mapping check on every muscle (docs/models.md, "The mapping check").
myoElbow runs here; the larger models are marked slow (MUSCLESIM_SLOW=1)."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

import musclesim
from musclesim.muscles import create
from musclesim.sim import plugin
from musclesim.sim.convert import convert_with_report, isometric, mujoco_muscles
from musclesim.sim.convert_check import CURVE_BOUND, TENDONS, check_mapping

myo_sim = pytest.importorskip("myo_sim", reason="MyoSuite's models: pip install --no-deps myo-sim==0.2.4")

ELBOWS = ["myoelbow", "myoelbow_2dof"]
LARGE = [pytest.param(n, marks=pytest.mark.slow) for n in ("myohand", "myoarm", "myolegs", "myofullbody")]


def compiled(name):
    return myo_sim.load_spec(name).compile()


@pytest.mark.parametrize("name", ELBOWS + LARGE)
@pytest.mark.parametrize("tendon", sorted(TENDONS))
def test_the_converted_hill_muscle_peaks_where_mujocos_does(name, tendon):
    muscles = mujoco_muscles(compiled(name))
    assert muscles and all(mm.force > 0 for mm in muscles)
    for mm in muscles:
        r = check_mapping(mm, tendon)
        assert r.force_error <= 0.01, (mm.name, r.force_error)      # F_max at MuJoCo's optimal length
        assert r.peak_shift <= 0.01, (mm.name, r.peak_shift)        # the peak within 1 % of L0
        assert r.curve_error <= CURVE_BOUND, (mm.name, r.curve_error)
        assert np.all(r.force >= 0) and np.all(np.isfinite(r.force))


@pytest.mark.parametrize("name", ELBOWS)
def test_in_mujoco_the_converted_muscle_gives_the_checked_force(name):
    """The engine path: at full activation across the joints' range, each plugin muscle's force is the
    isometric force of the mapped muscle at MuJoCo's actuator length, and MuJoCo's own muscle differs
    from it by no more than the curve bound."""
    spec = myo_sim.load_spec(name)
    m0 = spec.compile()
    out, maps = convert_with_report(spec, "hill_expanded", {"*": {"tendon": "rigid", "initial_activation": 1.0}})
    m = out.compile()
    d, d0 = mujoco.MjData(m), mujoco.MjData(m0)
    rng = np.random.default_rng(1)
    lo, hi = m.jnt_range[:, 0], m.jnt_range[:, 1]
    for _ in range(5):
        q = lo + rng.uniform(0, 1, m.njnt) * (hi - lo)
        mujoco.mj_resetData(m, d)
        d.qpos[:] = d0.qpos[:] = q
        d0.act[:] = 1.0
        mujoco.mj_forward(m, d)
        mujoco.mj_forward(m0, d0)
        views = plugin.muscles(m, d)
        for mp in maps:
            i = mp.muscle.index
            assert d.actuator_length[i] == pytest.approx(d0.actuator_length[i], abs=1e-12)
            muscle = create("hill_expanded", **{**mp.values, "tendon": "rigid"})
            (expect,), _ = isometric(muscle, [d.actuator_length[i]], length_offset=mp.length_offset)
            assert views[mp.muscle.name].force == pytest.approx(expect, rel=1e-9)
            assert abs(d.actuator_force[i] - d0.actuator_force[i]) <= CURVE_BOUND * mp.muscle.force
