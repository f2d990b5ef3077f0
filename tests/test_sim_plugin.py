"""musclesim's muscles as MuJoCo engine plugins (musclesim.sim.plugin): plain MuJoCo compiles and
steps them, on spatial tendons and joints; their state lives in mjData, so MuJoCo's own tools
(mj_getState/mj_setState, mj_copyData, mujoco.rollout, mujoco.batch, threads) carry them exactly;
the plugin form of a bundled model gives the control-callback path's numbers bit for bit."""

from __future__ import annotations

import copy
import threading

import mujoco
import numpy as np
import pytest

import musclesim  # noqa: F401 -- registers the plugins
from musclesim.sim import Simulation, plugin
from musclesim.sim.plugin_model import load_plugin_model

G = 9.81

# a mass hanging from a spatial tendon (two sites, 0.32 m apart at qpos = 0) under gravity
HANG = """<mujoco><option timestep="{dt}" gravity="0 0 -9.81"/>
<extension><plugin plugin="musclesim.{kind}"/></extension>
<worldbody><body name="mass"><joint name="z" type="slide" axis="0 0 1" damping="5"/>
<geom size=".03" mass="{mass}"/><site name="low"/></body><site name="high" pos="0 0 0.32"/></worldbody>
<tendon><spatial name="path"><site site="high"/><site site="low"/></spatial></tendon>
<actuator><plugin name="mus" plugin="musclesim.{kind}" tendon="path">{cfg}</plugin></actuator></mujoco>"""

# a muscle on a slide joint whose position the test prescribes (actuator_length = qpos)
SLIDE = """<mujoco><option timestep="{dt}" gravity="0 0 0"/>
<extension><plugin plugin="musclesim.{kind}"/></extension>
<worldbody><body><joint name="x" type="slide"/><geom size=".03" mass="1"/></body></worldbody>
<actuator><plugin name="mus" plugin="musclesim.{kind}" joint="x">
<config key="length_offset" value="0.32"/>{cfg}</plugin></actuator></mujoco>"""


def hang(kind="hill_expanded", dt=0.00025, mass=2.0, cfg=""):
    return mujoco.MjModel.from_xml_string(HANG.format(kind=kind, dt=dt, mass=mass, cfg=cfg))


def cfg(**kv):
    return "".join(f'<config key="{k}" value="{v}"/>' for k, v in kv.items())


@pytest.mark.parametrize("kind", ["hill_expanded", "huxley"])
def test_a_hanging_mass_settles_where_the_muscle_force_equals_its_weight(kind):
    m = hang(kind, mass=2.0, cfg=cfg(f_max=600, initial_activation=0.3))
    d = mujoco.MjData(m)
    d.ctrl[0] = 0.3
    for _ in range(int(2.0 / m.opt.timestep)):
        mujoco.mj_step(m, d)
    mujoco.mj_forward(m, d)
    v = plugin.MuscleView(m, d, "mus")
    assert v.force == pytest.approx(2.0 * G, rel=2e-3)       # static equilibrium: F = m g
    assert d.actuator_force[0] == -v.force                    # MuJoCo's sign: the muscle pulls
    assert v.mtc_length == pytest.approx(d.ten_length[0], abs=0)
    assert v.activation == pytest.approx(0.3, abs=1e-6)
    assert abs(d.qvel[0]) < 1e-4
    plugin.check(m, d)


@pytest.mark.parametrize("name, kind, shared", [("arm_1dof_ball", "hill_expanded", True),
                                                ("arm_1dof_ball", "hill_simple", False),
                                                ("arm_1dof_ball", "huxley", True), ("arm_1dof_ball", "huxley", False),
                                                ("arm_2dof_ball", "huxley", True), ("arm_2dof_reach", "hill_expanded", True),
                                                ("wrist_perturbator", "huxley", True)])
def test_the_plugin_form_of_a_bundled_model_equals_the_callback_path_bit_for_bit(name, kind, shared):
    # arm_2dof_*: the passive joint torques (eq. 2.45) become musclesim.joint_passive actuators
    sim = Simulation.load(name, kind=kind, activation=0.3)
    m = load_plugin_model(name, kind=kind, activation=0.3, shared=shared)
    n = sim.n_muscles
    njp = len(sim.muscles.spec.joint_passive)
    assert m.nplugin == (1 if shared else n) + (min(njp, 1) if shared else njp)
    d = mujoco.MjData(m)
    mujoco.mj_forward(m, d)
    u = np.linspace(0.5, 0.2, n)
    sim.set_excitation(u)
    ids = [mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_ACTUATOR, b.actuator) for b in sim.muscles.muscles]
    d.ctrl[ids] = u
    for n in (1, 7, 400):
        sim.step(n)
        for _ in range(n):
            mujoco.mj_step(m, d)
        sim.sync()
        mujoco.mj_forward(m, d)
        views = plugin.muscles(m, d)
        np.testing.assert_array_equal(d.qpos, sim.data.qpos)
        np.testing.assert_array_equal(d.qvel, sim.data.qvel)
        for b, f in zip(sim.muscles.muscles, sim.output("force")):
            assert views[b.actuator].force == f


@pytest.mark.parametrize("name, kind", [("arm_2dof_ball", "huxley"), ("wrist_perturbator", "hill_expanded"),
                                        ("arm_1dof_ball", "hill_srs")])
def test_a_rollout_of_the_plugin_form_equals_the_callback_rollout_bit_for_bit(name, kind):
    from musclesim.sim import Event, PluginSimulation, rollout

    sim = Simulation.load(name, kind=kind, activation=0.2)
    psim = PluginSimulation(load_plugin_model(name, kind=kind, activation=0.2))
    assert psim.names == tuple(b.actuator for b in sim.muscles.muscles)
    joint = mujoco.mj_id2name(sim.model, mujoco.mjtObj.mjOBJ_JOINT, 0)
    # hill_srs (De Groote's onset reference): the kick is the stretch onset, marked on both paths
    kw = dict(excitation=lambda t: 0.4 * (t >= 0.01) + 0.1,
              events=[Event(0.05, dqvel={joint: 0.3}, srs_onset=kind == "hill_srs")])
    if name == "wrist_perturbator":
        kw["controls"] = {"perturbator": lambda t: 0.5 * (t >= 0.02)}
    a = rollout(sim, 0.1, **kw)
    b = rollout(psim, 0.1, **kw)
    for col in ("t", "qpos", "qvel", "l_mtc", "v_mtc", "force", "f_ce", "l_ce", "activation", "stiffness"):
        np.testing.assert_array_equal(getattr(b, col), getattr(a, col), err_msg=col)
    for site, xyz in a.sites.items():
        np.testing.assert_array_equal(b.sites[site], xyz)
    state = psim.get_state()
    again = psim.copy()
    rollout(psim, 0.02, excitation=0.3)
    again.set_state(state)
    rollout(again, 0.02, excitation=0.3)
    np.testing.assert_array_equal(again.data.plugin_state, psim.data.plugin_state)


def _run(m, d, n):
    for _ in range(n):
        mujoco.mj_step(m, d)
    return d.qpos.copy(), d.plugin_state.copy()


@pytest.mark.parametrize("kind", ["hill_expanded", "huxley"])
def test_state_round_trip_and_copy_continue_bit_for_bit(kind):
    m = hang(kind)
    d = mujoco.MjData(m)
    d.ctrl[0] = 0.6
    _run(m, d, 300)
    spec = mujoco.mjtState.mjSTATE_INTEGRATION
    saved = np.empty(mujoco.mj_stateSize(m, spec))
    mujoco.mj_getState(m, d, saved, spec)
    d2 = mujoco.MjData(m)
    mujoco.mj_copyData(d2, m, d)
    d3 = copy.copy(d)
    ref = _run(m, d, 500)
    for other in (d2, d3):
        got = _run(m, other, 500)
        np.testing.assert_array_equal(got[0], ref[0])
        np.testing.assert_array_equal(got[1], ref[1])
    d4 = mujoco.MjData(m)
    mujoco.mj_setState(m, d4, saved, spec)
    got = _run(m, d4, 500)
    np.testing.assert_array_equal(got[1], ref[1])
    assert d2.plugin_data[0] != d.plugin_data[0] != d3.plugin_data[0]  # each mjData owns its buffer


def test_reset_restores_the_initial_isometric_state_and_forward_does_not_advance():
    m = hang("huxley", cfg=cfg(initial_activation=0.2))
    fresh = mujoco.MjData(m)
    mujoco.mj_forward(m, fresh)
    d = mujoco.MjData(m)
    d.ctrl[0] = 1.0
    _run(m, d, 200)
    mujoco.mj_forward(m, d)
    before = d.plugin_state.copy()
    mujoco.mj_forward(m, d)
    mujoco.mj_forward(m, d)
    np.testing.assert_array_equal(d.plugin_state, before)   # mj_forward never advances the muscle
    mujoco.mj_resetData(m, d)
    mujoco.mj_forward(m, d)
    np.testing.assert_array_equal(d.plugin_state, fresh.plugin_state)


def test_rk4_advances_the_muscle_once_per_step():
    # activation depends on the excitation and the step count only: under RK4 (four evaluations a
    # step) it must equal the Euler model's bit for bit, and the force is held across the stages
    acts = {}
    for integrator in (mujoco.mjtIntegrator.mjINT_EULER, mujoco.mjtIntegrator.mjINT_RK4):
        m = hang("hill_expanded")
        m.opt.integrator = integrator
        d = mujoco.MjData(m)
        d.ctrl[0] = 0.5
        _run(m, d, 50)
        mujoco.mj_forward(m, d)
        acts[integrator] = plugin.MuscleView(m, d, "mus").activation
        assert d.actuator_force[0] == -plugin.MuscleView(m, d, "mus").force
    assert acts[mujoco.mjtIntegrator.mjINT_RK4] == acts[mujoco.mjtIntegrator.mjINT_EULER] > 0.0


def test_mujoco_rollout_on_two_threads_equals_the_serial_rollout():
    rollout = pytest.importorskip("mujoco.rollout")
    m = hang("huxley")
    nstep, nroll = 200, 4
    spec = mujoco.mjtState.mjSTATE_FULLPHYSICS
    datas = [mujoco.MjData(m) for _ in range(2)]
    mujoco.mj_forward(m, datas[0])
    x0 = np.empty(mujoco.mj_stateSize(m, spec))
    mujoco.mj_getState(m, datas[0], x0, spec)
    x0 = np.tile(x0, (nroll, 1))
    ctrl = np.linspace(0.1, 0.9, nroll)[:, None, None] * np.ones((nroll, nstep, 1))
    serial, _ = rollout.rollout(m, datas[0], x0, ctrl)
    threaded, _ = rollout.rollout(m, datas, x0, ctrl)
    np.testing.assert_array_equal(threaded, serial)
    assert np.ptp(serial[:, -1, 1]) > 0  # the excitations made a difference


@pytest.mark.parametrize("persistent", [False, True])
def test_mujoco_batch_on_two_threads_equals_a_loop_over_mjdata(persistent):
    batch = pytest.importorskip("mujoco.batch")
    m = hang("huxley")
    u = np.array([0.2, 0.5, 0.9])
    b = batch.Batch(m, 3, nthread=2, persistent=persistent)
    ctrl = b.bind("ctrl")
    b.reset()
    ctrl[:, 0] = u
    b.step(nstep=150)
    for i in range(3):
        d = mujoco.MjData(m)
        d.ctrl[0] = u[i]
        qpos, pstate = _run(m, d, 150)
        got = b.get_data(i)
        np.testing.assert_array_equal(got.qpos, qpos)
        np.testing.assert_array_equal(got.plugin_state, pstate)
    assert len({float(b.get_data(i).qpos[0]) for i in range(3)}) == 3  # the excitations made a difference


def test_two_models_with_different_muscles_step_in_four_threads():
    models = [hang("huxley"), hang("hill_expanded", mass=1.0)]
    ref = []
    for m in models:
        d = mujoco.MjData(m)
        d.ctrl[0] = 0.7
        ref.append(_run(m, d, 400)[1])
    results: dict[int, np.ndarray] = {}

    def work(i):
        m = models[i % 2]
        d = mujoco.MjData(m)
        d.ctrl[0] = 0.7
        results[i] = _run(m, d, 400)[1]

    threads = [threading.Thread(target=work, args=(i,)) for i in range(4)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    for i in range(4):
        np.testing.assert_array_equal(results[i], ref[i % 2])


@pytest.mark.parametrize("kind, dt", [("huxley", 0.002), ("hill_expanded", 0.002)])
def test_at_a_2_ms_step_the_sub_steps_keep_the_force_within_1e_3_f_max_of_the_converged_solution(kind, dt):
    """Reference: a 0.25 ms MuJoCo step with ten 25 us muscle sub-steps (converged: halving it moves
    the force by < 1e-5 F_max, bench/bench_substeps.py)."""
    f_max = 600.0
    forces = {}
    for step in (0.00025, dt):
        sub = 10 if step == 0.00025 else "auto"
        m = mujoco.MjModel.from_xml_string(SLIDE.format(kind=kind, dt=step, cfg=cfg(f_max=f_max, substeps=sub)))
        d = mujoco.MjData(m)
        d.ctrl[0] = 1.0
        t = np.arange(0.0, 1.0 + 1e-9, step)
        x = np.where(t < 0.4, 0.0, np.minimum((t - 0.4) * 0.05, 0.002))       # 2 mm stretch at 50 mm/s
        x = x + np.where(t > 0.5, 0.001 * np.sin(2 * np.pi * 4 * (t - 0.5)), 0.0)  # 4 Hz sine, 1 mm
        x = x - np.where(t > 0.9, (t - 0.9) * 0.05, 0.0)                       # release at 50 mm/s
        v = np.gradient(x, step)
        out = []
        for k in range(t.size):
            d.qpos[0], d.qvel[0] = x[k], v[k]
            mujoco.mj_step(m, d)  # its first evaluation completes the muscle's step to t[k]
            out.append(plugin.MuscleView(m, d, "mus").force)
        forces[step] = np.asarray(out)
        if step == dt:
            assert plugin.MuscleView(m, d, "mus").substeps == round(dt / plugin.MAX_DT[kind])
    stride = round(dt / 0.00025)
    err = np.max(np.abs(forces[dt] - forces[0.00025][::stride]))
    assert err < 1e-3 * f_max, f"{kind}: {err:.4g} N"


@pytest.mark.parametrize("xml_cfg, needle", [
    (cfg(f_max=-3), "key f_max = -3.0 N: allowed range is (0, inf)"),
    (cfg(nosuch=1), "unrecognized attribute 'plugin:nosuch'"),
    (cfg(substeps="x"), "key 'substeps' = 'x': allowed values are 'auto' or an integer in [1, 10000]"),
    (cfg(initial_activation=2), "key 'initial_activation' = '2': allowed range is [0, 1]"),
    (cfg(force_length="maybe"), "key 'force_length' = 'maybe': expected true or false"),
])
def test_a_bad_config_fails_the_compile_with_one_line_naming_the_key(xml_cfg, needle):
    with pytest.raises(ValueError) as err:
        hang("hill_expanded", cfg=xml_cfg)
    assert needle in str(err.value)
    hang("hill_expanded")  # MuJoCo and the plugins keep working after the error


def test_a_too_coarse_explicit_sub_step_is_refused_with_the_numbers():
    with pytest.raises(ValueError, match=r"substeps = 1 at timestep 2 ms gives a muscle step of 2 ms, longer than "
                                         r"0.5 ms.*use substeps >= 4 or 'auto'"):
        hang("huxley", dt=0.002, cfg=cfg(substeps=1))


def _many_muscles(n=60):
    """n MuJoCo muscles with long names on one slide joint, converted into one plugin instance."""
    tendons = "".join(f'<fixed name="t{i}"><joint joint="x" coef="-1"/></fixed>' for i in range(n))
    acts = "".join(f'<muscle name="a_rather_long_muscle_name_{i:02d}" tendon="t{i}" lengthrange="0.1 0.3" '
                   'force="100"/>' for i in range(n))
    return mujoco.MjSpec.from_string(
        f'<mujoco><option timestep="0.002"/><worldbody><body><joint name="x" type="slide" range="-0.1 0.1"/>'
        f'<geom size="0.05" mass="1"/></body></worldbody><tendon>{tendons}</tendon><actuator>{acts}</actuator></mujoco>')


def test_an_error_of_an_instance_of_many_muscles_keeps_its_reason():
    # MuJoCo cuts mju_error's message at 1000 characters: naming all 60 actuators left no reason
    with pytest.raises(ValueError) as err:
        musclesim.convert(_many_muscles(), "huxley", substeps=1).compile()
    text = str(err.value)
    assert "musclesim.huxley actuators 'a_rather_long_muscle_name_00', 'a_rather_long_muscle_name_01', " \
           "'a_rather_long_muscle_name_02' and 57 more: substeps = 1 at timestep 2 ms" in text
    assert text.endswith("use substeps >= 4 or 'auto'") and len(text) < 1000


def test_a_bad_value_of_one_muscle_of_many_names_that_muscle():
    xml = musclesim.convert(_many_muscles(), "hill_expanded").to_xml()
    key = '<config key="f_max" value="'
    at = xml.index(key) + len(key)
    values = xml[at:xml.index('"', at)].split()
    values[41] = "-3"
    with pytest.raises(ValueError) as err:
        mujoco.MjModel.from_xml_string(xml[:at] + " ".join(values) + xml[xml.index('"', at):])
    assert ("musclesim.hill_expanded actuator 'a_rather_long_muscle_name_41' (value 42 of 60): key f_max = -3.0 N: "
            "allowed range is (0, inf)") in str(err.value)


# three Huxley muscles on three prescribed slide joints, in one shared instance or one instance each
THREE = """<mujoco><option timestep="0.002" gravity="0 0 0"/>
<extension><plugin plugin="musclesim.huxley">{inst}</plugin></extension>
<worldbody>{bodies}</worldbody><actuator>{acts}</actuator></mujoco>"""


def _three(shared: bool, cfgs: list[dict]):
    bodies = "".join(f'<body><joint name="x{i}" type="slide"/><geom size=".03" mass="1"/></body>' for i in range(3))
    if shared:
        conf = "".join(f'<config key="{k}" value="{" ".join(str(c[k]) for c in cfgs)}"/>' for k in cfgs[0])
        inst = f'<instance name="all">{conf}</instance>'
        acts = "".join(f'<plugin name="m{i}" instance="all" joint="x{i}"/>' for i in range(3))
    else:
        inst = ""
        acts = "".join(f'<plugin name="m{i}" plugin="musclesim.huxley" joint="x{i}">{cfg(**c)}</plugin>'
                       for i, c in enumerate(cfgs))
    return mujoco.MjModel.from_xml_string(THREE.format(inst=inst, bodies=bodies, acts=acts))


def test_huxley_muscles_sharing_their_instances_power_tables_step_as_alone():
    """A Huxley muscle's power tables (parameters and step length only) are kept once per rate set
    in its instance's plugin_data, not in its plugin_state: three muscles in one instance, two of
    one rate set and one with another f1, moving at speeds that give them different sub-steps under
    ``auto``, step bit for bit as each in an instance of its own; their state blocks hold no tables."""
    cfgs = [{"length_offset": 0.32, "f1": 275.8722}, {"length_offset": 0.31, "f1": 275.8722},
            {"length_offset": 0.32, "f1": 200.0}]
    runs = []
    for shared in (True, False):
        m = _three(shared, cfgs)
        d = mujoco.MjData(m)
        d.ctrl[:] = [1.0, 0.6, 0.8]
        t = np.arange(0.0, 0.6, m.opt.timestep)
        subs = set()
        forces = []
        for k in range(t.size):
            for i, (amp, f) in enumerate(((0.004, 3.0), (0.012, 7.0), (0.002, 2.0))):
                d.qpos[i] = amp * np.sin(2 * np.pi * f * t[k]) * (t[k] > 0.1)
                d.qvel[i] = amp * 2 * np.pi * f * np.cos(2 * np.pi * f * t[k]) * (t[k] > 0.1)
            mujoco.mj_step(m, d)
            views = plugin.muscles(m, d)
            forces.append([views[f"m{i}"].force for i in range(3)])
            subs.update(int(views[f"m{i}"].substeps) for i in (0, 1))
        plugin.check(m, d)
        runs.append((np.array(forces), [plugin.muscles(m, d)[f"m{i}"].state.copy() for i in range(3)], subs))
    (f_shared, s_shared, subs), (f_alone, s_alone, _) = runs
    assert len(subs) > 1, subs  # the two muscles of one rate set used more than one step length
    assert np.array_equal(f_shared, f_alone) and f_shared[-1].min() > 0.0
    for a, b in zip(s_shared, s_alone):
        assert a.size == 39 + 600 and np.array_equal(a, b, equal_nan=True)


def test_a_site_transmission_is_refused():
    xml = HANG.replace('tendon="path"', 'site="low"').format(kind="huxley", dt=0.00025, mass=1, cfg="")
    with pytest.raises(ValueError, match="transmission must be a tendon"):
        mujoco.MjModel.from_xml_string(xml)


@pytest.mark.parametrize("kind", ["hill_expanded", "huxley", "hill_simple"])
def test_a_muscle_driven_shorter_than_its_tendon_goes_slack_and_takes_up_again(kind):
    """While the MTC is no longer than the tendon's slack length: force 0, no error, the activation
    following the excitation by the closed form of first-order dynamics; taken up again, the muscle
    is in its isometric state at that length and activation (plugin_step, "Slack")."""
    from musclesim.sim.plugin import MuscleView

    dt = 0.001
    m = mujoco.MjModel.from_xml_string(SLIDE.format(kind=kind, dt=dt, cfg=cfg(initial_activation=0.2)))
    d = mujoco.MjData(m)
    d.ctrl[0] = 0.9
    mujoco.mj_step(m, d)
    mujoco.mj_forward(m, d)           # completes the step (the step rule): each mj_step below advances once
    v = MuscleView(m, d, "mus")
    l_s = v.muscle.min_l_mtc
    assert v.slack == 0 and v.force > 0
    a, p = v.activation, v.params
    d.qpos[0] = l_s - 0.01 - 0.32     # the MTC 1 cm shorter than the tendon's slack length
    d.qvel[0] = 0.0
    for _ in range(50):
        mujoco.mj_step(m, d)
        mujoco.mj_forward(m, d)
        d.qpos[0], d.qvel[0] = l_s - 0.01 - 0.32, 0.0
        assert v.slack == 1 and v.force == 0.0 and d.actuator_force[0] == 0.0 and v.error == 0
        a = 0.9 + (a - 0.9) * np.exp(-dt / p.t_act)                  # u > a: the activation time constant
        assert v.activation == pytest.approx(a, rel=1e-12)
    plugin.check(m, d)                                                 # slack is not an error
    l1 = l_s + 0.3 * p.l_ce_opt
    d.qpos[0], d.qvel[0] = l1 - 0.32, 0.0
    mujoco.mj_step(m, d)
    mujoco.mj_forward(m, d)
    assert v.slack == 0 and v.error == 0
    from musclesim.muscles import kernels as K

    expect = v.muscle.evaluate(v.muscle.initial_state(l1, a), l1)[K.OUT_FORCE]
    assert v.force == pytest.approx(float(expect), rel=1e-9, abs=1e-9 * p.f_max)
    assert v.activation == pytest.approx(a, rel=1e-12)


def test_the_passive_joint_plugin_gives_eq_2_45():
    xml = """<mujoco><extension><plugin plugin="musclesim.joint_passive"/></extension>
    <worldbody><body><joint name="a" type="hinge"/><geom size=".1" mass="1"/>
    <body><joint name="b" type="hinge"/><geom size=".1" mass="1"/></body></body></worldbody>
    <actuator><plugin name="p" plugin="musclesim.joint_passive" joint="b">
    <config key="angle_joints" value="a b"/><config key="rest" value="0.5"/><config key="t_max" value="10"/>
    <config key="shape" value="18"/><config key="range" value="1.5"/></plugin></actuator></mujoco>"""
    m = mujoco.MjModel.from_xml_string(xml)
    d = mujoco.MjData(m)
    d.qpos[:] = [0.9, 0.35]                 # angle 1.25 rad, 0.75 rad above the rest angle
    mujoco.mj_forward(m, d)
    want = -10.0 / (np.exp(18.0) - 1.0) * (np.exp(18.0 / 1.5 * 0.75) - 1.0)
    assert d.actuator_force[0] == pytest.approx(want, rel=1e-12)
    assert plugin.muscles(m, d) == {}       # not a muscle
    with pytest.raises(ValueError, match="no joint named 'c'"):
        mujoco.MjModel.from_xml_string(xml.replace('value="a b"', 'value="a c"'))


def test_one_passive_joint_instance_drives_several_actuators():
    # angle_joints: one group per actuator, the joints of a group joined by '+'
    xml = """<mujoco><extension><plugin plugin="musclesim.joint_passive">
    <instance name="jp"><config key="angle_joints" value="a a+b"/><config key="rest" value="0.2 0.5"/>
    <config key="t_max" value="10"/><config key="shape" value="18 12"/><config key="range" value="1.5"/>
    </instance></plugin></extension>
    <worldbody><body><joint name="a" type="hinge"/><geom size=".1" mass="1"/>
    <body><joint name="b" type="hinge"/><geom size=".1" mass="1"/></body></body></worldbody>
    <actuator><plugin instance="jp" joint="a"/><plugin instance="jp" joint="b"/></actuator></mujoco>"""
    m = mujoco.MjModel.from_xml_string(xml)
    assert m.nplugin == 1
    d = mujoco.MjData(m)
    d.qpos[:] = [0.9, 0.35]                 # angles 0.9 rad (0.7 above rest) and 1.25 rad (0.75 above)
    mujoco.mj_forward(m, d)
    want = [-10.0 / (np.exp(18.0) - 1.0) * (np.exp(18.0 / 1.5 * 0.7) - 1.0),
            -10.0 / (np.exp(12.0) - 1.0) * (np.exp(12.0 / 1.5 * 0.75) - 1.0)]
    assert d.actuator_force == pytest.approx(want, rel=1e-12)
    with pytest.raises(ValueError, match="key 'rest' has 3 values for the 2 actuators"):
        mujoco.MjModel.from_xml_string(xml.replace('value="0.2 0.5"', 'value="0.2 0.5 0.1"'))
    with pytest.raises(ValueError, match=r"key 'range' = '-1': allowed range is \(0, inf\) \(value 2 of 2\)"):
        mujoco.MjModel.from_xml_string(xml.replace('key="range" value="1.5"', 'key="range" value="1.5 -1"'))


def test_registration_is_idempotent_and_lists_every_kind():
    plugin.register()
    plugin.register()
    from musclesim.muscles import KINDS
    assert sorted(plugin.registered().values()) == sorted([*KINDS, plugin.JOINT_PASSIVE, plugin.SENSOR])


def test_the_renderer_draws_a_spatial_tendon_coloured_by_activation():
    pytest.importorskip("OpenGL")
    from musclesim.render.paths import HIGH, LOW, colour_plugin_muscles
    from musclesim.render.renderer import Renderer

    xml = HANG.format(kind="hill_expanded", dt=0.00025, mass=1.0, cfg=cfg(initial_activation=1.0)).replace(
        "<worldbody>", '<worldbody><light pos="0 -1 0.5" dir="0 1 -0.3"/><camera name="front" pos="0 -0.35 0.16" xyaxes="1 0 0 0 0 1"/>')
    m = mujoco.MjModel.from_xml_string(xml)
    m.tendon_width[0] = 0.02
    d = mujoco.MjData(m)
    mujoco.mj_forward(m, d)
    try:
        r = Renderer(m, width=64, height=96, camera="front", quality="fast")
    except Exception as exc:  # no offscreen OpenGL on this machine
        pytest.skip(f"no offscreen rendering: {exc}")
    with r:
        assert colour_plugin_muscles(m, d) == 1
        img = r.frame(d.qpos).astype(float) / 255.0
    column = img[10:60, 28:36].reshape(-1, 3)             # the tendon hangs along the image's centre line
    red = np.sum((column[:, 0] > 0.5) & (column[:, 1] < 0.3) & (column[:, 2] < 0.3))
    assert red > 20, f"{red} red pixels on the tendon's line"  # activation 1: red (HIGH), not grey (LOW)
    assert HIGH[0] > 0.8 and LOW[1] > 0.5


_LENGTHRANGE = """
import sys, musclesim, mujoco
xml = '''<mujoco><extension><plugin plugin="musclesim.hill_expanded"><instance name="h"/></plugin></extension>
<worldbody><site name="a" pos="0 0 0.1"/><body><joint name="x" type="hinge" axis="0 1 0" range="-60 60" limited="true"/>
<geom type="capsule" fromto="0 0 0 0.3 0 0" size=".02" mass="1"/><site name="b" pos="0.05 0 0"/></body></worldbody>
<tendon><spatial name="t1"><site site="a"/><site site="b"/></spatial><spatial name="t2"><site site="a"/><site site="b"/></spatial></tendon>
<actuator><plugin instance="h" tendon="t1"/><muscle tendon="t2"/></actuator></mujoco>'''
if sys.argv[1] == "after":  # a plugin instance was initialised before: the entry points are set
    m0 = mujoco.MjModel.from_xml_string(xml.replace('<muscle tendon="t2"/>', ''))
    mujoco.mj_step(m0, mujoco.MjData(m0))
m = mujoco.MjModel.from_xml_string(xml)
d = mujoco.MjData(m)
d.ctrl[:] = 0.5
for _ in range(50):
    mujoco.mj_step(m, d)
print(*m.actuator_lengthrange[1], *d.actuator_force)
"""


@pytest.mark.parametrize("order", ["first", "after"])
def test_mujocos_compile_time_lengthrange_steps_a_model_with_plugin_muscles(order):
    """MuJoCo's compiler simulates a <muscle> without a stored lengthrange, stepping every actuator,
    the plugins' too, on an MjData whose plugins it did not initialise: that crashed the process
    (a call through the not yet set entry point, or a null plugin_data). Now the plugin muscle does
    nothing there, and the compiled model steps both muscles."""
    import subprocess
    import sys

    r = subprocess.run([sys.executable, "-c", _LENGTHRANGE, order], capture_output=True, text=True, timeout=600)
    assert r.returncode == 0, r.stderr[-2000:]
    lo, hi, f_plugin, f_muscle = map(float, r.stdout.split()[-4:])
    # the tendon runs from (0, 0, 0.1) to a point 5 cm out on the arm: its length over the +-60 deg range
    lengths = [np.hypot(0.05 * np.cos(q), 0.1 + 0.05 * np.sin(q)) for q in np.radians(np.linspace(-60, 60, 241))]
    assert lo == pytest.approx(min(lengths), abs=1e-3) and hi == pytest.approx(max(lengths), abs=1e-3)
    assert f_muscle < 0 and f_plugin <= 0 and np.isfinite(f_plugin)


def test_a_muscle_that_starts_shorter_than_its_tendon_starts_slack():
    from musclesim.sim.plugin import MuscleView

    xml = SLIDE.format(kind="huxley", dt=0.001, cfg=cfg(initial_activation=0.4)).replace(
        'key="length_offset" value="0.32"', 'key="length_offset" value="0.01"')
    m = mujoco.MjModel.from_xml_string(xml)
    d = mujoco.MjData(m)
    mujoco.mj_forward(m, d)
    v = MuscleView(m, d, "mus")
    assert v.mtc_length == pytest.approx(0.01) and 0.01 <= v.muscle.min_l_mtc
    assert v.slack == 1 and v.force == 0.0 and v.activation == 0.4 and v.error == 0
    plugin.check(m, d)
