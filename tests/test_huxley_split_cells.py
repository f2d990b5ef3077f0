"""The Huxley transport's split cells: the re-split after the corrector's shift and the three-piece
fast path, each against an independent statement of what it must do.

* :func:`rebase_splits` moves a split back onto its breakpoint keeping the cell's mass and first
  moment, which are checked here by integrating the piecewise-constant profile before and after;
* ``_split_cell`` (a split cell on its breakpoint that stays split) must give what the general
  cell rule ``_special_cell`` gives for the same cell: same pieces, same characteristics, so
  the same numbers up to rounding.
"""

import numpy as np
import pytest

from musclesim.muscles import create, kernels as K
from musclesim.muscles import huxley_transport as T


@pytest.fixture(scope="module")
def packed():
    """The packed parameters of the default Huxley muscle (600 bins)."""
    return create("huxley").p.copy()


def _moments(pieces):
    """Mass and first moment of a piecewise-constant profile [(a, b, n), ...], integrated exactly."""
    mass = sum(n * (b - a) for a, b, n in pieces)
    first = sum(n * (b * b - a * a) / 2 for a, b, n in pieces)
    return mass, first


def _state(p, x0, splits):
    s = np.zeros(K.S_N + 3 * int(p[K.P_NB]))  # the Huxley state (layout.py): slots, n, power tables
    s[K.S_X0] = x0
    for j in range(2):
        s[K.S_SPLIT + 4 * j] = -1.0
    for j, (k, w_l, nl, nr) in splits.items():
        s[K.S_SPLIT + 4 * j:K.S_SPLIT + 4 * j + 4] = (k, w_l, nl, nr)
    return s


@pytest.mark.parametrize("seed", range(6))
def test_rebase_keeps_mass_and_first_moment_and_puts_the_split_on_the_breakpoint(packed, seed):
    p = packed
    rng = np.random.default_rng(seed)
    dx, h = p[K.P_DX], p[K.P_H]
    x0 = -2.0 * h + 0.5 * dx + rng.uniform(-0.4, 0.4) * dx  # cell k's left edge x0 + (k - 0.5) dx
    splits = {}
    for j, b in enumerate((0.0, h)):
        k = int(np.floor((b - x0) / dx + 0.5))
        L = x0 + (k - 0.5) * dx
        xi = rng.choice([-1.0, 1.0]) * 10.0 ** rng.uniform(-9, -3.2) * dx  # the shift the corrector made
        splits[j] = (k, (b - L) + xi, rng.uniform(0.0, 0.6), rng.uniform(0.0, 0.6))
    s = _state(p, x0, splits)
    T.rebase_splits(p, s)
    for j, b in enumerate((0.0, h)):
        k, w_l, nl, nr = splits[j]
        L = x0 + (k - 0.5) * dx
        before = _moments([(L, L + w_l, nl), (L + w_l, L + dx, nr)])
        k2, w2, nl2, nr2 = s[K.S_SPLIT + 4 * j:K.S_SPLIT + 4 * j + 4]
        assert k2 == k
        assert L + w2 == pytest.approx(b, abs=1e-15 * dx + 1e-12 * abs(b))
        after = _moments([(L, L + w2, nl2), (L + w2, L + dx, nr2)])
        assert after[0] == pytest.approx(before[0], rel=1e-12)
        assert after[1] == pytest.approx(before[1], rel=1e-12, abs=1e-12 * abs(before[0]) * dx)
        # the new means differ from the old by no more than the sliver's share of the cell
        sliver = abs(L + w_l - b) / dx
        assert abs(nl2 - nl) <= 2 * sliver * abs(nl - nr) / max((b - L) / dx, 1e-3) + 1e-15
        assert abs(nr2 - nr) <= 2 * sliver * abs(nl - nr) / max((L + dx - b) / dx, 1e-3) + 1e-15


def test_rebase_leaves_wide_slivers_and_cells_the_breakpoint_left(packed):
    p = packed
    dx, h = p[K.P_DX], p[K.P_H]
    x0 = -2.0 * h + 0.5 * dx + 0.1 * dx
    k = int(np.floor((0.0 - x0) / dx + 0.5))
    L = x0 + (k - 0.5) * dx
    wide = {0: (k, (0.0 - L) + 2 * T.REBASE_MAX * dx, 0.2, 0.5)}
    s = _state(p, x0, wide)
    T.rebase_splits(p, s)
    assert tuple(s[K.S_SPLIT:K.S_SPLIT + 4]) == wide[0]  # a sliver wider than REBASE_MAX bins: kept
    moved = {0: (k + 1, 0.3 * dx, 0.2, 0.5)}  # breakpoint x = 0 lies in cell k, not k + 1
    s = _state(p, x0, moved)
    T.rebase_splits(p, s)
    assert tuple(s[K.S_SPLIT:K.S_SPLIT + 4]) == moved[0]


@pytest.mark.parametrize("jb", [0, 1])
@pytest.mark.parametrize("frac", [-0.3, -1e-3, -1e-7, 0.0, 1e-7, 1e-3, 0.3])
def test_the_split_cell_fast_path_equals_the_general_cell(packed, jb, frac):
    p = packed
    dx, h = p[K.P_DX], p[K.P_H]
    b = 0.0 if jb == 0 else h
    dt = 2.5e-4
    rng = np.random.default_rng(int(1e6 * abs(frac)) + jb)
    x0 = -2.0 * h + 0.5 * dx + rng.uniform(-0.45, 0.45) * dx
    k = int(np.floor((b - x0) / dx + 0.5))
    L = x0 + (k - 0.5) * dx
    # the breakpoint inside the cell at the start and, moved by delta, at the end of the step
    delta = frac * min(b - L, L + dx - b)
    nl, nr = rng.uniform(0.0, 0.6, 2)
    results = []
    for fn in (T._special_cell, T._split_cell):
        s = _state(p, x0, {jb: (k, b - L, nl, nr)})
        s[K.S_OLD:K.S_OLD + 8] = s[K.S_SPLIT:K.S_SPLIT + 8]
        s[K.S_SPLIT + 4 * jb] = -1.0
        e0, sh, eh = k + 1, k + 40, k + 41  # any cells: the breakpoint cells use only their rates
        if jb == 1:
            e0, sh, eh = k - 40, k, k + 1
        r = T.cell_rates(p, s, s[K.S_N + int(p[K.P_NB]):], delta, dt, e0, sh, eh)  # the state's own tables
        sums = fn(r, s, k, x0, dx, delta, dt, jb, b)
        results.append((np.array(sums), s[K.S_SPLIT + 4 * jb:K.S_SPLIT + 4 * jb + 4].copy(), s[K.S_N + k]))
    (g_sums, g_split, g_n), (f_sums, f_split, f_n) = results
    assert g_split[0] == f_split[0] == k
    np.testing.assert_allclose(f_sums, g_sums, rtol=1e-13, atol=1e-13 * dx)
    # (the general rule finds the sliver's crossing time as (b - x_a) / delta dt, which for a
    # sliver 1e-7 of the cell wide carries a relative rounding of ~1e-9: hence 1e-10 here)
    np.testing.assert_allclose(f_split[1:], g_split[1:], rtol=1e-10, atol=1e-16 * dx)
    assert f_n == pytest.approx(g_n, rel=1e-13, abs=1e-16)


@pytest.mark.parametrize("seed", range(4))
def test_the_breakpoint_cells_are_those_whose_path_covers_the_breakpoint_whatever_the_first_guess(packed, seed):
    """``_special_range`` against its definition, cell by cell: cell i is special when the union of
    its span at the start and at the end of the step holds the breakpoint strictly inside. Its first
    guess comes from 1/dx (a product); a guess off by a few bins (1/dx scaled here) must give the same range."""
    p = packed
    dx, h, nb = p[K.P_DX], p[K.P_H], int(p[K.P_NB])
    rng = np.random.default_rng(seed)
    for _ in range(300):
        x0 = -2 * h + 0.5 * dx + rng.uniform(-0.5, 0.5) * dx
        delta = rng.normal() * 0.45 * h * 10 ** rng.uniform(-6, 0)
        lo_shift, hi_shift = min(delta, 0.0), max(delta, 0.0)
        for b in (0.0, h):
            left = x0 + (np.arange(nb) - 0.5) * dx
            covers = (left + lo_shift < b) & (b < left + dx + hi_shift)
            expect = (int(np.argmax(covers)), int(nb - np.argmax(covers[::-1]))) if covers.any() else None
            got = {T._special_range.py_func(x0, dx, f / dx, delta, b, nb) for f in (1.0, 0.97, 1.03)}
            assert len(got) == 1, (x0, delta, b, got)
            s, e = got.pop()
            if expect is not None:
                assert (s, e) == expect, (x0, delta, b, (s, e), expect)
            else:
                assert s == e
