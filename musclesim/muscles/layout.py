"""The packed layouts every kernel works on (the fast path of :mod:`musclesim.muscles`).

Every kernel works on two flat float64 arrays: ``p`` (packed parameters, written by
:func:`musclesim.muscles.model.pack`) and ``s`` (the state, advanced in place). Outputs go into
``out`` (length :data:`N_OUT`).

State layout (all models)::

    s[0] activation a (-)      s[1] l_ce (m)      s[2] v_ce (m/s, last step, + = lengthening)

Huxley adds::

    s[3] x0: position of bin 0's centre (m)       s[4] lo, s[5] hi: active bin index range
    s[6] X = sum x n dx   s[7] N0 = sum n dx   s[8] I_f = sum x f dx   s[9] I_H = -sum x (f+g) n dx
    s[10] dt of the cached power tables (unused where they are kept apart: the engine plugin)
    s[11 + 4j : 15 + 4j] for breakpoint j (x = 0, x = h): index of the cell that the breakpoint
          splits (-1: none), width of its left part (m), mean n of its left and right parts
    s[19:27] scratch
    s[27:39] caches of values that depend only on dt or on l_ce (each with the value it was made
          for: an exact match reuses it, so a cache never changes a result): s[27] dt, s[28:30]
          exp(-dt/t_act), exp(-dt/t_deact); s[30] dt, s[31] exp(-dt g2) (the transport's step);
          s[32] l_ce (NaN: none), s[33:36] F_L, dF_L/dl, dF_PE/dl there (the predictor's);
          s[36:39] the decays over dt/2 at the breakpoints, for dt s[30]: exp(-dt g2 / 2),
          exp(-dt (f1 + g1) / 2), exp(-dt g1 / 2) (x < 0; x = h from below; x = h from above)
    s[39:39+N] n (mean bound fraction in each bin); s[39+N:39+3N] power tables (cache; derived
          from the parameters and dt alone, ``Muscle.table_size``: the engine plugin keeps one copy
          per rate set in ``plugin_data`` and its ``plugin_state`` block ends at s[39+N])

hill_srs adds ``s[3]``: the state of its short-range stiffness element (in units of l_ce_opt, :mod:`.srs`).

The Huxley transport (the grid moving with the cross-bridges) is described in
:mod:`.huxley_transport`.
"""

from __future__ import annotations

# ---- output slots ----------------------------------------------------------------------------
OUT_FORCE, OUT_F_CE, OUT_F_PE, OUT_F_SE, OUT_L_CE, OUT_V_CE, OUT_ACT, OUT_STIFF = range(8)
N_OUT = 8
#: the one set of output names: per slot (in slot order) its name -- the attribute of
#: ``SimResult`` and of ``sim.Recording``, the key of ``Simulation.output`` -- and its series column
OUTPUTS = (("force", "force_N"), ("f_ce", "f_ce_N"), ("f_pe", "f_pe_N"), ("f_se", "f_se_N"), ("l_ce", "l_ce_m"),
           ("v_ce", "v_ce_m_per_s"), ("activation", "activation"), ("stiffness", "stiffness_N_per_m"))
OUTPUT_NAMES = tuple(name for name, _ in OUTPUTS)

# ---- packed parameter slots (shared) ----------------------------------------------------------
P_FMAX, P_LOPT, P_FLW, P_USE_FL, P_RIGID, P_LT, P_SE_EXP, P_SE_SLACK = range(8)
P_SE_SH, P_SE_XM, P_SE_FTOE, P_SE_EPS_TOE, P_SE_KLIN, P_USE_PE, P_PE_SLACK, P_PE_SH = range(8, 16)
P_PE_XM, P_TACT, P_TDEACT = range(16, 19)
# exp(shape) - 1 of the series and the parallel element: constants of the muscle, written by the
# packer (math.exp: the libm exp the kernels call) so that no kernel computes them per step
P_SE_DEN, P_PE_DEN = 19, 20
N_SHARED = 21
# Huxley
P_F1, P_G1, P_G2, P_G3, P_H, P_LAM, P_NB, P_DX, P_C2, P_C = range(N_SHARED, N_SHARED + 10)
N_P_HUXLEY = N_SHARED + 10
#: the packed slots the Huxley power tables depend on besides the step length
#: (``huxley_transport._huxley_tables``): muscles equal in these may share the tables (the engine plugin)
P_TABLES = (P_NB, P_DX, P_H, P_F1, P_G1, P_G3)
# Hill
P_USE_FV, P_VVM, P_VER, P_VML, P_VSH, P_VSHL, P_AMIN = range(N_SHARED, N_SHARED + 7)
N_P_HILL = N_SHARED + 7
# hill_srs (:mod:`.srs`): the Hill slots, then the short-range stiffness element
# (P_SRS_ONSET: 1 = De Groote's reference fixed at the stretch onset, 0 = this project's turnover variant)
P_SRS_GAMMA, P_SRS_RANGE, P_SRS_TAU, P_SRS_ONSET = range(N_P_HILL, N_P_HILL + 4)
N_P_HILL_SRS = N_P_HILL + 4

S_ACT, S_LCE, S_VCE = 0, 1, 2
N_S_HILL = 3  # the Hill state: a, l_ce, v_ce (the first three slots of every kind's state)
S_X0, S_LO, S_HI, S_X, S_N0, S_IF, S_IH = 3, 4, 5, 6, 7, 8, 9
S_DT = 10
# per breakpoint j (0: x = 0, 1: x = h): the cell holding a split, the split's material offset
# from the cell's left edge (m), and the mean n left and right of the split
S_SPLIT = 11
S_OLD = 19   # scratch: copy of the 8 split slots at the start of a step
S_ADT, S_EACT, S_EDEACT = 27, 28, 29  # activation decays over dt S_ADT
S_GDT, S_EG2 = 30, 31                 # exp(-dt g2) over the transport step S_GDT
S_PL, S_PFL, S_PDFL, S_PKPE = 32, 33, 34, 35  # F_L, dF_L/dl, dF_PE/dl at l_ce = S_PL
S_EG2H, S_E1H, S_E2H = 36, 37, 38     # decays over S_GDT / 2 at the breakpoints (the split cells')
S_N = 39

# huxley_thesis (:mod:`.huxley_thesis`): a, l_ce, v_ce, index of the smallest position, the trapezoid
# integrals X, N, I_f, I_H, then n_bins positions and n_bins bound fractions
T_ACT, T_LCE, T_VCE, T_HEAD, T_X_INT, T_N_INT, T_IF, T_IH = range(8)
T_X = 8

# hill_srs: the Hill state, then the state of its short-range stiffness element (-, in l_ce_opt): the
# strain x (turnover variant) or the CE stretch since the onset, unclipped (onset variant; :mod:`.srs`)
S_SRS_X = 3

# kernel dispatch codes (one branch each in kernels.init_any / step_any / evaluate_any); the
# kinds that use each, their state sizes and packers: musclesim.muscles.kinds
KIND_HUXLEY = 0
KIND_HILL = 1
KIND_HUXLEY_THESIS = 2
KIND_HILL_SRS = 4

# huxley_dm (:mod:`.huxley_dm`): the huxley parameter slots (grid slots unused), then the isometric
# moments of the distribution-moment model; state a, l_ce, v_ce, Q0, Q1, Q2
P_DM_Q0, P_DM_Q1, P_DM_Q2 = range(N_P_HUXLEY, N_P_HUXLEY + 3)
N_P_DM = N_P_HUXLEY + 3
D_ACT, D_LCE, D_VCE, D_Q0, D_Q1, D_Q2 = range(6)
N_S_DM = 6
KIND_HUXLEY_DM = 3

#: iterations of the safeguarded Newton solves (Hill and Huxley CE length)
NEWTON_MAX = 60

