"""The video of ``myoelbow_compare``: the scene ``myoelbow_compare`` of ``musclesim render`` and
``musclesim run myoelbow_compare --video`` (the ``scenes`` hook; built only when a video is asked for).

Side by side, on one clock: MyoSuite's myoElbow with MuJoCo's own muscles (left) and the same model
converted to the kind asked for (right; ``run --video`` with ``--muscle all``: huxley), each in the
scenario's own pattern run (:func:`.protocol.run_pattern`: the free elbow under gravity from
``pattern.start_angle_rad``, the baseline excitation, the flexor pulse, then the extensor pulse of
``[pattern]``; ``[quick]``'s shorter pattern with ``--quick``). The muscles are MuJoCo's spatial tendons,
coloured by activation (grey 0 to red 1), seen from the side by the camera ``muscles`` that frames them.
The stretch part (0.03 rad in 5 ms, the elbow prescribed) moves too little to see and is not shown.
"""

from __future__ import annotations

from typing import Any, Callable, Mapping

import numpy as np

from musclesim.io import UserError
from musclesim.render import scenes as render_scenes

from ..variants import VARIANTS
from .config import MODEL, MUJOCO
from .protocol import build, run_pattern, source_spec

__all__ = ["build_scene", "pattern_clip", "scenes"]


def pattern_clip(cfg: Mapping[str, Any], model: str, label: str):
    """A :class:`musclesim.render.video.Clip` of the pattern run of ``model`` (``"mujoco"`` or a
    variant): the elbow angle as ``qpos``, every muscle's activation as its tendon's colour."""
    from musclesim.render.video import Clip

    m, _ = build(cfg, model)
    if m.nq != 1:
        raise UserError(f"{MODEL}: {m.nq} position coordinates; the pattern run records the elbow angle only")
    cols = run_pattern(cfg, model)
    names = [m.actuator(i).name for i in range(m.nu)]
    tendons = tuple(m.tendon(int(m.actuator_trnid[i, 0])).name for i in range(m.nu))
    values = np.column_stack([cols[f"activation_{n}"] for n in names])
    return Clip(model=m, t=cols["t_s"], qpos=cols["angle_rad"][:, None], values=values, tendons=tendons,
                label=label)


def build_scene(cfg: Mapping[str, Any], kind: str) -> render_scenes.Scene:
    """The scene: MuJoCo's muscles beside ``kind`` (a variant of the scenario) under the pattern."""
    if kind not in VARIANTS:
        raise UserError(f"--muscle {kind!r}: use one of {', '.join(VARIANTS)}")
    source_spec()  # myo-sim installed, or the install line
    left = pattern_clip(cfg, MUJOCO, "MuJoCo's muscle (myoElbow as shipped)")
    right = pattern_clip(cfg, kind, f"{kind} (converted by musclesim)")
    rms = float(np.sqrt(np.mean((right.qpos[:, 0] - left.qpos[:, 0]) ** 2)))
    p = cfg["pattern"]
    return render_scenes.Scene(
        clips=[left, right], layout="side", camera="muscles",
        description=f"{MODEL}: MuJoCo's muscle vs {kind} under one pattern (flexors {p['flexor_level']:g} from "
                    f"{p['flexor_on_s']:g} to {p['flexor_off_s']:g} s, extensors {p['extensor_level']:g} from "
                    f"{p['extensor_on_s']:g} to {p['extensor_off_s']:g} s, baseline {p['baseline']:g})",
        info={"angle_rms_diff_rad": rms})


def _model():
    return source_spec().compile()


def scenes() -> dict[str, tuple[Callable[..., render_scenes.Scene], Any]]:
    """The ``scenes`` hook: ``myoelbow_compare`` as ``(build(cfg, kind), model)``; the model (for the
    camera check before anything is simulated) is made from myo-sim when asked for."""
    return {"myoelbow_compare": (build_scene, _model)}
