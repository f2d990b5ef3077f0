"""Videos of Experiments 2a and 2b: the scenes ``exp2a`` / ``exp2b`` of ``musclesim render`` (the ``scenes`` hook).

They are built here, in the experiment's package, because they are the experiment's own set-up and
verdict: :mod:`musclesim.render.scenes` (a lower layer) holds the scenes that need no experiment;
:func:`musclesim.experiments.registry.render_targets` looks up every experiment's :func:`scenes`
and puts them beside those (importing this module registers nothing).

What a scene shows, for one muscle kind:

* **Set-up** — exactly the scenario's (:func:`musclesim.experiments.exp2.protocol.task_args`): the example region
  (``analysis.example_region``, high positive: table A.3's ``l_ce_opt`` / ``l_CE0``), every muscle at
  its passive isometric equilibrium, the same excitation for all from ``excitation.t_on``, the
  scenario's kick at ``perturbation.time``.
* **Left, "holds"** — the least stable excitation ``u`` of the scenario's own threshold search
  (:func:`.stability.find_threshold` with the scenario's coarse grid and tolerance, each verdict by
  :func:`musclesim.experiments.exp2.protocol.simulate_task`, i.e. the Exp 2 criterion over ``stability.t_end``), so the level is
  the one ``musclesim run exp2a`` reports for that region (without its monotonicity probes).
* **Right, "falls"** — the first of ``FALL_FRACTIONS · u`` (0.5 u, 0.25 u, 0) at which the
  ball-carrying limb turns more than ``FALLEN`` (0.3 rad, 17°) from upright within the clip, so it
  visibly falls (checked in ``tests/test_render_scenes.py``); just below the threshold a Hill arm
  leans only a few degrees in several seconds, which reads as "holds" on screen. exp2a falls at
  0.5 u for every kind; exp2b's Hill arms lean only 0.08 rad in 3 s at 0.5 u and fall at 0.25 u.

The model defaults of the ``.muscles.toml`` are *not* used: they put the CE at
``l_rest - l_se_slack ≈ l_ce_opt`` (the top of F_L, no long-term stiffness) or, for Hill_simple
with its ``l_t``, beyond it, where no excitation holds the ball — the reason the first version of
this scene found no level at all for Huxley and Hill_simple.

``quick=True`` uses the scenario's ``[quick]`` overlay for the search (shorter runs, coarser search
and grid); the clips are as long either way.
"""

from __future__ import annotations

import functools
from typing import Any, Callable, Mapping

import numpy as np

from musclesim.render import scenes as render_scenes

from ..stability import SearchSpec, find_threshold
from ..variants import VARIANTS
from . import protocol as exp2
from .config import of


__all__ = ["FALL_FRACTIONS", "FALLEN", "CLIP_SECONDS", "exp2_levels", "exp2_recording", "build_exp2", "MODELS",
           "scenes"]

#: the "falls" clip runs at the first of these fractions of the least stable excitation ...
FALL_FRACTIONS = (0.5, 0.25, 0.0)
#: ... at which the limb turns more than this (rad) from upright within the clip
FALLEN = 0.3
#: clip length (s), with or without ``quick``: the "falls" arm passes 0.3 rad at about 1.6 s (Huxley)
#: to 2.1 s (Hill), and lies flat by 3 s
CLIP_SECONDS = 3.0


def exp2_levels(cfg: Mapping[str, Any], variant: str) -> dict[str, Any]:
    """The scenario's threshold search in its example region (no probes): ``find_threshold``'s result."""
    conf = of(cfg)
    region = conf.analysis.example_region
    if region not in [r.id for r in conf.regions]:
        region = conf.regions[0].id
    spec = exp2.search_spec(cfg)
    spec = SearchSpec(coarse=spec.coarse, tolerance=spec.tolerance, probes_above=(), probes_below=())

    def stable(e: float) -> bool:
        return exp2.simulate_task(exp2.task_args(cfg, variant, region, e))["stable"]

    res = find_threshold(stable, spec)
    res["region"] = region
    return res


def exp2_recording(cfg: Mapping[str, Any], variant: str, region: str, e: float, duration: float):
    """A :class:`musclesim.sim.Recording` of one Exp 2 run (the set-up of :func:`musclesim.experiments.exp2.protocol.simulate_task`)."""
    from musclesim.sim import Simulation, rollout

    args = exp2.task_args(cfg, variant, region, e)
    pert = args["perturbation"]
    with Simulation.load(args["model"], kind=args["kind"], overrides=args["overrides"], activation=0.0) as sim:
        dt = float(sim.model.opt.timestep)
        t_on = float(args["t_on"])
        rec = rollout(sim, duration, excitation=lambda t: e * (np.asarray(t) >= t_on - 0.5 * dt),
                      events=[exp2.kick_event(pert)])
        tendons = tuple(b.tendon for b in sim.muscles.muscles)
    return rec, tendons


def build_exp2(scenario: str, cfg: Mapping[str, Any], kind: str) -> render_scenes.Scene:
    """The ``musclesim render exp2a|exp2b`` scene of ``cfg`` (the scenario's config; its ``[quick]``
    search with ``--quick``): its set-up at its least stable excitation beside a fraction of it that falls."""
    from musclesim.io import UserError
    from musclesim.render.video import clip_from_recording

    conf = of(cfg)
    if conf.arm.model != MODELS[scenario]:
        raise UserError(f"{scenario}: its scenario file renders {conf.arm.model!r}; "
                        f"musclesim.experiments.exp2.scene.MODELS says {MODELS[scenario]!r}")
    variant = kind  # musclesim.render.scenes.build checked it: every muscle kind is a variant of its own name
    if variant not in VARIANTS:
        raise UserError(f"--muscle {kind!r}: use one of {', '.join(VARIANTS)}")
    res = exp2_levels(cfg, variant)
    u = res["min_excitation"]
    region = res["region"]
    label_region = next(r.label for r in conf.regions if r.id == region)
    if u is None:
        raise UserError(f"{scenario}: {kind} holds the ball at no excitation in [0, 1] in the {label_region} "
                        f"region (the scenario's criterion); nothing to contrast")
    duration = CLIP_SECONDS
    model = conf.arm.model
    rec, tendons = exp2_recording(cfg, variant, region, u, duration)
    clips = [clip_from_recording(rec, model=model, tendons=tendons,
                                 label=f"{kind}  u = {u:.3f}  holds: least stable u of the {label_region} region")]
    for frac in FALL_FRACTIONS:
        rec, tendons = exp2_recording(cfg, variant, region, frac * u, duration)
        limb = sum(rec.joint(j)[0] for j in conf.arm.limb_joints)
        if np.max(np.abs(limb - limb[0])) > FALLEN:
            break
    clips.append(clip_from_recording(rec, model=model, tendons=tendons,
                                     label=f"{kind}  u = {frac * u:.3f}  falls: {frac:g} x that u"))
    kick = conf.perturbation
    return render_scenes.Scene(
        clips=clips, layout="side", camera="side",
        description=f"{scenario} ({model}, {label_region}): least stable co-contraction vs {frac:g} x it; "
                    f"kick {kick.dqvel:.4f} rad/s on {kick.joint} at {kick.time:g} s",
        info={"min_excitation": u, "bracket": res["bracket"], "region": region, "fall_excitation": frac * u,
              "fall_fraction": frac})


#: scene -> the arm of its scenario (``[arm] model``; cameras are checked before anything runs)
MODELS = {"exp2a": "arm_1dof_ball", "exp2b": "arm_2dof_ball"}

def scenes() -> dict[str, tuple[Callable[..., render_scenes.Scene], str]]:
    """The ``scenes`` hook: ``exp2a`` and ``exp2b``, each ``(build(cfg, kind), model)``."""
    return {name: (functools.partial(build_exp2, name), model) for name, model in MODELS.items()}
