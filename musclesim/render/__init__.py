"""Offscreen videos of musclesim runs: MuJoCo scenes with each muscle drawn and coloured by its
activation (or force), written as MP4 (H.264, imageio-ffmpeg) or GIF, headless through EGL.

* :mod:`.gl` — backend choice (``MUJOCO_GL=egl`` without a display; clear error when none works).
* :mod:`.renderer` — :class:`Renderer`, a context-managed offscreen renderer with its own ``MjData``
  (rendering never steps the model or touches a muscle state).
* :mod:`.paths` — where a fixed-tendon muscle is drawn, and the colour map.
* :mod:`.video` — :func:`write_video` (a recorded rollout → file, no simulation), :func:`write_clips`,
  :func:`save_recording` / :func:`load_recording`.
* :mod:`.scenes` — representative runs (exp3, wrist; exp2a and exp2b come from
  :mod:`musclesim.experiments.exp2.scene`), environments ``DOMAIN-TASK``, and
  :func:`record_episode` (a video of a trained policy in a ``musclesim.envs`` environment).
* :mod:`.command` — ``musclesim render`` and ``musclesim run --video``.

Example::

    from musclesim.sim import Simulation, rollout
    from musclesim.render import write_video
    with Simulation.load("arm_1dof_ball", kind="huxley", activation=0.3) as sim:
        rec = rollout(sim, 2.0, excitation=0.3)
    write_video(rec, "arm.mp4", model="arm_1dof_ball", camera="side", fps=30)

Importing this package imports neither ``mujoco`` nor OpenGL (the names below load on first use),
so ``musclesim.cli`` can import it and still set ``MUJOCO_GL`` before ``mujoco`` is loaded.
"""

from __future__ import annotations

import importlib
from typing import Any

__all__ = ["Renderer", "write_video", "write_clips", "save_recording", "load_recording", "Clip", "VideoResult",
           "GLBackendError", "frame_indices", "record_episode"]

_WHERE = {"Renderer": "renderer", "write_video": "video", "write_clips": "video", "save_recording": "video",
          "load_recording": "video", "Clip": "video", "VideoResult": "video", "frame_indices": "video",
          "GLBackendError": "gl", "record_episode": "scenes"}


def __getattr__(name: str) -> Any:
    if name in _WHERE:
        return getattr(importlib.import_module(f".{_WHERE[name]}", __name__), name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
