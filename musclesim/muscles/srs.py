"""The short-range stiffness (SRS) element of ``hill_srs``: the one owner of its equations.

After De Groote, Allen & Ting 2017 (J Biomech 55:71-77): a spring in parallel with the Hill CE
whose stiffness is proportional to the active isometric force and which acts over a short stretch
only (docs/models.md, "hill_srs: a Hill model with explicit short-range stiffness")::

    F_SRS = gamma * F_max * a * F_L(l_ce) * x          0 <= x <= delta
    k_SRS = gamma * F_max * a * F_L(l_ce) / l_ce_opt    (isometric, for a stretch)

``x`` is the element's strain in units of ``l_ce_opt``: the stretch of the CE since its bonds
last attached. Beyond ``delta`` the bonds slip (x stays at delta: the force no longer rises), in
shortening they re-attach at the shorter length (x stays at 0: the element never pushes), and at
any length they turn over with time constant ``tau`` (x relaxes to 0: the force of a held stretch
fades and the full range recovers). The last is this project's addition (De Groote simulate only
the first 50-100 ms after a perturbation's onset and need no reset).

Discretisation, per step of length dt from CE length l_old with strain x_old to l::

    x(l) = clip(c * (x_old + (l - l_old) / l_ce_opt), 0, delta),   c = exp(-dt / tau)

exact for a length step followed by a hold; linear in l, so the Hill CE-length solve
(:mod:`.hill`) stays a scalar monotone equation.
"""

from __future__ import annotations

import math

from .elements import force_length
from .jit import kernel
from .layout import P_FMAX, P_LOPT, P_SRS_GAMMA, P_SRS_RANGE, P_SRS_TAU, S_LCE, S_SRS_X

#: ``keep`` argument meaning "no SRS element" (the plain Hill kinds)
NO_SRS = -1.0


@kernel
def srs_keep(p, dt):
    """Fraction c = exp(-dt / tau) of the element's strain kept over a step of dt."""
    return math.exp(-dt / p[P_SRS_TAU])


@kernel
def srs_strain(p, l_ce, l_old, x_old, keep):
    """Strain x at CE length ``l_ce`` at the end of a step from (``l_old``, ``x_old``), and dx/dl
    (1/m; the lengthening-side slope: at x = 0 the element is in range)."""
    lopt = p[P_LOPT]
    x = keep * (x_old + (l_ce - l_old) / lopt)
    if x < 0.0:
        return 0.0, 0.0
    if x >= p[P_SRS_RANGE]:
        return p[P_SRS_RANGE], 0.0
    return x, keep / lopt


@kernel
def srs_force(p, a, l_ce, x, dx):
    """F_SRS (N) and dF_SRS/dl_ce (N/m) at activation ``a``, CE length ``l_ce`` and strain ``x``
    (with dx/dl = ``dx``)."""
    fl, dfl = force_length(p, l_ce)
    g = p[P_SRS_GAMMA] * p[P_FMAX] * a
    return g * fl * x, g * (dfl * x + fl * dx)


@kernel
def srs_of_state(p, s, a):
    """F_SRS and its stiffness for the state ``s`` (strain ``s[S_SRS_X]`` at ``s[S_LCE]``)."""
    x = s[S_SRS_X]
    dx = 1.0 / p[P_LOPT] if x < p[P_SRS_RANGE] else 0.0
    return srs_force(p, a, s[S_LCE], x, dx)
