"""The one registry of experiments: the list :data:`EXPERIMENTS`, plus suites of scenarios.

Adding an experiment is one TOML file per scenario in ``scenarios/`` plus one package under
``musclesim/experiments/`` (its ``__init__`` provides :class:`musclesim.experiments.protocol.Protocol`: ``SCENARIOS``,
``run``, ``analyse``, ``causes``, ``figures``, ``notes``, ``tables``, ``scenes``), entered in
:data:`EXPERIMENTS` below (docs/guide/experiments.md, "Adding an experiment");
``musclesim run thesis`` runs :data:`SUITES` ["thesis"] in order. Everything else -- the scenario
names, which take ``--set spec.*`` and ``--max-sims``, the causes of failing checks, the render
scenes -- is read from the packages in that list. Nothing registers itself on import.
"""

from __future__ import annotations

from pathlib import Path
import functools
from typing import Any, Callable, Mapping, Sequence

from ..io import UserError
from ..resources import list_scenarios, model_path, scenario_path
from ..render import scenes as render_scenes
from ..sim import read_spec, spec_path
from . import exp1a, exp1b, exp1b_dynamic, exp1c, exp2, exp3, herzog_leonard2002, kirsch1994, wrist, wrist_validation
from . import myoelbow_compare
from .causes import Rule, annotate as _annotate
from .config import load_protocol_config
from .overrides import SPEC, Overrides
from .protocol import Protocol

__all__ = ["EXPERIMENTS", "PROTOCOLS", "index", "SUITES", "SUITE_DESCRIPTIONS", "taking", "names",
           "protocol", "load", "describe", "resolve", "annotate", "render_targets"]

#: every experiment package, in the order of ``musclesim list`` (the one list to add a new one to)
EXPERIMENTS: tuple[Protocol, ...] = (
    exp1a,
    exp1b,
    exp1c,
    exp1b_dynamic,       # K(jw) at Exp 1b's operating point (no thesis values)
    exp2,                # one package, two scenario files (exp2a: 1-DoF arm, exp2b: 2-DoF arm)
    exp3,
    wrist,               # Vardy et al. (seed 000): wrist perturbations and the Huxley fit
    wrist_validation,    # the wrist fit on data from another model (minutes; not in thesis)
    kirsch1994,          # cat soleus impedance vs real muscle (suite validation; not in thesis)
    herzog_leonard2002,  # cat soleus force enhancement vs real muscle (suite validation)
    myoelbow_compare,    # MyoSuite's myoElbow: MuJoCo's muscle vs each kind (needs myo-sim)
)


def index(experiments: Sequence[Protocol]) -> dict[str, Protocol]:
    """Scenario name -> experiment package, from each package's ``SCENARIOS`` (a name claimed twice is
    an error: two packages cannot run one scenario file)."""
    out: dict[str, Protocol] = {}
    for mod in experiments:
        for name in mod.SCENARIOS:
            if name in out:
                raise ValueError(f"scenario {name!r} is claimed by {out[name].__name__} and {mod.__name__}")
            out[name] = mod
    return out


#: scenario name -> its experiment package (:func:`index` of :data:`EXPERIMENTS`)
PROTOCOLS: dict[str, Protocol] = index(EXPERIMENTS)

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


def taking(flag: str) -> list[str]:
    """The scenarios whose package sets ``flag``: ``"TAKES_MAX_SIMS"`` (they stop after ``--max-sims``
    new simulations, resumable) or ``"TAKES_SPEC"`` (their muscles take ``--set spec.MUSCLE.PARAM``;
    the others refuse it: exp3 builds its arm in the workers from a frozen problem description, the
    wrist estimates its muscle parameters)."""
    return [n for n, m in PROTOCOLS.items() if getattr(m, flag)]


def load(name: str, *, quick: bool = False, overrides: Overrides | None = None, full: bool = False) -> dict[str, Any]:
    """Validated config of scenario ``name`` (its TOML read against its protocol's schema; ``quick`` /
    ``full``: with its ``[quick]`` / ``[full]`` table), with ``overrides`` (``--set``) applied and validated the same way; the muscle-parameter part of
    them is kept as ``cfg["muscle_spec"]`` (:func:`.overrides.merge_spec`)."""
    mod = protocol(name)
    cfg = load_protocol_config(scenario_file(name), mod, quick=quick,
                               overrides=overrides.scenario if overrides else None, full=full)
    if overrides and overrides.spec:
        if not mod.TAKES_SPEC:
            raise UserError(f"--set {SPEC}.*: scenario {name!r} does not take muscle parameters from the command "
                            f"line (scenarios that do: {', '.join(taking('TAKES_SPEC'))})")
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


def _rule(name: str) -> Rule | None:
    return PROTOCOLS[name].causes if name in PROTOCOLS else None


def annotate(summaries: Mapping[str, Mapping[str, Any]]) -> None:
    """:func:`.causes.annotate` with every scenario's own ``causes`` hook (``summaries``: scenario
    name -> summary, one scenario or every part of a suite)."""
    _annotate(summaries, _rule)


def _scene(build: Callable[[Mapping[str, Any], str], Any], name: str, kind: str, quick: bool) -> Any:
    return build(load(name, quick=quick), kind)


def render_targets(environments: Sequence[tuple[str, str]] = (), load_env: Callable[..., Any] | None = None,
                   load_model: Callable[..., Any] | None = None) -> render_scenes.Targets:
    """What ``musclesim render`` and ``run --video`` look names up in: the render layer's scenes,
    every experiment's ``scenes()`` (each built from its scenario's config, ``[quick]`` with
    ``quick``), the environments ``(domain, task)`` made by ``load_env``
    (``musclesim.envs.ALL_TASKS`` and ``musclesim.envs.load``, handed over by the command), and
    ``render --model``'s pose task of any model, made by ``load_model`` (``musclesim.envs.load_model``)."""
    found: dict[str, tuple[Callable[[str, bool], Any], str]] = {}
    for mod in EXPERIMENTS:
        for name, (build, model) in mod.scenes().items():
            found[name] = (functools.partial(_scene, build, name), model)
    return render_scenes.targets(found, environments, load_env, load_model)
