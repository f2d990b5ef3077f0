"""The fault suite (issue 17): every defect found by trying to break musclesim, reproduced, with the
promised behaviour asserted -- the exit status, one line on stderr naming the file / key / value,
the results folder unchanged, no stray processes or folders.

Cheap by design: ``--quick`` runs, hand-made recordings of a few samples, subprocesses only where
a signal or a second process is the point, and every wait bounded. Test names carry the item
number of the issue (``test_01_...`` .. ``test_15_...``).
"""

from __future__ import annotations

import contextlib
import json
import multiprocessing
import os
import re
import shutil
import signal
import stat
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import numpy as np
import pytest

from musclesim.app import cli, runner
from musclesim.experiments import registry
from musclesim.muscles import create, simulate

ROOT = Path(__file__).resolve().parents[1]
TIMEOUT_S = 60  # any single wait


# ---- helpers ----------------------------------------------------------------------------------------
def run_cli(capsys, *argv) -> tuple[int, str, str]:
    rc = cli.main([str(a) for a in argv])
    out, err = capsys.readouterr()
    return rc, out, err


def one_line_error(err: str) -> str:
    """The single stderr line of a refused command (warnings and progress excluded)."""
    lines = [ln for ln in err.strip().splitlines() if ln.startswith("musclesim: error: ")]
    assert "Traceback" not in err, err
    assert len(lines) == 1 and len(err.strip().splitlines()) == 1, err
    return lines[0]


def snapshot(folder: Path) -> dict[str, tuple[int, int]]:
    return {str(p.relative_to(folder)): (p.stat().st_size, p.stat().st_mtime_ns) for p in sorted(folder.rglob("*"))}


def no_temporary_folders(parent: Path) -> None:
    left = [p.name for p in parent.iterdir() if ".partial-" in p.name or ".old-" in p.name or p.name.endswith(".lock")]
    assert left == [], left


def children_of(pid: int) -> list[int]:
    """Process ids whose parent is ``pid`` (Linux /proc)."""
    out = []
    for d in Path("/proc").iterdir():
        if d.name.isdigit():
            try:
                fields = (d / "stat").read_text().rsplit(")", 1)[1].split()
            except OSError:
                continue
            if int(fields[1]) == pid:
                out.append(int(d.name))
    return out


def alive(pid: int) -> bool:
    try:
        state = (Path("/proc") / str(pid) / "stat").read_text().rsplit(")", 1)[1].split()[0]
    except OSError:
        return False
    return state != "Z"


def wait_until(cond, what: str, timeout: float = TIMEOUT_S) -> None:
    deadline = time.monotonic() + timeout
    while not cond():
        assert time.monotonic() < deadline, f"timed out waiting for {what}"
        time.sleep(0.02)


def musclesim_process(*argv, **kw) -> subprocess.Popen:
    """``python -m musclesim ARGV`` in its own session (so a signal to its group reaches its
    workers as a terminal's Ctrl-C would), SIGINT at its default (not ignored as in a background job)."""
    return subprocess.Popen([sys.executable, "-m", "musclesim", *map(str, argv)], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True, start_new_session=True, cwd=kw.get("cwd", ROOT),
                            preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))


def recording_rows(subject="S01", repetition=1, torque=1.0, n=151, dt=1e-3, onset=0.03):
    """A hand-made trial that the reader accepts: rest, then a -1.3 rad/s ramp from ``onset``."""
    t = np.arange(n) * dt
    angle = np.where(t < onset, 0.0, -1.3 * (t - onset))
    return [{"subject": subject, "condition": "v1.30_T1.00", "repetition": repetition, "t": float(ti),
             "angle": float(a), "torque": float(torque), "onset": onset} for ti, a in zip(t, angle)]


def write_csv(path: Path, rows: list[dict], *, bom: bool = False, encoding: str = "utf-8") -> Path:
    cols = list(rows[0])
    text = ",".join(cols) + "\n" + "".join(",".join(str(r[c]) for c in cols) + "\n" for r in rows)
    data = text.encode(encoding)
    path.write_bytes((b"\xef\xbb\xbf" if bom else b"") + data)
    return path


@pytest.fixture(scope="module")
def exp1a_result(tmp_path_factory):
    """One finished ``run exp1a --quick`` (copied by the tests that change it)."""
    out = tmp_path_factory.mktemp("runs") / "exp1a"
    assert cli.main(["run", "exp1a", "--quick", "--out", str(out), "--no-progress", "--workers", "1"]) == 0
    return out


@pytest.fixture(scope="module")
def wrist_recording(tmp_path_factory):
    """Two subjects, one fast ramp each, simulated on the MuJoCo wrist model (noise-free)."""
    from musclesim.wrist.fitting import nominal_huxley
    from musclesim.wrist.model import mjcf_hand
    from musclesim.wrist.recordings import write_recordings
    from musclesim.wrist.synth import SyntheticSpec, draw_subjects, simulate_trial_task, trial_tasks

    nom = {**nominal_huxley(), **mjcf_hand().as_dict()}
    spec = SyntheticSpec(velocities=(3.25,), initial_torques=(1.5,), amplitude=0.15, onset=0.02, duration=0.085,
                         sample_every=1, nominal=nom, spread={p: 0.1 for p in nom}, noise=0.0,
                         angle_per_torque=0.0005, seed=3)
    truth = draw_subjects(spec, 1)[0]
    rows = [r for a in trial_tasks(spec, [truth], 1).values() for r in simulate_trial_task(a)]
    rows += [dict(r, subject="S02") for r in rows]
    return rows, write_recordings(tmp_path_factory.mktemp("rec") / "rec.csv", rows)


# ---- 1. two runs into one --out ---------------------------------------------------------------------
def test_01_a_second_run_into_the_same_out_is_refused_and_touches_nothing(tmp_path, capsys):
    """A holds the folder (its lock and its task record); B is refused in one line and leaves A's
    record alone. The kernel drops the lock when A dies, even by SIGKILL: the next run works."""
    out = tmp_path / "r"
    holder = subprocess.Popen([sys.executable, "-c", textwrap.dedent(f"""
        import sys, pathlib
        from musclesim.io import results_lock
        with results_lock(pathlib.Path({str(out)!r})):
            work = pathlib.Path({str(tmp_path / '.r.tasks')!r}); work.mkdir(); (work / "A.jsonl").write_text("a")
            print("locked", flush=True)
            sys.stdin.read()
        """)], stdin=subprocess.PIPE, stdout=subprocess.PIPE, text=True)
    try:
        assert holder.stdout.readline().strip() == "locked"
        before = snapshot(tmp_path)
        rc, _, err = run_cli(capsys, "run", "exp2a", "--quick", "--muscle", "hill_simple", "--out", out, "--no-progress")
        line = one_line_error(err)
        assert rc == 2 and f"--out {out}: another musclesim run (pid {holder.pid})" in line
        assert snapshot(tmp_path) == before                    # A's record untouched, nothing new
    finally:
        holder.kill()
        holder.wait(timeout=TIMEOUT_S)
    assert not alive(holder.pid)
    shutil.rmtree(tmp_path / ".r.tasks")
    rc, _, err = run_cli(capsys, "run", "exp1a", "--quick", "--out", out, "--no-progress", "--workers", "1")
    assert rc == 0, err
    no_temporary_folders(tmp_path)


# ---- 2. muscle parameters of the wrong type, MTC shorter than its tendon ---------------------------
@pytest.mark.parametrize("kind,name", [("huxley", "t_act"), ("huxley", "t_deact"), ("huxley", "fl_width"),
                                       ("huxley", "f1"), ("hill_expanded", "v_sh"), ("hill_expanded", "v_er"),
                                       ("hill_simple", "a_min")])
def test_02_a_parameter_set_to_none_is_refused_by_name(kind, name):
    with pytest.raises(ValueError, match=rf"Params\.{name} = None: expected a number"):
        create(kind, **{name: None})


@pytest.mark.parametrize("value", ["900", True])
def test_02_f_max_must_be_a_number(value):
    with pytest.raises(ValueError, match=r"f_max = .*: expected a number in N"):
        create("huxley", f_max=value)


def test_02_options_keep_their_types_and_derived_lengths_may_be_none():
    with pytest.raises(ValueError, match=r"force_length = 1: expected True or False"):
        create("hill_expanded", force_length=1)
    with pytest.raises(ValueError, match=r"tendon = 3: expected a string"):
        create("huxley", tendon=3)
    m = create("huxley", l_se_slack=None, n_bins=np.int64(120), f_max=np.float32(900.0))  # numpy numbers are numbers
    assert m.params.resolved_l_se_slack == pytest.approx(0.2 * m.params.l_ce_opt)


@pytest.mark.parametrize("kind", ["huxley", "hill_expanded", "hill_simple"])
def test_02_an_mtc_shorter_than_its_tendon_is_refused(kind):
    m = create(kind)
    slack = m.min_l_mtc
    assert slack == pytest.approx(0.2 * m.params.l_ce_opt)      # [T] table A.1, also l_t of the rigid tendon
    with pytest.raises(ValueError, match=r"l_mtc = .* m: must be > 0.053432 m, the .*tendon"):
        m.initial_state(0.9 * slack, 0.5)
    t = np.linspace(0.0, 0.01, 11)
    with pytest.raises(ValueError, match=r"l_mtc\[5\] = .* m: must be > 0.053432 m"):
        simulate(m, t, np.where(t < 0.0045, 1.5 * slack, 0.5 * slack), activation=0.5)
    r = simulate(m, t, np.full(11, 5.0 * slack), activation=0.5)
    assert np.all(r.l_ce > 0)


# ---- 3. --resume on a finished folder; 15: the interrupt line names --resume -----------------------
def test_03_15_resume_of_a_finished_run_needs_force_and_ctrl_c_says_how_to_resume(tmp_path, capsys, monkeypatch):
    from musclesim.experiments import exp2

    out = tmp_path / "e2"
    argv = ["run", "exp2a", "--quick", "--muscle", "hill_simple", "--no-progress", "--workers", "1"]
    real, calls = exp2.simulate_task, []

    def interrupted(args):
        calls.append(1)
        if len(calls) == 4:
            raise KeyboardInterrupt
        return real(args)
    monkeypatch.setattr(exp2.protocol, "simulate_task", interrupted)
    rc, _, err = run_cli(capsys, *argv, "--out", out)
    assert rc == 130 and "Traceback" not in err
    assert f"the finished tasks are kept in {tmp_path / '.e2.tasks'}: continue with the same command plus " \
           f"--resume {out}" in err
    monkeypatch.setattr(exp2.protocol, "simulate_task", real)
    assert run_cli(capsys, *argv, "--resume", out)[0] == 0
    before = snapshot(out)
    rc, _, err = run_cli(capsys, "run", "exp2a", "--quick", "--muscle", "huxley", "--resume", out)
    line = one_line_error(err)
    assert rc == 2 and f"--resume {out}: this run has finished" in line and "add --force" in line
    assert snapshot(out) == before                              # the other models' results are still there
    no_temporary_folders(tmp_path)
    assert not (tmp_path / ".e2.tasks").exists()


# ---- 4. the fit's resume hint and refusal -----------------------------------------------------------
def test_04_following_the_fits_resume_hint_resumes(tmp_path, capsys, monkeypatch, wrist_recording):
    import musclesim.wrist.fitset as fitcmd  # where the fit's tasks are sent to the executor

    _, rec = wrist_recording
    out = tmp_path / "fit"
    real = fitcmd.fit_subject_task

    def stop_at_s02(args):
        if args[0][0].subject == "S02":
            raise KeyboardInterrupt
        return real(args)
    monkeypatch.setattr(fitcmd, "fit_subject_task", stop_at_s02)
    rc, _, err = run_cli(capsys, "fit", rec, "--out", out, "--starts", "1", "--solver", "lsmr", "--workers", "1",
                         "--no-progress")
    assert rc == 130
    hint = err.split("continue with '", 1)[1].split("'", 1)[0]
    assert "--starts 1" in hint and "--solver lsmr" in hint and hint.endswith("--resume")
    # other options: the refusal says which the stopped fit had, and what rerunning without --resume costs
    rc, _, err = run_cli(capsys, "fit", rec, "--out", out, "--starts", "2", "--resume", "--no-progress")
    line = one_line_error(err)
    assert rc == 2 and "(--starts 1 --seed 0 --solver lsmr)" in line and "discards the 1 recorded task(s)" in line
    monkeypatch.setattr(fitcmd, "fit_subject_task", real)
    assert hint.startswith("musclesim fit ")
    rc, _, err = run_cli(capsys, *hint.split()[1:], "--workers", "1", "--no-progress")
    assert rc == 0, err
    assert "resuming, 1 of 2 subject(s) already fitted" in err
    assert sorted(json.loads((out / "fit.json").read_text())["subjects"]) == ["S01", "S02"]


# ---- 5. --noise NaN / inf ---------------------------------------------------------------------------
@pytest.mark.parametrize("value", ["nan", "inf", "-inf", "-0.1", "1e6"])  # 1e6: issue 32 row 15
def test_05_noise_must_be_finite_and_non_negative(tmp_path, capsys, value):
    rc, _, err = run_cli(capsys, "run", "wrist", "--subjects", "1", f"--noise={value}", "--out", tmp_path / "w")
    line = one_line_error(err)
    assert rc == 2 and f"--noise {value}: allowed range is [0, 10] N m (a finite number)" in line
    assert list(tmp_path.iterdir()) == []


# ---- 6. files that are not UTF-8 ---------------------------------------------------------------------
def test_06_a_utf8_bom_is_accepted(tmp_path):
    from musclesim.wrist.recordings import read_recordings

    rows = recording_rows()
    plain = read_recordings(write_csv(tmp_path / "plain.csv", rows))
    bom = read_recordings(write_csv(tmp_path / "bom.csv", rows, bom=True))
    assert [t.key for t in bom.trials] == [t.key for t in plain.trials] == ["S01/v1.30_T1.00/rep1"]
    assert np.array_equal(bom.trials[0].angle, plain.trials[0].angle) and bom.trials[0].onset == 0.03


def _non_utf8_files(tmp_path: Path) -> dict[str, tuple[Path, str]]:
    rows = recording_rows()
    latin = tmp_path / "latin1.csv"
    latin.write_bytes("subject,condition\nJürgen,a\n".encode("latin-1"))
    parquet = tmp_path / "table.csv"
    parquet.write_bytes(b"PAR1\x15\x04\x15\x10\x15\x14L\x15\x02\x15\x00\x12\x00\x00")
    binary = tmp_path / "binary.csv"
    binary.write_bytes(bytes(range(256)))
    return {"utf16": (write_csv(tmp_path / "utf16.csv", rows, encoding="utf-16"), "UTF-16 text"),
            "latin1": (latin, "not UTF-8 text (byte 0xfc on line 2)"),
            "parquet": (parquet, "a Parquet file, not text; give it the suffix .parquet"),
            "binary": (binary, "a binary file, not text (NUL byte on line 1)")}


@pytest.mark.parametrize("which", ["utf16", "latin1", "parquet", "binary"])
def test_06_a_recording_that_is_not_utf8_is_one_line(tmp_path, capsys, which):
    path, says = _non_utf8_files(tmp_path)[which]
    rc, _, err = run_cli(capsys, "fit", path, "--out", tmp_path / "fit")
    line = one_line_error(err)
    assert rc == 2 and line == f"musclesim: error: {path}: {says}" + line.split(says, 1)[1]
    assert not (tmp_path / "fit").exists()


@pytest.mark.parametrize("which", ["utf16", "latin1", "binary"])
def test_06_a_scenario_or_muscle_spec_that_is_not_utf8_is_one_line(tmp_path, capsys, monkeypatch, which):
    from musclesim.io import UserError
    from musclesim.sim.spec import read_spec

    path, says = _non_utf8_files(tmp_path)[which]
    toml = path.with_suffix(".toml")
    path.rename(toml)
    monkeypatch.setattr(registry, "scenario_file", lambda name: toml)
    rc, _, err = run_cli(capsys, "run", "exp1a", "--quick", "--out", tmp_path / "o")
    assert rc == 2 and f"{toml}: {says}" in one_line_error(err)
    with pytest.raises(UserError, match=f"^{toml}: {says}".replace("(", r"\(").replace(")", r"\)")):
        read_spec(toml)


# ---- 7. an initial torque the model cannot hold ------------------------------------------------------
def test_07_a_trial_above_the_models_torque_limit_is_skipped_not_fatal(tmp_path, capsys, wrist_recording):
    from musclesim.wrist.model import load_setup
    from musclesim.wrist.recordings import write_recordings

    rows, _ = wrist_recording
    setup = load_setup()
    limit = setup.f_max * setup.moment_arm
    strong = dict(rows[0], repetition=2, torque=rows[0]["torque"] + 2.0 * limit)
    rec = write_recordings(tmp_path / "rec.csv", [rows[0], strong])
    out = tmp_path / "fit"
    rc, _, err = run_cli(capsys, "fit", rec, "--out", out, "--starts", "1", "--solver", "lsmr", "--workers", "1",
                         "--no-progress")
    assert rc == 0, err
    assert "skipped trial S01/v3.25_T1.50/rep2: resting torque: initial torque" in err
    fit = json.loads((out / "fit.json").read_text())
    assert [s["trial"] for s in fit["skipped_trials"]] == ["S01/v3.25_T1.50/rep2"]
    assert f"holds at most {limit:.3g} N m" in fit["skipped_trials"][0]["reason"]
    assert len(fit["subjects"]["S01"]["trials"]) == 1
    assert not (tmp_path / ".fit.tasks").exists()
    no_temporary_folders(tmp_path)


# ---- 8. negative seeds ---------------------------------------------------------------------------------
@pytest.mark.parametrize("argv", [["run", "exp3", "--quick"], ["run", "wrist", "--subjects", "1"],
                                  ["fit", "rec.csv"], ["run", "exp1a"]])
def test_08_a_negative_seed_is_one_line(tmp_path, capsys, argv):
    rc, _, err = run_cli(capsys, *argv, "--seed", "-3", "--out", tmp_path / "o")
    line = one_line_error(err)
    assert rc == 2 and "--seed -3: allowed range is [0, 9223372036854775807]" in line
    assert list(tmp_path.iterdir()) == []


def test_08_seeds_and_counts_are_checked_in_the_api_too(tmp_path):
    from musclesim.io import UserError
    from musclesim.app.fitcmd import fit_recordings

    with pytest.raises(UserError, match=r"^--seed -1: allowed range"):
        runner.run(runner.RunRequest("exp1a", out=tmp_path / "o", seed=-1))
    with pytest.raises(UserError, match=r"^--starts 0: allowed range is \[1, inf\]"):
        fit_recordings(tmp_path / "rec.csv", tmp_path / "o", n_starts=0)
    assert list(tmp_path.iterdir()) == []


# ---- 9. --out that cannot be replaced: refused before computing ------------------------------------
@pytest.fixture
def no_simulation(monkeypatch):
    def fail(spec):
        raise AssertionError("simulated before checking --out")
    from musclesim.experiments import protocol

    monkeypatch.setattr(protocol, "execute", fail)


def test_09_a_dangling_symlink_is_refused_before_computing(tmp_path, capsys, no_simulation):
    link = tmp_path / "link"
    link.symlink_to(tmp_path / "gone")
    rc, _, err = run_cli(capsys, "run", "exp1a", "--quick", "--out", link)
    assert rc == 2 and f"--out {link}: a dangling symbolic link (to {tmp_path / 'gone'})" in one_line_error(err)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["link"] and link.is_symlink()


def test_09_the_current_folder_is_refused_before_computing(tmp_path, capsys, monkeypatch, no_simulation):
    (tmp_path / "summary.json").write_text("{}")
    monkeypatch.chdir(tmp_path)
    for out in (".", str(tmp_path.parent)):
        rc, _, err = run_cli(capsys, "run", "exp1a", "--quick", "--out", out, "--force")
        assert rc == 2 and "is the current folder or one above it" in one_line_error(err)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["summary.json"]


def test_09_a_mount_point_is_refused_before_computing(capsys, no_simulation):
    mounts = [line.split()[1] for line in Path("/proc/self/mounts").read_text().splitlines()]
    here = Path.cwd().resolve()
    usable = [m for m in mounts if m != "/" and os.path.ismount(m) and Path(m) not in here.parents and Path(m) != here]
    if not usable:
        pytest.skip("no mount point to try")
    rc, _, err = run_cli(capsys, "run", "exp1a", "--quick", "--out", usable[0], "--force")
    assert rc == 2 and f"--out {usable[0]}: is a mount point" in one_line_error(err)


def test_09_an_empty_mount_point_is_refused_before_computing(tmp_path, capsys, monkeypatch, no_simulation):
    """What a user meets with a scratch volume mounted at --out: before, the whole run was computed
    and the final rename failed. (Mounting needs privileges: the mount point is simulated.)"""
    mnt = tmp_path / "scratch"
    mnt.mkdir()
    real = os.path.ismount
    monkeypatch.setattr(os.path, "ismount", lambda p: Path(p) == mnt or real(p))
    rc, _, err = run_cli(capsys, "run", "exp1a", "--quick", "--out", mnt, "--no-progress", "--workers", "1")
    assert rc == 2 and f"--out {mnt}: is a mount point" in one_line_error(err)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["scratch"] and list(mnt.iterdir()) == []


def test_09_15_out_through_a_symlink_writes_the_folder_it_points_to(tmp_path, capsys, exp1a_result):
    """An empty folder behind a link, then --force on a results folder behind a link: the link stays
    a link, the folder it names holds the result, and no .NAME.old-PID is left anywhere."""
    real, link = tmp_path / "real", tmp_path / "link"
    real.mkdir()
    link.symlink_to(real)
    argv = ["run", "exp1a", "--quick", "--out", link, "--no-progress", "--workers", "1"]
    assert run_cli(capsys, *argv)[0] == 0
    assert link.is_symlink() and (real / "summary.json").is_file()
    first = (real / "summary.json").stat().st_mtime_ns
    rc, _, err = run_cli(capsys, *argv)
    assert rc == 2 and f"--out {link}: folder exists and is not empty; pass --force" in one_line_error(err)
    assert run_cli(capsys, *argv, "--force")[0] == 0
    assert link.is_symlink() and (real / "summary.json").stat().st_mtime_ns != first
    no_temporary_folders(tmp_path)


# ---- 10. the Dask scheduler: lost, or a scheduler file that does not exist --------------------------
def test_10_a_missing_scheduler_file_is_one_line_at_once(tmp_path, capsys):
    pytest.importorskip("distributed")
    missing = tmp_path / "missing" / "file.json"
    t0 = time.monotonic()
    rc, _, err = run_cli(capsys, "run", "exp1a", "--quick", "--out", tmp_path / "o", "--no-progress", "--executor", "dask",
                         "--address", missing)
    assert rc == 2 and f"--address {missing}: no such scheduler file" in one_line_error(err)
    assert time.monotonic() - t0 < 10
    assert sorted(p.name for p in tmp_path.iterdir()) == []


@pytest.mark.parametrize("where", ["waiting", "gathering"])
def test_10_a_connection_lost_while_waiting_is_cluster_lost(monkeypatch, where):
    """The scheduler's connection closes while the client waits for the next result, or while it
    gathers one: a CommClosedError either way, which must become the one-line ClusterLost."""
    distributed = pytest.importorskip("distributed")
    from distributed.comm.core import CommClosedError

    from musclesim.executor import ClusterLost
    from musclesim.executor.dask import DaskExecutor

    closed = CommClosedError("in <TCP (closed) ConnectionPool.gather local=tcp://127.0.0.1:1>: Stream is closed")

    class Future:
        status = "pending"

        def result(self):
            raise closed

    class Client:
        loop = None

        def submit(self, *a, **kw):
            return Future()

        def cancel(self, futures):
            pass

    def as_completed(futures, loop=None):
        if where == "waiting":
            raise closed
        yield from futures
    ex = object.__new__(DaskExecutor)
    ex.address, ex._client = "tcp://127.0.0.1:8786", Client()
    monkeypatch.setattr(distributed, "as_completed", as_completed)
    with pytest.raises(ClusterLost) as lost:
        list(ex.map(len, {"a": [1], "b": [2]}))
    msg = str(lost.value)
    assert "\n" not in msg and msg.startswith("lost the Dask scheduler at tcp://127.0.0.1:8786 with 2 of 2 tasks")


def test_10_losing_the_scheduler_mid_run_is_one_line_that_says_how_to_resume(tmp_path):
    """The command line on a real cluster (``dask scheduler`` + ``dask worker`` subprocesses): the
    scheduler is SIGKILLed once a few simulations are recorded."""
    pytest.importorskip("distributed")
    from test_executor_dask import subprocess_cluster

    out = tmp_path / "e2"
    with subprocess_cluster(tmp_path, n_workers=1) as (scheduler, sched_file):
        proc = musclesim_process("run", "exp2a", "--quick", "--muscle", "hill_simple", "--no-progress",
                                 "--executor", "dask", "--address", sched_file, "--out", out)
        try:
            rec = tmp_path / ".e2.tasks" / "exp2a" / "tasks.jsonl"
            wait_until(lambda: proc.poll() is not None or (rec.is_file() and len(rec.read_text().splitlines()) >= 3),
                       "three recorded simulations")
            os.killpg(scheduler.pid, signal.SIGKILL)
            _, err = proc.communicate(timeout=TIMEOUT_S)
        finally:
            with contextlib.suppress(ProcessLookupError):
                os.killpg(proc.pid, signal.SIGKILL)
    line = one_line_error(err)
    assert proc.returncode == 2 and f"lost the Dask scheduler at {sched_file} with " in line
    assert line.endswith(f"the finished simulations are recorded in {tmp_path / '.e2.tasks'}: restart the cluster "
                         f"and continue with --resume {out}")
    assert not out.exists() and not any(".partial-" in p.name for p in tmp_path.iterdir())


# ---- 11. scenario values out of bounds ---------------------------------------------------------------
@pytest.mark.parametrize("edit,says", [
    (("n_bins = 300", "n_bins = 100"), "key 'quick.simulation.n_bins' = 100: must be a multiple of 6"),
    (("n_bins = 300", "n_bins = 600000000"), "key 'quick.simulation.n_bins' = 600000000: allowed range is [60, 12000]"),
    (("dt = 5e-4", "dt = 1e-12"), "t_end / dt = 6 s / 1e-12 s = 6000000000000 steps, more than the 5000000"),
    (("dt = 5e-4", "dt = 5e-4, t_end = 1e9"), "key 'quick.simulation.t_end' = 1000000000.0: allowed range is (0, 100] s"),
], ids=["bins_not_a_multiple_of_6", "bins_huge", "steps_huge", "t_end_huge"])
def test_11_scenario_values_are_bounded(tmp_path, capsys, monkeypatch, edit, says):
    text = registry.scenario_file("exp1a").read_text()
    quick = text.index("[quick]")
    head, tail = text[:quick], text[quick:]
    assert edit[0] in tail
    bad = tmp_path / "exp1a.toml"
    bad.write_text(head + tail.replace(edit[0], edit[1], 1))
    monkeypatch.setattr(registry, "scenario_file", lambda name: bad)
    rc, _, err = run_cli(capsys, "run", "exp1a", "--quick", "--out", tmp_path / "o")
    line = one_line_error(err)
    assert rc == 2 and line.startswith(f"musclesim: error: {bad}: ") and says in line
    assert sorted(p.name for p in tmp_path.iterdir()) == ["exp1a.toml"]


def test_11_a_ramp_after_t_end_is_an_error_not_dropped(tmp_path, capsys, monkeypatch):
    text = registry.scenario_file("exp1a").read_text()
    t_end = registry.load("exp1a", quick=True)["simulation"]["t_end"]
    at = text.index("[analysis]")
    bad = tmp_path / "exp1a.toml"
    bad.write_text(text[:at] + f'[[ramps]]\nlabel = "late"\nt_start = {t_end + 0.5}\nvelocity = 0.01\n'
                   f'duration = 0.1\n\n' + text[at:])
    monkeypatch.setattr(registry, "scenario_file", lambda name: bad)
    rc, _, err = run_cli(capsys, "run", "exp1a", "--quick", "--out", tmp_path / "o")
    line = one_line_error(err)
    assert rc == 2 and f"{bad}: ramp 'late': t_start + duration = {t_end + 0.6:g} s ends after the simulation " \
                       f"(t_end = {t_end:g} s)" in line
    assert sorted(p.name for p in tmp_path.iterdir()) == ["exp1a.toml"]


# ---- 12. report on edited or truncated results ---------------------------------------------------------
@pytest.mark.parametrize("edit", ["checks", "runs", "parameters"])
def test_12_report_on_an_edited_summary_is_one_line(tmp_path, capsys, exp1a_result, edit):
    d = tmp_path / "r"
    shutil.copytree(exp1a_result, d)
    s = json.loads((d / "summary.json").read_text())
    s[edit] = 7 if edit != "runs" else [{"id": "x"}]
    (d / "summary.json").write_text(json.dumps(s))
    before = snapshot(d)
    rc, _, err = run_cli(capsys, "report", d)
    line = one_line_error(err)
    assert rc == 2 and f"{d / 'summary.json'}" in line and "does not have the layout musclesim writes" in line
    assert snapshot(d) == before


def test_12_report_on_a_truncated_series_is_one_line(tmp_path, capsys, exp1a_result):
    d = tmp_path / "r"
    shutil.copytree(exp1a_result, d)
    f = sorted((d / "series").iterdir())[0]
    data = f.read_bytes()
    f.write_bytes(data[:len(data) // 2].rstrip(b"\n")[:-3])  # cut mid-row, as a full disk leaves it
    rc, _, err = run_cli(capsys, "report", d)
    line = one_line_error(err)
    assert rc == 2 and f"{f}: not a complete series table" in line


# ---- 13. SIGTERM and SIGKILL of the parent ---------------------------------------------------------------
def _started_workers(proc: subprocess.Popen, n: int) -> list[int]:
    wait_until(lambda: len(children_of(proc.pid)) >= n or proc.poll() is not None, "the worker processes")
    assert proc.poll() is None, proc.communicate()
    return children_of(proc.pid)


def test_13_sigterm_is_handled_like_ctrl_c(tmp_path):
    out = tmp_path / "r"
    proc = musclesim_process("run", "exp1b", "--quick", "--workers", "2", "--out", out, "--no-progress")
    try:
        workers = _started_workers(proc, 2)
        proc.send_signal(signal.SIGTERM)
        _, err = proc.communicate(timeout=TIMEOUT_S)
    finally:
        with contextlib.suppress(ProcessLookupError):
            os.killpg(proc.pid, signal.SIGKILL)
    assert proc.returncode == 143, err
    assert "musclesim: terminated (SIGTERM); nothing was written to" in err and "Traceback" not in err
    wait_until(lambda: not any(alive(w) for w in workers), "the workers to end", 10)
    assert list(tmp_path.iterdir()) == []


def test_13_workers_die_with_a_killed_parent_and_the_next_run_cleans_up(tmp_path, capsys):
    out = tmp_path / "r"
    proc = musclesim_process("run", "exp1b", "--quick", "--workers", "2", "--out", out, "--no-progress")
    try:
        workers = _started_workers(proc, 2)
        wait_until(lambda: any(".partial-" in p.name for p in tmp_path.iterdir()), "the temporary folder")
        proc.kill()
        proc.communicate(timeout=TIMEOUT_S)
    finally:
        with contextlib.suppress(ProcessLookupError):
            os.killpg(proc.pid, signal.SIGKILL)
    wait_until(lambda: not any(alive(w) for w in workers), "the orphaned workers to die", 10)
    assert any(".partial-" in p.name for p in tmp_path.iterdir())  # what SIGKILL leaves ...
    rc, _, err = run_cli(capsys, "run", "exp1a", "--quick", "--out", out, "--no-progress", "--workers", "1")
    assert rc == 0 and "removed 1 temporary folder(s) of an earlier run" in err
    no_temporary_folders(tmp_path)                                 # ... the next run removes


# ---- 14. worker processes: as many as tasks, quiet on Ctrl-C ----------------------------------------------
def _whoami(_):
    return os.getpid(), signal.getsignal(signal.SIGINT) == signal.SIG_IGN


def test_14_no_more_workers_than_tasks_and_workers_leave_ctrl_c_to_the_parent():
    from musclesim.executor import get_executor

    with get_executor("local", workers=6) as ex:
        seen = []
        for _, (pid, ignores_sigint) in ex.map(_whoami, {"a": 0, "b": 1}):
            seen.append(len(multiprocessing.active_children()))
            assert ignores_sigint and pid != os.getpid()
        assert max(seen) <= 2
    assert multiprocessing.active_children() == []


def test_14_ctrl_c_with_two_workers_prints_no_worker_traceback(tmp_path):
    out = tmp_path / "r"
    proc = musclesim_process("run", "exp1b", "--quick", "--workers", "2", "--out", out, "--no-progress")
    try:
        workers = _started_workers(proc, 2)
        os.killpg(proc.pid, signal.SIGINT)          # what a terminal's Ctrl-C does: the whole group
        _, err = proc.communicate(timeout=TIMEOUT_S)
    finally:
        with contextlib.suppress(ProcessLookupError):
            os.killpg(proc.pid, signal.SIGKILL)
    assert proc.returncode == 130, err
    assert "Traceback" not in err and "KeyboardInterrupt" not in err
    assert err.strip().splitlines()[-1].startswith("musclesim: interrupted; nothing was written to")
    wait_until(lambda: not any(alive(w) for w in workers), "the workers to end", 10)
    assert list(tmp_path.iterdir()) == []


def test_14_more_workers_than_cores_warns(tmp_path, capsys):
    from musclesim.executor import default_workers

    rc, _, err = run_cli(capsys, "run", "exp1a", "--quick", "--out", tmp_path / "o", "--no-progress",
                         "--workers", default_workers() + 1)
    assert rc == 0
    assert f"musclesim: warning: --workers {default_workers() + 1} is more than the {default_workers()} core(s)" in err


# ---- 15. file modes, --starts, a huge header ---------------------------------------------------------------
def test_15_results_files_follow_the_umask(exp1a_result, tmp_path):
    from musclesim.io import write_json

    for name in ("summary.json", "report.md"):
        mode = stat.S_IMODE((exp1a_result / name).stat().st_mode)
        assert mode == 0o666 & ~_umask(), (name, oct(mode))
    old = os.umask(0o027)
    try:
        write_json(tmp_path / "x.json", {"a": 1})
    finally:
        os.umask(old)
    assert stat.S_IMODE((tmp_path / "x.json").stat().st_mode) == 0o640


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


@pytest.mark.parametrize("starts", ["0", "-2"])
def test_15_starts_must_be_a_positive_integer(tmp_path, capsys, starts):
    rec = write_csv(tmp_path / "rec.csv", recording_rows())
    rc, _, err = run_cli(capsys, "fit", rec, "--out", tmp_path / "fit", "--starts", starts)
    line = one_line_error(err)
    assert rc == 2 and line.startswith(f"musclesim: error: --starts {starts}: ")
    assert not (tmp_path / "fit").exists()


def test_15_a_header_of_200000_columns_gives_a_short_line(tmp_path, capsys):
    rec = tmp_path / "wide.csv"
    names = ["subject", "repetition"] + [f"c{i}" for i in range(200_000)]
    rec.write_text(",".join(names) + "\n" + ",".join(["S01", "1"] + ["0"] * 200_000) + "\n")
    rc, _, err = run_cli(capsys, "fit", rec, "--out", tmp_path / "fit")
    line = one_line_error(err)
    assert rc == 2 and f"{rec}: missing column(s) t, angle, torque" in line
    assert "... and 199994 more" in line and len(line) < 1000


# ---- render's own numbers (its parser lives in musclesim.render.command) ---------------------------
@pytest.mark.parametrize("option, value, words", [
    ("--seed", "-1", "--seed -1: must be between 0"),
    ("--duration", "nan", "--duration nan: must be a finite number"),
    ("--fps", "inf", "--fps inf: must be a finite number"),
])
def test_render_refuses_bad_numbers_in_one_line(tmp_path, capsys, option, value, words):
    out = tmp_path / "x.gif"
    rc, _, err = run_cli(capsys, "render", "arm1dof-stabilise", "--quick", "--out", out, option, value)
    assert rc == 2 and words in one_line_error(err)
    assert not out.exists()


def test_output_piped_into_a_closed_reader_is_no_traceback():
    """`musclesim list | head -1`: the reader closes the pipe early; no BrokenPipeError traceback."""
    proc = subprocess.run(f"{sys.executable} -m musclesim list | head -1", shell=True, capture_output=True,
                          text=True, cwd=ROOT, timeout=120)
    assert proc.stdout.startswith("exp1a") and "Traceback" not in proc.stderr, proc.stderr


# =====================================================================================================
# Issue 32: 36 defects of an adversarial run; each test is named test_32_<row>_...
# =====================================================================================================
def _holding_lock(folder: Path) -> subprocess.Popen:
    """A process that holds the results-folder lock of ``folder`` until its stdin closes."""
    holder = subprocess.Popen([sys.executable, "-c", textwrap.dedent(f"""
        import sys, pathlib
        from musclesim.io import results_lock
        with results_lock(pathlib.Path({str(folder)!r})):
            print("locked", flush=True)
            sys.stdin.read()
        """)], stdin=subprocess.PIPE, stdout=subprocess.PIPE, text=True)
    assert holder.stdout.readline().strip() == "locked"
    return holder


def _fake_record(path: Path, n: int, *, config: bool = True, result=None) -> Path:
    path.parent.mkdir(parents=True, exist_ok=True)
    lines = ([json.dumps({"key": "__config__", "result": "0123456789abcdef"})] if config else [])
    res = {"stable": True, "simulated_s": 1.0, "wall_s": 0.1} if result is None else result
    lines += [json.dumps({"key": f"hill_simple/r/{i / 10:.9f}", "result": res}) for i in range(n)]
    path.write_text("\n".join(lines) + "\n")
    return path


# ---- 1. report --out one of the files report reads (mechanism a) ---------------------------------------
@pytest.mark.parametrize("target", ["summary.json", "series"])
def test_32_01_report_out_cannot_be_one_of_its_inputs(tmp_path, capsys, exp1a_result, target):
    d = tmp_path / "r"
    shutil.copytree(exp1a_result, d)
    out = d / "summary.json" if target == "summary.json" else sorted((d / "series").iterdir())[0]
    before = snapshot(d)
    rc, _, err = run_cli(capsys, "report", d, "--out", out)
    line = one_line_error(err)
    assert rc == 2 and f"--out {out}: is the input {out}, which this command reads" in line
    assert snapshot(d) == before
    assert run_cli(capsys, "report", d)[0] == 0                 # the folder still reports


# ---- 2. fit --out the folder that holds its recordings, with --force (mechanism a) ---------------------
def test_32_02_fit_out_cannot_replace_the_folder_of_its_recordings(tmp_path, capsys, exp1a_result):
    d = tmp_path / "r"
    shutil.copytree(exp1a_result, d)
    rec = write_csv(d / "recordings.csv", recording_rows())
    before = snapshot(d)
    rc, _, err = run_cli(capsys, "fit", rec, "--out", d, "--force", "--no-progress")
    line = one_line_error(err)
    assert rc == 2 and f"--out {d}: holds the input {rec}" in line and "delete" in line
    assert snapshot(d) == before
    no_temporary_folders(tmp_path)


# ---- 3. report takes the folder's lock (mechanism b) ---------------------------------------------------
def test_32_03_report_is_refused_while_a_run_holds_the_folder(tmp_path, capsys, exp1a_result):
    d = tmp_path / "r"
    shutil.copytree(exp1a_result, d)
    holder = _holding_lock(d)
    try:
        before = snapshot(d)
        rc, _, err = run_cli(capsys, "report", d)
        line = one_line_error(err)
        assert rc == 2 and f"report {d}: another musclesim run (pid {holder.pid}) is writing" in line
        assert snapshot(d) == before
    finally:
        holder.kill()
        holder.wait(timeout=TIMEOUT_S)
    assert run_cli(capsys, "report", d)[0] == 0
    no_temporary_folders(tmp_path)


# ---- 4, 5. --resume never deletes a record it did not make (mechanism c) -------------------------------
def test_32_04_resume_with_another_scenario_keeps_the_record(tmp_path, capsys):
    out = tmp_path / "R"
    rec = _fake_record(tmp_path / ".R.tasks" / "exp2a" / "tasks.jsonl", 25)
    data = rec.read_bytes()
    rc, _, err = run_cli(capsys, "run", "exp2b", "--quick", "--muscle", "hill_simple", "--no-progress",
                         "--resume", out)
    line = one_line_error(err)
    assert rc == 2 and "holds 25 finished task(s) of scenario 'exp2a', not of 'exp2b'" in line
    assert f"'musclesim run exp2a --resume {out}'" in line
    assert rec.read_bytes() == data and not out.exists()


def test_32_05_resume_without_ensemble_keeps_the_ensemble_record(tmp_path, capsys):
    out = tmp_path / "R"
    _fake_record(tmp_path / ".R.tasks" / "exp2a" / "tasks.jsonl", 3)
    ens = _fake_record(tmp_path / ".R.tasks" / "exp2a.ensemble" / "tasks.jsonl", 6,
                       result={"holds": {"c": True}, "wall_s": 1.0})
    data = ens.read_bytes()
    rc, _, err = run_cli(capsys, "run", "exp2a", "--quick", "--muscle", "hill_simple", "--no-progress",
                         "--resume", out)
    line = one_line_error(err)
    assert rc == 2 and "holds 6 finished ensemble variant(s) of 'exp2a'; resume with --ensemble N" in line
    assert ens.read_bytes() == data and not out.exists()


# ---- 6, 14. every option checked against every part before any work (mechanism d) ----------------------
def test_32_06_a_suite_checks_every_part_before_running(tmp_path, capsys):
    t0 = time.monotonic()
    rc, _, err = run_cli(capsys, "run", "thesis", "--quick", "--muscle", "hill_simple", "--no-progress",
                         "--out", tmp_path / "R")
    line = one_line_error(err)
    assert rc == 2 and "scenario 'wrist' (part of 'thesis') has no model of kind 'hill_simple'" in line
    assert time.monotonic() - t0 < 30 and list(tmp_path.iterdir()) == []


@pytest.mark.parametrize("argv,says", [
    (["wrist", "--quick", "--subjects", "1", "--resume", "R"], "--resume does not apply to the synthetic"),
    (["wrist", "--quick", "--subjects", "1", "--muscle", "huxley"], "--muscle huxley does not apply"),
    (["wrist", "--quick", "--subjects", "1", "--max-sims", "3"], "--max-sims does not apply"),
    (["wrist", "--quick", "--repetitions", "2"], "--repetitions needs --subjects N"),
    (["exp1a", "--quick", "--repetitions", "2"], "belong to scenario wrist only"),
    (["exp1a", "--quick", "--max-sims", "5"], "--max-sims 5: scenario 'exp1a' runs a fixed set of simulations"),
    (["wrist", "--quick", "--subjects", "10000000"], "--subjects 10000000: allowed range is [1, 1000]"),
], ids=["subjects_resume", "subjects_muscle", "subjects_max_sims", "repetitions_alone", "repetitions_exp1a",
        "max_sims_exp1a", "subjects_huge"])
def test_32_14_an_option_that_does_not_apply_is_an_error(tmp_path, capsys, monkeypatch, argv, says):
    monkeypatch.chdir(tmp_path)
    rc, _, err = run_cli(capsys, "run", *argv, "--no-progress")
    assert rc == 2 and says in one_line_error(err)
    assert list(tmp_path.iterdir()) == []


# ---- 10. a tolerance finer than the task keys: the search ends ------------------------------------------
def test_32_10_the_bisection_ends_when_midpoints_round_to_an_end():
    from musclesim.experiments.stability import SearchSpec, find_threshold

    def on_alarm(*_):
        raise TimeoutError("the search did not end")
    old = signal.signal(signal.SIGALRM, on_alarm)
    signal.setitimer(signal.ITIMER_REAL, 10.0)
    try:
        res = find_threshold(lambda e: e >= 0.3141592653589, SearchSpec(tolerance=1e-300, probes_above=(),
                                                                         probes_below=()))
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)
        signal.signal(signal.SIGALRM, old)
    lo, hi = res["bracket"]
    assert hi - lo <= 1.5e-9 and lo < 0.3141592653589 <= hi and res["n_evaluated"] < 60


def test_32_10_a_search_tolerance_below_the_key_resolution_is_refused(tmp_path, capsys):
    rc, _, err = run_cli(capsys, "run", "exp2a", "--quick", "--muscle", "hill_simple", "--no-progress",
                         "--set", "search.tolerance=1e-10", "--out", tmp_path / "R")
    assert rc == 2 and "search.tolerance" in one_line_error(err) and "1e-06" in err
    assert list(tmp_path.iterdir()) == []


# ---- 11. render --speed 1e-9: the frame count is bounded before anything is allocated ------------------
def test_32_11_the_frame_count_is_bounded_before_allocating(tmp_path, capsys):
    from musclesim.io import UserError
    from musclesim.render.video import MAX_FRAMES, frame_indices

    with pytest.raises(UserError, match=r"would have 3e\+12 frames .* more than the 36000"):
        frame_indices(np.linspace(0.0, 0.1, 11), 30.0, speed=1e-12)
    assert len(frame_indices(np.linspace(0.0, 1.0, 11), 30.0, speed=1.0)) == 31 < MAX_FRAMES
    rc, _, err = run_cli(capsys, "render", "arm1dof-stabilise", "--quick", "--duration", "0.1", "--speed", "1e-9",
                         "--out", tmp_path / "x.gif")
    assert rc == 2 and "--speed 1e-09: must be in [0.001, 1000]" in one_line_error(err)
    assert list(tmp_path.iterdir()) == []


# ---- 30. the only Dask worker is gone: one line, not a wait forever ---------------------------------------
def sleeping_task(seconds: float) -> float:
    time.sleep(seconds)
    return seconds


def test_32_30_a_batch_without_workers_is_given_up(tmp_path):
    """``dask scheduler`` + ``dask worker`` subprocesses; the worker (and its nanny) SIGKILLed while
    it runs a task: the batch is given up ``no_worker_s`` later in one line (it waited forever)."""
    pytest.importorskip("distributed")
    from test_executor_dask import subprocess_cluster

    from musclesim.executor import ClusterLost
    from musclesim.executor.dask import DaskExecutor

    with subprocess_cluster(tmp_path, n_workers=1) as (scheduler, sched_file):
        ex = DaskExecutor(str(sched_file), timeout_s=TIMEOUT_S, no_worker_s=2.0)
        try:
            results = ex.map(sleeping_task, {"a": 0.0, "b": 120.0})
            assert next(results) == ("a", 0.0)
            worker = _session_peers(scheduler)
            assert len(worker) == 1
            t0 = time.monotonic()
            for pid in worker:
                os.killpg(pid, signal.SIGKILL)
            with pytest.raises(ClusterLost, match=r"no Dask worker was connected to the scheduler at .* for 2 s, "
                                                  r"with 1 of 2 tasks of the batch unfinished"):
                next(results)
            assert time.monotonic() - t0 < 30
        finally:
            ex.close()


def _session_peers(scheduler: subprocess.Popen) -> list[int]:
    """The ``dask worker`` process started beside ``scheduler`` by ``subprocess_cluster`` (its own session)."""
    out = []
    for d in Path("/proc").iterdir():
        if d.name.isdigit() and int(d.name) != scheduler.pid:
            try:
                cmd = (d / "cmdline").read_bytes().split(b"\0")
                fields = (d / "stat").read_text().rsplit(")", 1)[1].split()
            except OSError:
                continue
            if b"worker" in cmd and b"dask" in cmd and int(fields[3]) == int(d.name) and int(fields[1]) == os.getpid():
                out.append(int(d.name))
    return out


# ---- 7. huxley_thesis with a prescribed activation -----------------------------------------------------
def test_32_07_huxley_thesis_follows_a_prescribed_activation_step_like_huxley():
    """Activation 0 -> 1 at 0.1 s, isometric from a slack tendon: huxley's force rises to f_max; the
    thesis scheme's must rise too (it stayed 0 for ever while F_CE said f_max), to the same
    permanent offset as with an excitation (its documented drift, test_huxley_thesis), and a step
    from 0.01 must not shorten the CE 1/0.01 times too far (12 f_max)."""
    t = np.arange(0.0, 0.3, 5e-4)
    act = (t > 0.1) * 1.0
    hux = simulate(create("huxley"), t, 0.32, activation=act)
    assert hux.force[-1] == pytest.approx(1.0, abs=0.01)         # f_max = 1 N
    th = simulate(create("huxley_thesis"), t, 0.32, activation=act)
    assert th.force[t < 0.1].max() == 0.0 and th.force[-1] > 0.9 * hux.force[-1]
    exc = simulate(create("huxley_thesis"), t, 0.32, excitation=act)
    assert th.force[-1] == pytest.approx(exc.force[-1], rel=0.02)
    small = simulate(create("huxley_thesis"), t, 0.32, activation=np.where(t > 0.1, 1.0, 0.01))
    assert small.force.max() < 1.05 * th.force.max()


# ---- 8, 12. the physical-validity guard (mechanism f) ------------------------------------------------------
def test_32_08_a_blown_up_standalone_run_raises_with_time_and_quantity():
    t = np.arange(0.0, 2.0, 0.02)                                 # dt = 20 ms: huxley_dm's explicit moments blow up
    with pytest.raises(FloatingPointError, match=r"huxley_dm muscle: \w+ = .* N, more than 10 x f_max = 10 N at "
                                                 r"t = [0-9.]+ s \(step \d+\)"):
        simulate(create("huxley_dm"), t, 0.32 + 2e-4 * np.arange(t.size), excitation=1.0)
    r = simulate(create("huxley_dm"), np.arange(0.0, 0.2, 1e-4), 0.32, excitation=1.0)  # a sane run passes
    assert np.isfinite(r.stiffness).all() and np.abs(r.force).max() <= 1.0


def test_32_12_mujoco_resetting_an_unstable_simulation_is_an_error():
    from musclesim.sim import Event, MuscleError, Simulation, rollout

    sim = Simulation.load("arm_2dof_ball", kind="hill_simple")
    with pytest.raises(MuscleError, match=r"MuJoCo found the simulation unstable after t = 0.25 s \(bad q"):
        rollout(sim, 0.5, events=[Event(0.25, dqvel={"shoulder": 1000.0})])
    sim.reset()
    rec = rollout(sim, 0.05)                                     # reset() recovers; a sane rollout passes
    assert np.isfinite(rec.t).all() and rec.t[-1] == pytest.approx(0.05)


# ---- 9. results do not depend on the worker count ------------------------------------------------------------
def test_32_09_one_and_two_workers_give_identical_fits(tmp_path, capsys, wrist_recording):
    """--workers 1 runs in this process, whose BLAS is multithreaded; worker processes use one
    thread: the fits differed in the 6th digit. Every engine pins BLAS to one thread per task."""
    _, rec = wrist_recording
    fits = []
    for workers in (1, 2):
        out = tmp_path / f"w{workers}"
        rc, _, err = run_cli(capsys, "fit", rec, "--out", out, "--starts", "2", "--workers", workers, "--no-progress")
        assert rc == 0, err
        fit = json.loads((out / "fit.json").read_text())
        for s in fit["subjects"].values():
            s.pop("wall_seconds")                                # the one field that may differ
        fits.append(fit["subjects"])
    assert fits[0] == fits[1]                                    # every estimate, bit for bit


def _blas_threads(_) -> int:
    from threadpoolctl import threadpool_info

    return max((p["num_threads"] for p in threadpool_info() if p["user_api"] == "blas"), default=1)


def test_32_09_every_engine_runs_its_tasks_with_one_blas_thread():
    """Where this process's BLAS has more than one thread (the fits above can agree anyway, when a
    problem is too small for BLAS to split): a task sees one thread whichever engine runs it."""
    from musclesim.executor import get_executor

    if _blas_threads(None) < 2:
        pytest.skip("this process's BLAS has one thread already")
    for workers in (1, 2):
        with get_executor("local", workers=workers) as ex:
            assert {n for _, n in ex.map(_blas_threads, {"a": 0, "b": 1})} == {1}, workers
    assert _blas_threads(None) >= 2                              # restored after the tasks


# ---- 17, 24. task records validated line by line (mechanism h) ---------------------------------------------
@pytest.mark.parametrize("edit,says", [
    ("stable_yes", 'stable = "yes", expected true or false'),
    ("no_config", "holds 3 task(s) but no __config__ line"),
    ("bad_utf8", "line 2: not UTF-8 text"),
    ("result_null", "has no result (null)"),
    ("not_json", "line 2: not a JSON line"),
])
def test_32_17_24_a_tampered_task_record_is_refused_by_line(tmp_path, edit, says):
    from musclesim.executor import RecordError, TaskRecord
    from musclesim.experiments.exp2.protocol import RECORD_SCHEMA

    path = _fake_record(tmp_path / "tasks.jsonl", 3, config=edit != "no_config")
    lines = path.read_bytes().split(b"\n")
    k = 1 if edit != "no_config" else 0
    if edit == "stable_yes":
        lines[k + 1] = lines[k + 1].replace(b"true", b'"yes"')
    elif edit == "bad_utf8":
        lines[k] = lines[k][:-2] + b"\xff\xfe}}"
    elif edit == "result_null":
        lines[k] = json.dumps({"key": "hill_simple/r/0.000000000", "result": None}).encode()
    elif edit == "not_json":
        lines[k] = b"{not json"
    path.write_bytes(b"\n".join(lines))
    data = path.read_bytes()
    with pytest.raises(RecordError, match=rf"{re.escape(str(path))}.*{re.escape(says)}"):
        with TaskRecord(path, schema=RECORD_SCHEMA) as rec:
            rec.bind_config("0123456789abcdef", "configuration of exp2a.toml")
    assert path.read_bytes() == data


def test_32_24_a_torn_last_line_is_still_a_killed_run_not_an_error(tmp_path):
    from musclesim.executor import TaskRecord

    path = _fake_record(tmp_path / "tasks.jsonl", 3)
    path.write_bytes(path.read_bytes() + b'{"key": "hill_simple/r/0.9000')   # SIGKILL mid-write
    with TaskRecord(path) as rec:
        assert len(rec) == 4                                    # __config__ and the 3 whole lines


def test_32_17_a_tampered_record_on_resume_is_one_line(tmp_path, capsys):
    out = tmp_path / "R"
    rec = _fake_record(tmp_path / ".R.tasks" / "exp2a" / "tasks.jsonl", 2)
    rec.write_bytes(rec.read_bytes().replace(b"true", b'"yes"', 1))
    rc, _, err = run_cli(capsys, "run", "exp2a", "--quick", "--muscle", "hill_simple", "--no-progress",
                         "--workers", "1", "--resume", out)
    assert rc == 2 and 'stable = "yes", expected true or false' in one_line_error(err)


# ---- 20, 21, 22, 32. the error boundary: the machine's faults are one line (mechanism g) --------------------
def test_32_22_an_out_name_too_long_is_one_line(tmp_path, capsys):
    out = tmp_path / ("x" * 300)
    rc, _, err = run_cli(capsys, "run", "exp1a", "--quick", "--no-progress", "--workers", "1", "--out", out)
    line = one_line_error(err)
    assert rc in (1, 2) and "name too long" in line.lower() and "choose a" in line


def test_32_32_an_out_through_a_symlink_loop_is_one_line(tmp_path, capsys):
    (tmp_path / "a").symlink_to(tmp_path / "b")
    (tmp_path / "b").symlink_to(tmp_path / "a")
    rc, _, err = run_cli(capsys, "run", "exp1a", "--quick", "--no-progress", "--workers", "1",
                         "--out", tmp_path / "a" / "r")
    line = one_line_error(err)
    assert rc in (1, 2) and "symbolic links" in line and "File exists" not in line


@pytest.mark.parametrize("fault", ["enospc", "broken_pool"])
def test_32_20_21_disk_full_and_a_killed_worker_are_one_line(tmp_path, capsys, monkeypatch, fault):
    import errno as errno_mod
    from concurrent.futures.process import BrokenProcessPool

    from musclesim.experiments import exp1a

    def fails(*a, **kw):
        if fault == "enospc":
            raise OSError(errno_mod.ENOSPC, "No space left on device", str(tmp_path / "x.csv"))
        raise BrokenProcessPool("A process in the process pool was terminated abruptly")
    monkeypatch.setattr(exp1a, "run", fails)
    rc, _, err = run_cli(capsys, "run", "exp1a", "--quick", "--no-progress", "--workers", "1", "--out", tmp_path / "r")
    line = one_line_error(err)
    assert rc == 1
    assert ("the disk is full" in line) if fault == "enospc" else ("a worker process died" in line)
    assert sorted(p.name for p in tmp_path.iterdir()) == []


# ---- 23. MUJOCO_GL that MuJoCo does not know: only rendering fails --------------------------------------------
def test_32_23_a_bogus_mujoco_gl_breaks_only_rendering(tmp_path):
    env = {**os.environ, "MUJOCO_GL": "bogus"}
    ok = subprocess.run([sys.executable, "-m", "musclesim", "list"], capture_output=True, text=True, cwd=ROOT,
                        env=env, timeout=300)
    assert ok.returncode == 0 and "exp1a" in ok.stdout and "Traceback" not in ok.stderr, ok.stderr
    bad = subprocess.run([sys.executable, "-m", "musclesim", "render", "arm1dof-stabilise", "--quick", "--muscle",
                          "hill_simple", "--duration", "0.05", "--out", str(tmp_path / "x.gif")],
                         capture_output=True, text=True, cwd=ROOT, env=env, timeout=300)
    assert bad.returncode == 2 and "Traceback" not in bad.stderr, bad.stderr
    assert "MUJOCO_GL='bogus' is not a backend MuJoCo knows" in bad.stderr


# ---- 27. a damaged numba cache file heals itself --------------------------------------------------------------
def test_32_27_a_truncated_numba_cache_file_is_dropped_and_rebuilt(tmp_path):
    """A cached function (numba's cache=True, as every kernel) whose index and data files are cut to a
    third, as a full disk leaves them: with musclesim.muscles imported, the next process warns once,
    compiles again and rewrites them; the one after is silent. (A tiny function in a private cache
    folder: a kernel's cold compile takes minutes.)"""
    (tmp_path / "tiny.py").write_text("from numba import njit\n\n@njit(cache=True)\n"
                                      "def f(x):\n    return 2.0 * x + 1.0\n")
    cache = tmp_path / "cache"
    code = "import musclesim.muscles, tiny; print(tiny.f(3.0))"
    env = {**os.environ, "NUMBA_CACHE_DIR": str(cache), "PYTHONPATH": str(tmp_path)}

    def run():
        return subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env, timeout=300)
    first = run()
    assert first.returncode == 0 and first.stdout.strip() == "7.0", first.stderr
    files = sorted(cache.rglob("tiny*.nb[ic]"))
    assert len(files) == 2
    for f in files:
        data = f.read_bytes()
        f.write_bytes(data[:len(data) // 3])
    second = run()
    assert second.returncode == 0 and "Traceback" not in second.stderr, second.stderr
    assert second.stdout == first.stdout
    assert second.stderr.count("was damaged") == 1 and "numba's cache file" in second.stderr
    third = run()
    assert third.returncode == 0 and "damaged" not in third.stderr and third.stdout == first.stdout


# ---- 13. a vector environment stays in step on a bad action -------------------------------------------------
def test_32_13_a_nan_action_steps_no_environment_of_the_vector():
    from musclesim.envs import load_vector

    with load_vector("arm1dof", "stabilise", 3, muscle="hill_simple", seeds=0) as vec:
        vec.reset()
        n = vec.action_spec().shape[1]
        before = [float(e.physics.data.time) for e in vec.envs]
        actions = np.full((3, n), 0.5)
        actions[1, 0] = np.nan
        with pytest.raises(ValueError, match=r"actions\[1, 0\] = nan: not finite .* no environment was stepped"):
            vec.step(actions)
        assert [float(e.physics.data.time) for e in vec.envs] == before
        vec.step(np.full((3, n), 0.5))
        assert len({float(e.physics.data.time) for e in vec.envs}) == 1


# ---- 26. a 5 000-digit --set value ----------------------------------------------------------------------------
def test_32_26_a_huge_set_value_is_one_line(tmp_path, capsys):
    rc, _, err = run_cli(capsys, "run", "exp1a", "--quick", "--no-progress", "--out", tmp_path / "R",
                         "--set", "simulation.dt=" + "1" * 5000)
    assert rc == 2 and "the value has 5000 characters, more than 200" in one_line_error(err)
    assert list(tmp_path.iterdir()) == []


# ---- 33. a fit stopped before any subject finished -------------------------------------------------------------
def test_32_33_a_fit_stopped_before_any_subject_offers_no_resume(tmp_path, capsys, monkeypatch, wrist_recording):
    import musclesim.wrist.fitset as fitcmd

    _, rec = wrist_recording

    def stop(args):
        raise KeyboardInterrupt
    monkeypatch.setattr(fitcmd, "fit_subject_task", stop)
    out = tmp_path / "fit"
    rc, _, err = run_cli(capsys, "fit", rec, "--out", out, "--starts", "1", "--workers", "1", "--no-progress")
    assert rc == 130 and "Traceback" not in err
    assert "--resume" not in err and "kept" not in err
    assert err.strip().splitlines()[-1] == f"musclesim: interrupted; nothing was written to {out}"


# ---- 36. the Python API's messages ---------------------------------------------------------------------------
def test_32_36_rollout_and_set_state_say_what_is_wrong():
    from musclesim.sim import Simulation, rollout

    sim = Simulation.load("arm_2dof_ball", kind="hill_simple")
    with pytest.raises(ValueError, match=r"duration = nan s: must be a finite number > 0"):
        rollout(sim, float("nan"))
    with pytest.raises(ValueError, match=r"duration = 10000000.0 s is .* steps .* more than the 5000000"):
        rollout(sim, 1e7)
    with pytest.raises(ValueError, match=r"excitation has 2 values; expected one per muscle \(6\)"):
        rollout(sim, 0.01, excitation=[0.1, 0.2])
    with pytest.raises(TypeError, match=r"set_state\(\) takes the SimState that get_state\(\) returned, not a ndarray"):
        sim.set_state(np.zeros(10))


# ---- 15. plausibility bounds for every number a user sets (mechanism e) -------------------------------------
@pytest.mark.parametrize("argv,says", [
    (["exp1a", "--muscle", "hill_simple", "--set", "spec.*.f_max=1e308"],
     "HillParams.f_max = 1e+308: implausibly large: the magnitude of a number in N may be at most 1e+06 N"),
    (["exp1a", "--muscle", "huxley", "--set", "spec.*.f1=1e300"],
     "HuxleyParams.f1 = 1e+300: implausibly large: the magnitude of a number in 1/s may be at most 1e+06 1/s"),
    (["exp1a", "--muscle", "hill_simple", "--set", "excitation.t_on=100"],
     "excitation.t_on = 100 s is after the simulation ends"),
    (["exp1a", "--muscle", "hill_simple", "--set", "output.detail=[2.1, 2.0]"],
     "output.detail window [2.1, 2] s is reversed"),
    (["exp1a", "--muscle", "hill_simple", "--set", "output.detail=[50.0, 60.0]"],
     "output.detail window [50, 60] s starts after the simulation ends"),
    (["exp2a", "--muscle", "hill_simple", "--set", "excitation.t_on=1000"],
     "key 'excitation.t_on' = 1000.0 s: at or after the end of every simulation (stability.t_end = 2 s)"),
], ids=["f_max_1e308", "f1_1e300", "t_on_after_t_end", "detail_reversed", "detail_outside", "exp2_t_on"])
def test_32_15_an_implausible_value_is_refused_before_any_work(tmp_path, capsys, argv, says):
    t0 = time.monotonic()
    rc, _, err = run_cli(capsys, "run", *argv, "--quick", "--no-progress", "--workers", "1", "--out", tmp_path / "R")
    assert rc == 2 and says in one_line_error(err)
    assert list(tmp_path.iterdir()) == [] and time.monotonic() - t0 < 30


def test_32_15_a_ramp_at_1e9_m_per_s_is_refused(tmp_path, capsys, monkeypatch):
    text = registry.scenario_file("exp1a").read_text()
    assert "velocity = 0.080" in text
    bad = tmp_path / "exp1a.toml"
    bad.write_text(text.replace("velocity = 0.080", "velocity = 1e9", 1))
    monkeypatch.setattr(registry, "scenario_file", lambda name: bad)
    rc, _, err = run_cli(capsys, "run", "exp1a", "--quick", "--out", tmp_path / "o")
    line = one_line_error(err)
    assert rc == 2 and line.startswith(f"musclesim: error: {bad}: key 'ramps[0].velocity' = 1000000000.0: ") \
        and "at most 100 m/s" in line


def test_32_15_a_model_spec_value_is_bounded(tmp_path):
    from musclesim.sim import SpecError, read_spec, spec_path
    from musclesim.resources import model_path

    src = spec_path(model_path("arm_2dof_ball"))
    text = src.read_text()
    assert "L_sh = " in text
    bad = tmp_path / src.name
    bad.write_text("\n".join("L_sh = 1e9" if ln.startswith("L_sh = ") else ln for ln in text.splitlines()) + "\n")
    with pytest.raises(SpecError, match=r"L_sh = 1000000000.0: implausibly large"):
        read_spec(bad)


@pytest.mark.parametrize("argv,says", [
    (["fit", "rec.csv", "--out", "F", "--starts", "1000000000"], "--starts 1000000000: allowed range is [1, 1000]"),
    (["run", "wrist", "--quick", "--subjects", "1", "--noise", "1e6"], "--noise 1e6: allowed range is [0, 10] N m"),
], ids=["starts", "noise"])
def test_32_15_command_line_numbers_are_bounded(tmp_path, capsys, monkeypatch, argv, says):
    monkeypatch.chdir(tmp_path)
    write_csv(tmp_path / "rec.csv", recording_rows())
    rc, _, err = run_cli(capsys, *argv)
    assert rc == 2 and says in one_line_error(err)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["rec.csv"]


def test_32_15_every_shipped_value_is_within_the_bounds():
    """The bounds refuse nothing that ships: every scenario (default, --quick, --full), every model
    with every muscle kind, the ensemble table."""
    from musclesim import resources
    from musclesim.experiments import ensemble
    from musclesim.muscles import KINDS
    from musclesim.sim import Simulation

    for name in registry.PROTOCOLS:
        for kw in ({}, {"quick": True}, {"full": True}):
            registry.load(name, **kw)
    ensemble.load_table()
    for model in resources.list_models():
        for kind in KINDS:
            Simulation.load(model, kind=kind).close()


# ---- 16. a --set parameter that no model of the run reads ----------------------------------------------------
@pytest.mark.parametrize("argv,says", [
    (["exp1a", "--muscle", "hill_simple", "--set", "spec.*.l_se_slack=10"],
     "--set spec.*.l_se_slack=10: no model of this run reads l_se_slack (model hill_simple (hill_simple): the "
     "rigid tendon's length is l_t = 0.05322 m)"),
    (["exp2a", "--muscle", "hill_simple", "--set", "spec.*.se_strain=0.1"],
     "--set spec.*.se_strain=0.1: no model of this run reads se_strain (model hill_simple (hill_simple): the "
     "tendon is rigid"),
], ids=["exp1a_l_se_slack", "exp2a_se_strain"])
def test_32_16_a_setting_that_changes_nothing_is_refused(tmp_path, capsys, argv, says):
    rc, _, err = run_cli(capsys, "run", *argv, "--quick", "--no-progress", "--workers", "1", "--out", tmp_path / "R")
    assert rc == 2 and says in one_line_error(err)
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize("kind,options", [
    ("hill_simple", {"l_t": 0.05}), ("huxley", {"tendon": "rigid", "l_t": 0.05}),
    ("hill_expanded", {"parallel_element": False, "force_length": False, "force_velocity": False}),
    ("huxley_dm", {"parallel_element": False}), ("hill_srs", {}), ("huxley", {}),
])
def test_32_16_the_parameters_declared_unused_change_no_output(kind, options):
    """Independent of the declaration: each parameter ``unused_parameters`` names, changed by 10 %
    (or to the other curve), leaves every output of a stretch-and-excite run bit-identical."""
    from musclesim.muscles import unused_parameters

    t = np.arange(0.0, 0.2, 5e-4)
    l = 0.32 + 0.01 * np.sin(20.0 * t)
    u = (t > 0.05) * 1.0
    m = create(kind, **options)
    base = simulate(m, t, l, excitation=u)
    unused = unused_parameters(m.params)
    assert ("l_t" in unused) == (m.params.tendon == "compliant")
    for name in unused:
        v = getattr(m.params, name)
        new = ("exponential" if v == "thelen" else "thelen") if isinstance(v, str) else 0.03 if v is None else 0.9 * v
        r = simulate(create(kind, **{**options, name: new}), t, l, excitation=u)
        for col in ("force", "f_ce", "f_pe", "f_se", "l_ce", "v_ce", "stiffness", "activation"):
            assert np.array_equal(getattr(r, col), getattr(base, col)), (name, col)


# ---- 18, 19. what can be checked without simulating is checked before any work (mechanism d) --------------------
@pytest.mark.parametrize("argv,says", [
    (["exp1a", "--muscle", "hill_expanded", "--set", "spec.*.l_se_slack=10"],
     "run 'hill_expanded' (model hill_expanded): the MTC length reaches 0.240112 m, not more than the tendon slack "
     "length l_se_slack = 10 m"),
    (["exp1a", "--muscle", "hill_simple", "--set", "spec.*.l_t=10"],
     "run 'hill_simple' (model hill_simple): the MTC length reaches 0.240112 m, not more than the rigid tendon's "
     "length l_t = 10 m"),
    (["exp2a", "--muscle", "hill_simple", "--set", 'perturbation.joint="nosuch"'],
     "key 'perturbation.joint' = 'nosuch': model 'arm_1dof_ball' has no such joint; its joints: shoulder"),
    (["exp2a", "--muscle", "hill_simple", "--set", "arm.ball_site=nosuch"],
     "key 'arm.ball_site' = 'nosuch': model 'arm_1dof_ball' records no such site"),
], ids=["tendon_longer_than_mtc", "rigid_tendon_longer_than_mtc", "no_such_joint", "no_such_site"])
def test_32_18_19_a_bad_setting_is_one_line_before_any_work(tmp_path, capsys, argv, says):
    t0 = time.monotonic()
    rc, _, err = run_cli(capsys, "run", *argv, "--quick", "--no-progress", "--workers", "2", "--out", tmp_path / "R")
    line = one_line_error(err)
    assert rc == 2 and says in line and line.startswith("musclesim: error: ")
    assert list(tmp_path.iterdir()) == [] and time.monotonic() - t0 < 30


def test_32_18_a_ramp_below_the_tendon_is_refused_naming_the_file(tmp_path, capsys, monkeypatch):
    text = registry.scenario_file("exp1a").read_text()
    assert "velocity = -0.080" in text
    bad = tmp_path / "exp1a.toml"
    bad.write_text(text.replace("velocity = -0.080", "velocity = -0.90", 1))
    monkeypatch.setattr(registry, "scenario_file", lambda name: bad)
    rc, _, err = run_cli(capsys, "run", "exp1a", "--quick", "--muscle", "hill_expanded", "--out", tmp_path / "o")
    line = one_line_error(err)
    assert rc == 2 and line.startswith(f"musclesim: error: {bad}: run 'hill_expanded' (model hill_expanded): the "
                                       f"MTC length reaches ") and "not more than the tendon slack length" in line


def test_32_18_a_rest_length_below_the_tendon_names_the_muscle():
    from musclesim.sim import Simulation, SpecError

    with pytest.raises(SpecError, match=r"\[\[muscle\]\] 'm1': muscle kind 'hill_expanded': l_rest = 0.001 m is "
                                        r"not more than the tendon slack length"):
        Simulation.load("arm_2dof_ball", kind="hill_expanded", overrides={"*": {"l_rest": 0.001}})


def test_32_06_18_a_suite_preflights_every_part(tmp_path, capsys, monkeypatch):
    """The suite's last-but-one part (exp3) is made to fail its preflight: nothing of exp1a... runs."""
    from musclesim.experiments import exp1a, protocol

    ran = []
    monkeypatch.setattr(exp1a, "run", lambda *a, **k: ran.append("exp1a"))
    real = protocol.preflight

    def failing(module, cfg, variants):
        real(module, cfg, variants)
        if module.__name__.endswith("exp3"):
            raise registry.UserError("exp3: preflight failed")
    monkeypatch.setattr("musclesim.app.runner.preflight", failing)
    rc, _, err = run_cli(capsys, "run", "thesis", "--quick", "--no-progress", "--out", tmp_path / "R")
    assert rc == 2 and "exp3: preflight failed" in one_line_error(err) and ran == []


# ---- 25. render of a damaged recording ------------------------------------------------------------------------
def test_32_25_a_damaged_recording_is_one_line(tmp_path, capsys):
    from musclesim.io import UserError
    from musclesim.render.video import load_recording

    good = dict(t=np.array([0.0, 0.01, 0.02]), qpos=np.zeros((3, 1)), act=np.zeros((3, 2)), force=np.zeros((3, 2)),
                muscle_names=np.array(["a", "b"]), tendons=np.array(["ta", "tb"]), model=np.array("arm_1dof_ball"))
    np.savez(tmp_path / "ok.npz", **good)
    assert load_recording(tmp_path / "ok.npz").t.size == 3
    np.savez(tmp_path / "nan.npz", **{**good, "t": np.array([0.0, np.nan, 0.02])})
    with pytest.raises(UserError, match=r"nan.npz: t\[1\] is not finite"):
        load_recording(tmp_path / "nan.npz")
    np.savez(tmp_path / "short.npz", **{**good, "act": np.zeros((2, 2))})
    with pytest.raises(UserError, match=r"act has shape \(2, 2\), expected \(3, 2\)"):
        load_recording(tmp_path / "short.npz")
    for name, data in (("text.npz", b"t,qpos\n0,1\n"), ("binary.npz", bytes(range(256)))):
        (tmp_path / name).write_bytes(data)
        rc, _, err = run_cli(capsys, "render", tmp_path / name, "--out", tmp_path / "x.gif")
        assert rc == 2 and f"{tmp_path / name}: not an .npz file (not a zip archive)" in one_line_error(err)
    assert not (tmp_path / "x.gif").exists()


# ---- 28. a --policy that raises or has the wrong signature ------------------------------------------------------
@pytest.mark.parametrize("policy,says", [
    ("badpolicy:act", "--policy badpolicy:act: calling it on the first time step raised RuntimeError: no model "
                      "loaded (a policy is a function f(time_step) -> action"),
    ("os:system", "--policy os:system: calling it on the first time step raised TypeError"),
    ("badpolicy:wrong_shape", "--policy badpolicy:wrong_shape: returned shape (7,) at step 0; expected an action "
                              "of shape (2,)"),
], ids=["raises", "wrong_signature", "wrong_shape"])
def test_32_28_a_policy_that_fails_is_one_line(tmp_path, capsys, monkeypatch, policy, says):
    (tmp_path / "badpolicy.py").write_text("import numpy as np\n\ndef act(ts):\n    raise RuntimeError('no model "
                                           "loaded')\n\ndef wrong_shape(ts):\n    return np.zeros(7)\n")
    monkeypatch.chdir(tmp_path)
    rc, _, err = run_cli(capsys, "render", "arm1dof-stabilise", "--quick", "--muscle", "hill_simple", "--duration",
                         "0.05", "--policy", policy, "--out", tmp_path / "x.gif")
    assert rc == 2 and says in one_line_error(err)
    assert not (tmp_path / "x.gif").exists()


# ---- 29. closing an environment frees its simulation slot -------------------------------------------------------
def test_32_29_closed_environments_free_their_slots():
    from musclesim.envs import load, load_vector
    from musclesim.sim.native import MAX_SLOTS, free_slots

    before = free_slots()
    kept = []
    for _ in range(MAX_SLOTS + 4):                               # references kept: only close() can free them
        env = load("arm1dof", "stabilise", muscle="hill_simple")
        env.reset()
        env.close()
        kept.append(env)
    assert free_slots() == before
    with pytest.raises(ValueError, match=rf"n = 300: more environments than the {before} simulations that can "
                                         rf"still be live at once \(at most {MAX_SLOTS}"):
        load_vector("arm1dof", "stabilise", 300, muscle="hill_simple")
    assert free_slots() == before


# ---- 31. a Dask address that cannot be a scheduler: at once, nothing left behind ---------------------------------
def test_32_31_a_bad_dask_address_is_refused_at_once(tmp_path, capsys):
    pytest.importorskip("distributed")
    import socket

    with socket.socket() as s:                                   # a port where nothing listens
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    for address, says in (("not a url", "--address not a url: not a scheduler address (tcp://HOST:PORT"),
                          (f"tcp://127.0.0.1:{port}", f"nothing listens at 127.0.0.1:{port} (connection refused)")):
        t0 = time.monotonic()
        rc, _, err = run_cli(capsys, "run", "exp1a", "--quick", "--no-progress", "--executor", "dask", "--address",
                             address, "--out", tmp_path / "R")
        assert rc == 2 and says in one_line_error(err)
        assert time.monotonic() - t0 < 10
        assert list(tmp_path.iterdir()) == []                    # no empty .R.tasks folder


# ---- 34. --force over a tree this user cannot remove -------------------------------------------------------------
def test_32_34_force_over_a_read_only_tree_is_refused_before_anything_moves(tmp_path, capsys, monkeypatch,
                                                                            exp1a_result):
    """As a user who cannot remove the files of ``R/series`` (simulated: the tests may run as root,
    whom the kernel lets remove anything): refused up front, R as it was, no hidden ``.R.old-PID``."""
    d = tmp_path / "R"
    shutil.copytree(exp1a_result, d)
    before = snapshot(d)
    real = os.access
    monkeypatch.setattr(os, "access", lambda p, mode, **kw: False if Path(p) == d / "series" else real(p, mode, **kw))
    rc, _, err = run_cli(capsys, "run", "exp1a", "--quick", "--no-progress", "--workers", "1", "--force", "--out", d)
    assert rc == 2 and f"--out {d}: cannot be replaced: {d / 'series'} is read-only for you" in one_line_error(err)
    assert snapshot(d) == before
    no_temporary_folders(tmp_path)


# ---- 35 and item 4: stderr is clean -------------------------------------------------------------------------------
def test_32_35_mujoco_instability_warnings_are_not_printed(tmp_path):
    """MuJoCo's "WARNING: Nan, Inf or huge value" lines (and its MUJOCO_LOG.TXT) after a large kick:
    the MuscleError says it; nothing else reaches stdout, stderr or the folder."""
    code = textwrap.dedent("""
        from musclesim.sim import Event, MuscleError, Simulation, rollout
        from musclesim.sim.binding import MUJOCO_WARNINGS
        sim = Simulation.load("arm_2dof_ball", kind="hill_simple")
        try:
            rollout(sim, 0.5, events=[Event(0.25, dqvel={"shoulder": 1000.0})])
        except MuscleError as exc:
            assert "unstable" in str(exc)
        assert any("The simulation is unstable" in w for w in MUJOCO_WARNINGS), list(MUJOCO_WARNINGS)
        """)
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=tmp_path, timeout=300)
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout == "" and "WARNING" not in proc.stderr, proc.stderr
    assert list(tmp_path.iterdir()) == []                        # no MUJOCO_LOG.TXT


def test_32_35_a_missing_gl_library_is_one_line_without_a_del_traceback(tmp_path):
    import ctypes.util

    if ctypes.util.find_library("OSMesa"):
        pytest.skip("OSMesa is installed here: its failure cannot be provoked")
    env = {**os.environ, "MUJOCO_GL": "osmesa", "PYOPENGL_PLATFORM": "osmesa"}
    proc = subprocess.run([sys.executable, "-m", "musclesim", "render", "arm1dof-stabilise", "--quick", "--muscle",
                           "hill_simple", "--duration", "0.05", "--out", str(tmp_path / "x.gif")],
                          capture_output=True, text=True, cwd=ROOT, env=env, timeout=300)
    assert proc.returncode == 2 and "Exception ignored" not in proc.stderr and "Traceback" not in proc.stderr
    assert [ln for ln in proc.stderr.splitlines() if ln.strip()] == \
        [ln for ln in proc.stderr.splitlines() if ln.startswith("musclesim: ")], proc.stderr


def test_32_35_a_normal_run_prints_only_its_own_lines(tmp_path):
    proc = subprocess.run([sys.executable, "-m", "musclesim", "run", "exp2a", "--quick", "--muscle", "hill_simple",
                           "--no-progress", "--workers", "1", "--out", str(tmp_path / "R")],
                          capture_output=True, text=True, cwd=tmp_path, timeout=600)
    assert proc.returncode == 0, proc.stderr
    assert all(ln.startswith("musclesim") for ln in proc.stderr.splitlines() if ln.strip()), proc.stderr
    assert sorted(p.name for p in tmp_path.iterdir()) == ["R"]


@pytest.mark.parametrize("env,says", [
    ({"MUJOCO_GL": "glfw"}, "GLFW renders into a window and needs a display"),
    ({"MUJOCO_GL": "egl", "PYOPENGL_PLATFORM": "osmesa"},
     "PYOPENGL_PLATFORM='osmesa' and MUJOCO_GL='egl' disagree"),
], ids=["glfw_headless", "pyopengl_platform_mismatch"])
def test_32_23_a_backend_that_cannot_render_here_is_one_line(tmp_path, env, says):
    base = {k: v for k, v in os.environ.items() if k not in ("DISPLAY", "WAYLAND_DISPLAY", "PYOPENGL_PLATFORM")}
    env = {**base, **env}
    ok = subprocess.run([sys.executable, "-m", "musclesim", "list"], capture_output=True, text=True, cwd=ROOT,
                        env=env, timeout=300)
    assert ok.returncode == 0 and "exp1a" in ok.stdout and ok.stderr.strip() == "", ok.stderr
    for argv in (["render", "arm1dof-stabilise", "--quick", "--muscle", "hill_simple", "--duration", "0.05", "--out",
                  str(tmp_path / "x.gif")],
                 ["run", "exp2a", "--quick", "--muscle", "hill_simple", "--video", "--out", str(tmp_path / "R")]):
        bad = subprocess.run([sys.executable, "-m", "musclesim", *argv], capture_output=True, text=True, cwd=ROOT,
                             env=env, timeout=300)
        lines = [ln for ln in bad.stderr.splitlines() if ln.strip()]
        assert bad.returncode == 2 and len(lines) == 1 and says in lines[0], bad.stderr
    assert list(tmp_path.iterdir()) == []
