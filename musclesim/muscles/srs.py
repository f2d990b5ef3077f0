"""The short-range stiffness (SRS) element of ``hill_srs``: the one owner of its equations.

After De Groote, Allen & Ting 2017 (J Biomech 55:71-77): a spring in parallel with the Hill CE
whose stiffness is proportional to the active isometric force and which acts over a short stretch
only (docs/models.md, "hill_srs: a Hill model with explicit short-range stiffness")::

    F_SRS = gamma * F_max * a * F_L(l_ce) * x          0 <= x <= delta
    k_SRS = gamma * F_max * a * F_L(l_ce) / l_ce_opt    (isometric, for a stretch)

``x`` is the element's strain in units of ``l_ce_opt``. Two variants (``srs_reference``):

* ``"onset"`` (De Groote's, the default): ``x = clip((l_ce - l_onset) / l_ce_opt, 0, delta)`` with
  the reference ``l_onset`` fixed at the stretch onset -- the state's initialisation, or the moment
  the protocol names as the perturbation's onset (``Muscle.srs_onset``, ``Simulation.srs_onset``,
  ``Event(srs_onset=True)``). The force is a function of the stretch since the onset alone: no
  turnover, no slip of the reference, none in shortening. The state ``s[3]`` holds the unclipped
  stretch ``(l_ce - l_onset) / l_ce_opt``.
* ``"turnover"`` (this project's variant): ``x`` is the stretch since the bonds last attached. Beyond
  ``delta`` they slip (x stays at delta), in shortening they re-attach at the shorter length (x stays
  at 0: the reference ratchets), and at any length they turn over with time constant ``tau`` (x
  relaxes to 0: a held stretch's force fades and the range recovers). ``tau`` is our choice (De
  Groote simulate only the first 50-100 ms after an onset and need no reset). ``s[3]`` holds x; an
  onset changes nothing.

Discretisation, per step of length dt from CE length l_old with state r_old to l::

    r(l) = c * (r_old + (l - l_old) / l_ce_opt),   x = clip(r, 0, delta)
    c = exp(-dt / tau) (turnover; the state becomes x)    c = 1 (onset; the state stays r)

exact for a length step followed by a hold; linear in l, so the Hill CE-length solve
(:mod:`.hill`) stays a scalar monotone equation.
"""

from __future__ import annotations

import math

from .elements import force_length
from .jit import kernel
from .layout import P_FMAX, P_LOPT, P_SRS_GAMMA, P_SRS_ONSET, P_SRS_RANGE, P_SRS_TAU, S_LCE, S_SRS_X

#: ``keep`` argument meaning "no SRS element" (the plain Hill kinds)
NO_SRS = -1.0


@kernel
def srs_keep(p, dt):
    """Fraction c of the element's state kept over a step of dt: exp(-dt / tau) (turnover), 1 (onset)."""
    if p[P_SRS_ONSET] != 0.0:
        return 1.0
    return math.exp(-dt / p[P_SRS_TAU])


@kernel
def srs_strain(p, l_ce, l_old, r_old, keep):
    """State r, strain x and dx/dl (1/m; the lengthening-side slope: at x = 0 the element is in range)
    at CE length ``l_ce`` at the end of a step from (``l_old``, state ``r_old``)."""
    lopt = p[P_LOPT]
    r = keep * (r_old + (l_ce - l_old) / lopt)
    if r < 0.0:
        x, dx = 0.0, 0.0
    elif r >= p[P_SRS_RANGE]:
        x, dx = p[P_SRS_RANGE], 0.0
    else:
        x, dx = r, keep / lopt
    if p[P_SRS_ONSET] == 0.0:
        r = x  # turnover: the reference follows a slip or a shortening
    return r, x, dx


@kernel
def srs_force(p, a, l_ce, x, dx):
    """F_SRS (N) and dF_SRS/dl_ce (N/m) at activation ``a``, CE length ``l_ce`` and strain ``x``
    (with dx/dl = ``dx``)."""
    fl, dfl = force_length(p, l_ce)
    g = p[P_SRS_GAMMA] * p[P_FMAX] * a
    return g * fl * x, g * (dfl * x + fl * dx)


@kernel
def srs_of_state(p, s, a):
    """F_SRS and its stiffness for the state ``s`` (element state ``s[S_SRS_X]`` at ``s[S_LCE]``)."""
    r = s[S_SRS_X]
    rng = p[P_SRS_RANGE]
    if r < 0.0:
        x, dx = 0.0, 0.0
    elif r >= rng:
        x, dx = rng, 0.0
    else:
        x, dx = r, 1.0 / p[P_LOPT]
    return srs_force(p, a, s[S_LCE], x, dx)
