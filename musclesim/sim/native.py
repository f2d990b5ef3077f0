"""The compiled half of the control callback: a registry of bound ``MjData`` and the dispatcher.

MuJoCo calls the process-wide control callback with raw ``(mjModel*, mjData*)`` pointers. The
registry ``REG`` is an ``int64[MAX_SLOTS, SLOT_WORDS]`` table; each row describes one bound
``MjData``: its address and the addresses of every array the dispatcher reads or writes (MuJoCo's
``ten_length``/``ten_velocity``/``ctrl``/``qpos``..., and the muscle set's parameter, state, output
and bookkeeping arrays, which the owning :class:`~musclesim.sim.binding.Simulation` keeps alive).

Once-per-step rule (the reason this works under every integrator): ``mjData.timer[mjTIMER_STEP]
.number`` counts *completed* ``mj_step`` calls (``mj_step2`` too) and is unchanged by ``mj_forward``,
by the RK4 stages and by rendering; ``mj_resetData`` sets it back to 0. The dispatcher keeps
``n_done``, the step count its muscle state belongs to:

* count == n_done + 1: a step has completed since the muscle state was last advanced; MuJoCo is now
  evaluating the new time t (first call of the next ``mj_step``, or an ``mj_forward``). Advance the
  muscles over dt with the MTC length and velocity at t, hold the new tensions.
* count == n_done: same step (``mj_forward``, RK4 stages 2-4): write the held tensions again.
* count < n_done: MuJoCo was reset; restore the muscle state captured at bind time.
* count > n_done + 1: steps happened without the callback (an error; flagged).

The muscle state for time t therefore exists once MuJoCo has evaluated time t; after a final
``mj_step`` it is completed by the next ``mj_forward`` (``Simulation.sync()`` does that).
"""

from __future__ import annotations

import ctypes
import math
import threading

import mujoco
import numpy as np
from llvmlite import binding as llvm_binding
from llvmlite import ir as llvm_ir
from numba import carray, cfunc, njit, types
from numba.extending import intrinsic

from musclesim.muscles import kernels as K
from musclesim.muscles.jitcache import maintain_beside

from . import cptr
from . import passive as P
from .cptr import addr as _addr, f64p as _f64p, i32p as _i32p, i64p as _i64p

# numba's on-disk cache of this module is keyed on this file only, not on the kernels it compiles
# in (nor on the row layout of .passive it reads, nor on the pointer intrinsics of .cptr): after an
# edit of any of them the cached dispatcher would keep running the old code.
# musclesim.muscles.jitcache keeps a digest of them beside this module's cache and drops its entries
# when it changes (before numba next compiles or loads anything: maintain_beside only records this
# module).
maintain_beside(__file__, extra=(P.__file__, cptr.__file__))

__all__ = ["REG", "REG_LOCK", "MAX_SLOTS", "SLOT_WORDS", "Slot", "free_slots", "dispatch", "build_cfunc",
           "model_timestep_offset", "data_time_offset"]

MAX_SLOTS = 256

# ---- slot layout (int64 words) ---------------------------------------------------------------
# Only this module reads or writes these words: the dispatcher below, and :class:`Slot` (which
# the Simulation and the rollouts go through).
(W_DATA, W_NMUS, W_KIND, W_PFLAT, W_POFF, W_SFLAT, W_SOFF, W_SLEN, W_TID, W_AID, W_LOFF, W_L, W_V,
 W_U, W_OUT, W_HELD, W_BOOK, W_TENLEN, W_TENVEL, W_NTEN, W_CTRL, W_NU, W_TIMER, W_S0,
 W_OUT0, W_HELD0, W_SCHED, W_SCHED_ROWS, W_SCHED_COLS, W_AUXAID, W_NAUX, W_REC, W_REC_ROWS, W_REC_W,
 W_TIME, W_QPOS, W_NQ, W_QVEL, W_NV, W_SITEX, W_SITEID, W_NSITE, W_JP, W_NJP) = range(44)
SLOT_WORDS = 48
assert W_DATA == 0  # Slot.bind/release write the other words as the slice W_DATA + 1:

# ---- bookkeeping words (int64) ---------------------------------------------------------------
(B_NDONE, B_ERR, B_ERRMUS, B_NADV, B_ERRSTEP, B_SCHED_START, B_REC_START, B_WANT_ROW0, B_REC_ON,
 B_SCHED_ON, B_NCALLS, B_NRESETS) = range(12)
BOOK_WORDS = 16
ERR_NONFINITE, ERR_MISSED = 1, 3

# passive joint torque rows ([T] eq. 2.45): layout, formula and derivative owned by .passive
JP_WIDTH = P.WIDTH
JP_SCALE = P.SCALE
_JP_ROW = P.ROW
_JP_ACT, _JP_REST, _JP_SHAPE, _JP_RANGE, _JP_NJ, _JP_ADR = P.ACT, P.REST, P.SHAPE, P.RANGE, P.N_JOINTS, P.ADR

REG = np.zeros((MAX_SLOTS, SLOT_WORDS), dtype=np.int64)

#: Serialises :meth:`Slot.bind` and :meth:`Slot.release` (taking and freeing rows). Thread safety of
#: the registry: the dispatcher only *reads* ``REG`` (it scans ``W_DATA`` for its ``MjData`` and
#: then works on that row's own arrays: every scratch value it uses -- MTC lengths, excitations,
#: outputs, bookkeeping -- lives in the slot, none is shared), so any number of threads may step
#: their own bound ``MjData`` at once, with no GIL (``mj_step`` releases it; the native callback
#: needs none). Rows are written while other threads scan: :meth:`Slot.bind` fills a row's other
#: words before its ``W_DATA`` word and :meth:`Slot.release` clears ``W_DATA`` first, so a scan
#: never matches a half-written row (aligned int64 stores are atomic on the supported platforms).
#: One ``MjData`` must be stepped by one thread at a time (as MuJoCo itself requires).
REG_LOCK = threading.Lock()


# ---- the one owner of a registry row ------------------------------------------------------------
class Slot:
    """One row of :data:`REG` and its bookkeeping words: the only writer of the slot layout.

    A :class:`~musclesim.sim.binding.Simulation` makes one (:meth:`__init__` allocates the
    bookkeeping words), :meth:`bind` s it to its ``MjData`` and arrays, and :meth:`release` s it;
    :func:`~musclesim.sim.rollout.rollout` points it at a schedule and a recording buffer for the
    length of one run (:meth:`set_schedule`, :meth:`set_recording`, :meth:`clear`). The arrays whose
    addresses a row holds must stay alive while it is bound: the owner keeps them (``keep``)."""

    def __init__(self) -> None:
        self.index = -1
        self.book = np.zeros(BOOK_WORDS, dtype=np.int64)
        # what an idle row points at: a 1 x 1 schedule and recording, no auxiliary actuator
        self._idle_sched = np.zeros((1, 1))
        self._idle_auxaid = np.zeros(1, dtype=np.int64)
        self._idle_rec = np.zeros((1, 1))
        self._keep: tuple = ()

    # ---- binding ---------------------------------------------------------------------------------
    def bind(self, model: mujoco.MjModel, data: mujoco.MjData, *, kind_ids: np.ndarray, p_flat: np.ndarray,
             p_off: np.ndarray, s_off: np.ndarray, tendon_ids: np.ndarray, actuator_ids: np.ndarray,
             offsets: np.ndarray, site_ids: np.ndarray, joint_passive: np.ndarray, state: np.ndarray,
             state0: np.ndarray, out: np.ndarray, out0: np.ndarray, held: np.ndarray, held0: np.ndarray,
             l: np.ndarray, v: np.ndarray, u: np.ndarray) -> int:
        """Take a free row for ``data`` and fill it; returns the row index. The muscle-set arrays
        (``kind_ids`` ... ``joint_passive``) and the state arrays (``state`` ... ``u``) are the ones
        the dispatcher reads and writes in place."""
        nm = int(l.size)
        row = np.zeros(SLOT_WORDS, dtype=np.int64)
        row[W_NMUS] = nm
        row[W_KIND] = kind_ids.ctypes.data
        row[W_PFLAT] = p_flat.ctypes.data
        row[W_POFF] = p_off.ctypes.data
        row[W_SFLAT] = state.ctypes.data
        row[W_SOFF] = s_off.ctypes.data
        row[W_SLEN] = state.size
        row[W_TID] = tendon_ids.ctypes.data
        row[W_AID] = actuator_ids.ctypes.data
        row[W_LOFF] = offsets.ctypes.data
        row[W_L] = l.ctypes.data
        row[W_V] = v.ctypes.data
        row[W_U] = u.ctypes.data
        row[W_OUT] = out.ctypes.data
        row[W_HELD] = held.ctypes.data
        row[W_BOOK] = self.book.ctypes.data
        row[W_TENLEN] = data.ten_length.ctypes.data
        row[W_TENVEL] = data.ten_velocity.ctypes.data
        row[W_NTEN] = model.ntendon
        row[W_CTRL] = data.ctrl.ctypes.data
        row[W_NU] = model.nu
        row[W_TIMER] = data.timer.number.ctypes.data + 0  # element mjTIMER_STEP = 0
        assert int(mujoco.mjtTimer.mjTIMER_STEP) == 0
        row[W_S0] = state0.ctypes.data
        row[W_OUT0] = out0.ctypes.data
        row[W_HELD0] = held0.ctypes.data
        row[W_TIME] = data._address + data_time_offset()
        row[W_QPOS] = data.qpos.ctypes.data
        row[W_NQ] = model.nq
        row[W_QVEL] = data.qvel.ctypes.data
        row[W_NV] = model.nv
        row[W_SITEX] = data.site_xpos.ctypes.data
        row[W_SITEID] = site_ids.ctypes.data
        row[W_NSITE] = site_ids.size
        jp = np.zeros((joint_passive.shape[0], _JP_ROW))
        jp[:, :JP_WIDTH] = joint_passive
        for j in range(jp.shape[0]):
            jp[j, JP_SCALE] = P.scale(jp[j, P.T_MAX], jp[j, P.SHAPE])
        self._jp = jp
        row[W_JP] = jp.ctypes.data
        row[W_NJP] = jp.shape[0]
        self._idle(row)
        with REG_LOCK:
            free = np.flatnonzero(REG[:, W_DATA] == 0)
            if free.size == 0:
                raise RuntimeError(f"more than {MAX_SLOTS} live musclesim simulations; close() some")
            index = int(free[0])
            REG[index, W_DATA + 1:] = row[W_DATA + 1:]
            REG[index, W_DATA] = data._address  # last: the dispatcher matches rows on this word
            self.index = index
            _CONSTS[1] = _scan_rows()  # after the row: a scan that reaches it finds it complete
        return self.index

    def release(self) -> None:
        """Free the row (the dispatcher no longer finds this ``MjData``)."""
        with REG_LOCK:
            if self.index >= 0:
                REG[self.index, W_DATA] = 0  # first: no scan matches the row from here on
                REG[self.index, W_DATA + 1:] = 0
                self.index = -1
                _CONSTS[1] = _scan_rows()

    # ---- one rollout: schedule and recording -----------------------------------------------------
    def set_schedule(self, table: np.ndarray, auxaid: np.ndarray, n_aux: int) -> None:
        """Drive the muscles (columns ``0 .. n_muscles - 1``) and ``n_aux`` other actuators (ids
        ``auxaid``, the next columns) from ``table`` (float64, C order), row k = step k from now."""
        row = REG[self.index]
        row[W_SCHED] = table.ctypes.data
        row[W_SCHED_ROWS] = table.shape[0]
        row[W_SCHED_COLS] = table.shape[1]
        row[W_AUXAID] = auxaid.ctypes.data
        row[W_NAUX] = n_aux
        self.book[B_SCHED_START] = self.book[B_NDONE]
        self.book[B_SCHED_ON] = 1

    def set_recording(self, rec: np.ndarray, rows: int) -> None:
        """Write sample k (from now) into row k of ``rec`` (float64, C order) for ``k < rows``
        (``rows = 0``: record nothing); sample 0 is taken at the next callback of this step."""
        row = REG[self.index]
        row[W_REC] = rec.ctypes.data
        row[W_REC_ROWS] = rows
        row[W_REC_W] = rec.shape[1]
        self.book[B_REC_START] = self.book[B_NDONE]
        self.book[B_REC_ON] = 1 if rows else 0
        self.book[B_WANT_ROW0] = 1

    def clear(self) -> None:
        """No schedule, no recording: the row points at its idle arrays again."""
        self._idle(REG[self.index])

    def _idle(self, row: np.ndarray) -> None:
        row[W_SCHED] = self._idle_sched.ctypes.data
        row[W_SCHED_ROWS] = 1
        row[W_SCHED_COLS] = 1
        row[W_AUXAID] = self._idle_auxaid.ctypes.data
        row[W_NAUX] = 0
        row[W_REC] = self._idle_rec.ctypes.data
        row[W_REC_ROWS] = 0
        row[W_REC_W] = 1
        self.book[B_SCHED_ON] = 0
        self.book[B_REC_ON] = 0
        self.book[B_WANT_ROW0] = 0

    # ---- bookkeeping ---------------------------------------------------------------------------
    def restart(self, n_done: int, *, error: int = 0) -> None:
        """Clear the bookkeeping (calls, advances, errors) and say the muscle state belongs to step
        ``n_done``, with ``error`` (0: none) -- after an equilibrium or a restored checkpoint."""
        self.book[:] = 0
        self.book[B_NDONE] = n_done
        self.book[B_ERR] = error

    def restore(self, n_done: int, error: int) -> None:
        """A checkpoint was restored: its error flag, and the step its muscle state belongs to."""
        self.book[B_ERR] = error
        self.book[B_NDONE] = n_done

    @property
    def n_done(self) -> int:
        """The step count the muscle state belongs to."""
        return int(self.book[B_NDONE])

    @property
    def advances(self) -> int:
        """How many times the muscle state was advanced."""
        return int(self.book[B_NADV])

    @property
    def calls(self) -> int:
        """How many times the callback ran for this data."""
        return int(self.book[B_NCALLS])

    @property
    def failed(self) -> bool:
        """Whether an error is flagged (cheaper than :attr:`error`, for a per-step check)."""
        return self.book[B_ERR] != 0

    @property
    def error(self) -> tuple[int, int, int]:
        """``(code, step, muscle index)``: code 0 none, ``ERR_NONFINITE`` or ``ERR_MISSED``."""
        return int(self.book[B_ERR]), int(self.book[B_ERRSTEP]), int(self.book[B_ERRMUS])


# ---- raw pointers ----------------------------------------------------------------------------
def free_slots() -> int:
    """How many more simulations can be live at once (of :data:`MAX_SLOTS`)."""
    with REG_LOCK:
        return int(np.count_nonzero(REG[:, W_DATA] == 0))


@njit(cache=True)
def _f(addr, n):
    return carray(_f64p(addr), (n,))


@njit(cache=True)
def _i(addr, n):
    return carray(_i64p(addr), (n,))


@njit(cache=True)
def _record(slot, row, l, v, out, nm):
    rows = slot[W_REC_ROWS]
    if row < 0 or row >= rows:
        return
    w = slot[W_REC_W]
    rec = carray(_f64p(slot[W_REC]), (rows, w))
    k = 0
    rec[row, k] = carray(_f64p(slot[W_TIME]), (1,))[0]
    k += 1
    nq = slot[W_NQ]
    qpos = _f(slot[W_QPOS], nq)
    for j in range(nq):
        rec[row, k] = qpos[j]
        k += 1
    nv = slot[W_NV]
    qvel = _f(slot[W_QVEL], nv)
    for j in range(nv):
        rec[row, k] = qvel[j]
        k += 1
    ns = slot[W_NSITE]
    if ns > 0:
        sid = _i(slot[W_SITEID], ns)
        for j in range(ns):
            sx = _f(slot[W_SITEX] + 24 * sid[j], 3)
            rec[row, k] = sx[0]
            rec[row, k + 1] = sx[1]
            rec[row, k + 2] = sx[2]
            k += 3
    for i in range(nm):
        rec[row, k] = l[i]
        k += 1
    for i in range(nm):
        rec[row, k] = v[i]
        k += 1
    for i in range(nm):
        for c in range(K.N_OUT):
            rec[row, k] = out[i, c]
            k += 1


@njit(cache=True)
def _advance(slot, m_addr, ts_off, book, n, nm, held):
    """The calls that change the muscle state (a new step, a reset) or record its first sample."""
    dt = carray(_f64p(m_addr + ts_off), (1,))[0]
    out = carray(_f64p(slot[W_OUT]), (nm, K.N_OUT))
    l = _f(slot[W_L], nm)
    v = _f(slot[W_V], nm)
    tid = _i(slot[W_TID], nm)
    loff = _f(slot[W_LOFF], nm)
    ntn = slot[W_NTEN]
    tl = _f(slot[W_TENLEN], ntn)
    tv = _f(slot[W_TENVEL], ntn)
    kinds = _i(slot[W_KIND], nm)
    poff = _i(slot[W_POFF], nm + 1)
    soff = _i(slot[W_SOFF], nm + 1)
    pflat = _f(slot[W_PFLAT], poff[nm])
    slen = slot[W_SLEN]
    sflat = _f(slot[W_SFLAT], slen)

    if n < book[B_NDONE]:
        # MuJoCo was reset (mj_resetData zeroes the step counter): back to the bound initial state
        s0 = _f(slot[W_S0], slen)
        out0 = _f(slot[W_OUT0], nm * K.N_OUT)
        held0 = _f(slot[W_HELD0], nm)
        for j in range(slen):
            sflat[j] = s0[j]
        for i in range(nm):
            held[i] = held0[i]
            for c in range(K.N_OUT):
                out[i, c] = out0[i * K.N_OUT + c]
        book[B_NDONE] = n
        book[B_ERR] = 0
        book[B_NRESETS] += 1
    elif n > book[B_NDONE]:
        if n == book[B_NDONE] + 1 and book[B_ERR] == 0:
            for i in range(nm):
                l[i] = loff[i] + tl[tid[i]]
                v[i] = tv[tid[i]]
            u = _f(slot[W_U], nm)
            if book[B_SCHED_ON] != 0:
                rows = slot[W_SCHED_ROWS]
                sched = carray(_f64p(slot[W_SCHED]), (rows, slot[W_SCHED_COLS]))
                r = n - 1 - book[B_SCHED_START]
                if r < 0:
                    r = 0
                if r > rows - 1:
                    r = rows - 1
                for i in range(nm):
                    u[i] = sched[r, i]
            # u is excitation, as a run-time bool (kernels: "one compile per kernel")
            K.step_set(kinds, pflat, poff, sflat, soff, l, v, u, np.bool_(False), dt, out)
            bad = -1
            for i in range(nm):
                for c in range(K.N_OUT):
                    if not math.isfinite(out[i, c]):
                        bad = i
                        break
                if bad >= 0:
                    break
            if bad >= 0:
                book[B_ERR] = ERR_NONFINITE
                book[B_ERRMUS] = bad
                book[B_ERRSTEP] = n
            else:
                for i in range(nm):
                    held[i] = out[i, K.OUT_FORCE]
                if book[B_REC_ON] != 0:
                    _record(slot, n - book[B_REC_START], l, v, out, nm)
            book[B_NADV] += 1
        elif book[B_ERR] == 0:
            book[B_ERR] = ERR_MISSED
            book[B_ERRSTEP] = n
        book[B_NDONE] = n
    elif book[B_WANT_ROW0] != 0:
        # first sample of a recording: outputs of the current state at the current lengths
        for i in range(nm):
            l[i] = loff[i] + tl[tid[i]]
            v[i] = tv[tid[i]]
        K.evaluate_set(kinds, pflat, poff, sflat, soff, l, out)
        book[B_WANT_ROW0] = 0
        if book[B_REC_ON] != 0:
            _record(slot, n - book[B_REC_START], l, v, out, nm)



@njit(cache=True)
def _handle(slot, m_addr, ts_off):
    book = _i(slot[W_BOOK], BOOK_WORDS)
    book[B_NCALLS] += 1
    n = np.int64(carray(_i32p(slot[W_TIMER]), (1,))[0])
    nm = slot[W_NMUS]
    held = _f(slot[W_HELD], nm)
    if n != book[B_NDONE] or book[B_WANT_ROW0] != 0:
        _advance(slot, m_addr, ts_off, book, n, nm, held)
    # every call (RK4 stages 2-4 and mj_forward come here directly): the held tensions, the
    # scheduled controls of other actuators and the passive joint torques
    aid = _i(slot[W_AID], nm)
    ctrl = _f(slot[W_CTRL], slot[W_NU])
    for i in range(nm):
        ctrl[aid[i]] = held[i]
    # scheduled controls of other actuators (e.g. a servo reference), row = current step
    naux = slot[W_NAUX]
    if naux > 0 and book[B_SCHED_ON] != 0:
        rows = slot[W_SCHED_ROWS]
        sched = carray(_f64p(slot[W_SCHED]), (rows, slot[W_SCHED_COLS]))
        auxaid = _i(slot[W_AUXAID], naux)
        r = n - book[B_SCHED_START]
        if r < 0:
            r = 0
        if r > rows - 1:
            r = rows - 1
        for j in range(naux):
            ctrl[auxaid[j]] = sched[r, nm + j]
    # passive joint torques (thesis eq. 2.45, passive.torque inline), a function of the current pose: every call
    njp = slot[W_NJP]
    if njp > 0:
        jp = carray(_f64p(slot[W_JP]), (njp, _JP_ROW))
        qpos = _f(slot[W_QPOS], slot[W_NQ])
        for j in range(njp):
            ang = 0.0
            for k in range(int(jp[j, _JP_NJ])):
                ang += qpos[int(jp[j, _JP_ADR + k])]
            dev = ang - jp[j, _JP_REST]
            mag = jp[j, JP_SCALE] * (math.exp(jp[j, _JP_SHAPE] / jp[j, _JP_RANGE] * abs(dev)) - 1.0)
            ctrl[int(jp[j, _JP_ACT])] = -mag if dev > 0 else mag


@njit(cache=True)
def dispatch(m_addr, d_addr, reg_addr, nrows, ts_off):
    """Handle one callback call; returns the slot used, or -1 if ``d_addr`` is not bound."""
    reg = carray(_i64p(reg_addr), (nrows, SLOT_WORDS))
    for r in range(nrows):
        if reg[r, W_DATA] == d_addr:
            _handle(reg[r], m_addr, ts_off)
            return r
    return -1


#: the three numbers the compiled callback needs (registry address, rows to scan, ``opt.timestep``
#: offset), reached through an external symbol so that the callback itself has no per-process
#: constant. The rows to scan are the bound rows' extent (:func:`_scan_rows`), kept by
#: :meth:`Slot.bind` / :meth:`Slot.release` under :data:`REG_LOCK`: an unbound ``MjData`` (MuJoCo's
#: own actuators stepped while musclesim's callback is installed) costs a scan of the live rows, not
#: of all :data:`MAX_SLOTS` (measured: 1.08x the built-in arm's step with the full scan).
_CONSTS = np.zeros(3, dtype=np.int64)


def _scan_rows() -> int:
    """1 + the highest bound row of :data:`REG` (0: none); callers hold :data:`REG_LOCK`."""
    live = np.flatnonzero(REG[:, W_DATA])
    return int(live[-1]) + 1 if live.size else 0


_CONSTS_SYMBOL = "musclesim_native_consts"


@intrinsic
def _consts_ptr(typingctx):
    """Pointer to :data:`_CONSTS`, as an external global resolved when the code is loaded."""
    sig = types.CPointer(types.int64)()

    def codegen(context, builder, signature, args):
        mod = builder.module
        try:
            gv = mod.get_global(_CONSTS_SYMBOL)
        except KeyError:
            gv = llvm_ir.GlobalVariable(mod, llvm_ir.ArrayType(llvm_ir.IntType(64), 3), name=_CONSTS_SYMBOL)
            gv.linkage = "external"
        return builder.bitcast(gv, context.get_value_type(types.CPointer(types.int64)))
    return sig, codegen


def _control(m, d):
    c = carray(_consts_ptr(), (3,))
    dispatch(_addr(m), _addr(d), c[0], c[1], c[2])


_CFUNC: list = []


def build_cfunc(reg_addr: int, nrows: int, ts_off: int):
    """The native ``void(const mjModel*, mjData*)`` callback for this process's registry.

    The callback reads the registry address, row count and timestep offset from :data:`_CONSTS`
    through an external symbol (registered here with LLVM before the code is compiled or loaded),
    so its machine code is the same in every process and comes from numba's disk cache: a new
    process loads it instead of compiling and linking the dispatcher again (~6 s under load).
    ``nrows`` bounds the rows it scans; bind and release keep the bound at the live rows."""
    with REG_LOCK:
        _CONSTS[:] = (reg_addr, min(nrows, _scan_rows()), ts_off)
    if not _CFUNC:
        llvm_binding.add_symbol(_CONSTS_SYMBOL, _CONSTS.ctypes.data)
        _CFUNC.append(cfunc(types.void(types.voidptr, types.voidptr), cache=True)(_control))
    return _CFUNC[0]


# ---- struct offsets, found by probing (the Python bindings expose no address for scalars) -------
def _find_double(base: int, span: int, field_setter, values=(1234.5678125, -8765.4321875)) -> int:
    hits = None
    for val in values:
        field_setter(val)
        buf = np.frombuffer(ctypes.string_at(base, span), dtype=np.float64)
        found = set(np.flatnonzero(buf == val).tolist())
        hits = found if hits is None else hits & found
    if not hits or len(hits) != 1:
        raise RuntimeError("could not locate a MuJoCo struct field; musclesim.sim does not support this "
                           f"mujoco version ({mujoco.__version__})")
    return hits.pop() * 8


_OFFSETS: dict[str, int] = {}


def model_timestep_offset() -> int:
    """Byte offset of ``mjModel.opt.timestep`` from the ``mjModel*`` address."""
    if "ts" not in _OFFSETS:
        m = mujoco.MjModel.from_xml_string("<mujoco/>")
        old = m.opt.timestep

        def setter(v):
            m.opt.timestep = v
        off = _find_double(m._address, 4096, setter)
        m.opt.timestep = old
        _OFFSETS["ts"] = off
    return _OFFSETS["ts"]


def data_time_offset() -> int:
    """Byte offset of ``mjData.time`` from the ``mjData*`` address."""
    if "time" not in _OFFSETS:
        m = mujoco.MjModel.from_xml_string("<mujoco/>")
        d = mujoco.MjData(m)

        def setter(v):
            d.time = v
        # mjData.time follows the (large) inline timer/solver statistics arrays
        start = d.timer.number.ctypes.data
        _OFFSETS["time"] = start - d._address + _find_double(start, 16384, setter)
    return _OFFSETS["time"]
