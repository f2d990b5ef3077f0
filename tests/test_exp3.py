"""Experiment 3: minimum-jerk reference, arm kinematics against MuJoCo, the feedback law, the costs,
the feedback delay, the reaches and restart seeds, the optimiser plumbing (stand-in cost,
worker-count invariance, resumable record) and the protocol (fractions over reaches x restarts)."""

from __future__ import annotations

import json
import math

import mujoco
import numpy as np
import pytest

from musclesim.executor import SerialExecutor, TaskRecord, get_executor
from musclesim.experiments.protocol import RunOptions
from musclesim.experiments import exp3, registry
from musclesim.experiments.exp3 import reach, reach_sim
from musclesim.io import UserError

T = 0.35
P0 = np.array([0.0, 0.45254833995939])
P1 = np.array([0.15, 0.30])


# ---- minimum jerk ---------------------------------------------------------------------------------
def test_min_jerk_endpoints_rest_and_closed_form():
    t = np.linspace(0.0, T, 3501)
    p, v, a = reach.min_jerk(t, P0, P1, T)
    np.testing.assert_allclose(p[0], P0, atol=1e-15)
    np.testing.assert_allclose(p[-1], P1, atol=1e-15)
    np.testing.assert_allclose(v[[0, -1]], 0.0, atol=1e-15)
    np.testing.assert_allclose(a[[0, -1]], 0.0, atol=1e-12)
    # half way: s(1/2) = 1/2 and the bell-shaped speed peaks at 1.875 D / T
    D = np.linalg.norm(P1 - P0)
    mid = t.size // 2
    np.testing.assert_allclose(p[mid], 0.5 * (P0 + P1), atol=1e-15)
    speed = np.linalg.norm(v, axis=1)
    assert int(np.argmax(speed)) == mid
    assert speed[mid] == pytest.approx(1.875 * D / T, rel=1e-12)
    # tau = 1/4 (sample 875 of 3500 intervals): s = 10/64 - 15/256 + 6/1024 = 0.103515625
    np.testing.assert_allclose(p[875], P0 + (P1 - P0) * 0.103515625, atol=1e-13)
    # velocity and acceleration are the derivatives of the position (central differences)
    dt = t[1] - t[0]
    np.testing.assert_allclose((p[2:] - p[:-2]) / (2 * dt), v[1:-1], atol=2e-6)
    np.testing.assert_allclose((v[2:] - v[:-2]) / (2 * dt), a[1:-1], atol=2e-4)
    # at rest outside the movement
    pe, ve, ae = reach.min_jerk(np.array([-0.1, T + 0.2]), P0, P1, T)
    np.testing.assert_allclose(pe, [P0, P1], atol=1e-15)
    assert np.all(ve == 0) and np.all(ae == 0)


# ---- kinematics against MuJoCo's own site ---------------------------------------------------------
@pytest.fixture(scope="module")
def reach_model():
    from musclesim.sim import load_model

    model, _ = load_model("arm_2dof_reach")
    return model


def _site(model, data, q, qd=(0.0, 0.0)):
    data.qpos[:] = q
    data.qvel[:] = qd
    mujoco.mj_forward(model, data)
    sid = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SITE, "hand")
    return data.site_xpos[sid].copy(), sid


def test_arm_geometry_read_from_the_mjcf(reach_model):
    arm = reach.PlanarArm.from_model(reach_model)
    assert (arm.l1, arm.l2, arm.origin) == (pytest.approx(0.32, abs=1e-15), pytest.approx(0.32, abs=1e-15), (0.0, 0.0))


def test_inverse_kinematics_round_trip_through_mujoco_site(reach_model):
    arm = reach.PlanarArm.from_model(reach_model)
    d = mujoco.MjData(reach_model)
    t = np.linspace(0.0, T, 36)
    pts = np.vstack([reach.min_jerk(t, P0, P1, T)[0], [[-0.2, 0.3], [0.3, 0.1], [0.05, 0.6]]])
    worst = 0.0
    for p in pts:
        q = arm.ik(p)
        assert q[1] > 0  # the flexed branch, as the model's start pose
        x, _ = _site(reach_model, d, q)
        worst = max(worst, float(np.max(np.abs(x[:2] - p))))
        assert abs(x[2]) < 1e-15  # the arm stays in the plane
    assert worst < 1e-9
    # the model's start pose is the reach's start point
    np.testing.assert_allclose(arm.ik(P0), [math.pi / 4, math.pi / 2], atol=1e-12)
    with pytest.raises(ValueError, match="out of reach"):
        arm.ik(np.array([0.7, 0.0]))


def test_joint_velocity_against_mujoco_site_jacobian(reach_model):
    arm = reach.PlanarArm.from_model(reach_model)
    d = mujoco.MjData(reach_model)
    t = np.linspace(0.02, T - 0.02, 7)
    p, v, _ = reach.min_jerk(t, P0, P1, T)
    q = arm.ik(p)
    qd = arm.joint_velocity(q, v)
    for k in range(t.size):
        _, sid = _site(reach_model, d, q[k], qd[k])
        jacp = np.zeros((3, reach_model.nv))
        mujoco.mj_jacSite(reach_model, d, jacp, None, sid)
        np.testing.assert_allclose(jacp[:2] @ qd[k], v[k], atol=1e-12)
        np.testing.assert_allclose(jacp[:2], arm.jacobian(q[k]), atol=1e-12)


def test_muscle_reference_is_mujocos_tendon_length_and_velocity(reach_model):
    """l_mtc,opt = offset + R q and v_mtc,opt = R q_dot agree with MuJoCo's fixed tendons."""
    from musclesim.sim import MuscleSet, read_spec, spec_path
    from musclesim.sim.binding import load_model

    model, path = load_model("arm_2dof_reach")
    ms = MuscleSet(model, read_spec(spec_path(path)), kind="hill_expanded")
    R = np.array([[b.moment_arms.get("shoulder", 0.0), b.moment_arms.get("elbow", 0.0)] for b in ms.muscles])
    arm = reach.PlanarArm.from_model(model)
    t = np.linspace(0.0, T, 11)
    ref = reach.reference(t, arm, P0, P1, T, moment_arms=R, l_offset=ms.offsets)
    d = mujoco.MjData(model)
    for k in range(t.size):
        d.qpos[:] = ref.q[k]
        d.qvel[:] = ref.qd[k]
        mujoco.mj_forward(model, d)
        np.testing.assert_allclose(ms.l_mtc(d), ref.l_mtc[k], atol=1e-14)
        np.testing.assert_allclose(d.ten_velocity[ms.tendon_ids], ref.v_mtc[k], atol=1e-14)
    # at the start pose every muscle is at its rest length l_r (table A.2)
    np.testing.assert_allclose(ref.l_mtc[0], [0.15, 0.15, 0.15, 0.15, 0.35, 0.35], atol=1e-14)


# ---- the feedback law ------------------------------------------------------------------------------
def test_feedback_law_and_clipping():
    x = np.array([64.6333, 9.2010, -1.2370, 0.1285])
    l_opt = np.array([0.15, 0.15, 0.35])
    v_opt = np.array([0.0, 0.1, -0.2])
    l = l_opt + np.array([0.001, -0.002, 0.010])
    v = v_opt + np.array([0.01, 0.0, 0.05])
    u = np.array([0.2, 0.1, 0.5])
    raw = 64.6333 * (l - l_opt) + 9.2010 * (v - v_opt) - 1.2370 * u + 0.1285
    # 0.0646333 + 0.09201 - 0.2474 + 0.1285 = 0.0377433 -> clipped up to 0.05;
    # -0.1292666 - 0.1237 + 0.1285 = -0.1244666 -> 0.05; 0.646333 + 0.46005 - 0.6185 + 0.1285 = 0.616383
    np.testing.assert_allclose(raw, [0.0377433, -0.1244666, 0.616383], atol=1e-12)
    np.testing.assert_allclose(reach.feedback(x, l, v, l_opt, v_opt, u), [0.05, 0.05, 0.616383], atol=1e-12)
    big = reach.feedback(np.array([1000.0, 0, 0, 0]), l, v, l_opt, v_opt, u)
    np.testing.assert_allclose(big, [1.0, 0.05, 1.0])
    np.testing.assert_allclose(reach.feedback(np.array([0, 0, 0.5, 0.1]), l, v, l_opt, v_opt, u, lo=0.0, hi=0.2),
                               [0.2, 0.15, 0.2])


# ---- costs ------------------------------------------------------------------------------------------
def test_costs_of_hand_made_trajectories():
    t = np.linspace(0.0, T, 351)
    p_opt = reach.min_jerk(t, P0, P1, T)[0]
    assert reach.radial_cost(t, p_opt, p_opt) == 0.0
    assert reach.euclidean_cost(t, p_opt, p_opt) == 0.0
    # a constant radial offset of 1 cm everywhere: C = 1e-4 * T for eq. 2.49; Euclidean the same
    r = np.linalg.norm(p_opt, axis=1)
    out = p_opt * ((r + 0.01) / r)[:, None]
    assert reach.radial_cost(t, out, p_opt) == pytest.approx(1e-4 * T, rel=1e-12)
    assert reach.euclidean_cost(t, out, p_opt) == pytest.approx(1e-4 * T, rel=1e-12)
    # a rotation about the shoulder by 0.1 rad keeps every radius: eq. 2.49 is blind to it,
    # the Euclidean error is (2 r sin 0.05)^2 integrated (trapezoid of the exact integrand)
    c, s = math.cos(0.1), math.sin(0.1)
    rot = p_opt @ np.array([[c, s], [-s, c]])
    assert reach.radial_cost(t, rot, p_opt) == pytest.approx(0.0, abs=1e-20)
    expect = reach.integrate(t, (2 * r * math.sin(0.05)) ** 2)
    assert reach.euclidean_cost(t, rot, p_opt) == pytest.approx(expect, rel=1e-12)
    # a shift by (3 mm, -4 mm): Euclidean 25e-6 * T exactly
    assert reach.euclidean_cost(t, p_opt + [0.003, -0.004], p_opt) == pytest.approx(25e-6 * T, rel=1e-12)
    # trapezoid of a linear ramp is exact: int_0^T (t/T)^2 ... checked on f = t: T^2 / 2
    assert reach.integrate(t, t) == pytest.approx(T ** 2 / 2, rel=1e-12)


# ---- optimiser plumbing on a stand-in cost with a known minimum ------------------------------------
X_STAR = np.array([1.5, -0.25, 0.75, 0.01])


def stand_in(x, scale):
    """Shifted, scaled quadratic bowl with its minimum 0 at X_STAR (module level: picklable)."""
    return float(scale * np.sum(((np.asarray(x) - X_STAR) / [1.0, 0.5, 1.0, 0.1]) ** 2))


OPT = {"strategy": "best1bin", "popsize": 8, "maxiter": 150, "tol": 1e-10, "mutation": [0.5, 1.0],
       "recombination": 0.7, "polish": False}
BOUNDS = [(0.0, 3.0), (-1.0, 1.0), (-2.0, 2.0), (-0.2, 0.2)]


def test_optimiser_finds_a_known_minimum_and_is_worker_count_invariant():
    with get_executor(workers=1) as ex:
        r1 = exp3.optimise(stand_in, BOUNDS, OPT, executor=ex, seed=7, args=(2.0,))
    np.testing.assert_allclose(r1["x"], X_STAR, atol=1e-4)
    assert r1["fun"] < 1e-8
    assert r1["nfev"] == r1["population"] * (r1["nit"] + 1)   # deferred updating: whole generations
    with get_executor(workers=2) as ex:
        r2 = exp3.optimise(stand_in, BOUNDS, dict(OPT, maxiter=20), executor=ex, seed=7, args=(2.0,))
    with get_executor(workers=1) as ex:
        r3 = exp3.optimise(stand_in, BOUNDS, dict(OPT, maxiter=20), executor=ex, seed=7, args=(2.0,))
    assert r2["x"] == r3["x"] and r2["fun"] == r3["fun"] and r2["nfev"] == r3["nfev"]
    with get_executor(workers=1) as ex:
        r4 = exp3.optimise(stand_in, BOUNDS, dict(OPT, maxiter=20), executor=ex, seed=8, args=(2.0,))
    assert r4["x"] != r3["x"]


def test_executor_map_record_resumes_and_budget_stops(tmp_path):
    rec = TaskRecord(tmp_path / "tasks.jsonl")
    budget = exp3.SimulationBudget(max_new=10)
    m = exp3.ExecutorMap(SerialExecutor(), record=rec, prefix="de/x/", budget=budget)
    xs = [np.array([i, 0.5, -1.0, 0.0]) for i in range(8)]
    first = m(lambda x: stand_in(x, 1.0), xs)
    assert first == [stand_in(x, 1.0) for x in xs] and budget.new == 8
    with pytest.raises(UserError, match="stopped after 10 new simulations"):
        m(lambda x: stand_in(x, 1.0), [x + 100 for x in xs])
    assert budget.new == 10   # the two that fitted the budget are recorded
    rec.close()
    rec2 = TaskRecord(tmp_path / "tasks.jsonl")
    assert len(rec2) == 10
    again = exp3.ExecutorMap(SerialExecutor(), record=rec2, prefix="de/x/")

    def must_not_run(x):
        raise AssertionError("a recorded evaluation was simulated again")
    assert again(must_not_run, xs) == first
    assert again.budget.reused == 8 and again.budget.new == 0
    rec2.close()


# ---- the reach simulation --------------------------------------------------------------------------
@pytest.fixture(scope="module")
def quick_cfg():
    cfg = registry.load("exp3", quick=True)
    cfg["seed"] = 0
    return cfg


def test_controller_in_the_loop_follows_eq_2_48(quick_cfg):
    """With a = b = 0 the excitation is the recursion u_{i+1} = clip(c u_i + d) from u_0 = 0.05."""
    p = exp3.problem_for(quick_cfg, "hill_simple")
    for c, d in ((0.5, 0.1), (-1.237, 0.1285)):
        r = exp3.simulate_reach(p, [0.0, 0.0, c, d], record=True)
        u = [p.u_initial]
        for _ in range(r["series"]["t_s"].size - 1):
            u.append(min(max(c * u[-1] + d, p.u_min), p.u_max))
        np.testing.assert_allclose(r["series"]["u_m1"][:-1], u[1:], rtol=0, atol=1e-15)
        np.testing.assert_allclose(r["series"]["u_m6"][:-1], u[1:], rtol=0, atol=1e-15)
        # the muscles are symmetric and equally excited: the arm stays where it is, the cost is that
        # of an arm that does not move
        assert r["cost_radial"] == pytest.approx(reach_sim.still_cost(p)["cost_radial"], rel=1e-3)


def test_reach_is_deterministic_and_history_free(quick_cfg):
    p = exp3.problem_for(quick_cfg, "hill_expanded")
    x1, x2 = [64.6333, 9.2010, -1.2370, 0.1285], [300.0, 30.0, 0.9, 0.4]
    a = exp3.simulate_reach(p, x1)
    exp3.simulate_reach(p, x2)
    b = exp3.simulate_reach(p, x1)
    assert a == b
    assert not a["failed"] and a["cost_radial"] < 0.05 * reach_sim.still_cost(p)["cost_radial"]
    assert exp3.objective(np.array(x1), p) == math.log10(a["cost_radial"])


def test_bad_configuration_is_named(quick_cfg):
    bad = dict(quick_cfg, controller=dict(quick_cfg["controller"], control_dt=0.0003, delay=0.0003 * 80))
    with pytest.raises(ValueError, match="control_dt = 0.0003 s is not a whole number of MuJoCo steps"):
        reach_sim._Bound(exp3.problem_for(bad, "hill_simple"))
    bad = dict(quick_cfg, optimiser=dict(quick_cfg["optimiser"], bounds=dict(quick_cfg["optimiser"]["bounds"],
                                                                                  c=[1.0, -1.0])))
    with pytest.raises(ValueError, match=r"optimiser.bounds.c = \[1.0, -1.0\]"):
        exp3.protocol._bounds(bad)
    groups = [dict(g) for g in quick_cfg["muscle_group"]]
    groups[1]["muscles"] = ["m5"]
    with pytest.raises(ValueError, match="does not cover muscle.* m6"):
        reach_sim._Bound(exp3.problem_for(dict(quick_cfg, muscle_group=groups), "hill_simple"))


def test_same_seed_same_optimum_with_one_or_two_workers(quick_cfg):
    p = exp3.problem_for(quick_cfg, "hill_expanded")
    reach_sim.built(p)   # built before the workers fork
    opt = dict(quick_cfg["optimiser"], popsize=2, maxiter=1)
    bounds = exp3.protocol._bounds(quick_cfg)
    out = []
    for w in (1, 2):
        with get_executor(workers=w) as ex:
            out.append(exp3.optimise(exp3.objective, bounds, opt, executor=ex, seed=3, args=(p,)))
    assert out[0]["x"] == out[1]["x"] and out[0]["fun"] == out[1]["fun"]
    assert out[0]["nfev"] == out[1]["nfev"] == 16


# ---- the feedback delay ------------------------------------------------------------------------------
#: simulate_reach before the feedback delay and the reach set existed (commit 942871d), quick config
#: (300 bins), reach (0, 0.4525) -> (0.15, 0.30) m: {model: {vector: (C radial, C Euclidean, end error)}}
BEFORE = {
    "huxley": {(64.6333, 9.2010, -1.2370, 0.1285): (4.775427189666852e-06, 2.719695762349382e-05, 0.0025916682631904452),
               (1634.0, 29.8, -0.613, 0.5): (1.7558872634632105e-07, 1.7378687388984282e-06, 0.005939929024787128)},
    "hill_expanded": {(64.6333, 9.2010, -1.2370, 0.1285): (4.479678036003434e-05, 0.00016845399202854055,
                                                           0.007581960208478628),
                      (1634.0, 29.8, -0.613, 0.5): (3.252101661786598e-07, 1.4373675558457274e-06,
                                                    0.0006443587156054131)},
}


#: how closely ``BEFORE`` must be met: the Hill kinds to the numba cache history (~1e-12). Huxley's
#: split cells are re-split on their breakpoints since then (docs/models.md 2.3, item 5), which moved
#: these Huxley numbers by up to 1.2e-4 relative; a one-interval (1 ms) delay moves at least one
#: number of each vector by 1e-2 or more (measured: 1.1e-3 to 1.1e-2, and 0.9 to 5.7).
RTOL_BEFORE = {"huxley": 1e-3, "hill_expanded": 1e-9}


def _with(cfg, **controller):
    return dict(cfg, controller=dict(cfg["controller"], **controller))


@pytest.mark.parametrize("model", sorted(BEFORE))
def test_zero_delay_reproduces_the_undelayed_law(quick_cfg, model):
    p = exp3.problem_for(_with(quick_cfg, delay=0.0), model, end=(0.15, 0.30))
    assert p.delay_steps == 0
    for x, want in BEFORE[model].items():
        r = exp3.simulate_reach(p, x)
        got = (r["cost_radial"], r["cost_euclidean"], r["endpoint_error"])
        np.testing.assert_allclose(got, want, rtol=RTOL_BEFORE[model], atol=0)


def test_delayed_feedback_uses_the_errors_of_k_intervals_ago(quick_cfg):
    """u_{i+1} = clip(a (l - l_opt)(t_{i-k}) + c u_i + d) with k = delay / control_dt, errors of t_0 before
    k intervals have passed (b = 0: the recorded series hold l_mtc and l_opt but not v)."""
    cfg = _with(quick_cfg, delay=0.025)
    p = exp3.problem_for(cfg, "hill_expanded", end=(0.15, 0.30))
    assert p.delay_steps == 25
    a, c, d = 800.0, -0.5, 0.2
    s = exp3.simulate_reach(p, [a, 0.0, c, d], record=True)["series"]
    n = s["t_s"].size - 1
    for m in ("m1", "m3", "m6"):
        err = s[f"l_mtc_{m}_m"] - s[f"l_opt_{m}_m"]
        u = [p.u_initial]
        for i in range(n):
            u.append(min(max(a * err[max(i - 25, 0)] + c * u[-1] + d, p.u_min), p.u_max))
        np.testing.assert_allclose(s[f"u_{m}"][:-1], u[1:], rtol=0, atol=1e-12)
    # the delay changes the reach, and an undelayed run differs from it
    r0 = exp3.simulate_reach(exp3.problem_for(_with(quick_cfg, delay=0.0), "hill_expanded", end=(0.15, 0.30)),
                             [a, 0.0, c, d])
    assert exp3.simulate_reach(p, [a, 0.0, c, d])["cost_radial"] != r0["cost_radial"]


def test_bad_delay_is_named(quick_cfg):
    with pytest.raises(ValueError, match=r"controller.delay = 0.0255 s is not a whole number of control intervals"):
        exp3.problem_for(_with(quick_cfg, delay=0.0255), "hill_simple")
    with pytest.raises(ValueError, match="not shorter than the reach"):
        reach_sim._Bound(exp3.problem_for(_with(quick_cfg, delay=0.35), "hill_simple"))


# ---- reaches and restart seeds ----------------------------------------------------------------------
def test_reaches_are_every_direction_times_every_distance(quick_cfg):
    cfg = dict(quick_cfg, reach=dict(quick_cfg["reach"], directions_deg=[30.0, 270.0], distances=[0.08, 0.15]))
    rs = exp3.reach_targets(cfg)
    assert [r["id"] for r in rs] == ["30deg_80mm", "30deg_150mm", "270deg_80mm", "270deg_150mm"]
    for r in rs:
        d = np.subtract(r["end_m"], r["start_m"])
        assert np.hypot(*d) == pytest.approx(r["distance_m"], abs=1e-15)
        assert math.degrees(math.atan2(d[1], d[0])) % 360 == pytest.approx(r["direction_deg"] % 360, abs=1e-12)
    # 270 deg, 0.15 m: straight towards the shoulder
    np.testing.assert_allclose(rs[3]["end_m"], [0.0, 0.45254833995939 - 0.15], atol=1e-15)
    far = dict(quick_cfg, reach=dict(quick_cfg["reach"], directions_deg=[90.0], distances=[0.2]))
    with pytest.raises(ValueError, match=r"reach \[0.0, 0.45254833995939\] -> \[0.0, 0.6525\] m: .*out of reach"):
        reach_sim._Bound(exp3.problem_for(far, "hill_simple", end=exp3.reach_targets(far)[0]["end_m"]))
    twice = dict(quick_cfg, reach=dict(quick_cfg["reach"], directions_deg=[30.0, 30.0]))
    with pytest.raises(ValueError, match="repeat a reach"):
        exp3.reach_targets(twice)


def test_restart_seeds_are_paired_and_distinct():
    seeds = {(r, k): exp3.restart_seed(0, r, k) for r in range(6) for k in range(5)}
    assert len(set(seeds.values())) == 30
    assert exp3.restart_seed(0, 2, 3) == seeds[2, 3]          # a pure function: every model gets the same
    assert exp3.restart_seed(1, 2, 3) != seeds[2, 3]


def test_de_task_is_the_optimiser_in_one_task(quick_cfg):
    p = exp3.problem_for(quick_cfg, "hill_simple")
    opt = dict(quick_cfg["optimiser"], popsize=2, maxiter=1)
    bounds = exp3.protocol._bounds(quick_cfg)
    r = exp3.de_task((p, bounds, opt, 11))
    with get_executor(workers=1) as ex:
        ref = exp3.optimise(exp3.objective, bounds, opt, executor=ex, seed=11, args=(p,))
    assert r["x"] == ref["x"] and r["fun"] == ref["fun"] and r["nfev"] == ref["nfev"] == 16
    assert r["cost_radial"] == pytest.approx(10 ** r["fun"], rel=1e-12) and r["seed"] == 11


# ---- the protocol end to end (--quick) --------------------------------------------------------------
def test_quick_run_writes_optima_fractions_profiles_and_figures(tmp_path):
    from musclesim.app.cli import main

    out = tmp_path / "exp3"
    assert main(["run", "exp3", "--quick", "--out", str(out), "--no-progress"]) == 0
    s = json.loads((out / "summary.json").read_text())
    cfg = registry.load("exp3", quick=True)
    res = s["results"]
    rids = [r["id"] for r in res["reaches"]]
    assert rids == ["90deg_150mm", "270deg_150mm"]
    n_rest = cfg["optimiser"]["restarts"]
    n_scales = len(cfg["robustness"]["scales_percent"])
    lo_hi = [cfg["optimiser"]["bounds"][n] for n in exp3.PARAM_NAMES]
    for m in ("huxley", "hill_expanded", "hill_simple"):
        for rid in rids:
            o = res["optimum"][m][rid]
            assert len(o["restarts"]) == n_rest
            for k, x in enumerate(o["restarts"]):
                assert all(lo <= v <= hi for v, (lo, hi) in zip(x["vector"], lo_hi))
                assert x["evaluations"] == 4 * cfg["optimiser"]["popsize"] * (cfg["optimiser"]["maxiter"] + 1)
                assert x["cost"] == x["cost_radial_m2s"] > 0
                assert x["seed"] == exp3.restart_seed(0, rids.index(rid), k)
            costs = [x["cost"] for x in o["restarts"]]
            assert o["cost"]["mean"] == pytest.approx(np.mean(costs)) and o["cost"]["sd"] == pytest.approx(
                np.std(costs, ddof=1))
            for sw in res["robustness"][m][rid]:
                for name in exp3.PARAM_NAMES:
                    cur = sw[name]
                    assert len(cur["normalised_change"]) == n_scales
                    i0 = cur["scale_percent"].index(0.0)
                    assert cur["normalised_change"][i0] == pytest.approx(0.0, abs=1e-12)   # the optimum itself
            prof = res["profile"][m][rid]
            assert prof["a"] == cfg["profile"]["a"] and len(prof["cost_m2s"]) == len(prof["a"])
            assert prof["argmin_a"] == prof["a"][int(np.argmin(prof["cost_m2s"]))]
        # the same seed gives every model the same initial population: the first members are paired
    assert res["optimum"]["huxley"][rids[0]]["restarts"][0]["seed"] == \
        res["optimum"]["hill_simple"][rids[0]]["restarts"][0]["seed"]
    checks = {c["id"]: c for c in s["checks"]}
    assert set(checks) == set(exp3.CLAIM_KEYS)
    H, E = res["optimum"]["huxley"], res["optimum"]["hill_expanded"]
    lower = [h["cost"] < e["cost"] for rid in rids for h, e in zip(H[rid]["restarts"], E[rid]["restarts"])]
    rep = checks["huxley_lower_cost"]["replicates"]
    assert rep["n"] == len(rids) * n_rest and rep["held"] == sum(lower) and rep["fraction"] == sum(lower) / rep["n"]
    c = checks["huxley_lower_cost"]
    assert c["numbers"].get("holds_if_conclusive", c["holds"]) == (rep["fraction"] > 0.5)
    # optima that mostly did not converge make the verdict inconclusive, with the convergence numbers
    conv = min(res["model_summary"][m]["converged_fraction"] for m in ("huxley", "hill_expanded"))
    assert (c["verdict"] == "inconclusive") == (conv < 0.5)
    if conv < 0.5:
        assert c["holds"] is None and "converged:" in c["inconclusive_because"]
    rob = res["robustness"]
    more_a = [rob["huxley"][rid][k]["a"]["mean_normalised_change"] < rob["hill_expanded"][rid][k]["a"][
        "mean_normalised_change"] for rid in rids for k in range(n_rest)]
    assert checks["huxley_more_robust_a"]["replicates"]["held"] == sum(more_a)
    no_opt = [not x["found"] for rid in rids for x in res["optimum"]["hill_simple"][rid]["restarts"]]
    assert checks["hill_simple_no_optimum"]["replicates"]["held"] == sum(no_opt)
    for name in ("exp3_fig3_7.png", "exp3_fig3_8.png", "exp3_profile.png"):
        assert (out / "figures" / name).stat().st_size > 10_000
    assert (out / "tasks" / "exp3.jsonl").is_file()
    md = (out / "report.md").read_text()
    assert "No optimum was found for the Hill_simple model" in md
    assert f"| {rep['held']} of {rep['n']} |" in md
    # the series hold what the figures need, and the cost can be recomputed from them
    from musclesim.io import read_series

    best = H[rids[0]]["restarts"][H[rids[0]]["best_restart"]]
    hs = read_series(out / "series" / f"huxley_{rids[0]}_optimum.csv")
    c = reach.radial_cost(hs["t_s"], np.c_[hs["hand_x_m"], hs["hand_y_m"]], np.c_[hs["ref_x_m"], hs["ref_y_m"]])
    assert c == pytest.approx(best["cost_radial_m2s"], rel=1e-6)
    np.testing.assert_allclose([hs["ref_x_m"][-1], hs["ref_y_m"][-1]], res["reaches"][0]["end_m"], atol=1e-12)
    # the tables the model card takes (scripts/exp3_tables.py) come from the same summary
    t = exp3.tables(s)
    assert set(t) == {"setup", "optimum", "models", "verdicts", "profile", "budget"}
    assert t["verdicts"] in md
    import importlib.util
    from pathlib import Path

    path = Path(__file__).resolve().parent.parent / "scripts" / "exp3_tables.py"
    spec = importlib.util.spec_from_file_location("exp3_tables", path)
    script = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(script)
    data_file = tmp_path / "exp3.json"
    assert script.main([str(out), "--prefix", "quick", "--out", str(data_file)]) == 0
    data = json.loads(data_file.read_text())
    assert data["tables"]["quick_verdicts"] == t["verdicts"] and data["runs"]["quick"]["quick"] is True
    assert script.main([str(tmp_path), "--prefix", "suite", "--out", str(data_file)]) == 0   # a suite: its exp3/
    (tmp_path / "empty").mkdir()
    assert script.main([str(tmp_path / "empty"), "--out", str(data_file)]) == 2   # not a results folder


def test_protocol_stops_at_max_sims_and_resumes_from_its_record(quick_cfg, tmp_path):
    """A run stopped by --max-sims keeps the optimisations it finished; the rerun runs only the rest and
    ends where an uninterrupted run ends."""
    work = tmp_path / "work"
    per_de = 4 * quick_cfg["optimiser"]["popsize"] * (quick_cfg["optimiser"]["maxiter"] + 1)
    with pytest.raises(UserError, match=f"stopped after {per_de} new simulations"):
        exp3.run(quick_cfg, ["hill_simple"], RunOptions("exp3", work=work, max_sims=per_de - 1, progress=False))
    with TaskRecord(work / "tasks.jsonl") as rec:
        assert len(rec) == 2   # the config fingerprint + one optimisation
    done = exp3.run(quick_cfg, ["hill_simple"], RunOptions("exp3", work=work, progress=False))
    ctx = done.context
    assert ctx["simulations_reused"] == per_de
    fresh = exp3.run(quick_cfg, ["hill_simple"], RunOptions("exp3", work=tmp_path / "fresh", progress=False))
    assert ctx["simulations_run"] + ctx["simulations_reused"] == fresh.context["simulations_run"]
    def _nowall(rs):
        return [{k: v for k, v in r.items() if k != "wall_seconds"} for r in rs]
    assert _nowall(done.runs[0]["restarts"]) == _nowall(fresh.runs[0]["restarts"])
    np.testing.assert_array_equal(done.series["hill_simple_robustness"]["cost_radial_m2s"],
                                  fresh.series["hill_simple_robustness"]["cost_radial_m2s"])
    # another configuration must not reuse the record
    other = dict(quick_cfg, seed=1)
    with pytest.raises(UserError, match="another configuration or seed"):
        exp3.run(other, ["hill_simple"], RunOptions("exp3", work=work, progress=False))


def test_full_fidelity_table_and_quick_full_exclusive():
    cfg = registry.load("exp3", full=True)
    base = registry.load("exp3")
    assert cfg["full"] and not base["full"]
    assert len(exp3.reach_targets(cfg)) > len(exp3.reach_targets(base)) >= 6
    assert base["optimiser"]["restarts"] >= 5 and cfg["optimiser"]["restarts"] >= 5
    assert cfg["optimiser"]["popsize"] > base["optimiser"]["popsize"]
    assert base["controller"]["delay"] == 0.0 and base["controller"]["sensitivity_delay"] == 0.025
    assert exp3.fingerprint(cfg) != exp3.fingerprint(base)
    with pytest.raises(UserError, match="--quick and --full exclude each other"):
        registry.load("exp3", quick=True, full=True)
    assert registry.load("exp1a", full=True)["full"] is False   # no [full] table: default fidelity
