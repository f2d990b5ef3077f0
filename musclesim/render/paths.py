"""Where to draw a muscle, and in which colour.

MuJoCo draws only *spatial* tendons; musclesim's muscles are ``<fixed>`` tendons (a constant moment
arm per joint, thesis eq. 2.4), which have no path in space, so ``model.tendon_rgba`` changes
nothing on screen (measured with mujoco 4.0.1: the rendered image is bit-identical). We draw each
muscle ourselves, as capsules added to the ``mjvScene`` after ``mjv_updateScene``:

* A constant moment arm ``r`` is a tendon wrapped round a pulley of radius ``r`` at the joint. The
  drawn path goes from an origin on the segment before the first joint of the tendon, through one
  via point per joint (at the joint, offset sideways by the drawn radius, on the bisector of the two
  segments), to an insertion on the segment after the last joint.
* Side: a flexor (coefficient < 0, shortens as the joint angle grows) is drawn on the side the child
  segment turns towards (``axis × segment``), an extensor on the other side. The drawn offset is
  ``max(2·|r|, 0.04 m)`` so the line clears the segment's capsule; it is a picture, not the geometry.
* Origin and insertion lie at the distance of the child segment's centre of mass from the joint.

Colour map (:func:`colour`): value 0 → light grey (0.75, 0.75, 0.78), 1 → red (0.85, 0.05, 0.05),
linear in RGB; values are clipped to [0, 1]. The value is the muscle's activation (default) or its
force divided by a stated scale (see :mod:`musclesim.render.video`).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Sequence

import mujoco
import numpy as np

from musclesim.sim.plugin import muscles

__all__ = ["MusclePath", "MuscleDrawer", "muscle_paths", "path_points", "colour", "add_muscles", "add_markers",
           "LOW", "HIGH", "LINE_RADIUS", "MARKER_RGBA", "colour_plugin_muscles", "split_tendons", "tendon_framing",
           "MUSCLE_VIEW"]

LOW = np.array([0.75, 0.75, 0.78])
HIGH = np.array([0.85, 0.05, 0.05])
LINE_RADIUS = 0.006  # m, drawn muscle radius
#: markers and reach targets: green, far from every colour of the grey-to-red muscle map
MARKER_RGBA = np.array([0.1, 0.7, 0.2, 0.9], dtype=np.float32)
_MIN_OFFSET = 0.04  # m
_OFFSET_SCALE = 2.0


def colour(value: float) -> np.ndarray:
    """RGBA (float32) of a muscle whose activation (or normalised force) is ``value``."""
    v = float(np.clip(value, 0.0, 1.0)) if np.isfinite(value) else 0.0
    rgb = LOW + v * (HIGH - LOW)
    return np.array([*rgb, 1.0], dtype=np.float32)


@dataclass(frozen=True)
class MusclePath:
    """Drawing recipe of one muscle: its fixed tendon's joints (kinematic order) and coefficients."""

    name: str
    tendon_id: int
    joint_ids: tuple[int, ...]
    coefs: tuple[float, ...]


def muscle_paths(model: mujoco.MjModel, tendons: Sequence[str], names: Sequence[str] | None = None) -> list[MusclePath]:
    """Recipes for the fixed tendons ``tendons`` (names); ``names`` label them (default: the tendon)."""
    out = []
    for i, tname in enumerate(tendons):
        tid = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_TENDON, tname)
        if tid < 0:
            have = [mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_TENDON, k) for k in range(model.ntendon)]
            raise ValueError(f"no tendon {tname!r} in the model; tendons: {', '.join(map(str, have))}")
        joints = []
        for w in range(model.tendon_adr[tid], model.tendon_adr[tid] + model.tendon_num[tid]):
            if model.wrap_type[w] != mujoco.mjtWrap.mjWRAP_JOINT:
                raise ValueError(f"tendon {tname!r} is not a <fixed> tendon (spatial tendons MuJoCo draws itself)")
            joints.append((int(model.wrap_objid[w]), float(model.wrap_prm[w])))
        depth = [_depth(model, int(model.jnt_bodyid[j])) for j, _ in joints]
        joints = [jc for _, jc in sorted(zip(depth, joints), key=lambda p: p[0])]
        out.append(MusclePath(name=(names[i] if names is not None else tname), tendon_id=tid,
                              joint_ids=tuple(j for j, _ in joints), coefs=tuple(c for _, c in joints)))
    return out


def _depth(model, body: int) -> int:
    n = 0
    while body != 0:
        body = int(model.body_parentid[body])
        n += 1
    return n


def _unit(v: np.ndarray, fallback: np.ndarray) -> np.ndarray:
    n = float(np.linalg.norm(v))
    return v / n if n > 1e-9 else fallback


def _child_dir(model, data, body: int, anchor: np.ndarray) -> np.ndarray:
    """Unit vector from the joint anchor along the body (towards its centre of mass)."""
    d = data.xipos[body] - anchor
    if np.linalg.norm(d) < 1e-9:
        d = data.xpos[body] - anchor
    return _unit(d, data.xmat[body].reshape(3, 3)[:, 2])


def path_points(model: mujoco.MjModel, data: mujoco.MjData, path: MusclePath,
                ref_dirs: dict[int, np.ndarray]) -> np.ndarray:
    """World points ``(n, 3)`` of the drawn muscle path in the pose of ``data`` (kinematics done).

    ``ref_dirs`` {joint id: child-segment direction in the reference pose}: the direction of a
    world-fixed parent "segment" (the opposite of the child's at qpos0), kept fixed as the joint moves.
    """
    pts = []
    n_j = len(path.joint_ids)
    for k, (j, c) in enumerate(zip(path.joint_ids, path.coefs)):
        body = int(model.jnt_bodyid[j])
        parent = int(model.body_parentid[body])
        anchor = data.xanchor[j].copy()
        axis = _unit(data.xaxis[j].copy(), np.array([0.0, 1.0, 0.0]))
        u_c = _child_dir(model, data, body, anchor)
        if parent == 0:
            u_p = -ref_dirs[j]
        else:
            u_p = _unit(data.xipos[parent] - anchor, -u_c)
        h = max(_OFFSET_SCALE * abs(c), _MIN_OFFSET)
        s = -np.sign(c) if c != 0 else 1.0
        n_c = s * _unit(np.cross(axis, u_c), np.array([1.0, 0.0, 0.0]))
        n_p = -s * _unit(np.cross(axis, u_p), n_c)
        dist = float(np.linalg.norm(data.xipos[body] - anchor)) or 0.1
        if k == 0:
            pts.append(anchor + dist * u_p + h * n_p)
        pts.append(anchor + h * _unit(n_p + n_c, n_c))
        if k == n_j - 1:
            pts.append(anchor + dist * u_c + h * n_c)
    return np.array(pts)


def reference_dirs(model: mujoco.MjModel, paths: Sequence[MusclePath]) -> dict[int, np.ndarray]:
    """Child-segment directions at qpos0 of the joints whose parent is the world."""
    d = mujoco.MjData(model)
    mujoco.mj_kinematics(model, d)
    mujoco.mj_comPos(model, d)
    out = {}
    for p in paths:
        for j in p.joint_ids:
            body = int(model.jnt_bodyid[j])
            if model.body_parentid[body] == 0:
                out[j] = _child_dir(model, d, body, d.xanchor[j].copy())
    return out


def _free_geom(scene: mujoco.MjvScene):
    """The scene's first unused geom. Through MuJoCo's own ``geoms`` property: dm_control's
    ``MjvScene`` (the scene of its ``scene_callback``) overrides ``geoms`` to end at ``ngeom``."""
    return mujoco.MjvScene.geoms.fget(scene)[scene.ngeom]


def _add_capsule(scene: mujoco.MjvScene, a: np.ndarray, b: np.ndarray, radius: float, rgba: np.ndarray) -> None:
    if scene.ngeom >= scene.maxgeom:
        raise RuntimeError(f"scene is full ({scene.maxgeom} geoms); raise max_geom")
    g = _free_geom(scene)
    mujoco.mjv_initGeom(g, mujoco.mjtGeom.mjGEOM_CAPSULE, np.zeros(3), np.zeros(3), np.eye(3).ravel(), rgba)
    mujoco.mjv_connector(g, mujoco.mjtGeom.mjGEOM_CAPSULE, radius, a, b)
    scene.ngeom += 1


def add_muscles(model, data, scene: mujoco.MjvScene, paths: Sequence[MusclePath], values: Sequence[float],
                ref_dirs: dict[int, np.ndarray], *, radius: float = LINE_RADIUS) -> None:
    """Append each muscle's path to ``scene``, coloured by ``values`` (one per path, in [0, 1])."""
    for p, v in zip(paths, values):
        pts = path_points(model, data, p, ref_dirs)
        rgba = colour(v)
        for a, b in zip(pts[:-1], pts[1:]):
            _add_capsule(scene, a, b, radius, rgba)


def add_markers(scene: mujoco.MjvScene, markers: dict[str, np.ndarray], *, radius: float = 0.02) -> None:
    """Append a green sphere at each marker position (e.g. a reach target, ``(3,)`` m)."""
    rgba = MARKER_RGBA
    for pos in markers.values():
        if scene.ngeom >= scene.maxgeom:
            raise RuntimeError(f"scene is full ({scene.maxgeom} geoms)")
        g = _free_geom(scene)
        mujoco.mjv_initGeom(g, mujoco.mjtGeom.mjGEOM_SPHERE, np.array([radius, 0, 0]),
                            np.asarray(pos, dtype=float), np.eye(3).ravel(), rgba)
        scene.ngeom += 1


class MuscleDrawer:
    """The one way musclesim muscles get into an ``mjvScene``: the CLI :class:`~.renderer.Renderer`
    and ``MusclePhysics.render`` (dm_control, Gymnasium) both call :meth:`draw` after
    ``mjv_updateScene``. Built once per model and muscle list (paths and reference directions cached).

    Example (inside a dm_control ``scene_callback``)::

        drawer = MuscleDrawer(model, ["m1_flexor", "m2_extensor"])
        drawer.draw(model, data, scene, activations)
    """

    def __init__(self, model: mujoco.MjModel, tendons: Sequence[str]):
        self.paths = muscle_paths(model, tendons)
        self.ref_dirs = reference_dirs(model, self.paths)

    @property
    def n_geoms(self) -> int:
        """Scene geoms one :meth:`draw` adds (capsules: one per path segment)."""
        return sum(len(p.joint_ids) + 1 for p in self.paths)

    def draw(self, model: mujoco.MjModel, data: mujoco.MjData, scene: mujoco.MjvScene,
             values: Sequence[float]) -> None:
        """Append every muscle to ``scene`` in the pose of ``data`` (kinematics done), coloured by
        ``values`` (one per muscle, in [0, 1]: activation or a normalised force)."""
        if len(values) != len(self.paths):
            raise ValueError(f"{len(values)} colour values for {len(self.paths)} muscles")
        add_muscles(model, data, scene, self.paths, values, self.ref_dirs)


def colour_plugin_muscles(model: mujoco.MjModel, data: mujoco.MjData) -> int:
    """Colour every musclesim plugin muscle's tendon by its activation in ``data`` (``model.tendon_rgba``,
    the colour MuJoCo draws a spatial tendon in: wrapping and pulleys as MuJoCo computes them).
    Returns how many tendons were coloured. A visual setting only: physics is unaffected."""
    n = 0
    for view in muscles(model, data).values():
        if int(model.actuator_trntype[view.actuator]) == int(mujoco.mjtTrn.mjTRN_TENDON):
            model.tendon_rgba[int(model.actuator_trnid[view.actuator, 0])] = colour(view.activation)
            n += 1
    return n


def split_tendons(model: mujoco.MjModel, tendons: Sequence[str]) -> tuple[list[int], list[int], list[int]]:
    """Which muscles of ``tendons`` (names, one per muscle) are drawn by us and which by MuJoCo:
    ``(fixed, spatial, spatial_ids)``: the indices of the muscles on ``<fixed>`` tendons (drawn as
    capsules, :func:`muscle_paths`), the indices of those on spatial tendons (MuJoCo draws them, wrapping
    included; coloured through ``model.tendon_rgba``) and those spatial tendons' ids. Unknown names
    raise ``ValueError`` listing the model's tendons."""
    fixed, spatial, ids = [], [], []
    for i, name in enumerate(tendons):
        tid = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_TENDON, name)
        if tid < 0:
            have = [mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_TENDON, k) for k in range(model.ntendon)]
            raise ValueError(f"no tendon {name!r} in the model; tendons: {', '.join(map(str, have))}")
        adr = int(model.tendon_adr[tid])
        if model.tendon_num[tid] and int(model.wrap_type[adr]) == int(mujoco.mjtWrap.mjWRAP_JOINT):
            fixed.append(i)
        else:
            spatial.append(i)
            ids.append(tid)
    return fixed, spatial, ids


#: the camera name that frames the muscles (:func:`tendon_framing`) in a model without a camera of that name
MUSCLE_VIEW = "muscles"
#: its direction: from the side (deg)
MUSCLE_VIEW_AZIMUTH, MUSCLE_VIEW_ELEVATION = 90.0, -10.0


def tendon_framing(data: mujoco.MjData, tendon_ids: Sequence[int]) -> tuple[np.ndarray, float]:
    """``(lookat, distance)`` (m) of a camera that frames the spatial tendons ``tendon_ids`` in the pose of
    ``data`` (``mj_tendon`` done): the centre of their path points, 1.5x their largest extent, at least
    0.3 m. Without tendon points, the bodies' positions are framed."""
    xyz = data.wrap_xpos.reshape(-1, 3)
    pts = [xyz[data.ten_wrapadr[t]:data.ten_wrapadr[t] + data.ten_wrapnum[t]] for t in tendon_ids if t >= 0]
    pts = np.concatenate(pts) if pts else data.xpos[1:]
    if len(pts) == 0:
        pts = data.xpos
    pts = pts[np.any(pts != 0, axis=1)] if np.any(pts != 0) else pts
    lo, hi = pts.min(axis=0), pts.max(axis=0)
    return (lo + hi) / 2, max(0.3, 1.5 * float(np.max(hi - lo)))
