"""Wrist recordings: format round trip, every bad-input case of the reader, onset detection, VAF.

No simulation here: synthetic ramp-and-hold angles and torques are written by hand."""

import math

import numpy as np
import pytest

from musclesim.wrist.fitting import condition_means, vaf
from musclesim.wrist.recordings import RecordingError, read_recordings, write_recordings
from musclesim.wrist.signal import OnsetError, detect_onset

DT = 1e-4
ONSET = 0.02


def _trial(subject="S01", v=3.25, T=1.5, rep=1, n=900, onset=ONSET):
    t = np.arange(n) * DT
    angle = -np.clip((t - onset) * v, 0.0, 0.15)
    torque = T + 5.0 * np.clip(t - onset, 0.0, None)
    return {"subject": subject, "condition": f"v{v:.2f}_T{T:.2f}", "velocity": v, "initial_torque": T,
            "repetition": rep, "t": t, "angle": angle, "torque": torque}


def _csv(tmp_path, header, rows, name="rec.csv"):
    p = tmp_path / name
    p.write_text(",".join(header) + "\n" + "\n".join(",".join(map(str, r)) for r in rows) + "\n")
    return p


def _rows_of(tr, cols=("subject", "condition", "repetition", "t", "angle", "torque")):
    return [[tr[c] if c in ("subject", "condition", "repetition") else tr[c][i] for c in cols]
            for i in range(len(tr["t"]))]


def test_round_trip_and_detected_onset(tmp_path):
    trials = [_trial(), _trial(rep=2), _trial(v=0.65, T=2.1)]
    p = write_recordings(tmp_path / "r.csv", trials)
    rs = read_recordings(p)
    assert [t.key for t in rs.trials] == ["S01/v3.25_T1.50/rep1", "S01/v3.25_T1.50/rep2", "S01/v0.65_T2.10/rep1"]
    t0 = rs.trials[0]
    assert np.allclose(t0.angle, trials[0]["angle"], atol=1e-12)
    assert np.allclose(t0.torque, trials[0]["torque"], atol=1e-12)
    assert t0.velocity == 3.25 and t0.initial_torque == 1.5
    assert t0.onset_source == "detected"
    assert t0.onset == pytest.approx(ONSET, abs=1e-9)  # an ideal ramp gives its onset exactly
    assert rs.skipped == [] and rs.ignored_columns == []


def test_units_are_converted(tmp_path):
    tr = _trial()
    rows = [[tr["subject"], tr["condition"], 1, 1e3 * tr["t"][i], math.degrees(tr["angle"][i]), 1e3 * tr["torque"][i]]
            for i in range(len(tr["t"]))]
    p = _csv(tmp_path, ["subject", "condition", "repetition", "t[ms]", "angle[deg]", "torque[N*mm]", "emg"],
             [r + [0.0] for r in rows])
    rs = read_recordings(p)
    t = rs.trials[0]
    assert np.allclose(t.t, tr["t"], rtol=1e-12, atol=1e-15)
    assert np.allclose(t.angle, tr["angle"], atol=1e-12)
    assert np.allclose(t.torque, tr["torque"], atol=1e-12)
    assert rs.ignored_columns == ["emg"]          # reported, not silently dropped


def test_condition_from_velocity_and_torque(tmp_path):
    tr = _trial()
    rows = [[tr["subject"], 3.25, 1.5, 1, tr["t"][i], tr["angle"][i], tr["torque"][i]] for i in range(len(tr["t"]))]
    p = _csv(tmp_path, ["subject", "velocity", "initial_torque", "repetition", "t", "angle", "torque"], rows)
    assert read_recordings(p).trials[0].condition == "v3.25_T1.50"


def test_missing_column(tmp_path):
    tr = _trial()
    p = _csv(tmp_path, ["subject", "condition", "repetition", "t", "angle"],
             [r[:5] for r in _rows_of(tr)])
    with pytest.raises(RecordingError, match=r"missing column\(s\) torque"):
        read_recordings(p)
    p = _csv(tmp_path, ["subject", "repetition", "t", "angle", "torque"], [[r[0]] + r[2:] for r in _rows_of(tr)])
    with pytest.raises(RecordingError, match=r"condition \(or both velocity and initial_torque\)"):
        read_recordings(p)


def test_unknown_unit(tmp_path):
    tr = _trial()
    p = _csv(tmp_path, ["subject", "condition", "repetition", "t", "angle[grad]", "torque"], _rows_of(tr))
    with pytest.raises(RecordingError, match=r"column 'angle\[grad\]': unknown unit 'grad'; allowed units for angle: rad"):
        read_recordings(p)


def test_nan_names_line_and_trial_and_strict_off_skips(tmp_path):
    good, bad = _trial(rep=1), _trial(rep=2)
    rows = _rows_of(good) + _rows_of(bad)
    rows[len(good["t"]) + 100][5] = "nan"       # torque of the second trial, data row 1001 -> line 1002
    p = _csv(tmp_path, ["subject", "condition", "repetition", "t", "angle", "torque"], rows)
    with pytest.raises(RecordingError, match=r"line 1002 \(trial S01/v3.25_T1.50/rep2\): torque = 'nan' is NaN"):
        read_recordings(p)
    rs = read_recordings(p, strict=False)
    assert [t.key for t in rs.trials] == ["S01/v3.25_T1.50/rep1"]
    assert len(rs.skipped) == 1
    assert rs.skipped[0]["trial"] == "S01/v3.25_T1.50/rep2"
    assert rs.skipped[0]["rows"] == [len(good["t"]) + 2, 2 * len(good["t"]) + 1]
    assert "line 1002" in rs.skipped[0]["reason"]


def test_text_in_number_column(tmp_path):
    rows = _rows_of(_trial())
    rows[7][4] = "abc"
    p = _csv(tmp_path, ["subject", "condition", "repetition", "t", "angle", "torque"], rows)
    with pytest.raises(RecordingError, match=r"line 9 \(trial S01/v3.25_T1.50/rep1\): angle = 'abc' is not a number"):
        read_recordings(p)


def test_non_monotone_time(tmp_path):
    rows = _rows_of(_trial())
    rows[50][3], rows[51][3] = rows[51][3], rows[50][3]
    p = _csv(tmp_path, ["subject", "condition", "repetition", "t", "angle", "torque"], rows)
    with pytest.raises(RecordingError, match=r"line 53 \(trial S01/v3.25_T1.50/rep1\): time is not increasing"):
        read_recordings(p)


def test_non_uniform_sampling(tmp_path):
    tr = _trial()
    rows = _rows_of(tr)
    del rows[300]
    p = _csv(tmp_path, ["subject", "condition", "repetition", "t", "angle", "torque"], rows)
    with pytest.raises(RecordingError, match=r"sampling is not uniform"):
        read_recordings(p)


def test_too_little_data_after_onset(tmp_path):
    tr = _trial(n=700)  # 50 ms after the onset at 20 ms: the fit needs 60 ms
    p = write_recordings(tmp_path / "r.csv", [tr])
    with pytest.raises(RecordingError, match=r"too little data after the onset: 49\.9 ms .*needs 60 ms"):
        read_recordings(p)
    assert len(read_recordings(p, window=0.04).trials) == 1


def test_too_little_rest_before_onset(tmp_path):
    tr = _trial(onset=0.004)
    p = write_recordings(tmp_path / "r.csv", [tr])
    with pytest.raises(RecordingError, match=r"(resting baseline|before the onset)"):
        read_recordings(p)


def test_no_perturbation_and_given_onset(tmp_path):
    tr = _trial()
    tr["angle"] = np.zeros_like(tr["t"])
    p = write_recordings(tmp_path / "r.csv", [tr])
    with pytest.raises(RecordingError, match="never leaves its baseline"):
        read_recordings(p)
    tr = _trial()
    tr["onset"] = 0.0215
    rs = read_recordings(write_recordings(tmp_path / "g.csv", [tr]))
    assert rs.trials[0].onset == 0.0215 and rs.trials[0].onset_source == "given"
    tr["onset"] = 5.0
    with pytest.raises(RecordingError, match=r"onset = 5 s is outside"):
        read_recordings(write_recordings(tmp_path / "o.csv", [tr]))


def test_trial_constant_changes_and_non_contiguous_rows(tmp_path):
    tr = _trial()
    tr["onset"] = ONSET
    p = write_recordings(tmp_path / "r.csv", [tr])
    lines = p.read_text().splitlines()
    parts = lines[10].split(",")
    parts[-1] = "0.03"
    lines[10] = ",".join(parts)
    p.write_text("\n".join(lines) + "\n")
    with pytest.raises(RecordingError, match=r"line 11 .*onset = 0.03 differs from the trial's first row"):
        read_recordings(p)
    a, b = _rows_of(_trial(rep=1)), _rows_of(_trial(rep=2))
    p = _csv(tmp_path, ["subject", "condition", "repetition", "t", "angle", "torque"], a[:400] + b + a[400:])
    with pytest.raises(RecordingError, match=r"rows of trial S01/v3.25_T1.50/rep1 are not contiguous"):
        read_recordings(p)


def test_row_without_trial_key_and_empty_file(tmp_path):
    rows = _rows_of(_trial())
    rows[3][0] = ""
    p = _csv(tmp_path, ["subject", "condition", "repetition", "t", "angle", "torque"], rows)
    with pytest.raises(RecordingError, match=r"line 5: subject is empty"):
        read_recordings(p)
    rows = _rows_of(_trial())
    rows[3][2] = "1.5"
    p = _csv(tmp_path, ["subject", "condition", "repetition", "t", "angle", "torque"], rows)
    with pytest.raises(RecordingError, match=r"line 5: repetition = '1.5' is not an integer"):
        read_recordings(p)
    (tmp_path / "e.csv").write_text("")
    with pytest.raises(RecordingError, match="the file is empty"):
        read_recordings(tmp_path / "e.csv")
    with pytest.raises(RecordingError, match="no such file"):
        read_recordings(tmp_path / "missing.csv")


def test_parquet_without_pyarrow_says_how(tmp_path, monkeypatch):
    for mod in ("pyarrow", "pyarrow.parquet"):
        monkeypatch.setitem(__import__("sys").modules, mod, None)   # import raises ImportError
    (tmp_path / "r.parquet").write_bytes(b"PAR1")
    with pytest.raises(RecordingError, match="needs the pyarrow package"):
        read_recordings(tmp_path / "r.parquet")
    with pytest.raises(RecordingError, match="needs the pyarrow package"):
        write_recordings(tmp_path / "w.parquet", [_trial()])
    assert not (tmp_path / "w.parquet").exists()


def test_parquet_round_trip_and_bad_rows(tmp_path):
    """Same format and checks as CSV (rows counted from 1); needs the 'parquet' extra (pyarrow)."""
    pa = pytest.importorskip("pyarrow")
    pq = pytest.importorskip("pyarrow.parquet")
    trs = [_trial(rep=1), _trial(rep=2, T=2.1, onset=0.025)]
    p = write_recordings(tmp_path / "r.parquet", trs)
    rs = read_recordings(p)
    assert [t.key for t in rs.trials] == ["S01/v3.25_T1.50/rep1", "S01/v3.25_T2.10/rep2"]
    for tr, back in zip(trs, rs.trials):
        np.testing.assert_array_equal(back.torque, tr["torque"])        # binary doubles: exact
        np.testing.assert_array_equal(back.t, tr["t"])
    assert rs.trials[1].onset == pytest.approx(0.025, abs=1e-9) and rs.trials[1].onset_source == "detected"
    # a NaN torque in the second trial: named by row and trial, and skipped when not strict
    table = pq.read_table(p)
    torque = table.column("torque[N*m]").to_pylist()
    torque[900 + 100] = float("nan")
    pq.write_table(table.set_column(table.column_names.index("torque[N*m]"), "torque[N*m]", pa.array(torque)),
                   tmp_path / "bad.parquet")
    with pytest.raises(RecordingError, match=r"row 1001 \(trial S01/v3.25_T2.10/rep2\): torque = nan is NaN"):
        read_recordings(tmp_path / "bad.parquet")
    rs = read_recordings(tmp_path / "bad.parquet", strict=False)
    assert [t.key for t in rs.trials] == ["S01/v3.25_T1.50/rep1"] and len(rs.skipped) == 1
    # a missing column and a file that is not Parquet
    pq.write_table(table.drop(["angle[rad]"]), tmp_path / "noangle.parquet")
    with pytest.raises(RecordingError, match="angle"):
        read_recordings(tmp_path / "noangle.parquet")
    (tmp_path / "junk.parquet").write_bytes(b"not parquet at all")
    with pytest.raises(RecordingError, match="cannot be read as Parquet"):
        read_recordings(tmp_path / "junk.parquet")


def test_onset_detection_known_onset_with_noise():
    rng = np.random.default_rng(3)
    t = np.arange(1200) * DT
    for v, onset in ((0.65, 0.0312), (3.25, 0.02505)):
        clean = -np.clip((t - onset) * v, 0.0, 0.15)
        assert detect_onset(t, clean) == pytest.approx(onset, abs=1e-9)
        noisy = clean + 1e-5 * rng.standard_normal(t.shape)
        assert detect_onset(t, noisy) == pytest.approx(onset, abs=2e-4)   # within 0.2 ms
    with pytest.raises(OnsetError):
        detect_onset(t[:3], np.zeros(3))


def test_vaf_formula():
    y = np.sin(np.linspace(0, 6, 200)) + 2.0
    assert vaf(y, y) == pytest.approx(100.0)
    assert vaf(y, np.full_like(y, y.mean())) == pytest.approx(0.0, abs=1e-12)
    # model = 0.9 (y - mean) + mean: residual variance 0.01 var(y) -> 99 %
    assert vaf(y, y.mean() + 0.9 * (y - y.mean())) == pytest.approx(99.0)
    # a constant offset is not penalised (variance, as in [V])
    assert vaf(y, y + 0.3) == pytest.approx(100.0)


def test_condition_means_average_repetitions():
    rows = [{"condition": "c", "velocity": 1.0, "initial_torque": 1.5, "vaf": 90.0 + i, "vaf_raw": 80.0,
             **{p: 1.0 + i for p in ("h", "f1", "g1", "g3")}, "stderr": {p: 0.3 for p in ("h", "f1", "g1", "g3")}}
            for i in range(3)]
    c = condition_means(rows)[0]
    assert c["h"] == pytest.approx(2.0) and c["vaf"] == pytest.approx(91.0)
    assert c["stderr"]["g1"] == pytest.approx(0.3 / math.sqrt(3))   # sqrt(3 * 0.3^2) / 3
    assert c["sd_over_repetitions"]["f1"] == pytest.approx(1.0)
    assert c["n_repetitions"] == 3
