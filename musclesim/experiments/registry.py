"""The one registry of scenarios: name -> protocol module, plus suites of scenarios.

Adding a scenario is one TOML file in ``scenarios/`` plus one protocol module (the interface is in
:mod:`.protocol`), entered in :data:`PROTOCOLS` below; ``musclesim run thesis`` runs :data:`SUITES`
["thesis"] in order. Nothing registers itself on import.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

from ..io import UserError
from ..resources import list_scenarios, scenario_path
from . import exp1a, exp1b, exp1b_dynamic, exp1c, exp2, exp3, wrist
from .config import load_config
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
}

SUITES: dict[str, tuple[str, ...]] = {
    "thesis": ("exp1a", "exp1b", "exp1c", "exp1b_dynamic", "exp2a", "exp2b", "exp3", "wrist"),
}
SUITE_DESCRIPTIONS: dict[str, str] = {
    "thesis": "every implemented thesis experiment at default fidelity, then one report.md "
              "(quantity | thesis | ours | agrees?)",
}


def names() -> list[str]:
    """Every runnable name: the scenarios, then the suites."""
    return list(PROTOCOLS) + list(SUITES)


def _unknown(name: str) -> UserError:
    return UserError(f"unknown scenario {name!r}; valid scenarios: {', '.join(names())}")


def protocol(name: str) -> Protocol:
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
    protocol(name)
    if name not in list_scenarios():
        raise UserError(f"scenario {name!r} is registered but its file {name}.toml is not installed; "
                        f"reinstall musclesim")
    return scenario_path(name)


def load(name: str, *, quick: bool = False) -> dict[str, Any]:
    """Validated config of scenario ``name`` (its TOML read against its protocol's schema)."""
    mod = protocol(name)
    return load_config(scenario_file(name), mod.SCHEMA, thesis_keys=mod.THESIS_KEYS,
                       claim_keys=mod.CLAIM_KEYS, quick=quick)


def describe(name: str) -> str:
    """One line for ``musclesim list``."""
    if name in SUITES:
        return SUITE_DESCRIPTIONS[name]
    return load(name)["description"]
