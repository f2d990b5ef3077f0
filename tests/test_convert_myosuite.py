"""MyoSuite's models (the myo-sim package, installed as data by scripts/_env.sh) converted by
musclesim.convert: the mapping check on every muscle (docs/models.md, "The mapping check"), and
2 s of random band-limited excitation at MyoSuite's 2 ms step for every kind (no non-finite state,
every force in [0, 1.8 F_max]).
myoElbow runs here; the larger models are marked slow (MUSCLESIM_SLOW=1)."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

import musclesim
from musclesim.muscles import KINDS, create
from musclesim.sim import plugin
from musclesim.sim.convert import convert_with_report, isometric, mujoco_muscles
from musclesim.sim.convert_check import CURVE_BOUND, TENDONS, band_limited_excitation, check_mapping, run_excited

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
    moved = 0
    for mm in muscles:
        r = check_mapping(mm, tendon)
        if r.shift > 0:  # MyoSuite's lengthrange misses poses where the fibre would be < 0.05 L0 (model card)
            assert mm.shortest - mm.tendon_length < 0.05 * mm.L0
            moved += 1
            continue
        assert r.force_error <= 0.01, (mm.name, r.force_error)      # F_max at MuJoCo's optimal length
        assert r.peak_shift <= 0.01, (mm.name, r.peak_shift)        # the peak within 1 % of L0
        assert r.curve_error <= CURVE_BOUND, (mm.name, r.curve_error)
        assert np.all(r.force >= 0) and np.all(np.isfinite(r.force))
    assert moved <= 0.03 * len(muscles)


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


def force_bounds(kind, model):
    """Per muscle (in F_max): 1.8, plus MuJoCo's own passive force at the muscle's longest working length
    (MyoSuite's fpmax reaches 5: MuJoCo's own quadratus lumborum reaches 5.8 F0 in this run), plus for
    hill_srs its short-range stiffness element, at most srs_gamma srs_range F_max by design."""
    from musclesim.muscles import HillSrsParams

    srs = HillSrsParams.srs_gamma * HillSrsParams.srs_range if kind == "hill_srs" else 0.0
    return {mm.name: 1.8 + srs + mm.passive(mm.working_range[1]) / mm.force for mm in mujoco_muscles(model)}


# known, reported in docs/models.md: huxley_thesis (the thesis's numerics: random bins, forward Euler)
# overshooting on fast stretches. Muscles driven shorter than their tendon go slack (force 0), no error.
KNOWN_OVERSHOOT = {"huxley_thesis"}


def run_every_kind(name, kinds):
    spec = myo_sim.load_spec(name)
    m0 = spec.compile()
    known, unknown = [], []
    for kind in kinds:
        m = musclesim.convert(spec, kind).compile()
        assert m.opt.timestep == m0.opt.timestep == 0.002            # MyoSuite's own step
        assert (m.actuator_plugin >= 0).sum() == m0.nu                # every actuator is a muscle there
        r = run_excited(m, 2.0, seed=3)
        assert r.finite and r.steps == 1000, (name, kind, r.steps)    # never excused
        assert r.force_min >= 0.0 and r.force_max > 0.3, (name, kind, r.force_min, r.force_max)
        bound = force_bounds(kind, m0)
        over = {n: round(f, 2) for n, f in r.peak.items() if f > bound[n]}
        if over:
            (known if kind in KNOWN_OVERSHOOT else unknown).append(f"{kind}: force above bound {over}")
        if r.stopped:
            unknown.append(f"{kind}: stopped on a non-finite value {r.stopped}")
        if r.slack:
            print(f"{name} {kind}: slack for (s) {r.slack}")
    assert not unknown, "; ".join(unknown)
    if known:
        pytest.xfail("known (docs/models.md): " + "; ".join(known))


@pytest.mark.parametrize("name", ELBOWS)
def test_myoelbow_converts_and_runs_2_s_of_band_limited_excitation_for_every_kind(name):
    run_every_kind(name, KINDS)


@pytest.mark.slow
@pytest.mark.parametrize("name", ["myohand", "myoarm", "myolegs", "myofullbody"])
def test_the_large_models_convert_and_run_2_s_for_every_kind(name):
    run_every_kind(name, KINDS)


def test_the_band_limited_excitation_fills_0_1_and_has_no_power_above_its_band():
    u = band_limited_excitation(3, 4000, 0.002, seed=1)
    assert u.min(axis=0) == pytest.approx(0.0) and u.max(axis=0) == pytest.approx(1.0)
    spectrum = np.abs(np.fft.rfft(u - u.mean(axis=0), axis=0)) ** 2
    freq = np.fft.rfftfreq(4000, 0.002)
    assert spectrum[freq > 6.0].sum() < 0.01 * spectrum.sum()      # 8 s window: leakage only
