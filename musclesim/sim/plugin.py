"""musclesim's muscles as MuJoCo engine plugins: ``musclesim.<kind>`` actuators on any tendon or joint.

After ``import musclesim`` (which calls :func:`register`), plain MuJoCo compiles models such as::

    <extension><plugin plugin="musclesim.huxley"/></extension>
    <actuator>
      <plugin name="biceps" plugin="musclesim.huxley" tendon="biceps_path">
        <config key="f_max" value="600"/> <config key="l_ce_opt" value="0.26716"/>
      </plugin>
    </actuator>

The actuator's ``ctrl`` is the excitation u in [0, 1] (clamped, as for MuJoCo's ``<muscle>``); the
MTC length and velocity are ``actuator_length + length_offset`` and ``actuator_velocity``; the
force goes to ``actuator_force`` (negative: the muscle pulls) and MuJoCo applies the moment arms.
The ``<config>`` keys are the fields of the kind's parameter set (:func:`musclesim.muscles.params_class`,
SI units, defaults as in the model card) plus:

* ``length_offset`` (m, default 0): added to ``actuator_length`` (a fixed tendon's length is a
  combination of joint angles, not a physical length);
* ``initial_activation`` ([0, 1], default 0): the activation of the isometric state that
  ``mj_resetData`` restores (built at the actuator length of the first evaluation after a reset);
* ``substeps`` (``auto`` or an integer >= 1, default ``auto``): muscle sub-steps per MuJoCo step;
  ``auto`` takes the fewest equal sub-steps no longer than the kind's largest accurate step
  (:data:`MAX_DT`, measured by ``bench/bench_substeps.py``); an explicit count that gives a longer
  sub-step is refused with the numbers;
* ``integrator`` (``hill_expanded`` only: ``trbdf2``, the default, or ``backward_euler``, the
  thesis's step and the callback path's): the muscle's step (:data:`INTEGRATORS`).

Errors (unknown key, bad value, a transmission that is not a tendon or a joint, a too coarse step)
fail the compile or ``MjData`` with one line naming the actuator, key, value and allowed range.
Outputs are read by name with :class:`MuscleView` (views into ``mjData.plugin_state``), or recorded
by MuJoCo as ``musclesim.sensor`` plugin sensors (:mod:`.plugin_sensor`); :func:`check` raises
:class:`MuscleError` for a muscle that produced a non-finite value.
"""

from __future__ import annotations

import ctypes
import dataclasses
import functools
import math
import threading
from typing import Any

import numpy as np

from musclesim.muscles import KINDS, create, kinds, params_class
from musclesim.muscles import layout as L

from . import plugin_abi as abi
from . import plugin_mem as mem
from . import plugin_native as P
from . import plugin_sensor
from .errors import MuscleError
from .plugin_mem import ConfigError
from .plugin_sensor import KEYS as SENSOR_KEYS
from .plugin_sensor import SENSOR

__all__ = ["register", "registered", "plugin_name", "MAX_DT", "INTEGRATORS", "max_dt", "CONFIG_EXTRA", "MuscleView",
           "muscles", "check",
           "srs_onset",
           "config_keys"]

#: largest muscle step (s) per kind, with its default integrator, at which a muscle stays within 1e-3 F_max
#: of the converged solution on the protocol of ``bench/bench_substeps.py`` (stretch, 4 Hz sine, release);
#: ``substeps="auto"`` honours it. Read from the kinds table (:attr:`musclesim.muscles.kinds.KindSpec.max_dt`)
MAX_DT = {s.name: s.max_dt for s in kinds.TABLE}
#: the ``integrator`` choices of the kinds that have one: kind -> {name: largest muscle step (s)}, the
#: default first (:attr:`musclesim.muscles.kinds.KindSpec.integrators`)
INTEGRATORS = {s.name: dict(s.integrators) for s in kinds.TABLE if s.integrators}
_INTEG_CODE = {"trbdf2": P.INTEG_TRBDF2, "backward_euler": P.INTEG_OWN}
#: the plugin's own config keys beside the parameter fields: (name, unit, default)
CONFIG_EXTRA = (("length_offset", "m", "0"), ("initial_activation", "-", "0"), ("substeps", "-", "auto"))
_TRN_OK = {3: "tendon", 0: "joint", 1: "joint"}  # mjTRN_TENDON, mjTRN_JOINT, mjTRN_JOINTINPARENT


#: the passive joint torque of the thesis arms ([T] eq. 2.45) as an actuator plugin on a joint (its
#: config keys: ``angle_joints``, names of the joints whose angles add up to the angle, and the
#: ``rest`` (rad), ``t_max`` (N m), ``shape`` (-), ``range`` (rad) of musclesim.sim.spec.JointPassiveSpec);
#: one shared instance may drive several such actuators (:func:`_passive_entries`), which costs less per step
JOINT_PASSIVE = "joint_passive"
_JP_KEYS = ("angle_joints", "rest", "t_max", "shape", "range")


def plugin_name(kind: str) -> str:
    """The MuJoCo plugin name of muscle kind ``kind`` (``musclesim.huxley``, ...)."""
    return f"musclesim.{kind}"


def config_keys(kind: str) -> tuple[str, ...]:
    """Every ``<config>`` key of kind ``kind``'s plugin: its parameter fields, then :data:`CONFIG_EXTRA`
    (and ``integrator`` where the kind has a choice, :data:`INTEGRATORS`)."""
    if kind == JOINT_PASSIVE:
        return _JP_KEYS
    if kind == SENSOR:
        return SENSOR_KEYS
    extra = tuple(k for k, _, _ in CONFIG_EXTRA) + (("integrator",) if kind in INTEGRATORS else ())
    return tuple(f.name for f in dataclasses.fields(params_class(kind))) + extra


def max_dt(kind: str, integrator: str | None = None) -> float:
    """The largest accurate muscle step (s) of ``kind`` with ``integrator`` (None: the kind's default)."""
    if integrator is None or kind not in INTEGRATORS:
        return MAX_DT[kind]
    return INTEGRATORS[kind][integrator]


_LOCK = threading.RLock()
_STATE: dict[str, Any] = {"done": False, "slots": {}, "keep": []}
_NSTATE_T = ctypes.CFUNCTYPE(ctypes.c_int, ctypes.c_void_p, ctypes.c_int)
_NSENS_T = ctypes.CFUNCTYPE(ctypes.c_int, ctypes.c_void_p, ctypes.c_int, ctypes.c_int)
_INIT_T = ctypes.CFUNCTYPE(ctypes.c_int, ctypes.c_void_p, ctypes.c_void_p, ctypes.c_int)


def _kind_of(m: int, instance: int) -> str:
    o = abi.offsets()
    nplugin = ctypes.c_int64.from_address(m + o["mjModel.nplugin"]).value
    slot = int(mem.i32_array(m, o["mjModel.plugin"], nplugin)[instance])
    kind = _STATE["slots"].get(slot)
    if kind is None:
        raise ConfigError(f"plugin instance {instance} is not a musclesim muscle")
    return kind


def _actuators_of(m: int, instance: int) -> list[int]:
    o = abi.offsets()
    nu = ctypes.c_int64.from_address(m + o["mjModel.nu"]).value
    acts = [int(a) for a in np.flatnonzero(mem.i32_array(m, o["mjModel.actuator_plugin"], nu) == instance)]
    if not acts:
        raise ConfigError(f"plugin instance {instance} drives no actuator; musclesim muscles are actuators "
                           "(<actuator><plugin ...>)")
    return acts


def _read_config(m: int, instance: int, kind: str) -> tuple[tuple[str, str], ...]:
    lib = abi.library()
    out = []
    for key in config_keys(kind):
        v = lib.mj_getPluginConfig(m, instance, key.encode())
        if v:
            out.append((key, v.decode("utf-8", "replace").strip()))
    return tuple(out)


def _parse_value(kind: str, field: dataclasses.Field, text: str) -> Any:
    declared = str(field.type)
    if declared == "bool":
        low = text.lower()
        if low in ("true", "1", "yes"):
            return True
        if low in ("false", "0", "no"):
            return False
        raise ConfigError(f"key '{field.name}' = '{text}': expected true or false")
    if declared == "str":
        return text
    try:
        v = float(text)
    except ValueError:
        raise ConfigError(f"key '{field.name}' = '{text}': expected a number in "
                           f"{field.metadata.get('unit', '')}".rstrip()) from None
    if declared == "int":
        if v != int(v):
            raise ConfigError(f"key '{field.name}' = '{text}': expected an integer")
        return int(v)
    return v


@dataclasses.dataclass(frozen=True)
class _Entry:
    kind: str
    muscle: Any
    length_offset: float
    initial_activation: float
    substeps: int  # 0: auto
    integrator: str = ""  # a name of INTEGRATORS[kind]; "" for a kind with one step

    @property
    def max_dt(self) -> float:
        return max_dt(self.kind, self.integrator or None)


def _split(key: str, text: str, n: int) -> list[str]:
    parts = text.split()
    if len(parts) == 1:
        return parts * n
    if len(parts) != n:
        raise ConfigError(f"key '{key}' has {len(parts)} values for the {n} actuators of this instance: give "
                           f"one value for all or one per actuator, in actuator order")
    return parts


@functools.lru_cache(maxsize=512)
def _entries(kind: str, config: tuple[tuple[str, str], ...], n: int) -> tuple[_Entry, ...]:
    """The muscles of an instance of ``kind`` with ``config`` driving ``n`` actuators."""
    per = [[] for _ in range(n)]
    for key, text in config:
        if not text:
            continue
        for i, part in enumerate(_split(key, text, n)):
            per[i].append((key, part))
    out = []
    for i in range(n):
        try:
            out.append(_entry(kind, tuple(per[i])))
        except ConfigError as exc:
            raise ConfigError(str(exc), index=i) from None
    return tuple(out)


def _entry(kind: str, config: tuple[tuple[str, str], ...]) -> _Entry:
    fields = {f.name: f for f in dataclasses.fields(params_class(kind))}
    values: dict[str, Any] = {}
    extra = {k: d for k, _, d in CONFIG_EXTRA}
    for key, text in config:
        if key in fields:
            values[key] = _parse_value(kind, fields[key], text)
        else:
            extra[key] = text
    try:
        muscle = create(kind, **values)
    except (ValueError, TypeError) as exc:
        raise ConfigError(str(exc).replace(f"{params_class(kind).__name__}.", "key ")) from None
    try:
        loff = float(extra["length_offset"])
        a0 = float(extra["initial_activation"])
    except ValueError:
        raise ConfigError(f"length_offset / initial_activation = '{extra['length_offset']}' / "
                           f"'{extra['initial_activation']}': expected numbers") from None
    if not math.isfinite(loff) or abs(loff) > 100.0:
        raise ConfigError(f"key 'length_offset' = '{extra['length_offset']}' m: allowed range is [-100, 100]")
    if not 0.0 <= a0 <= 1.0:
        raise ConfigError(f"key 'initial_activation' = '{extra['initial_activation']}': allowed range is [0, 1]")
    sub_text = extra["substeps"].lower()
    if sub_text == "auto":
        sub = 0
    else:
        try:
            sub = int(sub_text)
        except ValueError:
            sub = -1
        if not 1 <= sub <= 10000:
            raise ConfigError(f"key 'substeps' = '{extra['substeps']}': allowed values are 'auto' or an "
                               f"integer in [1, 10000]")
    integ = ""
    if kind in INTEGRATORS:
        choices = INTEGRATORS[kind]
        integ = extra.get("integrator", next(iter(choices))).lower()
        if integ not in choices:
            raise ConfigError(f"key 'integrator' = '{extra['integrator']}': allowed values are "
                               f"{', '.join(repr(c) for c in choices)}")
    return _Entry(kind, muscle, loff, a0, sub, integ)


#: actuators an error message names before it counts the rest: MuJoCo cuts ``mju_error``'s message
#: at 1000 characters, and the reason comes after the names (an instance may hold hundreds of muscles)
NAMES_SHOWN = 3


def _name(m: int, instance: int, index: int | None = None) -> str:
    """The instance's kind and actuators for a message; with ``index``, the one actuator whose
    config value (``index`` of the per-actuator values) is wrong."""
    try:
        kind = _kind_of(m, instance)
        acts = _actuators_of(m, instance)
        if index is not None and 0 <= index < len(acts):
            return (f"musclesim.{kind} actuator {mem.actuator_name(m, acts[index])}"
                    + (f" (value {index + 1} of {len(acts)})" if len(acts) > 1 else ""))
        names = ", ".join(mem.actuator_name(m, a) for a in acts[:NAMES_SHOWN])
        more = f" and {len(acts) - NAMES_SHOWN} more" if len(acts) > NAMES_SHOWN else ""
        return f"musclesim.{kind} actuator{'s' if len(acts) > 1 else ''} {names}{more}"
    except Exception:
        return f"musclesim plugin instance {instance}"


def _fail(m: int, instance: int, message: str, index: int | None = None) -> int:
    return mem.fail(f"{_name(m, instance, index)}: {message}")


def _instance(m: int, instance: int) -> tuple[str, list[int], tuple]:
    kind = _kind_of(m, instance)
    acts = _actuators_of(m, instance)
    if kind == JOINT_PASSIVE:
        return kind, acts, _passive_entries(_read_config(m, instance, kind), len(acts))
    return kind, acts, _entries(kind, _read_config(m, instance, kind), len(acts))


@dataclasses.dataclass(frozen=True)
class _Passive:
    joints: tuple[str, ...]
    rest: float
    t_max: float
    shape: float
    range: float


@functools.lru_cache(maxsize=128)
def _passive_entries(config: tuple[tuple[str, str], ...], n: int) -> tuple[_Passive, ...]:
    """The passive torques of a ``joint_passive`` instance driving ``n`` actuators: each value one for
    all or one per actuator, in actuator order; one actuator's ``angle_joints`` are its joint names
    separated by spaces (one actuator) or by ``+`` (``"shoulder shoulder+elbow"``, two actuators)."""
    cfg = dict(config)
    missing = [k for k in _JP_KEYS if not cfg.get(k)]
    if missing:
        raise ConfigError(f"missing config key(s) {', '.join(missing)} (keys: {', '.join(_JP_KEYS)})")
    groups = [cfg["angle_joints"].replace("+", " ")] if n == 1 else _split("angle_joints", cfg["angle_joints"], n)
    per_key = {key: _split(key, cfg[key], n) for key in ("rest", "t_max", "shape", "range")}
    out = []
    for i in range(n):
        where = f" (value {i + 1} of {n})" if n > 1 else ""
        joints = tuple(groups[i].replace("+", " ").split())
        if not 1 <= len(joints) <= 4:
            raise ConfigError(f"key 'angle_joints' = '{cfg['angle_joints']}': 1 to 4 joint names{where}")
        vals = {}
        for key, lo in (("rest", None), ("t_max", 0.0), ("shape", 0.0), ("range", 0.0)):
            text = per_key[key][i]
            try:
                v = float(text)
            except ValueError:
                raise ConfigError(f"key '{key}' = '{text}': expected a number{where}") from None
            if not math.isfinite(v) or (lo is not None and v <= lo):
                raise ConfigError(f"key '{key}' = '{text}': allowed range is "
                                   f"{'(-inf, inf)' if lo is None else '(0, inf)'}{where}")
            vals[key] = v
        out.append(_Passive(joints, **vals))
    return tuple(out)


def _joint_qposadr(m: int, name: str) -> int:
    o = abi.offsets()
    njnt = ctypes.c_int64.from_address(m + o["mjModel.njnt"]).value
    adr = mem.i32_array(m, o["mjModel.name_jntadr"], njnt)
    names = ctypes.c_void_p.from_address(m + o["mjModel.names"]).value
    for j in range(njnt):
        if ctypes.string_at(names + int(adr[j])).decode("utf-8", "replace") == name:
            if int(mem.i32_array(m, o["mjModel.jnt_type"], njnt)[j]) != 3:  # mjJNT_HINGE
                raise ConfigError(f"key 'angle_joints': joint '{name}' is not a hinge")
            return int(mem.i32_array(m, o["mjModel.jnt_qposadr"], njnt)[j])
    raise ConfigError(f"key 'angle_joints': no joint named '{name}'")


def _py_nstate(m: int, instance: int) -> int:
    try:
        if _kind_of(m, instance) == SENSOR:
            return 0
        kind, _, entries = _instance(m, instance)
        return 0 if kind == JOINT_PASSIVE else sum(_block(e) for e in entries)
    except ConfigError as exc:
        return _fail(m, instance, str(exc), exc.index)
    except Exception as exc:  # never let an exception cross into MuJoCo
        return _fail(m, instance, f"internal error: {type(exc).__name__}: {exc}")


def _py_init(m: int, d: int, instance: int) -> int:
    try:
        if _kind_of(m, instance) == SENSOR:
            return plugin_sensor.init(m, d, instance)
        kind, acts, entries = _instance(m, instance)
        o = abi.offsets()
        nu = ctypes.c_int64.from_address(m + o["mjModel.nu"]).value
        trn = mem.i32_array(m, o["mjModel.actuator_trntype"], nu)
        dt = ctypes.c_double.from_address(m + o["mjModel.opt.timestep"]).value
        if kind == JOINT_PASSIVE:
            for act in acts:
                if int(trn[act]) not in (0, 1):
                    raise ConfigError(f"actuator {mem.actuator_name(m, act)}: the transmission must be a joint")
            return mem.install(d, instance, _passive_buffer(entries, acts,
                                                            [[_joint_qposadr(m, j) for j in e.joints] for e in entries]))
        for k, (act, e) in enumerate(zip(acts, entries)):
            if int(trn[act]) not in _TRN_OK:
                raise ConfigError("the transmission must be a tendon (fixed or spatial) or a joint", index=k)
            if e.substeps > 0 and dt / e.substeps > e.max_dt * (1.0 + 1e-9):
                need = math.ceil(dt / e.max_dt * (1.0 - 1e-12))
                what = f"{kind} muscle ({e.integrator})" if e.integrator else f"{kind} muscle"
                raise ConfigError(
                    f"substeps = {e.substeps} at timestep {dt * 1e3:g} ms gives a muscle step of "
                    f"{dt / e.substeps * 1e3:g} ms, longer than {e.max_dt * 1e3:g} ms, the largest accurate step of a "
                    f"{what} (docs/coupling.md, 'Sub-steps'); use substeps >= {need} or 'auto'")
        return mem.install(d, instance, _buffer(entries, acts))
    except ConfigError as exc:
        return _fail(m, instance, str(exc), exc.index)
    except Exception as exc:
        return _fail(m, instance, f"internal error: {type(exc).__name__}: {exc}")


def _passive_buffer(entries: tuple[_Passive, ...], acts: list[int], qadrs: list[list[int]]) -> np.ndarray:
    nm = len(entries)
    words = P.I_N + nm * (1 + P.R_N + P.J_N)
    buf = np.zeros(words, dtype=np.float64)
    ints = buf.view(np.int64)
    ints[P.I_NM], ints[P.I_BYTES], ints[P.I_NSTATE] = nm, 8 * words, 0
    at = P.I_N + nm
    for k, (e, act, qadr) in enumerate(zip(entries, acts, qadrs)):
        ints[P.I_N + k] = at
        ints[at + P.R_KIND] = P.KIND_JOINT_PASSIVE
        ints[at + P.R_ACT] = act
        jp = buf[at + P.R_N:at + P.R_N + P.J_N]
        jp[P.J_REST], jp[P.J_SHAPE], jp[P.J_RANGE] = e.rest, e.shape, e.range
        jp[P.J_SCALE] = e.t_max / (math.exp(e.shape) - 1.0)  # math.exp: the libm exp the compiled code calls
        jp[P.J_NJ] = len(qadr)
        jp[P.J_QADR:P.J_QADR + len(qadr)] = qadr
        at += P.R_N + P.J_N
    return buf


def _block(e: _Entry) -> int:
    """The length of a muscle's plugin_state block: the ``Q_*`` slots and its state vector without
    the derived tables at its end (``Muscle.table_size``), which :func:`_buffer` keeps once per
    rate set in the instance's ``plugin_data``."""
    return P.Q_S + e.muscle.state_size - e.muscle.table_size


def _table_key(e: _Entry) -> tuple[float, ...]:
    """What a muscle's derived tables depend on besides the step length (Huxley's power tables:
    ``huxley_transport._huxley_tables``): muscles with the same key share them."""
    return tuple(float(e.muscle.p[i]) for i in L.P_TABLES)


def _offsets_in_state(entries: tuple[_Entry, ...]) -> list[int]:
    """Where each muscle's block starts in its instance's plugin_state."""
    out, at = [], 0
    for e in entries:
        out.append(at)
        at += _block(e)
    return out


def _buffer(entries: tuple[_Entry, ...], acts: list[int]) -> np.ndarray:
    nm = len(entries)
    records = P.I_N + nm + sum(P.R_N + P.F_N + e.muscle.p.size for e in entries)
    # the table cache: per rate set, a round-robin counter and TAB_SLOTS slots (key = dt, then the tables)
    groups: dict[tuple[float, ...], int] = {}  # rate set -> its cache's word offset
    slots = []  # (offset, slot length) of each cache
    words = records
    for e in entries:
        if e.muscle.table_size and _table_key(e) not in groups:
            groups[_table_key(e)] = words
            slots.append((words, 1 + e.muscle.table_size))
            words += 1 + P.TAB_SLOTS * slots[-1][1]
    buf = np.zeros(words, dtype=np.float64)
    for g, size in slots:  # every slot's key -1: no dt fits it (the first step builds the table)
        buf[g + 1:g + 1 + P.TAB_SLOTS * size:size] = -1.0
    ints = buf.view(np.int64)
    ints[P.I_NM] = nm
    ints[P.I_BYTES] = 8 * words
    ints[P.I_NSTATE] = sum(_block(e) for e in entries)
    at = P.I_N + nm
    for k, (e, act, soff) in enumerate(zip(entries, acts, _offsets_in_state(entries))):
        mus = e.muscle
        ints[P.I_N + k] = at
        r = ints[at:at + P.R_N]
        r[P.R_KIND] = mus.kind_id
        r[P.R_ACT] = act
        r[P.R_NP] = mus.p.size
        r[P.R_NSTATE] = _block(e)
        r[P.R_SOFF] = soff
        r[P.R_SUB] = e.substeps
        r[P.R_INTEG] = _INTEG_CODE.get(e.integrator, P.INTEG_OWN)
        r[P.R_TAB] = groups[_table_key(e)] - at if e.muscle.table_size else 0
        fl = buf[at + P.R_N:at + P.R_N + P.F_N]
        fl[P.F_LOFF] = e.length_offset
        fl[P.F_A0] = e.initial_activation
        fl[P.F_MAXDT] = e.max_dt
        fl[P.F_MINL] = mus.min_l_mtc
        buf[at + P.R_N + P.F_N:at + P.R_N + P.F_N + mus.p.size] = mus.p
        at += P.R_N + P.F_N + mus.p.size
    return buf


def register() -> None:
    """Register ``musclesim.<kind>`` for every kind, ``musclesim.joint_passive`` and ``musclesim.sensor``
    with MuJoCo (idempotent, thread-safe)."""
    if _STATE["done"]:
        return
    with _LOCK:
        if _STATE["done"]:
            return
        lib = abi.library()
        o = abi.offsets()
        for i, name in enumerate(P.C_NAMES[:P.C_PYNSTATE]):
            P.CONSTS[i] = o[name]
        py_nstate, py_init = _NSTATE_T(_py_nstate), _INIT_T(_py_init)
        py_nsens = _NSENS_T(plugin_sensor.nsensordata)
        _STATE["keep"] += [py_nstate, py_init, py_nsens]
        P.CONSTS[P.C_PYNSTATE] = ctypes.cast(py_nstate, ctypes.c_void_p).value
        P.CONSTS[P.C_PYINIT] = ctypes.cast(py_init, ctypes.c_void_p).value
        P.CONSTS[P.C_PYNSENS] = ctypes.cast(py_nsens, ctypes.c_void_p).value
        P.CONSTS[P.C_ERROR] = ctypes.cast(lib.mju_error, ctypes.c_void_p).value
        P.CONSTS[P.C_MSG] = ctypes.addressof(mem.MSG)
        cbs = P.callbacks()
        for kind in (*KINDS, JOINT_PASSIVE, SENSOR):
            name = plugin_name(kind).encode()
            slot = ctypes.c_int(-1)
            if lib.mjp_getPlugin(name, ctypes.byref(slot)):
                _STATE["slots"][slot.value] = kind  # registered already (another copy of this module)
                continue
            keys = config_keys(kind)
            attrs = (ctypes.c_char_p * len(keys))(*[k.encode() for k in keys])
            plug = abi.MjpPlugin()
            lib.mjp_defaultPlugin(ctypes.byref(plug))
            plug.name = name
            plug.nattribute = len(keys)
            plug.attributes = attrs
            plug.capabilityflags = abi.CAP_SENSOR if kind == SENSOR else abi.CAP_ACTUATOR
            if kind == SENSOR:
                plug.needstage = abi.STAGE_ACC  # after the forces: the muscles of this evaluation are done
            for cb, address in cbs.items():
                if cb != "nsensordata" or kind == SENSOR:
                    setattr(plug, cb, address)
            _STATE["keep"] += [attrs, plug, name]
            _STATE["slots"][lib.mjp_registerPlugin(ctypes.byref(plug))] = kind
        _STATE["done"] = True


def registered() -> dict[int, str]:
    """MuJoCo plugin slot -> musclesim kind, for the registered plugins."""
    return dict(_STATE["slots"])


# ---- reading the muscles of a model -------------------------------------------------------------
class MuscleView:
    """One plugin muscle's values, read from ``data.plugin_state`` (no copy is made until read).

    Attributes (floats, SI): ``force`` (MTC force, N, >= 0), ``f_ce``, ``f_pe``, ``f_se``, ``l_ce``,
    ``v_ce``, ``activation``, ``stiffness`` (N/m), ``mtc_length``, ``mtc_velocity``, ``excitation``
    (the clamped ctrl of the last step), ``substeps`` (of the last step), ``error`` (0: none),
    ``slack`` (1 while the MTC is no longer than the tendon's slack length: force 0).
    ``view`` is the raw slice of ``plugin_state`` holding them (slots named in
    :data:`musclesim.sim.plugin_step.QUANTITIES`); ``state`` is the muscle's own state vector
    less the derived tables at its end (``Muscle.table_size``: Huxley's power tables, which the
    instance keeps once per rate set in ``plugin_data``);
    ``params`` its parameter set; ``muscle`` its :class:`musclesim.muscles.Muscle`.
    """

    def __init__(self, model, data, actuator: int | str):
        import mujoco
        act = actuator if isinstance(actuator, int) else mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_ACTUATOR,
                                                                              actuator)
        if act < 0 or act >= model.nu:
            raise KeyError(f"no actuator {actuator!r} in the model")
        inst = int(model.actuator_plugin[act])
        if inst < 0 or _STATE["slots"].get(int(model.plugin[inst]), JOINT_PASSIVE) == JOINT_PASSIVE:
            raise KeyError(f"actuator {actuator!r} is not a musclesim plugin muscle")
        self.actuator = act
        self.name = mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_ACTUATOR, act) or f"actuator {act}"
        kind, acts, entries = _instance(model._address, inst)
        k = acts.index(act)
        self.kind = kind
        self.muscle = entries[k].muscle
        self.params = self.muscle.params
        adr = int(model.plugin_stateadr[inst]) + _offsets_in_state(entries)[k]
        self.view = data.plugin_state[adr:adr + P.Q_S]
        self.state = data.plugin_state[adr + P.Q_S:adr + _block(entries[k])]

    def __getattr__(self, name: str) -> float:
        from .plugin_step import QUANTITIES
        if name in QUANTITIES:
            return float(self.view[QUANTITIES[name]])
        raise AttributeError(name)

    def __repr__(self) -> str:
        return f"MuscleView({self.name!r}, {self.kind}, force={self.force:.6g} N)"


def muscles(model, data) -> dict[str, MuscleView]:
    """Every musclesim plugin muscle of ``model``, by actuator name, as :class:`MuscleView` s of ``data``."""
    out = {}
    for act in range(model.nu):
        inst = int(model.actuator_plugin[act])
        if inst >= 0 and _STATE["slots"].get(int(model.plugin[inst]), JOINT_PASSIVE) != JOINT_PASSIVE:
            v = MuscleView(model, data, act)
            out[v.name] = v
    return out


def srs_onset(model, data) -> None:
    """Mark now as the stretch onset of every ``hill_srs`` plugin muscle of ``data`` (De Groote's
    formulation, ``srs_reference = onset``: the element's reference becomes the current CE length;
    :meth:`musclesim.muscles.Muscle.srs_onset`). Without a call the reference is the initial state's
    (``mj_resetData``). Other kinds, and the turnover formulation, are unchanged."""
    for v in muscles(model, data).values():
        v.muscle.srs_onset(v.state)


def check(model, data) -> None:
    """Raise :class:`MuscleError` if a plugin muscle of ``data`` stopped on a non-finite value (its force
    is then held at the last valid value). A slack muscle (``slack`` 1: an MTC no longer than the
    tendon's slack length, :mod:`.plugin_step`) is not an error."""
    for v in muscles(model, data).values():
        if v.error:
            what = "a non-finite value" if v.error == P.ERR_NONFINITE else f"error code {v.error:g}"
            raise MuscleError(f"muscle {v.name!r} ({v.kind}) stopped at t = {data.time:.6g} s on {what}; "
                              f"mj_resetData restarts it", muscle=v.name, time=float(data.time))
