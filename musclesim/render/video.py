"""Videos of recorded rollouts: MP4 (H.264, through the ffmpeg in ``imageio-ffmpeg``'s wheel) or GIF.

Frames are taken at the video frame rate, not at every physics step: frame k shows the recorded
sample nearest to ``t0 + k·Δ`` with ``Δ = speed / fps`` seconds of simulated time (``speed`` < 1: slow motion), so a
2 s rollout at 0.25 ms steps and 30 fps renders 61 frames, not 8001. A clip has
``floor(duration / Δ) + 1`` frames.

* :func:`write_video` — one recording (a :class:`musclesim.sim.Recording`, a
  :class:`SavedRecording`, or anything with ``t``, ``qpos``, ``act``, ``force``, ``muscle_names``)
  to a file, without simulating.
* :func:`write_clips` — several :class:`Clip` s side by side (``layout="side"``: same clock,
  frames concatenated horizontally) or one after the other (``"sequence"``).
* :func:`save_recording` / :func:`load_recording` — an ``.npz`` with exactly what a video needs,
  so a video can be made later from saved results.

The output is written under a temporary name beside the target and renamed when complete: an
interrupted or failed render leaves no half-written video. Existing files are replaced only with
``force=True`` (``--force``).
"""

from __future__ import annotations

import os
import time
import zipfile
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Iterator, Mapping, Sequence

import numpy as np

from musclesim.io import UserError

__all__ = ["Clip", "VideoResult", "SavedRecording", "write_video", "write_clips", "frame_indices",
           "check_output", "save_recording", "load_recording", "muscle_tendons", "FORMATS", "write_frames"]

FORMATS = (".mp4", ".gif")
COLOUR_BY = ("activation", "force")


# ---- output files -----------------------------------------------------------------------------
def check_output(path: str | Path, *, force: bool = False) -> Path:
    """Validate a video path before anything is simulated or rendered; returns it as a Path.

    Raises :class:`UserError` for: a format other than .mp4/.gif, a folder, an existing file
    without ``force``, a missing parent folder, a folder we cannot write to."""
    p = Path(path)
    if p.is_dir():
        raise UserError(f"video file {p}: is a folder; give a file name ending in .mp4 or .gif")
    if p.suffix.lower() not in FORMATS:
        raise UserError(f"video file {p}: unknown format {p.suffix or '(no extension)'!r}; use .mp4 (H.264) or .gif")
    if p.exists() and not force:
        raise UserError(f"video file {p} exists; pass --force (force=True) to replace it")
    parent = p.parent if str(p.parent) else Path(".")
    if not parent.exists():
        raise UserError(f"video file {p}: folder {parent} does not exist")
    if not parent.is_dir():
        raise UserError(f"video file {p}: {parent} is not a folder")
    probe = _partial(p)
    try:
        with open(probe, "xb"):
            pass
        os.remove(probe)
    except FileExistsError:
        pass  # another render of ours is writing there; the write itself will say
    except OSError as exc:
        raise UserError(f"video file {p}: cannot write in {parent} ({exc.strerror or exc})") from None
    return p


def _partial(p: Path) -> Path:
    return p.with_name(f".{p.stem}.partial-{os.getpid()}{p.suffix}")


class _Writer:
    """Frames in, one finished file out (renamed into place on success)."""

    def __init__(self, path: Path, *, fps: float, width: int, height: int):
        self.path, self.fps = path, float(fps)
        self.tmp = _partial(path)
        self.gif = path.suffix.lower() == ".gif"
        self.size = (width + width % 2, height + height % 2)  # H.264 4:2:0 needs even sizes
        self.frames: list[np.ndarray] = []
        self.n = 0
        self._gen = None
        if not self.gif:
            import imageio_ffmpeg
            self._gen = imageio_ffmpeg.write_frames(
                str(self.tmp), self.size, fps=self.fps, codec="libx264", pix_fmt_out="yuv420p", quality=None,
                bitrate=None, macro_block_size=2, ffmpeg_log_level="error",
                output_params=["-crf", "20", "-preset", "veryfast", "-movflags", "+faststart"])
            self._gen.send(None)

    def add(self, frame: np.ndarray) -> None:
        w, h = self.size
        if frame.shape[1] != w or frame.shape[0] != h:
            frame = np.pad(frame, ((0, h - frame.shape[0]), (0, w - frame.shape[1]), (0, 0)), mode="edge")
        if self.gif:
            self.frames.append(frame.copy())
        else:
            self._gen.send(np.ascontiguousarray(frame))
        self.n += 1

    def finish(self) -> None:
        if self.gif:
            import imageio.v3 as iio
            # GIF delays are whole centiseconds: 30 fps is stored as 30 ms per frame (plays at 33 fps)
            iio.imwrite(self.tmp, np.stack(self.frames), extension=".gif", duration=1000.0 / self.fps, loop=0)
        else:
            self._gen.close()
            self._gen = None
        os.replace(self.tmp, self.path)

    def abort(self) -> None:
        if self._gen is not None:
            try:
                self._gen.close()
            except Exception:
                pass
            self._gen = None
        try:
            os.remove(self.tmp)
        except OSError:
            pass


# ---- what to render ---------------------------------------------------------------------------
@dataclass(frozen=True)
class Clip:
    """One recorded run to render.

    ``t`` (n,) s; ``qpos`` (n, nq); ``values`` (n, M) colour values in [0, 1] (activation, or force
    over ``legend``'s scale); ``tendons`` the M muscles' tendons (``<fixed>``: drawn by musclesim as
    capsules; spatial: drawn by MuJoCo, coloured through ``tendon_rgba``); ``model`` an ``MjModel`` or a
    shipped model name / MJCF path; ``markers`` {name: (3,) m} drawn as green spheres."""

    model: Any
    t: np.ndarray
    qpos: np.ndarray
    values: np.ndarray
    tendons: tuple[str, ...]
    label: str = ""
    legend: str = "activation"
    markers: Mapping[str, np.ndarray] = field(default_factory=dict)
    camera: str | int | None = None
    legend_ends: tuple[str, str] = ("0", "1")  # what colour value 0 and 1 stand for, printed at the bar's ends

    @property
    def duration(self) -> float:
        """Length of the clip (s)."""
        return float(self.t[-1] - self.t[0])


@dataclass
class SavedRecording:
    """What :func:`save_recording` keeps of a rollout: ``t`` (n,) s, ``qpos`` (n, nq), ``activation``
    and ``force`` (n, M), ``muscle_names`` (M,), ``tendons`` (M,), ``model`` (shipped name or MJCF path)."""

    t: np.ndarray
    qpos: np.ndarray
    activation: np.ndarray
    force: np.ndarray
    muscle_names: tuple[str, ...]
    tendons: tuple[str, ...]
    model: str


@dataclass(frozen=True)
class VideoResult:
    """What :func:`write_video` wrote: the file, its frame count, rate and size."""
    path: Path
    frames: int
    fps: float
    width: int
    height: int
    backend: str
    render_seconds: float  # rendering + overlay only
    total_seconds: float   # including encoding and writing


def muscle_tendons(model: str | Path, muscle_names: Sequence[str]) -> tuple[str, ...]:
    """The fixed tendon of each muscle, from the model's ``.muscles.toml``."""
    from musclesim.sim import read_spec, spec_path
    from musclesim.sim.binding import load_model

    _, xml = load_model(model)
    spec = read_spec(spec_path(xml))
    by_name = {m.name: m.tendon for m in spec.muscles}
    missing = [n for n in muscle_names if n not in by_name]
    if missing:
        raise UserError(f"muscles {', '.join(missing)} are not in {spec.path.name} (muscles: {', '.join(by_name)})")
    return tuple(by_name[n] for n in muscle_names)


def save_recording(rec: Any, path: str | Path, *, model: str | Path, tendons: Sequence[str] | None = None) -> Path:
    """Write what a video needs of ``rec`` to ``path`` (.npz). ``model``: shipped name or MJCF path."""
    names = tuple(rec.muscle_names)
    tendons = tuple(tendons) if tendons is not None else muscle_tendons(model, names)
    p = Path(path)
    np.savez_compressed(p, t=np.asarray(rec.t), qpos=np.asarray(rec.qpos), act=np.asarray(rec.activation),
                        force=np.asarray(rec.force), muscle_names=np.array(names), tendons=np.array(tendons),
                        model=np.array(str(model)))
    return p


def load_recording(path: str | Path) -> SavedRecording:
    """Read a recording written by :func:`save_recording` (a :class:`~musclesim.io.UserError` naming the file if it cannot)."""
    p = Path(path)
    if not p.is_file():
        raise UserError(f"saved recording {p} not found")
    if not zipfile.is_zipfile(p):  # np.load would try a text file as a pickle, a binary one as .npy
        raise UserError(f"{p}: not an .npz file (not a zip archive); give a recording written by "
                        f"musclesim.render.save_recording")
    try:
        with np.load(p, allow_pickle=False) as z:
            rec = SavedRecording(t=z["t"], qpos=z["qpos"], activation=z["act"], force=z["force"],  # file key "act"
                                 muscle_names=tuple(str(s) for s in z["muscle_names"]),
                                 tendons=tuple(str(s) for s in z["tendons"]), model=str(z["model"]))
    except (KeyError, ValueError, OSError, zipfile.BadZipFile) as exc:
        raise UserError(f"{p}: not a recording written by musclesim.render.save_recording ({exc})") from None
    _check_saved(p, rec)
    return rec


def _check_saved(p: Path, rec: SavedRecording) -> None:
    """The arrays of a saved recording: times finite and increasing, one row of ``qpos``, ``act`` and
    ``force`` per time, finite positions (a :class:`UserError` naming the file and the array)."""
    def bad(why: str) -> UserError:
        return UserError(f"{p}: {why}; not a recording musclesim.render.save_recording writes")
    t = np.asarray(rec.t)
    if t.ndim != 1 or t.size < 1 or t.dtype.kind not in "fiu":
        raise bad(f"t has shape {t.shape} and type {t.dtype}, expected one number per sample")
    if not np.isfinite(t).all():
        raise bad(f"t[{int(np.flatnonzero(~np.isfinite(t))[0])}] is not finite")
    if t.size > 1 and not (np.diff(t) > 0).all():
        raise bad(f"t is not increasing (at sample {int(np.flatnonzero(np.diff(t) <= 0)[0]) + 1})")
    nm = len(rec.muscle_names)
    for name, arr, width in (("qpos", rec.qpos, None), ("act", rec.activation, nm), ("force", rec.force, nm)):
        a = np.asarray(arr)
        if (a.ndim != 2 or a.shape[0] != t.size or (width is not None and a.shape[1] != width)
                or a.dtype.kind not in "fiu"):
            cols = width if width is not None else "nq"
            raise bad(f"{name} has shape {a.shape}, expected ({t.size}, {cols}) numbers")
    if not np.isfinite(np.asarray(rec.qpos, dtype=float)).all():
        raise bad("qpos holds NaN or inf")
    if len(rec.tendons) != nm:
        raise bad(f"{len(rec.tendons)} tendons for {nm} muscles")


def clip_from_recording(rec: Any, *, model: Any = None, tendons: Sequence[str] | None = None,
                        colour_by: str = "activation", force_scale: float | None = None,
                        force_range: tuple[float, float] | None = None, label: str = "",
                        markers: Mapping[str, np.ndarray] | None = None, camera: str | int | None = None) -> Clip:
    """A :class:`Clip` of a rollout. ``colour_by="force"`` divides the MTC force by ``force_scale``
    (N; default the clip's peak force), stated on the legend; or, with ``force_range=(lo, hi)`` N,
    maps ``lo`` → 0 and ``hi`` → 1 (``force_range="run"``: the run's own minimum and maximum, for a
    force that changes little about a large mean), the legend's ends printed in N."""
    if colour_by not in COLOUR_BY:
        raise UserError(f"colour_by {colour_by!r}: use one of {', '.join(COLOUR_BY)}")
    model = model if model is not None else getattr(rec, "model", None)
    if model is None:
        raise UserError("which model does this recording belong to? pass model= (a shipped model name or MJCF path)")
    if tendons is None:
        tendons = getattr(rec, "tendons", None)
    if tendons is None:
        if not isinstance(model, (str, Path)):
            raise UserError("pass tendons= (each muscle's fixed tendon name) when model is an MjModel")
        tendons = muscle_tendons(model, rec.muscle_names)
    if colour_by == "activation":
        values, legend = np.asarray(rec.activation, dtype=float), "activation"
    ends = ("0", "1")
    if colour_by == "force":
        f = np.asarray(rec.force, dtype=float)
        if force_range is not None:
            lo, hi = (float(np.nanmin(f)), float(np.nanmax(f))) if force_range == "run" else map(float, force_range)
            if not hi > lo:
                hi = lo + 1.0
            values, legend, ends = (f - lo) / (hi - lo), "force (N)", (f"{lo:.0f}", f"{hi:.0f}")
        else:
            scale = float(force_scale) if force_scale else float(np.nanmax(np.abs(f))) or 1.0
            values, legend = f / scale, f"force / {scale:.0f} N"
    return Clip(model=model, t=np.asarray(rec.t, dtype=float), qpos=np.asarray(rec.qpos, dtype=float),
                values=values, tendons=tuple(tendons), label=label, legend=legend,
                markers=dict(markers or {}), camera=camera, legend_ends=ends)


# ---- sampling ---------------------------------------------------------------------------------
#: the most frames of one video (10 minutes at 60 fps): a frame is width x height x 3 bytes, a GIF keeps all
MAX_FRAMES = 36_000


def frame_indices(t: np.ndarray, fps: float, *, speed: float = 1.0, duration: float | None = None) -> np.ndarray:
    """Sample index shown by each frame: the sample nearest to ``t0 + k·speed / fps``,
    ``k = 0 … floor(duration·fps / speed)`` (duration default: the recording's). Past the end of
    the recording the last sample is held."""
    if fps <= 0 or speed <= 0:
        raise UserError(f"fps ({fps}) and speed ({speed}) must be positive")
    t = np.asarray(t, dtype=float)
    span = float(t[-1] - t[0]) if duration is None else float(duration)
    frames = span * fps / speed
    if not frames < MAX_FRAMES:  # bounded before anything is allocated (NaN included)
        raise UserError(f"the video would have {frames:.3g} frames ({span:g} s of simulated time at --speed {speed:g} "
                        f"and {fps:g} fps), more than the {MAX_FRAMES}; raise --speed or shorten --duration")
    n = int(np.floor(frames + 1e-9)) + 1
    want = t[0] + np.arange(n) * (speed / fps)
    i = np.clip(np.searchsorted(t, want), 1, len(t) - 1) if len(t) > 1 else np.zeros(n, dtype=int)
    if len(t) > 1:
        i = np.where(np.abs(t[i - 1] - want) <= np.abs(t[i] - want), i - 1, i)
    return i.astype(int)


# ---- rendering --------------------------------------------------------------------------------
def _model_of(clip: Clip):
    import mujoco

    if isinstance(clip.model, mujoco.MjModel):
        return clip.model
    from musclesim.sim.binding import load_model

    try:
        return load_model(clip.model)[0]
    except Exception as exc:  # ModelFileError: say it as a user error
        raise UserError(str(exc)) from None


def _frames(clips: Sequence[Clip], *, layout: str, fps: float, speed: float, width: int, height: int,
            camera: str | int | None, overlay: bool, info: dict, quality: str) -> Iterator[tuple[int, np.ndarray]]:
    """Yield (total frames, frame) for every output frame."""
    import copy

    from .overlay import annotate
    from .paths import muscle_paths, split_tendons
    from .renderer import Renderer

    models = [_model_of(c) for c in clips]
    split = []
    for i, (c, m) in enumerate(zip(clips, models)):
        try:
            fixed, spatial, ids = split_tendons(m, c.tendons)
        except ValueError as exc:
            raise UserError(f"clip {c.label or i}: {exc}") from None
        if spatial:  # coloured through tendon_rgba: on a copy, the caller's model keeps its colours
            models[i] = copy.copy(m)
        split.append((np.asarray(fixed, dtype=np.intp), np.asarray(spatial, dtype=np.intp), ids))
    renderers = []
    try:
        for c, m in zip(clips, models):
            renderers.append(Renderer(m, width=width, height=height, quality=quality,
                                      camera=camera if camera is not None else c.camera))
            info["backend"] = renderers[-1].backend
        paths = [muscle_paths(m, [c.tendons[i] for i in fx]) for c, m, (fx, _, _) in zip(clips, models, split)]

        def draw(c, r, p, sp, j):
            fixed, spatial, ids = sp
            values = np.asarray(c.values[j], dtype=float)
            return r.frame(c.qpos[j], paths=p, values=values[fixed], markers=c.markers, tendons=ids,
                           tendon_values=values[spatial])
        tag = "" if speed == 1 else f"  (x{speed:g} speed)"
        if layout == "side":
            span = max(c.duration for c in clips)
            idx = [frame_indices(c.t, fps, speed=speed, duration=span) for c in clips]
            idx = [np.minimum(i, len(c.t) - 1) for i, c in zip(idx, clips)]
            n = len(idx[0])
            for k in range(n):
                parts = []
                for c, r, p, sp, ii in zip(clips, renderers, paths, split, idx):
                    j = ii[k]
                    img = draw(c, r, p, sp, j)
                    if overlay:
                        annotate(img, lines=(c.label, f"t = {c.t[j]:.3f} s{tag}"), legend=c.legend,
                                 ends=c.legend_ends)
                    parts.append(img)
                yield n, np.concatenate(parts, axis=1)
        elif layout == "sequence":
            idx = [frame_indices(c.t, fps, speed=speed) for c in clips]
            n = sum(len(i) for i in idx)
            for c, r, p, sp, ii in zip(clips, renderers, paths, split, idx):
                for j in ii:
                    img = draw(c, r, p, sp, j)
                    if overlay:
                        annotate(img, lines=(c.label, f"t = {c.t[j]:.3f} s{tag}"), legend=c.legend,
                                 ends=c.legend_ends)
                    yield n, img
        else:
            raise UserError(f"layout {layout!r}: use 'side' or 'sequence'")
    finally:
        for r in renderers:
            r.close()


def write_clips(clips: Sequence[Clip], path: str | Path, *, layout: str = "side", fps: float = 30.0,
                speed: float = 1.0, width: int = 640, height: int = 480, camera: str | int | None = None,
                overlay: bool = True, quality: str = "auto", force: bool = False,
                progress: bool = True) -> VideoResult:
    """Render ``clips`` into ``path`` (.mp4 or .gif). ``width``/``height`` are per clip; side by side
    the video is ``len(clips)·width`` wide. Returns what was written and how long it took."""
    from musclesim.progress import bar

    if not clips:
        raise UserError("nothing to render (no clips)")
    if layout not in ("side", "sequence"):
        raise UserError(f"layout {layout!r}: use 'side' or 'sequence'")
    p = check_output(path, force=force)
    t0 = time.perf_counter()
    out_w = width * (len(clips) if layout == "side" else 1)
    writer = _Writer(p, fps=fps, width=out_w, height=height)
    render_s = 0.0
    info: dict = {}
    try:
        gen = _frames(clips, layout=layout, fps=fps, speed=speed, width=width, height=height,
                      camera=camera, overlay=overlay, info=info, quality=quality)
        pbar = None
        try:
            while True:
                tr = time.perf_counter()
                try:
                    n, img = next(gen)
                except StopIteration:
                    break
                render_s += time.perf_counter() - tr
                if pbar is None:
                    pbar = bar(total=n, desc=f"render {p.name}", unit="frame", enabled=progress)
                writer.add(img)
                pbar.update(1)
        finally:
            if pbar is not None:
                pbar.close()
            gen.close()
        writer.finish()
    except BaseException:
        writer.abort()
        raise
    return VideoResult(path=p, frames=writer.n, fps=float(fps), width=writer.size[0], height=writer.size[1],
                       backend=info.get("backend", ""), render_seconds=render_s, total_seconds=time.perf_counter() - t0)


def write_frames(frames: Iterator[np.ndarray], path: str | Path, *, fps: float, width: int, height: int,
                 force: bool = False) -> Path:
    """Write RGB frames ``(height, width, 3)`` uint8 (an iterator: e.g. an environment's episode) to
    ``path`` (.mp4 / .gif) at ``fps``, atomically (nothing is left behind if the iterator raises)."""
    p = check_output(path, force=force)
    writer = _Writer(p, fps=fps, width=width, height=height)
    try:
        for frame in frames:
            writer.add(np.asarray(frame))
        writer.finish()
    except BaseException:
        writer.abort()
        raise
    return p


def write_video(rec: Any, path: str | Path, *, model: Any = None, tendons: Sequence[str] | None = None,
                camera: str | int | None = None, fps: float = 30.0, speed: float = 1.0, width: int = 640,
                height: int = 480, colour_by: str = "activation", force_scale: float | None = None,
                label: str = "", markers: Mapping[str, np.ndarray] | None = None, overlay: bool = True,
                quality: str = "auto", force: bool = False, progress: bool = True) -> VideoResult:
    """Write a video of a recorded rollout without simulating.

    Args:
        rec: a :class:`musclesim.sim.Recording`, a :class:`SavedRecording` (:func:`load_recording`)
            or any object with ``t`` (n,), ``qpos`` (n, nq), ``act``/``force`` (n, M), ``muscle_names``.
        path: ``.mp4`` (H.264) or ``.gif``; checked before rendering (exists → needs ``force``).
        model: shipped model name (``"arm_1dof_ball"``), MJCF path or ``MjModel`` (then give
            ``tendons``); default ``rec.model`` of a saved recording.
        camera: camera name (default the model's first); unknown names list the cameras.
        fps: video frame rate; a frame every ``speed / fps`` s of the recording (``speed`` 0.1: 1/10 speed).
        colour_by: ``"activation"`` (default) or ``"force"`` (÷ ``force_scale`` N, default peak force).
        quality: ``"auto"``/``"fast"``/``"full"``, see :class:`musclesim.render.renderer.Renderer`.
    """
    check_output(path, force=force)
    clip = clip_from_recording(rec, model=model, tendons=tendons, colour_by=colour_by, force_scale=force_scale,
                               label=label, markers=markers, camera=camera)
    return write_clips([clip], path, fps=fps, speed=speed, width=width, height=height, overlay=overlay,
                       quality=quality, force=force, progress=progress)
