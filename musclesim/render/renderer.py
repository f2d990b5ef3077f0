"""A context-managed offscreen renderer that draws musclesim's muscles.

It renders from its **own** ``MjData``: :meth:`Renderer.frame` copies a pose (``qpos``) into it and
runs ``mj_kinematics``/``mj_comPos``/``mj_camlight``/``mj_tendon`` only, which never call the control
callback or an engine plugin, so rendering can never advance, re-apply or reset a muscle state (docs/coupling.md: the callback keys
on ``mjData.timer[mjTIMER_STEP]`` of the *bound* data; the renderer's data is not bound, and no step
is taken). ``tests/test_render.py`` checks a live simulation is bit-identical after rendering.

It is built on MuJoCo's low-level API (``MjvScene``, ``MjrContext``, ``mjr_render``,
``mjr_readPixels``) rather than ``mujoco.Renderer`` because ``mujoco.Renderer`` takes its GL
context class from ``MUJOCO_GL`` as it was when ``mujoco`` was first imported; here the backend is
chosen at construction by :func:`musclesim.render.gl.open_context`, so EGL works even when
``mujoco`` was imported before anything set ``MUJOCO_GL``.

Example::

    with Renderer(model, width=640, height=480, camera="side") as r:
        rgb = r.frame(qpos, values=[0.2, 0.8], paths=paths)      # (480, 640, 3) uint8
"""

from __future__ import annotations

from typing import Mapping, Sequence

import mujoco
import numpy as np

from musclesim.io import UserError

from . import gl
from .paths import (MUSCLE_VIEW, MUSCLE_VIEW_AZIMUTH, MUSCLE_VIEW_ELEVATION, MusclePath, add_markers, add_muscles,
                    colour, reference_dirs, tendon_framing)

__all__ = ["Renderer", "camera_id", "camera_names"]


def camera_names(model: mujoco.MjModel) -> list[str]:
    """The names of ``model``'s cameras (``#i`` for an unnamed one)."""
    return [mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_CAMERA, i) or f"#{i}" for i in range(model.ncam)]


def camera_id(model: mujoco.MjModel, camera: str | int | None) -> int:
    """Id of a named camera (None: the model's first camera, -1 if it has none: MuJoCo's free camera;
    ``"muscles"`` in a model without a camera of that name: -1, a free camera that the
    :class:`Renderer` points at the muscles). Unknown names raise :class:`UserError` listing the model's cameras."""
    if camera is None:
        return 0 if model.ncam else -1
    if camera == MUSCLE_VIEW and mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_CAMERA, MUSCLE_VIEW) < 0:
        return -1
    if isinstance(camera, (int, np.integer)):
        if not -1 <= int(camera) < model.ncam:
            raise UserError(f"camera id {camera} out of range; the model has {model.ncam} camera(s): "
                            f"{', '.join(camera_names(model)) or 'none'}")
        return int(camera)
    cid = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_CAMERA, camera)
    if cid < 0:
        raise UserError(f"unknown camera {camera!r}; cameras of this model: "
                        f"{', '.join(camera_names(model)) or 'none'}, or {MUSCLE_VIEW!r} (framing the muscles)")
    return cid


def _gl_renderer() -> str:
    """GL_RENDERER of the current context ("llvmpipe (LLVM 15.0.6, 256 bits)" for Mesa on a CPU)."""
    try:
        from OpenGL import GL

        s = GL.glGetString(GL.GL_RENDERER)
        return s.decode() if isinstance(s, bytes) else str(s or "")
    except Exception:
        return ""


class Renderer:
    """Offscreen RGB frames of ``model`` from one camera, with muscles drawn and coloured.

    Args:
        model: the compiled model. If ``width``/``height`` exceed its offscreen buffer
            (``<visual><global offwidth offheight>``), the buffer of this model is enlarged (a
            visual setting only; physics is unaffected) unless ``resize_buffer=False``, in which
            case a :class:`UserError` says which attribute to change.
        width, height: frame size in pixels.
        camera: camera name or id (default the model's first camera); ``"muscles"`` (in a model without a
            camera of that name): a camera from the side framing the spatial tendons coloured in the
            first frame (:func:`musclesim.render.paths.tendon_framing`), fixed from then on.
        max_geom: scene capacity (model geoms + drawn muscle segments + markers).
        quality: ``"full"`` (MuJoCo's shadows and reflections), ``"fast"`` (neither), or ``"auto"``:
            fast on a software OpenGL (Mesa llvmpipe/softpipe, where the 4096² shadow map makes a
            frame 4-5x slower; measured in bench/bench_render.py), full otherwise.
    """

    QUALITIES = ("auto", "fast", "full")

    def __init__(self, model: mujoco.MjModel, *, width: int = 640, height: int = 480,
                 camera: str | int | None = None, max_geom: int = 2000, resize_buffer: bool = True,
                 quality: str = "auto"):
        if width < 1 or height < 1:
            raise UserError(f"frame size {width}x{height} must be at least 1x1 pixels")
        self.model = model
        self.width, self.height = int(width), int(height)
        if quality not in self.QUALITIES:
            raise UserError(f"quality {quality!r}: use one of {', '.join(self.QUALITIES)}")
        self.camera = camera_id(model, camera)
        self._ctx = None
        self._con = None
        g = model.vis.global_
        if self.width > g.offwidth or self.height > g.offheight:
            if not resize_buffer:
                ow, oh = max(self.width, g.offwidth), max(self.height, g.offheight)
                raise UserError(f"frame {self.width}x{self.height} is larger than the model's offscreen buffer "
                                f"{g.offwidth}x{g.offheight}; add <visual><global offwidth=\"{ow}\" "
                                f"offheight=\"{oh}\"/></visual> to the MJCF, or pass a smaller --width/--height")
            g.offwidth = max(self.width, g.offwidth)
            g.offheight = max(self.height, g.offheight)
        self.data = mujoco.MjData(model)  # our own: never bound to the muscle callback
        self.scene = mujoco.MjvScene(model, maxgeom=max_geom)
        self.option = mujoco.MjvOption()
        self.cam = mujoco.MjvCamera()
        if self.camera >= 0:
            self.cam.type = mujoco.mjtCamera.mjCAMERA_FIXED
            self.cam.fixedcamid = self.camera
        else:
            self.cam.type = mujoco.mjtCamera.mjCAMERA_FREE
            mujoco.mjv_defaultFreeCamera(model, self.cam)
        self._frame_muscles = camera == MUSCLE_VIEW and self.camera < 0  # set at the first frame
        self._ctx, self.backend = gl.open_context(self.width, self.height)
        try:
            self._con = mujoco.MjrContext(model, mujoco.mjtFontScale.mjFONTSCALE_100)
        except mujoco.FatalError as exc:  # the backend made a context MuJoCo cannot render into
            self._ctx.free()
            raise gl.GLBackendError(f"the OpenGL backend {self.backend} gave no usable context ({exc}); try "
                                    f"MUJOCO_GL=egl or MUJOCO_GL=osmesa") from None
        mujoco.mjr_setBuffer(mujoco.mjtFramebuffer.mjFB_OFFSCREEN, self._con)
        self._rect = mujoco.MjrRect(0, 0, self.width, self.height)
        self.gl_renderer = _gl_renderer()
        software = any(k in self.gl_renderer.lower() for k in ("llvmpipe", "softpipe", "swrast"))
        self.quality = ("fast" if software else "full") if quality == "auto" else quality
        if self.quality == "fast":
            self.scene.flags[mujoco.mjtRndFlag.mjRND_SHADOW] = 0
            self.scene.flags[mujoco.mjtRndFlag.mjRND_REFLECTION] = 0
        self._buf = np.empty((self.height, self.width, 3), dtype=np.uint8)
        self._ref: dict[tuple[int, ...], dict[int, np.ndarray]] = {}

    # ---- frames --------------------------------------------------------------------------------
    def pose(self, qpos: np.ndarray) -> mujoco.MjData:
        """Put ``qpos`` (nq,) into the renderer's own data and compute positions (no step, no callback)."""
        d = self.data
        d.qpos[:] = qpos
        mujoco.mj_kinematics(self.model, d)
        mujoco.mj_comPos(self.model, d)
        mujoco.mj_camlight(self.model, d)
        if self.model.ntendon:
            mujoco.mj_tendon(self.model, d)  # the spatial tendons' paths (wrapping, pulleys) that MuJoCo draws
        return d

    def frame(self, qpos: np.ndarray, *, paths: Sequence[MusclePath] = (), values: Sequence[float] = (),
              markers: Mapping[str, np.ndarray] | None = None, out: np.ndarray | None = None,
              tendons: Sequence[int] = (), tendon_values: Sequence[float] = ()) -> np.ndarray:
        """RGB frame ``(height, width, 3)`` uint8 of pose ``qpos`` with ``paths`` (fixed-tendon muscles,
        drawn by us) coloured by ``values`` and the spatial tendons ``tendons`` (ids; MuJoCo draws them)
        coloured by ``tendon_values`` (``model.tendon_rgba``: a visual setting of the renderer's model)."""
        if self._con is None:
            raise RuntimeError("the renderer is closed")
        for t, v in zip(tendons, tendon_values):
            self.model.tendon_rgba[int(t)] = colour(v)
        d = self.pose(qpos)
        if self._frame_muscles:
            lookat, distance = tendon_framing(d, list(tendons))
            self.cam.lookat[:], self.cam.distance = lookat, distance
            self.cam.azimuth, self.cam.elevation = MUSCLE_VIEW_AZIMUTH, MUSCLE_VIEW_ELEVATION
            self._frame_muscles = False
        mujoco.mjv_updateScene(self.model, d, self.option, None, self.cam, mujoco.mjtCatBit.mjCAT_ALL, self.scene)
        if paths:
            key = tuple(p.tendon_id for p in paths)
            if key not in self._ref:
                self._ref[key] = reference_dirs(self.model, paths)
            add_muscles(self.model, d, self.scene, paths, values, self._ref[key])
        if markers:
            add_markers(self.scene, dict(markers))
        self._ctx.make_current()
        mujoco.mjr_render(self._rect, self.scene, self._con)
        mujoco.mjr_readPixels(self._buf, None, self._rect, self._con)
        img = out if out is not None else np.empty_like(self._buf)
        img[:] = self._buf[::-1]  # OpenGL's rows start at the bottom
        return img

    # ---- lifetime ------------------------------------------------------------------------------
    def close(self) -> None:
        """Free the rendering context."""
        if self._con is not None and self._ctx is not None:
            self._ctx.make_current()
            self._con.free()
        self._con = None
        if self._ctx is not None:
            self._ctx.free()
        self._ctx = None

    def __enter__(self) -> "Renderer":
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def __del__(self) -> None:
        try:
            self.close()
        except Exception:
            pass
