"""The passive elements and the force-length factor, shared by every muscle kind: the Gaussian
force-length relation of the CE, the series element (tendon: exponential or Thelen toe + linear)
and the parallel element.
"""

from __future__ import annotations

import math

from .jit import kernel
from .layout import (OUT_ACT, OUT_F_CE, OUT_F_PE, OUT_F_SE, OUT_FORCE, OUT_L_CE, OUT_STIFF, OUT_V_CE, P_FLW, P_FMAX,
                     P_LOPT, P_PE_DEN, P_PE_SH, P_PE_SLACK, P_PE_XM, P_RIGID, P_SE_DEN, P_SE_EPS_TOE, P_SE_EXP,
                     P_SE_FTOE, P_SE_KLIN, P_SE_SH, P_SE_SLACK, P_SE_XM, P_USE_FL, P_USE_PE)


@kernel(inline="always")
def force_length(p, l_ce):
    """Gaussian force-length factor and its derivative (1/m)."""
    if p[P_USE_FL] == 0.0:
        return 1.0, 0.0
    w = p[P_FLW]
    d = (l_ce - p[P_LOPT]) / w
    fl = math.exp(-d * d)
    return fl, -2.0 * d / w * fl


@kernel
def series_element(p, l_se):
    """Tendon force (N) and stiffness (N/m) at tendon length l_se."""
    return series_element_inline(p, l_se)


@kernel(inline="always")
def series_element_inline(p, l_se):
    """:func:`series_element`, inlined into its caller (a kernel that evaluates the tendon several
    times per step). exp(shape) - 1 is the packed constant ``P_SE_DEN``."""
    slack = p[P_SE_SLACK]
    eps = (l_se - slack) / slack
    if eps <= 0.0:
        return 0.0, 0.0
    fmax = p[P_FMAX]
    k = p[P_SE_SH]
    if p[P_SE_EXP] != 0.0:
        e0 = p[P_SE_XM]
        den = p[P_SE_DEN]
        ex = math.exp(k * eps / e0)
        return fmax * (ex - 1.0) / den, fmax * k / e0 * ex / (den * slack)
    eps_toe = p[P_SE_EPS_TOE]
    if eps <= eps_toe:
        den = p[P_SE_DEN]
        ex = math.exp(k * eps / eps_toe)
        ftoe = p[P_SE_FTOE]
        return fmax * ftoe * (ex - 1.0) / den, fmax * ftoe * k / eps_toe * ex / (den * slack)
    klin = p[P_SE_KLIN]
    return fmax * (p[P_SE_FTOE] + klin * (eps - eps_toe)), fmax * klin / slack


@kernel
def parallel_element(p, l_ce):
    """Passive force (N) and stiffness (N/m) at CE length l_ce (l_PE = l_CE)."""
    return parallel_element_inline(p, l_ce)


@kernel(inline="always")
def parallel_element_inline(p, l_ce):
    """:func:`parallel_element`, inlined into its caller. exp(shape) - 1 is the packed constant
    ``P_PE_DEN``."""
    if p[P_USE_PE] == 0.0:
        return 0.0, 0.0
    slack = p[P_PE_SLACK]
    eps = (l_ce - slack) / slack
    if eps <= 0.0:
        return 0.0, 0.0
    k = p[P_PE_SH]
    e0 = p[P_PE_XM]
    den = p[P_PE_DEN]
    ex = math.exp(k * eps / e0)
    return p[P_FMAX] * (ex - 1.0) / den, p[P_FMAX] * k / e0 * ex / (den * slack)


@kernel
def mtc_outputs(p, a, l_ce, v_ce, fce, stiffness, l_mtc, out):
    """Write every output slot of a muscle-tendon complex whose CE gives ``fce`` (N) and
    ``stiffness`` (N/m) at ``l_ce``: the parallel element at ``l_ce`` and the MTC force, which is the
    tendon force at ``l_mtc`` (a rigid tendon carries F_CE + F_PE). Shared by every muscle kind."""
    fpe, _k = parallel_element(p, l_ce)
    fse = 0.0
    if p[P_RIGID] == 0.0:
        fse, _k = series_element(p, l_mtc - l_ce)
    mtc_write(p, a, l_ce, v_ce, fce, stiffness, fpe, fse, out)


@kernel(inline="always")
def mtc_write(p, a, l_ce, v_ce, fce, stiffness, fpe, fse, out):
    """:func:`mtc_outputs` given the parallel element's force ``fpe`` at ``l_ce`` and the tendon's
    ``fse`` at ``l_mtc - l_ce`` (ignored for a rigid tendon), for a kernel that has them already."""
    if p[P_RIGID] != 0.0:
        fse = fce + fpe
    out[OUT_FORCE] = fse
    out[OUT_F_CE] = fce
    out[OUT_F_PE] = fpe
    out[OUT_F_SE] = fse
    out[OUT_L_CE] = l_ce
    out[OUT_V_CE] = v_ce
    out[OUT_ACT] = a
    out[OUT_STIFF] = stiffness
