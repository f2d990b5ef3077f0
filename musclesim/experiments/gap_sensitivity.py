"""Experiment 2: how the gap choices that decide the regions move the static-stiffness bound.

The measured thresholds sit on the static-stiffness bound of :mod:`.stability_bound` (25 of 30 within
the search tolerance; the report says why for the others), and the bound costs ~0.1 s where a
threshold search costs minutes. So the sensitivity of the regions to the seeds' gaps is read off the
bound: for each gap choice below, the bound is recomputed with that choice applied to every muscle
(on top of the scenario's own per-region set-up). A region whose bound stays ``none`` under every
choice cannot be stabilised by any of these readings; one whose bound moves below 1 could.
``musclesim run exp2a --set spec.*.PARAM=VALUE`` runs the full search under any of them.

The kick reading (where the 0.005 pi rad/s perturbation goes, [T] 2.4) does not enter the bound: it
is a static property of the pose; the kick only decides how a run near the bound is judged.
"""

from __future__ import annotations

from typing import Any, Callable, Mapping, Sequence

from .stability_bound import bound_for

__all__ = ["GAP_CHOICES", "KICK_NOTE", "sensitivity", "table"]

#: (label, source, muscle parameters applied to every muscle)
GAP_CHOICES: tuple[tuple[str, str, dict[str, Any]], ...] = (
    ("as run", "the scenario and model files", {}),
    ("tendon strain at F_max 0.04", "[V] / Thelen's 0.04; the thesis raised it to 0.06 for Exp 1 ([T] 2.3.1)",
     {"se_strain": 0.04}),
    ("F_L width 0.1225 m", "the Exp 1 rule (the bi-articular muscle's length range, [T] eq. 2.3 with L_sh 0.6) "
     "instead of eq. 2.3 over each muscle's own joint range", {"fl_width": 0.1225}),
    ("F_max 2000 N", "[T] table A.2's value for the 0.03 m muscles, applied to every muscle", {"f_max": 2000.0}),
)

KICK_NOTE = ("the kick reading (which joint gets the 0.005 pi rad/s, [T] 2.4) does not enter the static bound; it "
             "only decides how runs close to the bound are judged")

#: the bound is the same for Huxley and Hill_expanded (same static force a F_L F_max, same tendon)
_MODELS = ("huxley", "hill_simple")


def sensitivity(cfg: Mapping[str, Any], variants: Sequence[str], regions: Sequence[str], *,
                task_args: Callable[..., Mapping[str, Any]]) -> dict[str, Any]:
    """``{"choices": [{label, source, set, bound: {model: {region: activation | None}}}], "kick": ...}``
    for the published models that ran (``huxley`` stands for Hill_expanded too)."""
    models = [m for m in _MODELS if m in variants]
    out = []
    for label, source, params in GAP_CHOICES:
        bound: dict[str, dict[str, Any]] = {}
        for m in models:
            bound[m] = {}
            for r in regions:
                a = task_args(cfg, m, r, 0.0)
                over = {name: {**p, **params} for name, p in a["overrides"].items()}
                bound[m][r] = bound_for(a["model"], a["kind"], over)["activation"]
        out.append({"label": label, "source": source, "set": dict(params), "bound": bound})
    return {"choices": out, "kick": KICK_NOTE, "models": models}


def _cell(v: Any) -> str:
    return "none" if v is None else f"{v:.3f}"


def table(res: Mapping[str, Any], regions: Sequence[str], labels: Mapping[str, str]) -> str:
    """The report's table: one row per gap choice, per region the bound Huxley (= Hill_expanded) /
    Hill_simple."""
    gs = res.get("gap_sensitivity")
    if not gs or not gs["choices"]:
        return ""
    models = gs["models"]
    head = "| gap choice | " + " | ".join(labels.get(r, r) for r in regions) + " |"
    lines = [f"Static-stiffness bound under the gap choices (least activation; {' / '.join(models)}, "
             "Huxley = Hill_expanded; `none`: no activation <= 1 reaches it):", "", head,
             "|---" * (len(regions) + 1) + "|"]
    for c in gs["choices"]:
        cells = [" / ".join(_cell(c["bound"][m][r]) for m in models) for r in regions]
        lines.append(f"| {c['label']} | " + " | ".join(cells) + " |")
    lines += ["", "Sources: " + "; ".join(f"{c['label']}: {c['source']}" for c in gs["choices"]) + ". "
              f"Not in the table: {gs['kick']}."]
    return "\n".join(lines)
