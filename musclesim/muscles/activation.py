"""First-order activation dynamics, shared by every muscle kind (exact update over a step).
"""

from __future__ import annotations

import math

from .jit import kernel
from .layout import P_TACT, P_TDEACT


@kernel(inline="always")
def _excitation(u):
    """The excitation clipped to [0, 1]."""
    if u < 0.0:
        return 0.0
    if u > 1.0:
        return 1.0
    return u


@kernel(inline="always")
def activation_step(p, a, u, dt):
    """Exact update of da/dt = (u - a)/tau over dt, tau = t_act if u > a else t_deact."""
    u = _excitation(u)
    tau = p[P_TACT] if u > a else p[P_TDEACT]
    return u + (a - u) * math.exp(-dt / tau)


@kernel(inline="always")
def activation_decays(p, dt):
    """The two decays :func:`activation_step` uses over dt (exp(-dt/t_act), exp(-dt/t_deact)), for a
    kernel that caches them."""
    return math.exp(-dt / p[P_TACT]), math.exp(-dt / p[P_TDEACT])


@kernel(inline="always")
def activation_step_with(a, u, e_act, e_deact):
    """:func:`activation_step` given its two decays over dt (:func:`activation_decays`): the same
    numbers."""
    u = _excitation(u)
    return u + (a - u) * (e_act if u > a else e_deact)
