"""musclesim/ranges.py: the one finite-number-in-range check, and its users' messages."""

from __future__ import annotations

import math

import numpy as np
import pytest

from musclesim.ranges import OutOfRange, check_number, interval


def test_interval_notation():
    assert interval(0.0) == "[0, inf)"
    assert interval(0.0, lo_open=True) == "(0, inf)"
    assert interval(0, 1, hi_open=True) == "[0, 1)"
    assert interval(None, 5) == "(-inf, 5]"
    assert interval(0, math.inf) == "[0, inf]"  # an explicit infinite bound, as --noise writes it


@pytest.mark.parametrize("value, kw, reason", [
    (True, {}, "type"), (np.bool_(True), {}, "type"), ("1", {}, "type"), (None, {}, "type"),
    (1.5, {"integer": True}, "type"), (math.nan, {}, "finite"), (-math.inf, {}, "finite"),
    (0.0, {"lo": 0.0, "lo_open": True}, "range"), (-1e-300, {"lo": 0.0}, "range"),
    (1.0, {"hi": 1.0, "hi_open": True}, "range"), (2**63, {"hi": 2**63 - 1, "integer": True}, "range"),
])
def test_refused(value, kw, reason):
    with pytest.raises(OutOfRange) as e:
        check_number(value, **kw)
    assert e.value.reason == reason


def test_accepted_and_converted():
    assert check_number(0.0, lo=0.0) == 0.0
    assert check_number(np.float64(0.5), lo=0, hi=1, hi_open=True) == 0.5
    assert check_number(2**63 - 1, lo=0, hi=2**63 - 1, integer=True) == float(2**63 - 1)  # exact for integers
    assert check_number(np.int64(3), integer=True) == 3.0


def test_message_names_the_interval_and_unit():
    with pytest.raises(OutOfRange, match=r"^allowed range is \(0, 100\] s$") as e:
        check_number(200.0, lo=0.0, hi=100.0, lo_open=True, unit="s")
    assert e.value.allowed == "(0, 100]"
    with pytest.raises(OutOfRange, match=r"^expected a number in N$"):
        check_number("x", unit="N")


def test_every_layer_uses_it():
    """The four readers of user numbers name the check (no private copy of it)."""
    from pathlib import Path

    root = Path(__file__).resolve().parents[1] / "musclesim"
    for rel in ("muscles/params.py", "experiments/config.py", "sim/spec.py", "app/options.py"):
        src = (root / rel).read_text()
        assert "check_number(" in src and "math.isfinite" not in src, rel
