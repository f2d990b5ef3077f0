"""The ``musclesim`` command: list, run and report scenarios.

::

    musclesim list
    musclesim run SCENARIO [--muscle huxley|hill_expanded|hill_simple|all] [--out DIR] [--quick | --full]
                           [--seed N] [--workers N] [--force] [--resume DIR] [--max-sims N]
                           [--executor local|dask] [--address tcp://HOST:PORT] [--ensemble N]
    musclesim report DIR... [--out FILE]
    musclesim convert IN.xml|MYO_SIM_NAME -o OUT.xml [--kind KIND|FILE.toml] [--substeps auto|N] [--force]
    musclesim fit RECORDINGS --out DIR [--workers N] [--starts N] [--seed N] [--solver trf|lsmr] [--force]
                                   [--resume]
                                   [--executor local|dask] [--address tcp://HOST:PORT]
    musclesim render TARGET [--muscle M] [--camera NAME] [--out FILE.mp4|.gif] [--fps N] [--width W --height H]
                            [--force] ...      (musclesim.render.command; `run ... --video` too)
    musclesim render --model FILE.xml|MYO_SIM_NAME [--muscle M] [--out FILE] [--duration S] [--seed N] ...

``main(argv)`` returns the exit status: 0 success, 2 bad input (one line on stderr, no traceback),
130 interrupted (Ctrl-C), 143 terminated (SIGTERM, handled like Ctrl-C): nothing is left that looks
like a finished result, and the message says how to continue with ``--resume`` where a task record was kept.

Imports: the modules that import ``mujoco`` (the registry, runner, report, fit and synthetic
commands) are imported inside the command functions, after ``main`` has called
:func:`musclesim.render.gl.configure`: ``MUJOCO_GL`` must be set before the first ``import mujoco``.
Everything imported at the top is free of mujoco.
"""

from __future__ import annotations

import argparse
import errno
import os
import signal
import sys
import threading
from concurrent.futures.process import BrokenProcessPool
from pathlib import Path

import musclesim

from ..executor import EXECUTORS, TaskRecord, check_address, check_available, default_workers
from ..experiments.variants import MUSCLE_CHOICES
from ..io import UserError, folders_locked, read_summary, refuse_input_as_output
from ..render import command as render_command
from ..render import gl
from . import convertcmd
from . import options as opt
from .options import argtype

__all__ = ["main", "build_parser"]

EXIT_OK, EXIT_FAILED, EXIT_USAGE, EXIT_INTERRUPTED, EXIT_TERMINATED = 0, 1, 2, 130, 143


class _Parser(argparse.ArgumentParser):
    """argparse that raises instead of printing usage and exiting, so main() reports one line."""

    def error(self, message: str):  # type: ignore[override]
        raise UserError(f"{message} (see '{self.prog} --help')")


def build_parser() -> argparse.ArgumentParser:
    """The ``musclesim`` argument parser (every command and option; the CLI reference is generated from it)."""
    p = _Parser(prog="musclesim", description="Huxley and Hill muscle-tendon models: thesis experiments.")
    p.add_argument("--version", action="version", version=f"musclesim {musclesim.__version__}")
    sub = p.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)
    sub.required = True
    ls = sub.add_parser("list", help="every scenario with a one-line description, then the muscle kinds (--kinds: each kind described)")
    ls.add_argument("--kinds", action="store_true",
                    help="describe each muscle kind instead (the values of --muscle, envs' muscle=, render --muscle)")
    r = sub.add_parser("run", help="run a scenario (or 'thesis': all of them) into a results folder")
    r.add_argument("scenario", metavar="SCENARIO", help="a name from 'musclesim list'")
    r.add_argument("--muscle", default="all", metavar="|".join(MUSCLE_CHOICES),
                   help="run only this muscle kind (default: all)")
    r.add_argument("--out", type=Path, default=None, metavar="DIR",
                   help="results folder (default: results/SCENARIO-<timestamp>)")
    r.add_argument("--quick", action="store_true", help="reduced fidelity (coarser step, fewer runs) for tests")
    r.add_argument("--full", action="store_true",
                   help="the heavy version of scenarios that have one (exp3: more reaches, full optimiser budget, "
                        "5 %% sweep steps; docs/models.md, Experiment 3); the others run at default fidelity")
    r.add_argument("--seed", type=argtype(opt.seed, "--seed"), default=0, metavar="N",
                   help="seed recorded with the results (default 0)")
    r.add_argument("--workers", type=argtype(opt.count, "--workers"), default=None, metavar="N",
                   help="parallel processes (default: all cores); with --executor dask: Dask workers that "
                        "must have joined before the run starts (default 1)")
    add_executor_options(r)
    r.add_argument("--force", action="store_true", help="replace an existing results folder")
    r.add_argument("--resume", type=Path, default=None, metavar="DIR",
                   help="continue a stopped run into DIR from its task record, redoing nothing finished "
                        "(searching scenarios: exp2a, exp2b; and every --ensemble)")
    r.add_argument("--max-sims", type=argtype(opt.count, "--max-sims"), default=None, metavar="N",
                   help="stop after N new simulations of a searching scenario; continue with --resume")
    r.add_argument("--set", action="append", default=None, metavar="KEY=VALUE", dest="set",
                   help="change one value of the scenario file (dotted key, e.g. search.tolerance=0.01) or "
                        "of its muscles (spec.MUSCLE.PARAM or spec.*.PARAM, e.g. spec.*.f_max=2000); "
                        "repeatable, validated like the file, recorded in summary.json")
    r.add_argument("--ensemble", type=argtype(opt.count, "--ensemble", hi=10_000), default=None, metavar="N",
                   help="after the run, N variants with their uncertain muscle parameters drawn from "
                        "scenarios/ensemble.toml (variant i's draw from --seed and i, the same for every "
                        "muscle kind); every check gets the fraction of variants in which it holds with a "
                        "Wilson 95 %% interval (docs/ensembles.md). Resumable; runs on --executor")
    r.add_argument("--no-progress", action="store_true", help="no progress bars")
    # wrist only (musclesim.experiments.wrist): also write a synthetic recording set and its truth
    r.add_argument("--subjects", type=argtype(opt.count, "--subjects", hi=opt.MAX_SUBJECTS), default=None, metavar="N",
                   help="wrist: also write a synthetic recording set of N subjects (recordings.csv, truth.json)")
    r.add_argument("--repetitions", type=argtype(opt.count, "--repetitions", hi=100), default=None, metavar="R",
                   help="wrist --subjects: repetitions per condition (3)")
    r.add_argument("--noise", type=argtype(opt.amount, "--noise", unit="N m", hi=10.0), default=None, metavar="SIGMA",
                   help="wrist: torque noise sd in N m (default: scenarios/wrist.toml)")
    render_command.add_video_option(r)
    rep = sub.add_parser("report", help="rebuild figures and report.md from saved results, without simulating")
    rep.add_argument("dirs", nargs="+", type=Path, metavar="DIR")
    rep.add_argument("--out", type=Path, default=None, metavar="FILE",
                     help="report file (default: DIR/report.md for one DIR, ./report.md for several)")
    render_command.add_parser(sub)
    convertcmd.add_parser(sub)
    f = sub.add_parser("fit", help="estimate Huxley and hand parameters from wrist recordings (Vardy et al.)")
    f.add_argument("recordings", type=Path, metavar="RECORDINGS", help="CSV or Parquet (README: 'Wrist recordings')")
    f.add_argument("--out", type=Path, required=True, metavar="DIR", help="results folder")
    f.add_argument("--workers", type=argtype(opt.count, "--workers"), default=None, metavar="N",
                   help="parallel processes across subjects (default: all cores)")
    f.add_argument("--starts", type=argtype(opt.count, "--starts", hi=1000), default=None, metavar="N",
                   help="starts per subject (scenarios/wrist.toml)")
    f.add_argument("--seed", type=argtype(opt.seed, "--seed"), default=0, metavar="N",
                   help="seed of the random starts (0)")
    f.add_argument("--solver", choices=("trf", "lsmr"), default=None,
                   help="scipy's trust-region reflective with the exact (SVD, default) or the LSMR subproblem "
                        "solver; lsmr is ~2x faster on noisy data (docs/models.md, 'Wrist')")
    f.add_argument("--force", action="store_true", help="replace an existing results folder")
    f.add_argument("--resume", action="store_true",
                   help="continue a stopped fit into DIR, fitting only the subjects not yet recorded")
    f.add_argument("--no-progress", action="store_true", help="no progress bars")
    add_executor_options(f)
    return p


def _default_workers(a: argparse.Namespace) -> None:
    """--workers left out: all cores locally, one worker to wait for on a cluster."""
    local = getattr(a, "executor", "local") == "local"
    if a.workers is None:
        a.workers = 1 if not local else default_workers()
    elif local and a.workers > default_workers():
        print(f"musclesim: warning: --workers {a.workers} is more than the {default_workers()} core(s) this process "
              f"may use; the extra processes only share those cores", file=sys.stderr)


def _cmd_fit(a: argparse.Namespace) -> int:
    from .fitcmd import fit_recordings  # imports mujoco: after gl.configure() (module docstring)

    check_executor_options(a)
    _default_workers(a)
    out = fit_recordings(a.recordings, a.out, workers=a.workers, seed=a.seed, n_starts=a.starts, force=a.force,
                         progress=not a.no_progress, executor=a.executor, address=a.address, resume=a.resume,
                         solver=a.solver)
    r = read_summary(out)["results"]
    print(f"{out}: {r['n_subjects']} subject(s), {r['n_trials']} trial(s) fitted, {r['n_skipped']} skipped; VAF "
          f"{r['vaf_mean_pct']:.2f} % (min condition {r['vaf_min_condition_pct']:.2f} %); fit.json, report: "
          f"{out / 'report.md'}")
    return EXIT_OK


def add_executor_options(p: argparse.ArgumentParser) -> None:
    """``--executor local|dask`` and ``--address``: where the simulations of ``run`` (and fits) go."""
    p.add_argument("--executor", choices=EXECUTORS, default="local",
                   help="local: processes on this machine (default); dask: an existing Dask cluster "
                        "(pip install 'musclesim[dask]'; README, 'Running sweeps on a cluster')")
    p.add_argument("--address", default=None, metavar="tcp://HOST:PORT",
                   help="with --executor dask: the scheduler's address, or its --scheduler-file")


def check_executor_options(a: argparse.Namespace) -> None:
    """Refuse ``--address`` without ``--executor dask`` and the reverse, and an engine that is not
    installed (saying how to install it), before anything runs."""
    if a.executor == "dask" and not a.address:
        raise UserError("--executor dask needs --address tcp://HOST:PORT of a running Dask scheduler "
                        "(start one with 'dask scheduler'; README, 'Running sweeps on a cluster')")
    if a.address is not None and a.executor != "dask":
        raise UserError(f"--address {a.address}: only --executor dask connects to a cluster; "
                        f"add --executor dask or drop --address")
    check_available(a.executor)
    if a.executor == "dask":
        check_address(a.address)  # at once: distributed would retry a bad address for 60 s


def _cmd_list() -> int:
    from ..experiments import registry  # imports mujoco: after gl.configure() (module docstring)

    names = registry.names()
    width = max(len(n) for n in names)
    for n in names:
        print(f"{n:<{width}}  {registry.describe(n)}")
    from ..muscles import KINDS
    print(f"\nmuscle kinds: {', '.join(KINDS)} (described by: musclesim list --kinds)")
    return EXIT_OK


def _cmd_list_kinds() -> int:
    from ..muscles import KIND_SUMMARY, KINDS, params_class

    width = max(len(k) for k in KINDS)
    for k in KINDS:  # nothing is built, no kernel compiles
        print(f"{k:<{width}}  {KIND_SUMMARY[k]} (parameters: {params_class(k).__name__})")
    return EXIT_OK


def _cmd_run(a: argparse.Namespace) -> int:
    from ..experiments import registry  # these import mujoco: after gl.configure() (module docstring)
    from ..experiments.overrides import parse as parse_overrides
    from . import runner, synthetic

    scenario_names = registry.resolve(a.scenario)  # unknown name: fail before anything else
    render_command.check_video(a, scenario_names, registry.render_targets())
    if a.resume is not None and a.out is not None and Path(a.out) != Path(a.resume):
        raise UserError(f"--out {a.out} and --resume {a.resume} name different folders; give one")
    if a.max_sims is not None and a.max_sims < 1:
        raise UserError(f"--max-sims {a.max_sims}: must be at least 1")
    check_executor_options(a)
    _default_workers(a)
    overrides = parse_overrides(a.set)
    if a.subjects is not None or a.noise is not None or a.repetitions is not None:
        if a.scenario != "wrist":
            raise UserError("--subjects / --repetitions / --noise belong to scenario wrist only")
        if a.subjects is None:
            given = "--noise" if a.noise is not None else "--repetitions"
            raise UserError(f"{given} needs --subjects N (the synthetic recording set)")
        # every other option of run either applies to the synthetic set or is an error (never ignored)
        ignored = [flag for flag, given in (("--set", bool(overrides)), ("--ensemble", a.ensemble is not None),
                                             ("--resume", a.resume is not None), ("--max-sims", a.max_sims is not None),
                                             (f"--muscle {a.muscle}", a.muscle != "all"), ("--full", a.full),
                                             ("--video", bool(getattr(a, "video", None))))
                   if given]
        if ignored:
            raise UserError(f"{ignored[0]} does not apply to the synthetic recording set (--subjects): the wrist "
                            f"run with --subjects is one fresh run of its Huxley model; drop {ignored[0].split()[0]}")
        out = synthetic.run_with_synthetic(out=a.out, subjects=a.subjects, repetitions=a.repetitions or 3,
                                           noise=a.noise, seed=a.seed, workers=a.workers, force=a.force,
                                           quick=a.quick, progress=not a.no_progress, executor=a.executor,
                                           address=a.address)
        s = read_summary(out)
        print(f"{out}: {s['scenario']} done; synthetic recordings: {out / 'recordings.csv'}, truth: "
              f"{out / 'truth.json'}; report: {out / 'report.md'}")
        return EXIT_OK
    out = runner.run(runner.RunRequest(
        a.scenario, muscle=a.muscle, out=a.resume if a.resume is not None else a.out, quick=a.quick, full=a.full,
        seed=a.seed, workers=a.workers, force=a.force, progress=not a.no_progress, resume=a.resume is not None,
        max_sims=a.max_sims, executor=a.executor, address=a.address, overrides=overrides, ensemble=a.ensemble))
    s = read_summary(out)
    checks = s["checks"]
    held = sum(bool(c["holds"]) for c in checks)
    print(f"{out}: {s['scenario']} done in {s['wall_seconds']:.1f} s; {held} of {len(checks)} published "
          f"conclusions hold; report: {out / 'report.md'}")
    for video in render_command.video_after_run(a, out, scenario_names, registry.render_targets()):
        print(f"video: {video}")
    return EXIT_OK


def _cmd_report(a: argparse.Namespace) -> int:
    from . import report  # imports mujoco: after gl.configure() (module docstring)

    for d in a.dirs:
        read_summary(d)  # a folder that is not a result: say so before anything else
    md = a.out if a.out is not None else (a.dirs[0] / "report.md" if len(a.dirs) == 1 else Path("report.md"))
    what = f"--out {md}" if a.out is not None else f"report file {md}"
    if md.is_dir():
        raise UserError(f"{what}: is a folder; give a file name")
    if not md.parent.is_dir():
        raise UserError(f"{what}: folder {md.parent} does not exist")
    # what report reads (everything saved in the folders but the report and figures it rebuilds)
    inputs = [p for d in a.dirs for p in Path(d).rglob("*") if p.is_file() and p.name != "report.md"
              and "figures" not in p.relative_to(d).parts]
    refuse_input_as_output(md, inputs, "--out")
    with folders_locked(a.dirs, "report"):  # no run replaces a folder while it is read, and the reverse
        try:
            path = report.build(list(a.dirs), md, saved=True)
        except PermissionError as exc:
            raise UserError(f"cannot write the report or its figures ({exc.filename}: permission denied)") from None
    print(path)
    return EXIT_OK


#: what to do about an OS error a command met (the file it names is in the message)
_OS_FAULTS = {
    errno.ENOSPC: "the disk is full: free space (or choose an --out on another disk) and run again",
    errno.EDQUOT: "the disk quota is exceeded: free space (or choose an --out on another disk) and run again",
    errno.ENAMETOOLONG: "the name is too long for the file system: choose a shorter --out",
    errno.ELOOP: "a loop of symbolic links: remove the link or choose another --out",
    errno.EACCES: "permission denied: choose an --out you can write, or change the folder's permissions",
    errno.EPERM: "operation not permitted: choose an --out you can write",
    errno.EROFS: "the file system is read-only: choose an --out on a writable disk",
}


def _machine_fault(exc: BaseException) -> str | None:
    """One line for an OS error or a broken worker pool (:data:`_OS_FAULTS`), or None for an error
    that is a bug of ours (a traceback is the right report there)."""
    if isinstance(exc, BrokenProcessPool):
        return ("a worker process died (killed from outside, or by the system for want of memory); the finished "
                "work is kept where the run keeps a task record")
    if isinstance(exc, OSError) and exc.errno in _OS_FAULTS:
        where = exc.filename if exc.filename is not None else ""
        return f"{where}{': ' if where else ''}{exc.strerror or exc}: {_OS_FAULTS[exc.errno]}"
    return None


class Terminated(KeyboardInterrupt):
    """SIGTERM (what ``timeout``, ``kill`` and batch schedulers send): handled like Ctrl-C."""


def _on_sigterm(signum, frame):  # pragma: no cover - exercised through a subprocess
    raise Terminated()


def _one_line(text: str, limit: int = 600) -> str:
    """A message as one line of at most ``limit`` characters (an input file can hold anything)."""
    text = " ".join(str(text).split())
    return text if len(text) <= limit else text[:limit - 30] + f" ... ({len(text) - limit + 30} more characters)"


def _n_recorded(work: Path) -> int:
    """Finished tasks in the task records under ``work`` (their configuration lines not counted: a
    fit stopped before any subject finished has a record with nothing in it to resume)."""
    n = 0
    try:
        records = list(work.glob("**/*.jsonl"))
    except OSError:  # an --out the file system refuses (too long a name, a loop of links): no record
        return 0
    for rec in records:
        try:
            with TaskRecord(rec, readonly=True) as r:
                n += sum(not k.startswith("__") for k in r.done)
        except UserError:  # damaged: --resume will say so
            n += 1
    return n


def _interrupted_hint(args: argparse.Namespace | None) -> str:
    """What an interrupted command left and how to continue it."""
    if args is None:
        return ""
    out = getattr(args, "resume", None) if args.command == "run" else None
    out = out if isinstance(out, Path) else getattr(args, "out", None)
    if out is None:
        return ""
    from .runner import work_dir

    work = work_dir(Path(out))
    if _n_recorded(work):
        again = f"--resume {out}" if args.command == "run" else "--resume"
        return f"; nothing was written to {out}, the finished tasks are kept in {work}: continue with the same command plus {again}"
    return f"; nothing was written to {out}"


def main(argv: list[str] | None = None) -> int:
    """Entry point of the ``musclesim`` command; returns the exit status."""
    gl.configure()  # MUJOCO_GL=egl on a headless machine: must precede the first `import mujoco`
    args = None
    previous = None
    if threading.current_thread() is threading.main_thread():
        previous = signal.signal(signal.SIGTERM, _on_sigterm)
    try:
        args = build_parser().parse_args(argv)
        if args.command == "list":
            return _cmd_list_kinds() if args.kinds else _cmd_list()
        if args.command == "run":
            return _cmd_run(args)
        if args.command == "render":
            gl.check_platform()  # before dm_control is imported (it fails on a mismatch with an ImportError)
            from .. import envs
            from ..experiments import registry

            return render_command.run(args, registry.render_targets(envs.ALL_TASKS, envs.load,  # + DOMAIN-TASK
                                                                    envs.load_model))  # + --model
        if args.command == "fit":
            return _cmd_fit(args)
        if args.command == "convert":
            return convertcmd.run(args)
        return _cmd_report(args)
    except UserError as exc:
        print(f"musclesim: error: {_one_line(exc)}", file=sys.stderr)
        return EXIT_USAGE
    except KeyboardInterrupt as exc:
        what = "terminated (SIGTERM)" if isinstance(exc, Terminated) else "interrupted"
        print(f"\nmusclesim: {what}{_interrupted_hint(args)}", file=sys.stderr)
        return EXIT_TERMINATED if isinstance(exc, Terminated) else EXIT_INTERRUPTED
    except SystemExit as exc:  # --help
        return int(exc.code or 0) if not isinstance(exc.code, str) else EXIT_USAGE
    except BrokenPipeError:  # the reader went away (`musclesim list | head -1`): not an error of ours
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())  # so that the interpreter's final flush stays quiet
        return EXIT_OK
    except (OSError, BrokenProcessPool) as exc:  # the error boundary: the machine's faults, one line each
        what = _machine_fault(exc)
        if what is None:
            raise
        print(f"musclesim: error: {_one_line(what + _interrupted_hint(args))}", file=sys.stderr)
        return EXIT_FAILED
    finally:
        if previous is not None:
            signal.signal(signal.SIGTERM, previous)


if __name__ == "__main__":
    sys.exit(main())
