"""The one registry of scenarios: name -> protocol module, plus suites of scenarios.

Adding a scenario is one TOML file in ``scenarios/`` plus one protocol module (the interface is in
:mod:`.protocol`), entered in :data:`PROTOCOLS` below; ``musclesim run thesis`` runs :data:`SUITES`
["thesis"] in order. Nothing registers itself on import.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any, Mapping

from ..io import UserError
from ..resources import list_scenarios, model_path, scenario_path
from ..sim import read_spec, spec_path
from . import exp1a, exp1b, exp1b_dynamic, exp1c, exp2, exp3, herzog_leonard2002, kirsch1994, wrist, wrist_validation
from . import myoelbow_compare
from .config import load_protocol_config
from .overrides import SPEC, Overrides
from .protocol import Protocol

__all__ = ["PROTOCOLS", "SUITES", "SUITE_DESCRIPTIONS", "names", "protocol", "load", "describe", "resolve"]

PROTOCOLS: dict[str, Protocol] = {
    "exp1a": exp1a,
    "exp1b": exp1b,
    "exp1c": exp1c,
    "exp1b_dynamic": exp1b_dynamic,  # K(jw) at Exp 1b's operating point (no thesis values)
    "exp2a": exp2,   # one protocol module, two scenario files (1-DoF / 2-DoF arm)
    "exp2b": exp2,
    "exp3": exp3,
    "wrist": wrist,  # Vardy et al. (seed 000): wrist perturbations and the Huxley fit
    "wrist_validation": wrist_validation,  # the wrist fit on data from another model (minutes; not in thesis)
    "kirsch1994": kirsch1994,  # cat soleus impedance vs real muscle (suite validation; not in thesis)
    "herzog_leonard2002": herzog_leonard2002,  # cat soleus force enhancement vs real muscle (suite validation)
    "myoelbow_compare": myoelbow_compare,  # MyoSuite's myoElbow: MuJoCo's muscle vs each kind (needs myo-sim)
}

SUITES: dict[str, tuple[str, ...]] = {
    "validation": ("kirsch1994", "herzog_leonard2002"),
    "thesis": ("exp1a", "exp1b", "exp1c", "exp1b_dynamic", "exp2a", "exp2b", "exp3", "wrist"),
}
SUITE_DESCRIPTIONS: dict[str, str] = {
    "validation": "every muscle kind against real cat soleus measurements (Kirsch 1994 impedance, Herzog & "
                  "Leonard 2002 force enhancement), then one report.md",
    "thesis": "every implemented thesis experiment at default fidelity, then one report.md "
              "(quantity | thesis | ours | agrees?)",
}


def names() -> list[str]:
    """Every runnable name: the scenarios, then the suites."""
    return list(PROTOCOLS) + list(SUITES)


def _unknown(name: str) -> UserError:
    return UserError(f"unknown scenario {name!r}; valid scenarios: {', '.join(names())}")


def protocol(name: str) -> Protocol:
    """The protocol module of scenario ``name`` (a :class:`~musclesim.io.UserError` listing the valid names if unknown)."""
    if name not in PROTOCOLS:
        raise _unknown(name)
    return PROTOCOLS[name]


def resolve(name: str) -> list[str]:
    """The scenarios that ``name`` runs (itself, or the members of a suite)."""
    if name in SUITES:
        return list(SUITES[name])
    protocol(name)
    return [name]


def scenario_file(name: str) -> Path:
    """The installed scenario file of ``name`` (a :class:`~musclesim.io.UserError` if it is unknown or missing)."""
    protocol(name)
    if name not in list_scenarios():
        raise UserError(f"scenario {name!r} is registered but its file {name}.toml is not installed; "
                        f"reinstall musclesim")
    return scenario_path(name)


#: scenarios that take ``--max-sims`` (their protocols stop after that many new simulations, resumable)
MAX_SIMS_SCENARIOS = ("exp2a", "exp2b", "exp3", "wrist")

#: scenarios whose muscles take ``--set spec.MUSCLE.PARAM`` (the others refuse it: exp3 builds its arm
#: in the workers from a frozen problem description, the wrist estimates its muscle parameters)
SPEC_SCENARIOS = ("exp1a", "exp1b", "exp1c", "exp1b_dynamic", "exp2a", "exp2b")


def load(name: str, *, quick: bool = False, overrides: Overrides | None = None, full: bool = False) -> dict[str, Any]:
    """Validated config of scenario ``name`` (its TOML read against its protocol's schema; ``quick`` /
    ``full``: with its ``[quick]`` / ``[full]`` table), with ``overrides`` (``--set``) applied and validated the same way; the muscle-parameter part of
    them is kept as ``cfg["muscle_spec"]`` (:func:`.overrides.merge_spec`)."""
    mod = protocol(name)
    cfg = load_protocol_config(scenario_file(name), mod, quick=quick,
                               overrides=overrides.scenario if overrides else None, full=full)
    if overrides and overrides.spec:
        if name not in SPEC_SCENARIOS:
            raise UserError(f"--set {SPEC}.*: scenario {name!r} does not take muscle parameters from the command "
                            f"line (scenarios that do: {', '.join(SPEC_SCENARIOS)})")
        _check_muscle_names(cfg, name, overrides.spec)
        cfg["muscle_spec"] = {k: dict(v) for k, v in overrides.spec.items()}
    return cfg


def _check_muscle_names(cfg: Mapping[str, Any], name: str, spec: Mapping[str, Any]) -> None:
    named = sorted(set(spec) - {"*"})
    if not named:
        return
    model = cfg.get("arm", {}).get("model")
    if model is None:
        raise UserError(f"--set {SPEC}.{named[0]}.*: scenario {name!r} has one unnamed muscle; use {SPEC}.*.PARAM")
    valid = read_spec(spec_path(model_path(model))).muscle_names
    bad = [m for m in named if m not in valid]
    if bad:
        raise UserError(f"--set {SPEC}.{bad[0]}.*: model {model!r} has no muscle {bad[0]!r}; its muscles: "
                        f"{', '.join(valid)} (or * for all)")


def describe(name: str) -> str:
    """One line for ``musclesim list``."""
    if name in SUITES:
        return SUITE_DESCRIPTIONS[name]
    return load(name)["description"]
