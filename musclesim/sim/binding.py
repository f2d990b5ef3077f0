"""Muscle binding: a model's muscle spec turned into muscles on its tendons, and one bound MjData.

* :func:`load_model` compiles a shipped (or any) MJCF file, with errors that name the file.
* :class:`MuscleSet` (one per ``MjModel``): which tendon carries which muscle model, its actuator,
  the length offset of thesis eq. 2.4, the force-length width of eq. 2.3, the passive joint torques.
* :class:`Simulation` (one per ``MjData``): the muscle state, registered with the process-wide
  control callback, plus stepping, reset, copy and checkpoint helpers.

Quick start::

    from musclesim.sim import Simulation
    sim = Simulation.load("arm_1dof_ball", kind="huxley")
    sim.set_excitation([0.5, 0.5])
    sim.step(2000)                      # mujoco.mj_step(sim.model, sim.data, nstep=2000) works too
    sim.outputs()                       # (n_muscles, N_OUT): force, F_CE, F_PE, F_SE, l_CE, v_CE, a, stiffness

Size (~530 lines): the spec validation of :class:`MuscleSet` (every error names the file, the
entry and the valid names) and the Simulation's lifecycle (equilibrium, registration, reset,
checkpoints, copy, release) belong together; the raw slot layout is in :mod:`.native`.
"""

from __future__ import annotations

import collections
import itertools
import weakref
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Mapping, Sequence

import mujoco
import numpy as np

from musclesim import resources
from musclesim.muscles import KINDS, N_OUT, OUT_FORCE, OUTPUT_NAMES, Muscle, create
from musclesim.muscles.guard import first_absurd

from . import callback as CB
from . import excitation as excitation_rule
from . import native as N
from . import passive as P
from .errors import ModelFileError, MuscleError, SpecError
from .spec import ModelSpec, read_spec

__all__ = ["load_model", "spec_path", "MuscleSet", "Simulation", "SimState", "OUTPUT_NAMES"]


_STEP = int(mujoco.mjtTimer.mjTIMER_STEP)


def load_model(name_or_path: str | Path) -> tuple[mujoco.MjModel, Path]:
    """Compile a shipped model by name (``"arm_1dof_ball"``) or an MJCF file by path."""
    p = Path(name_or_path)
    if p.suffix == ".xml" or p.is_file() or len(p.parts) > 1:
        path = p
        if not path.is_file():
            raise ModelFileError(f"MJCF file {path} not found; shipped models: {', '.join(resources.list_models())}")
    else:
        try:
            path = resources.model_path(str(name_or_path))
        except FileNotFoundError as exc:
            raise ModelFileError(str(exc)) from None
    try:
        model = mujoco.MjModel.from_xml_path(str(path))
    except ValueError as exc:
        raise ModelFileError(f"{path}: the MJCF does not compile: {exc}") from None
    return model, path


def spec_path(xml_path: Path) -> Path:
    """``models/foo.xml`` -> ``models/foo.muscles.toml``."""
    return xml_path.with_name(xml_path.stem + ".muscles.toml")


def _name(model: mujoco.MjModel, obj: int, i: int) -> str:
    return mujoco.mj_id2name(model, obj, i) or f"#{i}"


@dataclass(frozen=True)
class BoundMuscle:
    """One muscle on one tendon. ``offset`` (m): l_MTC = offset + ten_length (thesis eq. 2.4)."""

    name: str
    kind: str
    muscle: Muscle
    tendon: str
    tendon_id: int
    actuator: str
    actuator_id: int
    offset: float
    l_rest: float
    moment_arms: Mapping[str, float]


class MuscleSet:
    """The muscles of one ``MjModel``, built from its spec with optional Python overrides.

    Args:
        model: the compiled model.
        spec: its parsed ``.muscles.toml``.
        kind: one muscle kind for all muscles, or ``{muscle name: kind}``; default the spec's.
        overrides: ``{muscle name or "*": {parameter: value}}``; ``l_rest`` (m) moves the eq. 2.4
            offset, every other key goes to :func:`musclesim.muscles.create`. Applied after the spec.
    """

    def __init__(self, model: mujoco.MjModel, spec: ModelSpec, *, kind: str | Mapping[str, str] | None = None,
                 overrides: Mapping[str, Mapping[str, Any]] | None = None):
        self.model = model
        self.spec = spec
        src = spec.path
        names = spec.muscle_names
        kinds = _fix_kinds(kind, spec)
        overrides = dict(overrides or {})
        bad = sorted(set(overrides) - set(names) - {"*"})
        if bad:
            raise SpecError(f"overrides name unknown muscle(s) {', '.join(bad)}; muscles of {src.name}: "
                            f"{', '.join(names)} (or '*' for all)")
        self.muscles: list[BoundMuscle] = []
        used_act: dict[int, str] = {}
        for ms in spec.muscles:
            where = f"{src}: [[muscle]] {ms.name!r}"
            tid = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_TENDON, ms.tendon)
            if tid < 0:
                have = [_name(model, mujoco.mjtObj.mjOBJ_TENDON, i) for i in range(model.ntendon)]
                raise SpecError(f"{where}: tendon = {ms.tendon!r} does not exist in {spec.mjcf}; tendons: "
                                f"{', '.join(have) or 'none'}")
            arms = self._fixed_tendon(model, tid, where, ms.tendon)
            aid = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_ACTUATOR, ms.actuator)
            if aid < 0:
                have = [_name(model, mujoco.mjtObj.mjOBJ_ACTUATOR, i) for i in range(model.nu)]
                raise SpecError(f"{where}: actuator = {ms.actuator!r} does not exist in {spec.mjcf}; "
                                f"actuators: {', '.join(have) or 'none'}")
            self._check_actuator(model, aid, tid, where, ms)
            if aid in used_act:
                raise SpecError(f"{where}: actuator {ms.actuator!r} is already driven by muscle {used_act[aid]!r}")
            used_act[aid] = ms.name
            k = kinds[ms.name]
            prm = ms.overrides_for(k)
            prm.update(overrides.get("*", {}))
            prm.update(overrides.get(ms.name, {}))
            l_rest = float(prm.pop("l_rest", ms.l_rest))
            if "fl_width" not in prm and spec.fl_width_rule == "eq2.3":
                prm["fl_width"] = self._fl_width(model, arms, spec.L_sh, where)
            try:
                muscle = create(k, **prm)
            except (TypeError, ValueError) as exc:
                raise SpecError(f"{where}: muscle kind {k!r}: {exc}") from None
            if not l_rest > muscle.min_l_mtc:  # checked here, not at the first step (a ValueError in a worker)
                raise SpecError(f"{where}: muscle kind {k!r}: l_rest = {l_rest:g} m is not more than the "
                                f"{muscle._tendon_what} = {muscle.min_l_mtc:g} m (the contractile element would "
                                f"have a negative length)")
            offset = l_rest - sum(c * model.qpos0[model.jnt_qposadr[j]] for j, c in arms)
            self.muscles.append(BoundMuscle(
                name=ms.name, kind=k, muscle=muscle, tendon=ms.tendon, tendon_id=tid, actuator=ms.actuator,
                actuator_id=aid, offset=float(offset), l_rest=l_rest,
                moment_arms={_name(model, mujoco.mjtObj.mjOBJ_JOINT, j): float(c) for j, c in arms}))
        # packed arrays for the compiled dispatcher
        self.kind_ids = np.array([b.muscle.kind_id for b in self.muscles], dtype=np.int64)
        ps = [np.ascontiguousarray(b.muscle.p, dtype=np.float64) for b in self.muscles]
        self.p_off = np.concatenate([[0], np.cumsum([len(p) for p in ps])]).astype(np.int64)
        self.p_flat = np.concatenate(ps).astype(np.float64)
        self.s_off = np.concatenate([[0], np.cumsum([b.muscle.state_size for b in self.muscles])]).astype(np.int64)
        self.tendon_ids = np.array([b.tendon_id for b in self.muscles], dtype=np.int64)
        self.actuator_ids = np.array([b.actuator_id for b in self.muscles], dtype=np.int64)
        self.offsets = np.array([b.offset for b in self.muscles], dtype=np.float64)
        self.joint_passive = self._joint_passive(model, spec, used_act)
        self.site_ids = np.array([self._site(model, s, src) for s in spec.record_sites], dtype=np.int64)

    # ---- construction helpers ------------------------------------------------------------------
    @staticmethod
    def _valid_kind(k: str, src: Path) -> bool:
        if k not in KINDS:
            raise SpecError(f"{src.name}: unknown muscle kind {k!r}; valid kinds: {', '.join(KINDS)}")
        return True

    @staticmethod
    def _fixed_tendon(model, tid: int, where: str, tname: str) -> list[tuple[int, float]]:
        arms = []
        for w in range(model.tendon_adr[tid], model.tendon_adr[tid] + model.tendon_num[tid]):
            if model.wrap_type[w] != mujoco.mjtWrap.mjWRAP_JOINT:
                raise SpecError(f"{where}: tendon {tname!r} is not a <fixed> tendon; muscles need fixed tendons "
                                f"whose joint coefficients are the moment arms (thesis eq. 2.4)")
            arms.append((int(model.wrap_objid[w]), float(model.wrap_prm[w])))
        return arms

    @staticmethod
    def _check_actuator(model, aid: int, tid: int, where: str, ms) -> None:
        problems = []
        if model.actuator_trntype[aid] != mujoco.mjtTrn.mjTRN_TENDON or model.actuator_trnid[aid, 0] != tid:
            problems.append(f"it must act on tendon {ms.tendon!r}")
        if model.actuator_gear[aid, 0] != -1.0:
            problems.append(f"gear must be -1 (ctrl = tension in N), is {model.actuator_gear[aid, 0]:g}")
        if (model.actuator_gaintype[aid] != mujoco.mjtGain.mjGAIN_FIXED or model.actuator_gainprm[aid, 0] != 1.0
                or model.actuator_biastype[aid] != mujoco.mjtBias.mjBIAS_NONE
                or model.actuator_dyntype[aid] != mujoco.mjtDyn.mjDYN_NONE):
            problems.append("it must be a plain <motor> (gain 1, no bias, no dynamics)")
        if model.actuator_ctrllimited[aid]:
            problems.append("ctrl must be unlimited (remove ctrlrange)")
        if problems:
            raise SpecError(f"{where}: actuator {ms.actuator!r} does not match the spec: " + "; ".join(problems)
                            + f". Expected <motor name=\"{ms.actuator}\" tendon=\"{ms.tendon}\" gear=\"-1\"/>")

    @staticmethod
    def _fl_width(model, arms, l_sh: float, where: str) -> float:
        span = 0.0
        for j, c in arms:
            lo, hi = model.jnt_range[j]
            if not hi > lo:
                raise SpecError(f"{where}: fl_width_rule 'eq2.3' needs a range on joint "
                                f"{_name(model, mujoco.mjtObj.mjOBJ_JOINT, j)!r} (add range=\"lo hi\" "
                                f"with limited=\"false\" to the MJCF joint)")
            span += abs(c) * (hi - lo)
        return float(l_sh * span)

    @staticmethod
    def _joint_passive(model, spec: ModelSpec, used_act) -> np.ndarray:
        rows = []
        for i, jp in enumerate(spec.joint_passive):
            where = f"{spec.path}: [[joint_passive]] #{i + 1}"
            aid = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_ACTUATOR, jp.actuator)
            if aid < 0:
                raise SpecError(f"{where}: actuator = {jp.actuator!r} does not exist in {spec.mjcf}")
            if aid in used_act:
                raise SpecError(f"{where}: actuator {jp.actuator!r} is a muscle actuator")
            if model.actuator_trntype[aid] != mujoco.mjtTrn.mjTRN_JOINT or model.actuator_gear[aid, 0] != 1.0:
                raise SpecError(f"{where}: actuator {jp.actuator!r} must be a <motor joint=... gear=\"1\"/>")
            row = np.zeros(P.WIDTH)
            row[[P.ACT, P.REST, P.T_MAX, P.SHAPE, P.RANGE, P.N_JOINTS]] = [aid, jp.rest, jp.t_max, jp.shape, jp.range,
                                                                            len(jp.angle_joints)]
            for k, jn in enumerate(jp.angle_joints):
                j = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, jn)
                if j < 0:
                    raise SpecError(f"{where}: angle_joints names joint {jn!r}, which does not exist in {spec.mjcf}")
                row[P.ADR + k] = model.jnt_qposadr[j]
            rows.append(row)
        return np.array(rows, dtype=np.float64).reshape(len(rows), P.WIDTH)

    @staticmethod
    def _site(model, name: str, src: Path) -> int:
        sid = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SITE, name)
        if sid < 0:
            raise SpecError(f"{src}: [model] record_sites names site {name!r}, which does not exist")
        return sid

    # ---- info ----------------------------------------------------------------------------------
    @property
    def names(self) -> tuple[str, ...]:
        """The muscles' names, in spec order."""
        return tuple(b.name for b in self.muscles)

    def __len__(self) -> int:
        return len(self.muscles)

    def index(self, name: str) -> int:
        """Position of muscle ``name`` (a ``KeyError`` listing the muscles if unknown)."""
        try:
            return self.names.index(name)
        except ValueError:
            raise KeyError(f"no muscle {name!r}; muscles: {', '.join(self.names)}") from None

    def l_mtc(self, data: mujoco.MjData) -> np.ndarray:
        """MTC lengths (m) from the tendon lengths in ``data`` (valid after mj_forward)."""
        return self.offsets + data.ten_length[self.tendon_ids]


def _fix_kinds(kind, spec: ModelSpec) -> dict[str, str]:
    names = spec.muscle_names
    if kind is None:
        return {n: spec.default_kind for n in names}
    if isinstance(kind, str):
        MuscleSet._valid_kind(kind, spec.path)
        return {n: kind for n in names}
    bad = sorted(set(kind) - set(names))
    if bad:
        raise SpecError(f"kind names unknown muscle(s) {', '.join(bad)}; muscles of {spec.path.name}: {', '.join(names)}")
    out = {n: spec.default_kind for n in names}
    for n, k in kind.items():
        MuscleSet._valid_kind(k, spec.path)
        out[n] = k
    return out


@dataclass(frozen=True)
class SimState:
    """A checkpoint: MuJoCo's full physics state plus the muscle state. Restore with ``set_state``."""

    physics: np.ndarray
    muscle: np.ndarray
    held: np.ndarray
    out: np.ndarray
    excitation: np.ndarray
    error: int


class Simulation:
    """One ``MjData`` with its muscle state, driven by the process-wide control callback.

    The muscle state starts at the isometric equilibrium of the current pose (``qpos`` of ``data``,
    by default the model's reference pose) and ``activation``. Excitations are set with
    :meth:`set_excitation` (held until changed) or by :func:`musclesim.sim.rollout` schedules.
    ``mujoco.mj_step``/``mj_forward`` may be called directly; :meth:`step` additionally raises
    :class:`MuscleError` when a muscle produced a non-finite value.
    """

    def __init__(self, muscles: MuscleSet, *, data: mujoco.MjData | None = None,
                 activation: float | Sequence[float] = 0.0, callback: str | None = None):
        self.muscles = muscles
        self.model = muscles.model
        self.data = data if data is not None else mujoco.MjData(self.model)
        nm = len(muscles)
        self._nm = nm
        self._s = np.zeros(int(muscles.s_off[-1]))
        self._s0 = np.zeros_like(self._s)
        self._out = np.zeros((nm, N_OUT))
        self._out0 = np.zeros_like(self._out)
        self._held = np.zeros(nm)
        self._held0 = np.zeros(nm)
        self._l = np.zeros(nm)
        self._v = np.zeros(nm)
        self._u = np.zeros(nm)
        self._fmax = np.array([float(b.muscle.params.f_max) for b in muscles.muscles])
        self._warned = 0  # MuJoCo's instability warnings already reported (check())
        self._t_checked = 0.0  # the time of the last check() that passed
        self._native = N.Slot()  # its registry row and bookkeeping words
        self._slot = -1
        self._initial_activation = np.zeros(nm)
        self._set_initial(activation)
        self._register(callback)
        self._finalizer = weakref.finalize(self, _release, self._native, self._token)
        mujoco.mj_forward(self.model, self.data)

    # ---- construction --------------------------------------------------------------------------
    @classmethod
    def load(cls, name_or_path: str | Path, *, kind: str | Mapping[str, str] | None = None,
             overrides: Mapping[str, Mapping[str, Any]] | None = None, activation: float | Sequence[float] = 0.0,
             keyframe: str | None = None, callback: str | None = None) -> "Simulation":
        """Compile a model, read its ``.muscles.toml``, bind the muscles and make a simulation."""
        model, path = load_model(name_or_path)
        spec = read_spec(spec_path(path))
        ms = MuscleSet(model, spec, kind=kind, overrides=overrides)
        data = mujoco.MjData(model)
        if keyframe is not None:
            kid = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_KEY, keyframe)
            if kid < 0:
                keys = [_name(model, mujoco.mjtObj.mjOBJ_KEY, i) for i in range(model.nkey)]
                raise SpecError(f"{path}: no keyframe {keyframe!r}; keyframes: {', '.join(keys) or 'none'}")
            mujoco.mj_resetDataKeyframe(model, data, kid)
        return cls(ms, data=data, activation=activation, callback=callback)

    def _activation_vector(self, activation) -> np.ndarray:
        a = np.broadcast_to(np.asarray(activation, dtype=float), (self._nm,)).copy()
        if not np.all((a >= 0) & (a <= 1)):
            raise ValueError(f"activation = {activation!r}: each value must be in [0, 1]")
        return a

    def _set_initial(self, activation) -> None:
        """Isometric equilibrium of every muscle at the current pose of ``data``."""
        a = self._activation_vector(activation)
        self._initial_activation = a
        d = self.data
        mujoco.mj_kinematics(self.model, d)
        mujoco.mj_tendon(self.model, d)
        lm = self.muscles.l_mtc(d)
        for i, b in enumerate(self.muscles.muscles):
            lo, hi = self.muscles.s_off[i], self.muscles.s_off[i + 1]
            s = b.muscle.initial_state(float(lm[i]), float(a[i]))
            self._s[lo:hi] = s
            self._out[i] = b.muscle.evaluate(s, float(lm[i]))
            if not np.all(np.isfinite(self._out[i])):
                raise MuscleError(f"muscle {b.name!r}: no finite isometric equilibrium at l_MTC = {lm[i]:.6g} m "
                                  f"(activation {a[i]:g}); check l_rest / l_ce_opt", muscle=b.name, time=d.time)
        self._held[:] = self._out[:, OUT_FORCE]
        self._u[:] = a
        self._s0[:] = self._s
        self._out0[:] = self._out
        self._held0[:] = self._held
        self._native.restart(int(d.timer.number[_STEP]))

    def _register(self, callback: str | None) -> None:
        ms = self.muscles
        self._keep = (ms.kind_ids, ms.p_flat, ms.p_off, ms.s_off, ms.tendon_ids, ms.actuator_ids, ms.offsets,
                      ms.joint_passive, ms.site_ids)  # the registry holds raw addresses: keep the arrays alive
        with CB.LOCK:  # simulations may be made and closed from several threads
            CB.install(mode=callback, raiser=_raise_for_slot)
            try:
                slot = self._native.bind(self.model, self.data, kind_ids=ms.kind_ids, p_flat=ms.p_flat,
                                         p_off=ms.p_off, s_off=ms.s_off, tendon_ids=ms.tendon_ids,
                                         actuator_ids=ms.actuator_ids, offsets=ms.offsets, site_ids=ms.site_ids,
                                         joint_passive=ms.joint_passive, state=self._s, state0=self._s0,
                                         out=self._out, out0=self._out0, held=self._held, held0=self._held0,
                                         l=self._l, v=self._v, u=self._u)
            except BaseException:
                CB.uninstall()
                raise
            self._slot = slot
            self._token = next(_TOKENS)
            _LIVE[slot] = (self._token, weakref.ref(self))

    # ---- user API ------------------------------------------------------------------------------
    @property
    def names(self) -> tuple[str, ...]:
        """The muscles' names, in spec order."""
        return self.muscles.names

    @property
    def n_muscles(self) -> int:
        """Number of muscles."""
        return self._nm

    @property
    def time(self) -> float:
        """Simulated time (s), ``data.time``."""
        return float(self.data.time)

    @property
    def advances(self) -> int:
        """How many times the muscle state was advanced (one per completed mj_step)."""
        return self._native.advances

    @property
    def callback_calls(self) -> int:
        """How many times the control callback ran for this simulation (steps, ``mj_forward`` and RK4 stages)."""
        return self._native.calls

    def set_excitation(self, u: float | Sequence[float]) -> None:
        """Excitation per muscle (or one value for all), held until changed: the rule of
        :mod:`.excitation` (NaN/inf refused, values outside [0, 1] clipped to it)."""
        excitation_rule.hold(u, self._u, self.names)

    @property
    def excitation(self) -> np.ndarray:
        """The excitation per muscle now held (a copy)."""
        return self._u.copy()

    @property
    def excitation_buffer(self) -> np.ndarray:
        """The held excitation itself (``(n_muscles,)`` float64, read by the dispatcher at every
        muscle advance), for hot loops that validate their values once and write it in place
        (``np.clip(u, 0, 1, out=sim.excitation_buffer)``); every value must stay in [0, 1]."""
        return self._u

    @property
    def output_buffer(self) -> np.ndarray:
        """The current outputs themselves (``(n_muscles, N_OUT)``, written by the dispatcher), for
        hot loops that read a few columns (:meth:`output` copies); do not write to it."""
        return self._out

    def step(self, nstep: int = 1) -> None:
        """``mj_step`` ``nstep`` times, then raise :class:`MuscleError` if a muscle failed."""
        mujoco.mj_step(self.model, self.data, nstep=int(nstep))
        self.check()

    def sync(self) -> None:
        """``mj_forward``: completes the muscle advance of the last step (see native.py)."""
        mujoco.mj_forward(self.model, self.data)
        self.check()

    def outputs(self) -> np.ndarray:
        """``(n_muscles, N_OUT)`` outputs of the current muscle state (call :meth:`sync` after stepping)."""
        return self._out.copy()

    def output(self, name: str) -> np.ndarray:
        """One output column by name (``OUTPUT_NAMES``), per muscle."""
        if name not in OUTPUT_NAMES:
            raise ValueError(f"no output {name!r}; outputs: {', '.join(OUTPUT_NAMES)}")
        return self._out[:, OUTPUT_NAMES.index(name)].copy()

    def l_mtc(self) -> np.ndarray:
        """Muscle-tendon lengths (m) of the current pose (thesis eq. 2.4)."""
        return self.muscles.l_mtc(self.data)

    def check(self) -> None:
        """Raise :class:`~musclesim.sim.errors.MuscleError` if a muscle produced a non-finite output
        or a force beyond :data:`musclesim.muscles.guard.FORCE_LIMIT` f_max, or MuJoCo flagged the
        simulation unstable (its ``BADQPOS/BADQVEL/BADQACC/BADCTRL`` warnings: it then resets the
        state itself and would go on from there)."""
        _raise_for_slot(self._slot)
        d = self.data
        warned = self._n_warnings()
        if warned > self._warned:
            self._warned = warned
            kinds = [f"{_UNSTABLE_NAMES[j]} x{int(d.warning[w].number)} (index {int(d.warning[w].lastinfo)})"
                     for j, w in enumerate(_UNSTABLE) if d.warning[w].number]
            raise MuscleError(f"{self!r}: MuJoCo found the simulation unstable after t = {self._t_checked:.6g} s "
                              f"({', '.join(kinds)}) and reset its state; the results from there are not a "
                              f"continuation. Reduce the time step or the kicks, or check the model; call reset() "
                              f"or set_state() to continue.", time=self._t_checked)
        absurd = first_absurd(self._out[None], self._fmax)
        if absurd is not None:
            _, i, _, why = absurd
            b = self.muscles.muscles[i]
            raise MuscleError(f"muscle {b.name!r} ({b.kind} on tendon {b.tendon!r}): {why} at t = "
                              f"{float(d.time):.6g} s; a numerical blow-up: reduce the time step or check the "
                              f"inputs. Call reset() or set_state() to continue.", muscle=b.name, time=float(d.time))
        self._t_checked = float(d.time)

    @property
    def failed(self) -> bool:
        """Whether the muscles flagged an error (what :meth:`check` raises for); a cheap test for
        hot loops, which call :meth:`check` only when it is set."""
        return self._native.failed

    def reset(self, *, keyframe: str | None = None, activation: float | Sequence[float] | None = None) -> None:
        """Reset MuJoCo (to ``keyframe`` if given) and the muscles to the isometric equilibrium there."""
        m, d = self.model, self.data
        if keyframe is None:
            mujoco.mj_resetData(m, d)
        else:
            kid = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_KEY, keyframe)
            if kid < 0:
                raise KeyError(f"no keyframe {keyframe!r} in the model")
            mujoco.mj_resetDataKeyframe(m, d, kid)
        self._native.clear()
        self._warned, self._t_checked = self._n_warnings(), float(self.data.time)
        self._set_initial(self._initial_activation if activation is None else activation)
        mujoco.mj_forward(m, d)

    def srs_onset(self) -> None:
        """Mark now as the stretch onset of every ``hill_srs`` muscle's short-range stiffness element
        (:meth:`musclesim.muscles.Muscle.srs_onset`; the muscle state starts there, too): each
        reference becomes the current CE length, and the outputs and held tensions follow. Call
        after :meth:`sync`; the turnover variant and other kinds are untouched."""
        lm = self.muscles.l_mtc(self.data)
        for i, b in enumerate(self.muscles.muscles):
            if b.muscle.kind != "hill_srs":
                continue
            lo, hi = self.muscles.s_off[i], self.muscles.s_off[i + 1]
            s = self._s[lo:hi]
            b.muscle.srs_onset(s)
            self._out[i] = b.muscle.evaluate(s, float(lm[i]))
            self._held[i] = self._out[i, OUT_FORCE]

    def _n_warnings(self) -> int:
        return sum(int(self.data.warning[w].number) for w in _UNSTABLE)

    def get_state(self) -> SimState:
        """Checkpoint of MuJoCo's full physics state and the muscle state (after :meth:`sync`)."""
        spec = mujoco.mjtState.mjSTATE_FULLPHYSICS
        phys = np.empty(mujoco.mj_stateSize(self.model, spec))
        mujoco.mj_getState(self.model, self.data, phys, spec)
        return SimState(physics=phys, muscle=self._s.copy(), held=self._held.copy(), out=self._out.copy(),
                        excitation=self._u.copy(), error=self._native.error[0])

    def set_state(self, state: SimState) -> None:
        """Restore a :meth:`get_state` checkpoint (of this or a same-model simulation)."""
        if not isinstance(state, SimState):
            raise TypeError(f"set_state() takes the SimState that get_state() returned, not a "
                            f"{type(state).__name__}")
        if state.muscle.shape != self._s.shape:
            raise ValueError("the checkpoint belongs to a different muscle set")
        mujoco.mj_setState(self.model, self.data, state.physics, mujoco.mjtState.mjSTATE_FULLPHYSICS)
        self._s[:] = state.muscle
        self._held[:] = state.held
        self._out[:] = state.out
        self._u[:] = state.excitation
        self._native.restore(int(self.data.timer.number[_STEP]), state.error)
        self._native.clear()
        self._warned, self._t_checked = self._n_warnings(), float(self.data.time)
        mujoco.mj_forward(self.model, self.data)

    def copy(self) -> "Simulation":
        """An independent simulation (own MjData and muscle state) in the same state as this one."""
        d2 = mujoco.MjData(self.model)
        mujoco.mj_copyData(d2, self.model, self.data)
        new = Simulation.__new__(Simulation)
        Simulation.__init__(new, self.muscles, data=d2, activation=self._initial_activation,
                            callback=CB.mode())
        new._s0[:] = self._s0
        new._out0[:] = self._out0
        new._held0[:] = self._held0
        new.set_state(self.get_state())
        return new

    def close(self) -> None:
        """Unregister from the callback (the last simulation restores the previous callback)."""
        if self._slot >= 0:
            self._finalizer.detach()
            _release(self._native, self._token)
            self._slot = -1

    def __enter__(self) -> "Simulation":
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def __repr__(self) -> str:
        kinds = sorted({b.kind for b in self.muscles.muscles})
        return (f"Simulation({self.muscles.spec.mjcf}, muscles={list(self.names)}, kinds={kinds}, "
                f"t={self.data.time:.4f} s)")


_LIVE: dict[int, tuple[int, "weakref.ref[Simulation]"]] = {}
_TOKENS = itertools.count(1)


def _release(native: N.Slot, token: int) -> None:
    with CB.LOCK:
        slot = native.index
        entry = _LIVE.get(slot)
        if entry is not None and entry[0] == token:
            native.release()
            del _LIVE[slot]
            CB.uninstall()


#: MuJoCo's warnings after which it resets the simulation itself (mjtWarning)
_UNSTABLE = (mujoco.mjtWarning.mjWARN_BADQPOS, mujoco.mjtWarning.mjWARN_BADQVEL, mujoco.mjtWarning.mjWARN_BADQACC,
             mujoco.mjtWarning.mjWARN_BADCTRL)
_UNSTABLE_NAMES = ("bad qpos", "bad qvel", "bad qacc", "bad ctrl")

#: MuJoCo's last warning texts. MuJoCo prints each warning to stdout and appends it to a
#: MUJOCO_LOG.TXT in the current folder; musclesim reads its warning counters instead
#: (:meth:`Simulation.check` turns the instability warnings into a MuscleError with the time), so the
#: texts are kept here, not printed: a user cannot act on a "WARNING: Nan, Inf or huge value" line
#: that the error right after it explains
MUJOCO_WARNINGS: collections.deque[str] = collections.deque(maxlen=32)


def _keep_mujoco_warning(text: str) -> None:
    MUJOCO_WARNINGS.append(str(text).strip())


if mujoco.get_mju_user_warning() is None:  # the user's own handler, if any, stays
    mujoco.set_mju_user_warning(_keep_mujoco_warning)


def _raise_for_slot(slot: int) -> None:
    entry = _LIVE.get(slot)
    sim = entry[1]() if entry is not None else None
    if sim is None:
        return
    err, n_err, i = sim._native.error
    if err == 0:
        return
    n_now = int(sim.data.timer.number[_STEP])
    t_err = float(sim.data.time) - (n_now - n_err) * float(sim.model.opt.timestep)
    if err == N.ERR_NONFINITE:
        b = sim.muscles.muscles[i]
        vals = ", ".join(f"{k}={v:.4g}" for k, v in zip(OUTPUT_NAMES, sim._out[i]))
        raise MuscleError(f"muscle {b.name!r} ({b.kind} on tendon {b.tendon!r}) produced a non-finite value at "
                          f"t = {t_err:.6g} s (step {n_err}): {vals}; l_MTC = {sim._l[i]:.6g} m, v_MTC = "
                          f"{sim._v[i]:.6g} m/s. Its state is invalid: call reset() or set_state() to continue.",
                          muscle=b.name, time=t_err, step=n_err)
    raise MuscleError(f"{sim!r}: MuJoCo completed steps without the musclesim callback (step count jumped to "
                      f"{n_err}); was mujoco.set_mjcb_control replaced? Call reset() or set_state() to continue.",
                      time=t_err, step=n_err)
