"""What the two cat soleus scenarios (``kirsch1994``, ``herzog_leonard2002``) share: the muscle of a
scenario model, the activation that holds a force, per-model checks and the table of every kind
beside both experiments. (Their tasks run through :func:`musclesim.experiments.protocol.run_recorded`.)"""

from __future__ import annotations

import math
from typing import Any, Mapping

from . import cat_soleus
from .base import check
from .variants import VARIANTS

__all__ = ["make_muscle", "activation_for_force", "model_check", "kind_table", "HUXLEY_KINDS", "explain", "round_evidence",
           "kind_of", "srs_range_mm"]


def make_muscle(variant: str, extra: Mapping[str, Any] | None = None):
    """The cat soleus muscle of scenario model ``variant`` (:func:`.cat_soleus.overrides`, plus ``extra``)."""
    from musclesim.muscles import create

    return create(VARIANTS[variant].kind, **{**cat_soleus.overrides(variant), **(extra or {})})


def activation_for_force(muscle, l_mtc: float, force: float) -> float:
    """The constant activation whose isometric equilibrium at ``l_mtc`` (m) has MTC force ``force`` (N)
    (bisection on the model's own equilibrium; a ``ValueError`` naming the reachable range)."""
    from scipy.optimize import brentq

    from musclesim.muscles import OUT_FORCE

    def f(a: float) -> float:
        return float(muscle.evaluate(muscle.initial_state(l_mtc, a), l_mtc)[OUT_FORCE]) - force

    lo, hi = f(0.0), f(1.0)
    if not lo <= 0.0 <= hi:
        raise ValueError(f"a force of {force:g} N is outside what {muscle.kind} holds at this length "
                         f"({lo + force:.3g} to {hi + force:.3g} N)")
    return float(brentq(f, 0.0, 1.0, xtol=1e-10))


def model_check(cfg: Mapping[str, Any], key: str, model: str, holds: bool, criterion: str,
                **numbers: Any) -> dict[str, Any]:
    """:func:`.base.check` for one model: the claim prefixed with the model's label, ``model`` set."""
    c = check(cfg, key, holds, criterion, **numbers)
    c["claim"] = f"{VARIANTS[model].label}: {c['claim']}"
    c["model"] = model
    return c


def kind_table(kirsch: Mapping[str, Any], herzog: Mapping[str, Any], models: list[str]) -> str:
    """The Markdown table model x (K/F slope, B/F slope, gain and phase error at 5 N, RMS force error,
    residual force enhancement) beside the measured values, from the ``results`` of a ``kirsch1994``
    and a ``herzog_leonard2002`` run."""
    import numpy as np

    ref = kirsch["kirsch_soleus"]
    labels = list(next(iter(kirsch["fig3_error"].values()), {}))
    rfe = herzog["rfe_N"]
    big = max(rfe["measured"], key=lambda n: float(n.split("to")[1][:-2]) - float(n.split("to")[0]))

    def rfe_cell(w: str) -> str:
        return ", ".join(f"{v:.2f}" for v in rfe[w][big].values())

    speeds = ", ".join(k.replace("mm_per_s", "") for k in rfe["measured"][big])
    head = (["model", "K/F slope (1/mm)", "B/F slope (ms/mm)"]
            + [f"5 N, {lab}: gain error (RMS %), phase error (RMS deg)" for lab in labels]
            + ["RMS force error, median (max) over trials (N)", f"RFE after {big.replace('to', ' -> ')} at {speeds} mm/s (N)"])
    rows = [["**measured** (Kirsch 1994; Herzog & Leonard 2002)", f"{ref['K']['slope']:.3f}",
             f"{1e3 * ref['B']['slope']:.2f}"] + ["-" for _ in labels] + ["-", rfe_cell("measured")]]
    for m in models:
        if m not in kirsch["slopes"] or m not in herzog["rms_error_N"]:
            continue
        e = kirsch["fig3_error"][m]
        rms = list(herzog["rms_error_N"][m].values())
        rows.append([m, f"{kirsch['slopes'][m]['K']['slope']:.3f}", f"{1e3 * kirsch['slopes'][m]['B']['slope']:.2f}"]
                    + [f"{100 * e[lab]['gain_rms_rel']:.0f}, {e[lab]['phase_rms_deg']:.0f}" for lab in labels]
                    + [f"{np.median(rms):.2f} ({max(rms):.2f})", rfe_cell(m)])
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    lines += ["| " + " | ".join(r) + " |" for r in rows]
    return "\n".join(lines)


# ---- the causes of both validation scenarios (their causes hooks) ----------------------------------

#: the Huxley kinds (their SRS range and bridge turnover explain the validation checks)
HUXLEY_KINDS = ("huxley", "huxley_thesis", "huxley_dm")


def round_evidence(x: Any) -> Any:
    """A cause's evidence with its floats to 4 significant digits (non-finite: None), dicts walked."""
    if isinstance(x, float):
        return float(f"{x:.4g}") if math.isfinite(x) else None
    if isinstance(x, Mapping):
        return {k: round_evidence(v) for k, v in x.items()}
    return x


def explain(cause: str, why: str, also: list[str] | None = None, **evidence: Any) -> dict[str, Any]:
    """One cause (a name of :data:`.causes.CAUSES`; tests/test_validation_suite.py checks them) with its evidence."""
    return {"cause": cause, "also": list(also or []), "why": why, "evidence": round_evidence(evidence)}


def kind_of(s: Mapping[str, Any], model: str) -> str:
    """The muscle kind that ran as ``model`` in summary ``s`` (its recorded parameters)."""
    return s["parameters"]["muscles"].get(model, {}).get("kind", model)


def srs_range_mm(p: Mapping[str, Any]) -> float:
    """lambda h: the MTC-equivalent stretch (mm) over which a bound bridge's force rises from 0 to its
    maximum (lambda = 2 l_ce_opt / s)."""
    return 1e3 * 2.0 * p["l_ce_opt"] / p["s"] * p["h"]

