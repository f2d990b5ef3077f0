"""The model variants a scenario can name in its ``models`` list.

A variant is a muscle kind of :func:`musclesim.muscles.create` plus fixed options; the thesis
plots Hill_expanded once more without its force-velocity relation (Fig. 3.1.C). ``huxley_thesis``
is the Huxley model with the thesis's own numerics (random bins, forward Euler, no drift
correction): a control experiment, not one of the thesis's models, so the published checks compare
``huxley`` with the Hill models and ``huxley_thesis`` sits beside ``huxley`` in the results.
``huxley_dm`` (Zahalak's distribution-moment approximation of the same Huxley model) is a control
too: a scenario can list it in ``models`` to run it beside ``huxley``.
``hill_srs`` (Hill_expanded plus De Groote et al. 2017's short-range stiffness, their formulation: the
reference fixed at the stretch onset) is a control that asks the thesis's question "is *augmented*
stiffness as good as *intrinsic* stiffness?" (§5.2), answered beside the published checks by
:mod:`.srs_compare`; ``hill_srs_turnover`` is the same kind with this project's turnover variant
(``srs_reference = "turnover"``, tau = 35 ms, our choice), shown beside it.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

from musclesim.muscles import kinds

__all__ = ["Variant", "VARIANTS", "MUSCLE_CHOICES", "CONTROLS", "select_variants", "published"]


@dataclass(frozen=True)
class Variant:
    """One muscle variant of a scenario: a kind of :func:`musclesim.muscles.create` with fixed options, and its label and colour in figures and reports."""
    name: str
    kind: str                      # argument of musclesim.muscles.create
    options: dict[str, Any] = field(default_factory=dict)
    label: str = ""                # for figures and reports
    color: str = "k"


#: one variant per muscle kind (its label and colour from the kinds table), then the thesis's extra
VARIANTS: dict[str, Variant] = {
    **{k.name: Variant(k.name, k.name, {}, k.label, k.color) for k in kinds.TABLE},
    "hill_srs_turnover": Variant("hill_srs_turnover", "hill_srs", {"srs_reference": "turnover"},
                                 "Hill_expanded + SRS, turnover (ours)", "tab:olive"),
    "hill_expanded_nofv": Variant("hill_expanded_nofv", "hill_expanded", {"force_velocity": False},
                                  "Hill_expanded without F_V", "tab:purple"),
}

#: control variants: they run beside the thesis's models but no published check counts them
CONTROLS = (*(k.name for k in kinds.TABLE if k.control), "hill_srs_turnover")

#: values of ``musclesim run --muscle``
MUSCLE_CHOICES = (*kinds.KINDS, "all")


def select_variants(models: list[str], muscle: str) -> list[str]:
    """The scenario's ``models`` restricted by ``--muscle`` (a kind; ``all`` keeps every one).

    ``--muscle hill_expanded`` keeps Hill_expanded and its variant without F_V."""
    if muscle == "all":
        return list(models)
    return [m for m in models if VARIANTS[m].kind == muscle]


def published(models: list[str]) -> list[str]:
    """``models`` without the control variants: the models the thesis's conclusions are about."""
    return [m for m in models if m not in CONTROLS]
