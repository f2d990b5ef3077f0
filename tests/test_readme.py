"""Every command and every Python example in README.md and in the site's guide pages runs as written.

The fenced blocks of README.md and then of ``docs/guide/*.md`` (in the site's order, :data:`GUIDE`)
are run in document order in one empty folder (so a block may use what an
earlier block wrote, as a reader following the README would): ``python`` blocks are executed,
``bash`` and unlabelled blocks are read line by line. A line is a command when it starts with one of
:data:`PROGRAMS`; anything else in such a block (an error message shown as an example, a comment)
is text. Each command is either run or listed in :data:`NOT_RUN` with the reason; a command the
test does not know fails it, so the README cannot grow a command that nobody ran.

Reduced fidelity, the one liberty taken: ``musclesim run`` gets ``--quick``; the synthetic wrist
set is made with one subject and one repetition; ``fit`` uses one start. Everything else (renders
included) runs at the README's settings.

Takes ~3 minutes (the thesis at --quick is most of it).
"""

from __future__ import annotations

import contextlib
import io
import os
import re
import shlex
import signal
import subprocess
import sys
import time
from pathlib import Path


from musclesim.app import cli

ROOT = Path(__file__).resolve().parent.parent
README = ROOT / "README.md"
#: the guide pages in the order the site lists them (docs/index.md); pages not named here follow, sorted
GUIDE = ("getting-started", "scenarios", "environments", "videos", "recordings", "cluster", "faults",
         "benchmarks", "cli", "building", "tutorials")


def documents() -> list[Path]:
    """README.md, then every page of docs/guide/ (commands moved out of the README are run there)."""
    pages = sorted((ROOT / "docs" / "guide").glob("*.md"), key=lambda p: (p.stem not in GUIDE,
                   GUIDE.index(p.stem) if p.stem in GUIDE else 0, p.name))
    return [README, *pages]

#: what starts a command line in a shell block
PROGRAMS = ("musclesim", "bash", "pip", "dask", "sbatch", "python")

#: commands not run here, each with why; a pattern must match a README line (kept honest below)
NOT_RUN: dict[str, str] = {
    r"^bash scripts/test\.sh\b": "the test command itself (CI runs it: .ci/run)",
    r"^pip install\b": "installs into the reader's own environment; the test command installs this checkout "
                       "with every extra, and tests/test_wheel.py installs the built wheel into a clean venv",
    r"^pip wheel\b": "builds the wheel: tests/test_wheel.py builds it the same way and tests it in a clean venv",
    r"HEAD-NODE|\$HOME": "a placeholder for the user's cluster; the same commands run against a local "
                         "scheduler in the README's one-machine block (run here)",
    r"^sbatch\b": "needs a SLURM cluster",
    r"^bash scripts/docs\.sh\b": "builds the documentation site: tests/test_docs.py runs that build",
    r"^python scripts/compare_results\.py\b": "compares two results folders the reader made: "
                                                "tests/test_compare_results.py runs it on two small ones",
}

#: the one liberty taken: reduced fidelity
_SET_VALUE = {"--subjects": "1", "--repetitions": "1"}


def _blocks(text: str) -> list[tuple[str, int, str]]:
    """``(language, line number of the opening fence, body)`` of every fenced block."""
    out, lines, i = [], text.splitlines(), 0
    while i < len(lines):
        m = re.match(r"^```(\{[\w-]+\}|\w*)(\s.*)?$", lines[i])   # ```{include} ...: a MyST directive, not run
        if not m:
            i += 1
            continue
        start, body = i + 1, []
        i += 1
        while i < len(lines) and not lines[i].startswith("```"):
            body.append(lines[i])
            i += 1
        out.append((m.group(1).lower(), start, "\n".join(body) + "\n"))
        i += 1
    return out


def _commands(body: str) -> list[str]:
    cmds = []
    for line in body.splitlines():
        line = line.strip()
        if line.startswith("#") or not line:
            continue
        words = line.split()
        if words[0] in PROGRAMS:
            cmds.append(re.sub(r"\s+#.*$", "", line).strip())
    return cmds


def _reduced(argv: list[str]) -> list[str]:
    argv = list(argv)
    for i, a in enumerate(argv[:-1]):
        if a in _SET_VALUE:
            argv[i + 1] = _SET_VALUE[a]
    if argv[0] == "run" and "--quick" not in argv:
        argv.append("--quick")
    if argv[0] == "fit" and "--starts" not in argv:
        argv += ["--starts", "1"]
    return argv


def _musclesim(argv: list[str]) -> tuple[int, str]:
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        rc = cli.main(argv)
    return rc, out.getvalue() + err.getvalue()


class _Background:
    """``dask scheduler`` / ``dask worker`` lines: long-running servers, stopped after their block."""

    def __init__(self) -> None:
        self.procs: list[subprocess.Popen] = []

    def start(self, cmd: str, cwd: Path) -> None:
        log = open(cwd / f".bg-{len(self.procs)}.log", "w")
        argv = shlex.split(cmd)
        beside = Path(sys.executable).parent / argv[0]  # the test environment's own `dask`
        if beside.is_file():
            argv[0] = str(beside)
        self.procs.append(subprocess.Popen(argv, cwd=cwd, stdout=log, stderr=subprocess.STDOUT,
                                           start_new_session=True))
        time.sleep(4.0 if "scheduler" in cmd else 6.0)  # the scheduler must listen before a worker joins
        if self.procs[-1].poll() is not None:
            raise AssertionError(f"{cmd}: exited at once: {(cwd / log.name).read_text()[-2000:]}")

    def stop(self) -> None:
        for p in reversed(self.procs):
            with contextlib.suppress(ProcessLookupError):
                os.killpg(p.pid, signal.SIGTERM)
        for p in self.procs:
            try:
                p.wait(timeout=20)
            except subprocess.TimeoutExpired:
                os.killpg(p.pid, signal.SIGKILL)
        self.procs.clear()


def test_not_run_list_matches_readme_lines():
    cmds = [c for doc in documents() for lang, _, body in _blocks(doc.read_text()) if lang != "python"
            for c in _commands(body)]
    for pattern in NOT_RUN:
        assert any(re.search(pattern, c) for c in cmds), f"NOT_RUN entry {pattern!r} matches no documented command"


def test_readme_runs_as_written(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    monkeypatch.setenv("MUSCLESIM_NO_PROGRESS", "1")
    failures, ran, seen = [], [], set()
    bg = _Background()
    try:
        for lang, line_no, body, where in [(*b, doc.relative_to(ROOT)) for doc in documents()
                                           for b in _blocks(doc.read_text())]:
            if lang == "python":
                try:
                    exec(compile(body, f"{where}:{line_no}", "exec"), {"__name__": "__readme__"})
                    ran.append(f"python block at {where}:{line_no}")
                except Exception as exc:  # noqa: BLE001 - report every failing block at once
                    failures.append(f"{where}:{line_no}: python block: {type(exc).__name__}: {exc}")
                continue
            if lang not in ("", "bash", "sh", "console"):
                continue
            for cmd in _commands(body):
                skip = [why for pattern, why in NOT_RUN.items() if re.search(pattern, cmd)]
                if skip:
                    continue
                words = shlex.split(cmd)
                if words[:2] == ["bash", "scripts/thesis.sh"]:
                    words = ["musclesim", "run", "thesis", *words[2:]]
                if words[0] == "dask":
                    bg.start(cmd, tmp_path)
                    ran.append(cmd)
                    continue
                if words[0] != "musclesim":
                    failures.append(f"{where}:{line_no}: {cmd}: a command this test does not know how to run; "
                                    f"run it or list it in NOT_RUN with the reason")
                    continue
                argv = _reduced(words[1:])
                key = tuple(argv)
                if key in seen:  # e.g. scripts/thesis.sh and `musclesim run thesis`: one run is enough
                    continue
                seen.add(key)
                rc, text = _musclesim(argv)
                ran.append(" ".join(["musclesim", *argv]))
                if rc != 0:
                    failures.append(f"{where}:{line_no}: musclesim {' '.join(argv)} exited {rc}: {text[-1500:]}")
            bg.stop()
    finally:
        bg.stop()
    assert not failures, "\n".join(failures)
    assert any(c.startswith("musclesim run thesis") for c in ran), ran
    # the main job's report reads in minutes: no table row over 600 characters (musclesim/app/report.py)
    from musclesim.app.report import MAX_ROW
    reports = sorted(tmp_path.glob("results/thesis-*/report.md"))
    assert reports, sorted(p.name for p in (tmp_path / "results").iterdir())
    text = reports[-1].read_text()
    rows = [ln for ln in text.splitlines() if ln.startswith("|")]
    longest = max(rows, key=len)
    assert len(longest) <= MAX_ROW == 600, (len(longest), longest)
    assert text.index("published conclusions tested hold") < text.index("\n## ")   # the headline comes first


def test_readme_ten_lines_print_what_the_readme_says():
    """The "Ten lines of Python" print exactly the block shown under them, and that block tells the
    Exp 1b report's story: over the fast small stretch Hill_expanded's force rises more than Huxley's,
    while Huxley's CE stiffness at the onset (its short-range stiffness) is hundreds of times Hill's."""
    blocks = _blocks(README.read_text())
    i = next(k for k, b in enumerate(blocks) if b[0] == "python")
    code, (lang, _, shown) = blocks[i][2], blocks[i + 1]
    assert lang == "text", "the README's first python block must be followed by the ```text block of its output"
    out = io.StringIO()
    with contextlib.redirect_stdout(out):
        exec(compile(code, "README.md", "exec"), {"__name__": "__readme__"})
    assert out.getvalue().split() == shown.split()
    rise = {ln.split()[0]: float(ln.split()[3]) for ln in shown.splitlines() if ln.strip()}
    k0 = {ln.split()[0]: float(ln.split()[-2]) for ln in shown.splitlines() if ln.strip()}
    assert rise["huxley"] < rise["hill_expanded"]
    assert k0["huxley"] > 100 * k0["hill_expanded"]
