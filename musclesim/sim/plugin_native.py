"""The compiled callbacks that MuJoCo calls for musclesim's engine plugins (one set, every kind).

Per plugin instance (= one actuator) MuJoCo keeps two things for us:

* ``plugin_data[instance]``: a buffer allocated with ``malloc`` (:func:`_init` asks Python to fill
  it once per ``mjData``; ``copy`` duplicates it, ``destroy`` frees it). It holds what depends only
  on the model, for each muscle the instance drives: the kind's code, the actuator id, the sizes,
  the sub-step setting and the packed parameters (:func:`musclesim.muscles.pack`). Layout: ``I_N``
  header words (``I_*``), a table of record offsets, then per muscle a record of ``R_N`` int64
  words (``R_*``), ``F_N`` float64 (``F_*``) and the packed parameters.
  Then the table caches (``R_TAB``): tables that depend only on the parameters and the step length
  (Huxley's power tables), one copy per rate set and step length instead of one per muscle.
* ``plugin_state[stateadr : stateadr + nstate]``: everything that changes, per muscle a block of
  ``Q_S`` values (``Q_*``) and the muscle's own state vector (less its derived tables), so
  ``mj_getState``/``mj_setState``, ``mj_copyData``, rollouts and batches carry the muscles exactly.

One instance per muscle is the natural MJCF; one shared instance for many muscles costs less
(MuJoCo's plugin machinery is paid per instance: measured on the 6-muscle arm, 6 instances that
do nothing add ~6 % to a step, one shared instance ~1 %).

The callbacks here are small and independent of the muscle kernels, so registering the plugins
(``import musclesim``) loads no kernel; ``compute`` and ``advance`` jump to the kernels' entry
points in :mod:`.plugin_step`, whose addresses :mod:`.plugin` writes into ``CONSTS`` when the
first musclesim plugin instance is initialised. Error paths: a Python callback (``py_nstate``,
``py_init``) that returns -1 has written a message; the callback then calls ``mju_error`` with it,
so the model's compilation (or ``MjData``) fails with that one line.
"""

from __future__ import annotations

from numba import carray, cfunc, types

from musclesim.muscles.jitcache import in_memory

from .cptr import (addr, c_free, c_malloc, c_memcpy, call_i32_pi, call_i32_pii, call_i32_ppi, call_v_p, call_v_ppi,
                   call_v_ppii, external_consts, f64p, i64p)

__all__ = ["CONSTS", "C_NAMES", "N_CONSTS", "I_N", "R_N", "F_N", "Q_S", "N_Q", "SB_SLOTS", "callbacks"]

# ---- the process's constants (struct offsets, Python entry points), set before loading ------------
# the struct offsets come first (up to C_PYNSTATE: plugin.register fills them from plugin_abi.offsets)
C_NAMES = ("mjData.plugin_data", "mjData.plugin_state", "mjModel.plugin_stateadr", "mjModel.opt.timestep",
           "mjData.ctrl", "mjData.actuator_length", "mjData.actuator_velocity", "mjData.actuator_force",
           "mjData.qpos", "mjData.qfrc_passive", "mjData.sensordata", "py_nstate", "py_init", "mju_error", "message",
           "compute", "advance", "py_nsensordata")
(C_PDATA, C_PSTATE, C_STATEADR, C_TS, C_CTRL, C_ALEN, C_AVEL, C_AFORCE, C_QPOS, C_QFRCP, C_SENSORDATA, C_PYNSTATE,
 C_PYINIT, C_ERROR, C_MSG, C_COMPUTE, C_ADVANCE, C_PYNSENS) = range(len(C_NAMES))
N_CONSTS = 24  # room for a few more
CONSTS, consts_ptr = external_consts("musclesim_plugin_consts", N_CONSTS)

# ---- plugin_data buffer of an instance: header, record table, one record per muscle -------------------
# An instance drives one actuator (an <actuator><plugin> with its own <config>) or several (a shared
# <instance>: each config value one number for all or one per actuator, in actuator order).
# I_SENS: the word offset of a sensor block (a ``musclesim.sensor`` instance, which drives no muscle:
# I_NM = 0), 0 for a muscle or passive-torque instance
(I_NM, I_BYTES, I_NSTATE, I_SENS) = range(4)
I_N = 4            # header words; then I_NM words: the word offset of each muscle's record
# a record: R_N int64 words, F_N float64, then the packed parameters
# R_INTEG: the muscle step, INTEG_OWN (the kind's own, as the callback path takes) or INTEG_TRBDF2
# R_TAB: for a kind with derived tables (Huxley's power tables, ``Muscle.table_size``), the word offset
# from the record to its rate set's table cache in this buffer, 0 for none. A cache: one word counting
# the slots replaced (round robin), then TAB_SLOTS slots of [dt the tables were built for, tables]
# (the muscles of a rate set taking different sub-steps under ``auto`` use a slot each)
(R_KIND, R_ACT, R_NP, R_NSTATE, R_SOFF, R_SUB, R_INTEG, R_TAB) = range(8)
R_N = 8
TAB_SLOTS = 4
INTEG_OWN, INTEG_TRBDF2 = 0, 1
(F_LOFF, F_A0, F_MAXDT, F_MINL) = range(4)
F_N = 4
#: R_KIND of a passive joint torque record (``musclesim.joint_passive``, thesis eq. 2.45): its floats
#: (in place of F_*) are rest, scale = t_max / (exp(shape) - 1), shape, range, the number of joints
#: summed into the angle and their qpos addresses (up to 4), and it has no plugin_state block
KIND_JOINT_PASSIVE = -1
(J_REST, J_SCALE, J_SHAPE, J_RANGE, J_NJ, J_QADR) = range(6)
J_N = J_QADR + 4

# ---- the sensor block of a ``musclesim.sensor`` instance (int64 words, at I_SENS) -------------------
# the number of values, their first index in sensordata, the muscle's actuator and plugin instance, the
# offset of the muscle's plugin_state block in that instance's state (-1 until the first evaluation finds
# it in the instance's records), then one plugin_state slot (Q_*) per value
(SB_N, SB_ADR, SB_ACT, SB_INST, SB_SOFF) = range(5)
SB_SLOTS = 5

# ---- plugin_state block of one muscle (at stateadr + R_SOFF) ---------------------------------------
# Q_SLACK: 1 while the MTC is no longer than the tendon's slack length (plugin_step, "slack")
(Q_INIT, Q_PEND, Q_ERR, Q_HELD, Q_L, Q_V, Q_U, Q_NSUB, Q_SLACK) = range(9)
Q_OUT = 9
N_Q = 8  # output slots reserved (musclesim.muscles.N_OUT of them used; checked by plugin_step)
Q_S = Q_OUT + N_Q
ERR_NONFINITE = 1.0


def _nstate(m, instance):
    c = carray(consts_ptr(), (N_CONSTS,))
    n = call_i32_pi(c[C_PYNSTATE], addr(m), instance)
    if n < 0:
        call_v_p(c[C_ERROR], c[C_MSG])  # raises MuJoCo's error: the compile fails with our message
    return n


def _nsensordata(m, instance, sensor_id):
    c = carray(consts_ptr(), (N_CONSTS,))
    n = call_i32_pii(c[C_PYNSENS], addr(m), instance, sensor_id)
    if n < 0:
        call_v_p(c[C_ERROR], c[C_MSG])
    return n


def _init(m, d, instance):
    c = carray(consts_ptr(), (N_CONSTS,))
    r = call_i32_ppi(c[C_PYINIT], addr(m), addr(d), instance)
    if r < 0:
        call_v_p(c[C_ERROR], c[C_MSG])
    return r


def _destroy(d, instance):
    c = carray(consts_ptr(), (N_CONSTS,))
    pdata = carray(i64p(carray(i64p(addr(d) + c[C_PDATA]), (1,))[0]), (instance + 1,))
    if pdata[instance] != 0:
        c_free(pdata[instance])
        pdata[instance] = 0


def _copy(dst, m, src, instance):
    c = carray(consts_ptr(), (N_CONSTS,))
    ps = carray(i64p(carray(i64p(addr(src) + c[C_PDATA]), (1,))[0]), (instance + 1,))[instance]
    pd_arr = carray(i64p(carray(i64p(addr(dst) + c[C_PDATA]), (1,))[0]), (instance + 1,))
    if ps == 0:
        return
    nbytes = i64p(ps)[I_BYTES]
    if pd_arr[instance] == 0 or pd_arr[instance] == ps:
        pd_arr[instance] = c_malloc(nbytes)
    c_memcpy(pd_arr[instance], ps, nbytes)


def _reset(m, plugin_state, plugin_data, instance):
    buf = addr(plugin_data)
    if buf == 0:
        return
    n = i64p(buf)[I_NSTATE]
    q = f64p(addr(plugin_state))
    for j in range(n):
        q[j] = 0.0


def _compute(m, d, instance, capability_bit):
    c = consts_ptr()
    if c[C_COMPUTE] != 0:  # 0 until an instance was initialised (MuJoCo's compile-time lengthrange
        call_v_ppii(c[C_COMPUTE], addr(m), addr(d), instance, capability_bit)  # steps an MjData without init)


def _advance(m, d, instance):
    c = consts_ptr()
    if c[C_ADVANCE] != 0:
        call_v_ppi(c[C_ADVANCE], addr(m), addr(d), instance)


_SIGS = {"nstate": (types.int32(types.voidptr, types.int32), _nstate),
         "nsensordata": (types.int32(types.voidptr, types.int32, types.int32), _nsensordata),
         "init": (types.int32(types.voidptr, types.voidptr, types.int32), _init),
         "destroy": (types.void(types.voidptr, types.int32), _destroy),
         "copy": (types.void(types.voidptr, types.voidptr, types.voidptr, types.int32), _copy),
         "reset": (types.void(types.voidptr, types.voidptr, types.voidptr, types.int32), _reset),
         "compute": (types.void(types.voidptr, types.voidptr, types.int32, types.int32), _compute),
         "advance": (types.void(types.voidptr, types.voidptr, types.int32), _advance)}
_BUILT: dict = {}


def callbacks() -> dict[str, int]:
    """The callbacks' machine-code addresses; ``CONSTS`` must be filled first. Compiled once per
    process in memory (~0.4 s, at ``import musclesim``, which registers the plugins): a disk cache
    would write files at import."""
    if not _BUILT:
        with in_memory():
            for name, (sig, fn) in _SIGS.items():
                _BUILT[name] = cfunc(sig, cache=False)(fn)
    return {name: f.address for name, f in _BUILT.items()}

