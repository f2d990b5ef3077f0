"""The static-stiffness bound of Experiment 2 (musclesim/experiments/stability_bound.py).

The analytic linearised joint stiffness is checked against an independent finite difference of the
static joint torque that MuJoCo computes with the control callback (muscle tensions from the
kernels' equilibrium solver, tendon moment arms, passive torques, gravity), and against closed forms."""

from __future__ import annotations

import math

import mujoco
import numpy as np
import pytest

from musclesim.experiments import exp2, stability_bound as SB
from musclesim.experiments.registry import load


def _args(scenario: str, model: str, region: str):
    cfg = load(scenario)
    return cfg, exp2.task_args(cfg, model, region, 0.0)


@pytest.mark.parametrize("model", ["huxley", "hill_expanded", "hill_simple"])
@pytest.mark.parametrize("scenario,region", [("exp2b", "low_negative"), ("exp2a", "medium_positive")])
def test_stiffness_matches_finite_difference_of_simulated_torque(scenario, region, model):
    _, a = _args(scenario, model, region)
    act = 0.6
    arm = SB.Arm(a["model"], a["kind"], a["overrides"])
    js = arm.stiffness(act)
    K = np.array(js["K"])
    q0 = arm.d.qpos.copy()
    h = 1e-6
    Kfd = np.zeros_like(K)
    for k, jn in enumerate(js["joints"]):
        adr = arm.m.jnt_qposadr[mujoco.mj_name2id(arm.m, mujoco.mjtObj.mjOBJ_JOINT, jn)]
        qp, qm = q0.copy(), q0.copy()
        qp[adr] += h
        qm[adr] -= h
        tp = SB.static_torque(a["model"], a["kind"], a["overrides"], act, qp, js["joints"])
        tm = SB.static_torque(a["model"], a["kind"], a["overrides"], act, qm, js["joints"])
        Kfd[:, k] = -(tp - tm) / (2 * h)
    # the muscles contribute several N m/rad; agreement to 1e-6 of the largest entry
    assert np.max(np.abs(K - Kfd)) <= 1e-6 * np.max(np.abs(K)) + 1e-9
    assert np.max(np.abs(K)) > 1.0


def test_gravity_stiffness_of_the_1dof_arm_is_minus_m_g_l():
    _, a = _args("exp2a", "hill_simple", "high_positive")
    js = SB.joint_stiffness(a["model"], a["kind"], a["overrides"], 0.5)
    # arm 1.8 kg with its centre of mass at 0.16 m, ball 1 kg at 0.32 m, upright (arm_1dof_ball.xml)
    assert js["K_gravity"][0][0] == pytest.approx(-(1.8 * 0.16 + 1.0 * 0.32) * 9.81, rel=1e-12)
    assert js["K_passive"] == [[0.0]]


def test_rigid_tendon_stiffness_is_the_force_length_slope():
    cfg, a = _args("exp2a", "hill_simple", "high_positive")
    reg = next(r for r in cfg["regions"] if r["id"] == "high_positive")["long"]
    act = 0.4
    js = SB.joint_stiffness(a["model"], a["kind"], a["overrides"], act)
    w = 0.6 * 0.03 * math.pi            # eq. 2.3 over the shoulder's range [0, pi]
    d = reg["l_ce0"] - reg["l_ce_opt"]  # the CE sits at l_ce0 (rigid tendon l_t = slack)
    k = act * 600.0 * (-2.0 * d / w ** 2) * math.exp(-(d / w) ** 2)
    assert js["l_ce"][0] == pytest.approx(reg["l_ce0"], abs=1e-12)
    assert js["k_mtc"][0] == pytest.approx(k, rel=1e-9)
    assert js["K_muscle"][0][0] == pytest.approx(2 * 0.03 ** 2 * k, rel=1e-9)


def test_least_activation():
    assert SB.least_activation(lambda a: a - 0.3) == pytest.approx(0.3, abs=1e-6)
    assert SB.least_activation(lambda a: 1.0) == 0.0
    assert SB.least_activation(lambda a: -1.0 + 0.5 * a) is None


def test_compare_explains_a_threshold_below_the_bound():
    cfg = load("exp2a")
    sk = "hill_simple/high_positive"
    searches = {sk: {"min_excitation": 0.3, "bracket": [0.25, 0.3], "evaluated": [[0.25, False], [0.3, True]]}}
    verdicts = {sk: {"0.300000000": {"reason": "stable", "max_dev_window_m": 4e-4,
                                     "outward_velocity_rad_per_s": 1e-5, "t_stop_s": 10.0}}}
    out = SB.compare(cfg, ["hill_simple"], ["high_positive"], searches, verdicts, task_args=exp2.task_args)
    d = out["stability_bound_detail"]["hill_simple"]["high_positive"]
    assert out["stability_bound"]["hill_simple"]["high_positive"] == pytest.approx(0.3704, abs=5e-4)
    assert d["agrees"] is False
    (run,) = d["contradicting_runs"]
    assert run["excitation"] == 0.3 and run["lambda_min"] < 0 and run["efold_s"] > 0
    assert "stable below the static bound" in d["why"] and "0.4 mm" in d["why"]


def test_the_srs_stiffness_the_bound_leaves_out_is_de_grootes_k_srs():
    """hill_srs (De Groote's onset reference): k_SRS = gamma F_max a F_L(l_ce) / l_ce_opt per muscle,
    reported beside the bound (not in it); the turnover variant and Hill_expanded have none."""
    from musclesim.experiments.variants import VARIANTS

    act = 0.05
    _, a = _args("exp2a", "hill_srs", "high_negative")
    arm = SB.Arm(a["model"], a["kind"], a["overrides"])
    js = arm.stiffness(act)
    for b, k, l_ce in zip(arm.ms.muscles, js["k_srs"], js["l_ce"]):
        p = b.muscle.params
        fl = math.exp(-((l_ce - p.l_ce_opt) / p.fl_width) ** 2)
        assert k == pytest.approx(280.0 * p.f_max * act * fl / p.l_ce_opt, rel=1e-12)
    assert js["lambda_min_srs"] > js["lambda_min"]
    # the bound itself is Hill_expanded's (the element is left out of K)
    _, e = _args("exp2a", "hill_expanded", "high_negative")
    assert SB.Arm(e["model"], e["kind"], e["overrides"]).stiffness(act)["K"] == js["K"]
    for v in ("hill_expanded", "hill_srs_turnover"):
        _, t = _args("exp2a", v, "high_negative")
        jt = SB.Arm(t["model"], t["kind"], t["overrides"]).stiffness(act)
        assert not any(jt["k_srs"]) and jt["lambda_min_srs"] is None
    assert VARIANTS["hill_srs_turnover"].options == {"srs_reference": "turnover"}
