"""TR-BDF2, the engine plugin's default Hill_expanded step (musclesim.muscles.hill.hill_step_trbdf2):
its order of convergence, its L-stability (no ringing where the CE dynamics are stiff), its identity
with backward Euler where there are no CE dynamics, and the plugin's ``integrator`` key."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

import musclesim  # noqa: F401 -- registers the plugins
from musclesim.muscles import create, kernels as K
from musclesim.muscles.hill import hill_step_trbdf2
from musclesim.sim import plugin
from musclesim.sim.convert import convert
from musclesim.sim.errors import SpecError

F_MAX = 600.0


def _run(muscle, dt, t_end, length, excitation, integrator):
    """Forces and CE velocities at t = 0, dt, ..., t_end for a prescribed MTC length and excitation."""
    t = np.arange(int(round(t_end / dt)) + 1) * dt
    lm = length(t)
    s = muscle.initial_state(lm[0], excitation(0.0))
    f = np.empty(t.size)
    v = np.empty(t.size)
    out = np.empty(K.N_OUT)
    f[0], v[0] = muscle.evaluate(s, lm[0])[K.OUT_FORCE], s[K.S_VCE]
    for k in range(1, t.size):
        u = excitation(t[k - 1])
        vm = (lm[k] - lm[k - 1]) / dt
        if integrator == "trbdf2":
            hill_step_trbdf2(muscle.p, s, lm[k - 1], lm[k], vm, u, dt, out)
        else:
            out = muscle.step(s, lm[k], vm, u, dt)
        f[k], v[k] = out[K.OUT_FORCE], s[K.S_VCE]
    return t, f, v


def _smooth(t):
    return 0.32 + 0.002 * np.sin(2 * np.pi * 3 * t)  # 2 mm, 3 Hz: smooth MTC length


@pytest.mark.parametrize("integrator, order", [("trbdf2", 2), ("backward_euler", 1)])
def test_the_error_falls_with_the_step_at_the_method_s_order(integrator, order):
    """On a smooth protocol (held excitation, the muscle starting in its isometric state at that
    activation) halving the step divides the error by 2**order: 4 for TR-BDF2, 2 for backward Euler."""
    m = create("hill_expanded", f_max=F_MAX)
    ref = _run(m, 1e-5, 0.3, _smooth, lambda t: 0.6, "trbdf2")[1]
    errs = []
    for dt in (0.004, 0.002, 0.001):
        f = _run(m, dt, 0.3, _smooth, lambda t: 0.6, integrator)[1]
        errs.append(np.max(np.abs(f - ref[::int(round(dt / 1e-5))])))
    ratios = np.array(errs[:-1]) / np.array(errs[1:])
    assert np.all(ratios > 0.75 * 2 ** order) and np.all(ratios < 1.3 * 2 ** order), (errs, ratios)


def test_where_the_ce_dynamics_are_stiff_it_does_not_overshoot():
    """L-stability: a 10 ms step, longer than the CE-tendon time constant, at the onset of a 20 mm/s
    stretch of a fully active muscle. The exact CE velocity rises to the MTC's and never passes it
    (the tendon only stretches); TR-BDF2 stays below it (to 1e-4), while the trapezoidal rule alone
    (the control, same solve) overshoots it by several per cent and rings."""
    m = create("hill_expanded", f_max=F_MAX)
    ramp = lambda t: 0.32 + np.where(t > 0.1, (t - 0.1) * 0.02, 0.0)  # noqa: E731
    t, f, v = _run(m, 0.01, 0.3, ramp, lambda t: 1.0, "trbdf2")
    assert v.max() <= 0.02 * (1 + 1e-4) and v[-1] == pytest.approx(0.02, rel=1e-3)
    # the control: trapezoidal rule, v = 2 (l - l_n)/dt - v_n, by the same solve
    from musclesim.muscles.activation import activation_step
    from musclesim.muscles.hill import _hill_solve
    from musclesim.muscles.srs import NO_SRS
    s = m.initial_state(0.32, 1.0)
    vt = []
    for k in range(1, t.size):
        a = activation_step(m.p, s[K.S_ACT], 1.0, 0.01)
        lm = ramp(t[k])
        l_new = _hill_solve(m.p, a, lm, s[K.S_LCE] + 0.005 * s[K.S_VCE], s[K.S_LCE], 0.005, False, 0.0, NO_SRS, 0.0)
        s[K.S_VCE] = 2 * (l_new - s[K.S_LCE]) / 0.01 - s[K.S_VCE]
        s[K.S_ACT], s[K.S_LCE] = a, l_new
        vt.append(s[K.S_VCE])
    assert max(vt) > 0.02 * 1.03


@pytest.mark.parametrize("overrides", [{"tendon": "rigid"}, {"force_velocity": False}])
def test_without_ce_dynamics_it_is_backward_euler_bit_for_bit(overrides):
    m = create("hill_expanded", f_max=F_MAX, **overrides)
    exc = lambda t: 0.3 + 0.5 * (t > 0.05)  # noqa: E731
    a = _run(m, 0.002, 0.2, _smooth, exc, "trbdf2")
    b = _run(m, 0.002, 0.2, _smooth, exc, "backward_euler")
    np.testing.assert_array_equal(a[1], b[1])


SLIDE = """<mujoco><option timestep="{dt}" gravity="0 0 0"/>
<extension><plugin plugin="musclesim.{kind}"/></extension>
<worldbody><body><joint name="x" type="slide"/><geom size=".03" mass="1"/></body></worldbody>
<actuator><plugin name="mus" plugin="musclesim.{kind}" joint="x">
<config key="length_offset" value="0.32"/>{cfg}</plugin></actuator></mujoco>"""


def _model(kind="hill_expanded", dt=0.002, **kv):
    cfg = "".join(f'<config key="{k}" value="{v}"/>' for k, v in kv.items())
    return mujoco.MjModel.from_xml_string(SLIDE.format(kind=kind, dt=dt, cfg=cfg))


def _substeps(m):
    d = mujoco.MjData(m)
    d.ctrl[0] = 1.0
    mujoco.mj_step(m, d)
    mujoco.mj_step(m, d)
    return int(plugin.MuscleView(m, d, "mus").substeps)


def test_the_integrator_key_sets_the_step_and_auto_sub_steps_follow_it():
    assert next(iter(plugin.INTEGRATORS["hill_expanded"])) == "trbdf2"
    # at rest in its isometric state (no transient for the error control to retry)
    assert _substeps(_model(initial_activation=1)) == round(0.002 / plugin.max_dt("hill_expanded", "trbdf2")) == 1
    assert _substeps(_model(initial_activation=1, integrator="backward_euler")) == 8
    with pytest.raises(ValueError, match=r"muscle \(backward_euler\).*use substeps >= 8 or 'auto'"):
        _model(integrator="backward_euler", substeps=1)


def test_trbdf2_and_backward_euler_agree_to_the_accuracy_they_promise():
    """Plugin at 2 ms (TR-BDF2, 1 sub-step) and at 0.25 ms (backward Euler, the thesis's step) on
    an isometric rise and a stretch: within 2.5e-3 F_max of each other (1e-3 + 1.1e-3 from the
    converged solution, bench_substeps)."""
    out = {}
    for integ, dt in (("trbdf2", 0.002), ("backward_euler", 0.00025)):
        m = _model(dt=dt, integrator=integ, f_max=F_MAX)
        d = mujoco.MjData(m)
        d.ctrl[0] = 1.0
        t = np.arange(int(round(0.6 / dt)) + 1) * dt
        x = np.clip((t - 0.4) * 0.05, 0.0, 0.002)
        f = []
        for k in range(t.size):
            d.qpos[0], d.qvel[0] = x[k], (0.05 if 0.4 < t[k] < 0.44 else 0.0)
            mujoco.mj_step(m, d)
            f.append(plugin.MuscleView(m, d, "mus").force)
        out[integ] = np.asarray(f)
    err = np.max(np.abs(out["trbdf2"] - out["backward_euler"][::8]))
    assert 0 < err < 2.5e-3 * F_MAX


def test_a_bad_integrator_is_refused_in_one_line_and_other_kinds_have_no_such_key():
    with pytest.raises(ValueError, match=r"key 'integrator' = 'rk4': allowed values are 'trbdf2', 'backward_euler'"):
        _model(integrator="rk4")
    with pytest.raises(ValueError, match="unrecognized attribute 'plugin:integrator'"):
        _model(kind="huxley", integrator="trbdf2")


def test_convert_passes_the_integrator_and_refuses_it_for_a_kind_without_a_choice():
    xml = """<mujoco><option timestep="0.002"/><worldbody><body><joint name="j" type="hinge" range="-1 1"/>
    <geom size=".05" mass="1" pos="0.2 0 0"/><site name="a" pos="0.1 0 0"/></body><site name="b" pos="0.1 0.2 0"/>
    </worldbody><tendon><spatial name="t"><site site="a"/><site site="b"/></spatial></tendon>
    <actuator><muscle name="mus" tendon="t" force="500"/></actuator></mujoco>"""
    spec = mujoco.MjSpec.from_string(xml)
    out = convert(spec, kind="hill_expanded", overrides={"*": {"integrator": "backward_euler"}})
    m = out.compile()
    assert _substeps_of(m) == 8
    with pytest.raises(SpecError, match=r"integrator = 'trbdf2': allowed values are none"):
        convert(mujoco.MjSpec.from_string(xml), kind="huxley", overrides={"*": {"integrator": "trbdf2"}})


def _substeps_of(m):
    d = mujoco.MjData(m)
    d.ctrl[:] = 0.5
    mujoco.mj_step(m, d)
    mujoco.mj_step(m, d)
    return int(plugin.MuscleView(m, d, m.actuator(0).name).substeps)


def test_the_error_estimate_matches_the_local_error_of_one_step():
    """From one state on a smooth stretch, one TR-BDF2 step of 2 ms against 200 sub-steps of the same
    interval: the returned estimate (N) is within a factor 3 of the step's real force error."""
    m = create("hill_expanded", f_max=F_MAX)
    out = np.empty(K.N_OUT)
    s0 = m.initial_state(0.32, 0.3)
    for k in range(40):  # a 4 Hz stretch under rising activation: l_ce has a non-zero third derivative
        t0, t1 = 0.002 * k, 0.002 * (k + 1)
        hill_step_trbdf2(m.p, s0, _smooth(t0), _smooth(t1), 0.0, 0.9, 0.002, out)
    checked = 0
    for k in range(40, 60):
        t0, t1 = 0.002 * k, 0.002 * (k + 1)
        one = s0.copy()
        est = hill_step_trbdf2(m.p, one, _smooth(t0), _smooth(t1), 0.0, 0.9, 0.002, out)
        f_one = out[K.OUT_FORCE]
        fine = s0.copy()
        for j in range(200):
            ta, tb = t0 + 1e-5 * j, t0 + 1e-5 * (j + 1)
            hill_step_trbdf2(m.p, fine, _smooth(ta), _smooth(tb), 0.0, 0.9, 1e-5, out)
        err = abs(f_one - out[K.OUT_FORCE])
        if err > 1e-6 * F_MAX:  # where the error is not at rounding level
            assert err / 3 < est < 3 * err, (k, err, est)
            checked += 1
        s0 = one
    assert checked >= 10


def test_auto_sub_steps_take_a_length_jump_in_more_sub_steps_and_stay_accurate():
    """A 4 mm jump of the MTC length within one 2 ms step (a wrapping tendon changing sides does
    this): ``auto`` retries that step with more sub-steps and stays within 1e-3 F_max of the
    converged solution (320 sub-steps), where one fixed sub-step is off by more; on the smooth
    parts it takes one sub-step."""
    def run(sub):
        m = _model(f_max=F_MAX, substeps=sub)
        d = mujoco.MjData(m)
        d.ctrl[0] = 0.6
        x = np.where(np.arange(201) * 0.002 < 0.2, 0.0, -0.004)
        f, n = [], []
        for k in range(x.size):
            d.qpos[0] = x[k]
            d.qvel[0] = (x[k] - x[k - 1]) / 0.002 if k else 0.0
            mujoco.mj_step(m, d)
            v = plugin.MuscleView(m, d, "mus")
            f.append(v.force)
            n.append(v.substeps)
        return np.asarray(f), np.asarray(n)
    ref, _ = run(320)
    auto, n = run("auto")
    one, _ = run(1)
    assert np.max(np.abs(auto - ref)) < 1e-3 * F_MAX
    assert np.max(np.abs(one - ref)) > 1e-3 * F_MAX
    assert n.max() > 4 and np.median(n[150:]) == 1


# MyoSuite's myoLegs ehl_l as `musclesim convert` maps it (a tendon 4.4 times the fibre): from rest its
# tendon is slack, and the first excitation shortens the unloaded CE at ~0.6 m/s until the tendon takes up
EHL = dict(f_max=265.537, l_ce_opt=0.0748003931925047, l_pe_slack=0.0748003931925047, l_se_slack=0.3267948253429932,
           fl_width=0.06557157958097286, pe_shape=4.432878732201031, pe_strain=0.8079228218785901,
           f1=275.8722, g1=176.6001, g2=1065.6713, g3=305.0962, h=2.8418e-08, s=2.6e-06)


def _ehl_onset(substeps):
    cfg = "".join(f'<config key="{k}" value="{v!r}"/>' for k, v in EHL.items())
    xml = SLIDE.replace('<config key="length_offset" value="0.32"/>', '<config key="length_offset" value="0.4045065"/>')
    m = mujoco.MjModel.from_xml_string(xml.format(kind="huxley", dt=0.002, cfg=cfg + f'<config key="substeps" value="{substeps}"/>'))
    d = mujoco.MjData(m)
    f, n = [], []
    for _ in range(20):
        d.ctrl[0] = 0.8
        mujoco.mj_step(m, d)
        v = plugin.MuscleView(m, d, "mus")
        f.append(v.force)
        n.append(v.substeps)
    return np.asarray(f), np.asarray(n)


def test_huxley_auto_sub_steps_follow_the_predicted_ce_speed_at_an_unloaded_onset():
    """Huxley's ``auto`` takes at least enough sub-steps that the CE moves no more than 0.1
    cross-bridge reaches (lambda h) per sub-step at the step's predicted velocity: at the onset of
    a slack-tendon muscle that is many more than its 4, and the force comes 5x closer to the
    converged solution (320 sub-steps) than with 4 fixed ones."""
    ref, _ = _ehl_onset(320)
    auto, n = _ehl_onset("auto")
    four, _ = _ehl_onset(4)
    e_auto, e_four = np.max(np.abs(auto - ref)), np.max(np.abs(four - ref))
    assert n[1] > 16 and n.min() >= 0 and np.all(n[1:] >= 4)   # n[0]: the reset's isometric build
    assert e_auto < e_four / 5, (e_auto, e_four)


def test_convert_says_which_integrator_the_muscle_gets():
    from musclesim.sim.convert import convert_with_report
    xml = """<mujoco><option timestep="0.002"/><worldbody><body><joint name="j" type="hinge" range="-1 1"/>
    <geom size=".05" mass="1" pos="0.2 0 0"/><site name="a" pos="0.1 0 0"/></body><site name="b" pos="0.1 0.2 0"/>
    </worldbody><tendon><spatial name="t"><site site="a"/><site site="b"/></spatial></tendon>
    <actuator><muscle name="mus" tendon="t" force="500"/></actuator></mujoco>"""
    _, (m,) = convert_with_report(mujoco.MjSpec.from_string(xml), "hill_expanded")
    assert [a for a in m.assumed if a.startswith("integrator")] == [
        "integrator = trbdf2 (the plugin's default, with error-controlled sub-steps; override integrator = "
        "'backward_euler' for the thesis's step)"]
    _, (m,) = convert_with_report(mujoco.MjSpec.from_string(xml), "hill_expanded",
                                  {"*": {"integrator": "backward_euler"}})
    assert [a for a in m.assumed if a.startswith("integrator")] == ["integrator = backward_euler (override)"]
    _, (m,) = convert_with_report(mujoco.MjSpec.from_string(xml), "huxley")
    assert not [a for a in m.assumed if a.startswith("integrator")]
