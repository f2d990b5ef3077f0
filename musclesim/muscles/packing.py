"""The packers: one function per muscle kind that writes a parameter set into the flat float64
vector the kernels read (slots named in :mod:`.layout`). :mod:`.kinds` names each kind's packer;
:func:`musclesim.muscles.pack` picks it from the parameter set's class."""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from . import kernels as K
from .params import HillParams, HillSrsParams, HuxleyDMParams, HuxleyParams, HuxleyThesisParams, MuscleParams

__all__ = ["thelen_toe", "pack_huxley", "pack_thesis", "pack_dm", "pack_hill", "pack_hill_srs"]


def thelen_toe(f_toe: float, shape: float, strain: float) -> tuple[float, float]:
    """Toe strain and normalised linear stiffness of the Thelen tendon ([T] eq. 2.36-2.38).

    They make the curve and its slope continuous at the toe and give F_SE(strain) = F_max."""
    e = math.exp(shape)
    A = f_toe * shape * e - f_toe * e + f_toe + e - 1.0
    eps_toe = f_toe * shape * e * strain / A
    k_lin = A / (strain * (e - 1.0))
    return eps_toe, k_lin


def _pack_shared(prm: MuscleParams, n: int) -> np.ndarray:
    p = np.zeros(n)
    eps_toe, k_lin = thelen_toe(prm.se_f_toe, prm.se_shape, prm.se_strain)
    p[K.P_FMAX] = prm.f_max
    p[K.P_LOPT] = prm.l_ce_opt
    p[K.P_FLW] = prm.fl_width
    p[K.P_USE_FL] = float(prm.force_length)
    p[K.P_RIGID] = float(prm.tendon == "rigid")
    p[K.P_LT] = prm.resolved_l_t
    p[K.P_SE_EXP] = float(prm.se_curve == "exponential")
    p[K.P_SE_SLACK] = prm.resolved_l_se_slack
    p[K.P_SE_SH] = prm.se_shape
    p[K.P_SE_XM] = prm.se_strain
    p[K.P_SE_FTOE] = prm.se_f_toe
    p[K.P_SE_EPS_TOE] = eps_toe
    p[K.P_SE_KLIN] = k_lin
    p[K.P_USE_PE] = float(prm.parallel_element)
    p[K.P_PE_SLACK] = prm.resolved_l_pe_slack
    p[K.P_PE_SH] = prm.pe_shape
    p[K.P_PE_XM] = prm.pe_strain
    p[K.P_TACT] = prm.t_act
    p[K.P_TDEACT] = prm.t_deact
    p[K.P_SE_DEN] = math.exp(prm.se_shape) - 1.0
    p[K.P_PE_DEN] = math.exp(prm.pe_shape) - 1.0
    return p


def pack_huxley(prm: HuxleyParams) -> np.ndarray:
    """``huxley``: the shared slots, the rates and the aligned grid; C2 normalises the isometric
    force to F_max."""
    p = _pack_shared(prm, K.N_P_HUXLEY)
    nb = int(prm.n_bins)
    dx = 6.0 * prm.h / nb
    c = prm.f1 / (prm.f1 + prm.g1)
    # X of the isometric state on the aligned grid (midpoint rule, exact for x*c on [0, h])
    centres = -2.0 * prm.h + (np.arange(nb) + 0.5) * dx
    x_iso = float(np.sum(centres[(centres >= 0.0) & (centres <= prm.h)]) * c * dx)
    p[K.P_F1], p[K.P_G1], p[K.P_G2], p[K.P_G3] = prm.f1, prm.g1, prm.g2, prm.g3
    p[K.P_H] = prm.h
    p[K.P_LAM] = prm.lam
    p[K.P_NB] = nb
    p[K.P_DX] = dx
    p[K.P_C2] = prm.f_max / x_iso
    p[K.P_C] = c
    return p


def pack_thesis(prm: HuxleyThesisParams) -> np.ndarray:
    """``huxley_thesis``: the Huxley slots, then the seeded uniform positions on [-2h, 4h]
    (ascending); C2 from the trapezoid rule over them ([T] eq. 2.33)."""
    p = pack_huxley(HuxleyParams(**{f.name: getattr(prm, f.name) for f in dataclasses.fields(HuxleyParams)}))
    rng = np.random.default_rng(int(prm.seed))
    x0 = np.sort(rng.uniform(-2.0 * prm.h, 4.0 * prm.h, int(prm.n_bins)))
    n0 = np.where((x0 > 0.0) & (x0 <= prm.h), prm.f1 / (prm.f1 + prm.g1), 0.0)
    y = x0 * n0
    p[K.P_C2] = prm.f_max / float(np.sum(0.5 * (y[1:] + y[:-1]) * np.diff(x0)))
    return np.concatenate([p, x0])


def pack_dm(prm: HuxleyDMParams) -> np.ndarray:
    """``huxley_dm``: the rate slots of ``huxley`` and the DM's isometric moments (the fixed point of
    its closed moment equations, :func:`.huxley_dm.dm_steady_state`); C2 normalises its force to F_max."""
    p = _pack_shared(prm, K.N_P_DM)
    c = prm.f1 / (prm.f1 + prm.g1)
    p[K.P_F1], p[K.P_G1], p[K.P_G2], p[K.P_G3] = prm.f1, prm.g1, prm.g2, prm.g3
    p[K.P_H] = prm.h
    p[K.P_LAM] = prm.lam
    p[K.P_C] = c
    m = K.dm_steady_state(p, 0.0, np.array([c, c / 2.0, c / 3.0]))  # from the Huxley moments
    if not np.all(np.isfinite(m)) or m[0] <= 0.0 or m[1] <= 0.0:
        raise ValueError(f"huxley_dm: no isometric steady state of the moment equations for f1 = {prm.f1:g}, "
                         f"g1 = {prm.g1:g}, g2 = {prm.g2:g}, g3 = {prm.g3:g} 1/s")
    h = prm.h
    p[K.P_DM_Q0], p[K.P_DM_Q1], p[K.P_DM_Q2] = m[0] * h, m[1] * h * h, m[2] * h ** 3
    p[K.P_C2] = prm.f_max / p[K.P_DM_Q1]
    return p


def pack_hill(prm: HillParams) -> np.ndarray:
    """``hill_expanded`` and ``hill_simple``: the shared slots and the force-velocity constants."""
    p = _pack_shared(prm, K.N_P_HILL)
    p[K.P_USE_FV] = float(prm.force_velocity)
    p[K.P_VVM] = prm.resolved_v_vm
    p[K.P_VER] = prm.v_er
    p[K.P_VML] = prm.v_ml
    p[K.P_VSH] = prm.v_sh
    p[K.P_VSHL] = prm.v_shl
    p[K.P_AMIN] = prm.a_min
    return p


def pack_hill_srs(prm: HillSrsParams) -> np.ndarray:
    """``hill_srs``: the Hill slots, then the short-range stiffness element's."""
    hill = pack_hill(HillParams(**{f.name: getattr(prm, f.name) for f in dataclasses.fields(HillParams)}))
    p = np.concatenate([hill, np.zeros(K.N_P_HILL_SRS - hill.size)])
    p[K.P_SRS_GAMMA], p[K.P_SRS_RANGE], p[K.P_SRS_TAU] = prm.srs_gamma, prm.srs_range, prm.srs_tau
    p[K.P_SRS_ONSET] = float(prm.srs_reference == "onset")
    return p
