"""Results folders, series files and summary.json: the data every figure and report is made from.

A results folder is only ever complete or absent. :class:`ResultsDir` builds it under a hidden
temporary name beside the target (``.NAME.partial-<pid>``) and renames it into place when the run
has finished; an interrupted or failed run removes its temporary folder and leaves the target
untouched. One run at a time writes a folder: :func:`results_lock` (``.NAME.lock`` beside it). Every
user file is decoded in one place, :func:`read_text`.

Layout of one scenario's folder::

    summary.json             scenario, models, parameters, results, thesis, checks, version, seed, wall_seconds
    series/<run id>.csv      one file per simulated run; units in the column names (t_s, force_N, ...)
    figures/*.png            made from the two above by :mod:`musclesim.report`
    report.md                made by :mod:`musclesim.report`
"""

from __future__ import annotations

import contextlib
import errno
import fcntl
import glob
import io
import json
import math
import os
import shutil
import sys
import tempfile
from pathlib import Path
from typing import Any, Callable, Iterable, Iterator, Mapping, Sequence

import numpy as np

__all__ = ["UserError", "ResultsDir", "write_series", "read_series", "write_json", "read_json",
           "read_summary", "atomic_write_text", "SUMMARY_KEYS", "jsonable", "read_text", "decode_text",
           "shorten", "results_lock", "resolve_out", "markdown_table", "folders_locked",
           "refuse_input_as_output"]

#: keys every summary.json carries (other tools read them)
SUMMARY_KEYS = ("scenario", "models", "parameters", "results", "thesis", "checks", "version", "seed",
                "wall_seconds")


class UserError(Exception):
    """A mistake in the user's input (scenario, option, TOML, output folder).

    The command line prints its message as one line and exits non-zero, without a traceback."""


def shorten(items: Any, n: int = 8) -> str:
    """``items`` joined by ", ", at most ``n`` of them (then "... and K more"): keeps a one-line error
    short whatever the file held (a header of 200 000 columns)."""
    items = [str(i) for i in items]
    text = ", ".join(i if len(i) <= 60 else i[:57] + "..." for i in items[:n])
    return text + (f", ... and {len(items) - n} more" if len(items) > n else "")


# ---- decoding a user's file: the one place ------------------------------------------------------
_BOM = b"\xef\xbb\xbf"


def decode_text(path: str | os.PathLike, data: bytes, *, error: type[UserError] = UserError) -> str:
    """``data`` (the bytes of file ``path``) as text: UTF-8, with or without a byte-order mark (what
    Excel writes). Anything else -- UTF-16, a binary file, a Parquet file under another suffix --
    raises ``error`` (a :class:`UserError`) naming the file, the line and what to do."""
    if data.startswith(_BOM):
        data = data[len(_BOM):]
    if data[:2] in (b"\xff\xfe", b"\xfe\xff"):
        raise error(f"{path}: UTF-16 text; musclesim reads UTF-8: save it as UTF-8 (Excel: 'CSV UTF-8')")
    if data.startswith(b"PAR1"):
        raise error(f"{path}: a Parquet file, not text; give it the suffix .parquet")
    nul = data.find(b"\x00")
    if nul >= 0:
        line = data.count(b"\n", 0, nul) + 1
        raise error(f"{path}: a binary file, not text (NUL byte on line {line}); "
                    f"give a UTF-8 text file")
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError as exc:
        line = data.count(b"\n", 0, exc.start) + 1
        raise error(f"{path}: not UTF-8 text (byte 0x{data[exc.start]:02x} on line {line}); save it as UTF-8") from None


def read_text(path: str | os.PathLike, *, error: type[UserError] = UserError) -> str:
    """The text of a user's file (recordings, scenario TOML, muscle specs, summaries, series), decoded
    by :func:`decode_text`; an unreadable file raises ``error`` naming it."""
    try:
        data = Path(path).read_bytes()
    except OSError as exc:
        raise error(f"{path}: cannot be read ({exc.strerror or exc})") from None
    return decode_text(path, data, error=error)


# ---- JSON -------------------------------------------------------------------------------------
def jsonable(obj: Any) -> Any:
    """``obj`` with numpy scalars/arrays turned into plain Python; NaN/inf become None."""
    if isinstance(obj, Mapping):
        return {str(k): jsonable(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [jsonable(v) for v in obj]
    if isinstance(obj, np.ndarray):
        return jsonable(obj.tolist())
    if isinstance(obj, (np.bool_, bool)):
        return bool(obj)
    if isinstance(obj, (np.integer,)):
        return int(obj)
    if isinstance(obj, (float, np.floating)):
        v = float(obj)
        return v if math.isfinite(v) else None
    return obj


def atomic_write_text(path: Path, text: str) -> None:
    """Write ``text`` to ``path`` through a temporary file in the same folder and a rename."""
    path = Path(path)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    try:
        os.fchmod(fd, 0o666 & ~_umask())  # mkstemp makes 0600; a result is as readable as any other file
        with os.fdopen(fd, "w", encoding="utf-8") as fh:
            fh.write(text)
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


def write_json(path: Path, data: Any) -> None:
    """Write ``data`` (made JSON-able, no NaN) to ``path`` atomically."""
    atomic_write_text(path, json.dumps(jsonable(data), indent=2, allow_nan=False) + "\n")


def read_json(path: Path) -> Any:
    """The JSON content of ``path``; :class:`UserError` if it is not UTF-8 text (other problems:
    ``ValueError``/``OSError`` as :func:`json.loads` and :func:`open` raise them)."""
    text = read_text(path)
    return json.loads(text)


def read_summary(folder: Path) -> dict[str, Any]:
    """The summary.json of a results folder; :class:`UserError` if it is missing or broken."""
    folder = Path(folder)
    path = folder / "summary.json"
    if not folder.is_dir():
        raise UserError(f"{folder}: no such results folder")
    if not path.is_file():
        raise UserError(f"{folder}: not a musclesim results folder (no summary.json); "
                        f"make one with 'musclesim run SCENARIO --out {folder}'")
    try:
        data = read_json(path)
    except (OSError, ValueError) as exc:
        raise UserError(f"{path}: cannot be read as JSON ({exc})") from None
    missing = [k for k in SUMMARY_KEYS if k not in data]
    if missing:
        raise UserError(f"{path}: missing key(s) {', '.join(missing)}; rerun the scenario")
    return data


# ---- series -----------------------------------------------------------------------------------
def write_series(path: Path, columns: Mapping[str, np.ndarray]) -> None:
    """One CSV, header = column names (with units), one row per sample, 12 significant digits."""
    names = list(columns)
    for n in names:
        if "," in n or not n:
            raise ValueError(f"bad column name {n!r}")
    data = np.column_stack([np.asarray(columns[n], dtype=float) for n in names])
    path = Path(path)
    tmp = path.with_name(f".{path.name}.tmp")
    np.savetxt(tmp, data, delimiter=",", header=",".join(names), comments="", fmt="%.12g")
    os.replace(tmp, path)


def read_series(path: Path) -> dict[str, np.ndarray]:
    """Columns of a series CSV written by :func:`write_series`, keyed by their header names.

    A file that is not such a table (edited, truncated by a full disk) raises :class:`UserError`
    naming the file and the line."""
    path = Path(path)
    text = read_text(path)
    header = text.split("\n", 1)[0].strip().split(",")
    try:
        data = np.loadtxt(io.StringIO(text), delimiter=",", skiprows=1, ndmin=2)
    except ValueError as exc:
        raise UserError(f"{path}: not a complete series table ({str(exc).splitlines()[0][:200]}); rerun the "
                        f"scenario to rewrite it") from None
    if data.shape[0] == 0:
        raise UserError(f"{path}: the series table has no rows; rerun the scenario to rewrite it")
    if data.shape[1] != len(header):
        raise UserError(f"{path}: {data.shape[1]} columns but {len(header)} names in the header")
    return {name: data[:, i].copy() for i, name in enumerate(header)}


# ---- the results folder -----------------------------------------------------------------------
def _is_nonempty_dir(path: Path) -> bool:
    return path.is_dir() and any(path.iterdir())


def resolve_out(target: Path) -> Path:
    """The folder ``--out target`` names: a symbolic link is followed (the results replace the
    folder it points to, never the link); a dangling one is refused with :class:`UserError`."""
    target = Path(target)
    try:  # a loop of links or a name too long for the file system: the error boundary's (app/cli.py) one line
        os.stat(target)
    except OSError as exc:
        if exc.errno in (errno.ELOOP, errno.ENAMETOOLONG):
            raise
    real = Path(os.path.realpath(target))
    here = Path.cwd().resolve()
    if real == here or real in here.parents:
        raise UserError(f"--out {target}: is the current folder or one above it, which cannot be replaced; "
                        f"give a sub-folder")
    if target.is_symlink():
        if not target.exists():
            raise UserError(f"--out {target}: a dangling symbolic link (to {os.readlink(target)}); remove it or "
                            f"choose another --out")
        return Path(os.path.realpath(target))
    return target


# one lock per results folder: which runs of this process hold which lock file (reentrant)
_HELD: dict[str, list[Any]] = {}


def _lock_file(target: Path) -> Path:
    return target.parent / f".{target.name}.lock"


def _acquire(target: Path, what: str | None = None) -> str:
    path = _lock_file(target)
    what = what or f"--out {target}"
    key = os.path.abspath(path)
    if key in _HELD:
        _HELD[key][1] += 1
        return key
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        probe = path.parent
        while not probe.exists() and probe != probe.parent:
            probe = probe.parent
        raise UserError(f"{what}: cannot write in {probe} ({exc.strerror or exc}); "
                        f"choose another --out") from None
    while True:
        try:
            fd = os.open(path, os.O_RDWR | os.O_CREAT, 0o644)
        except OSError as exc:
            raise UserError(f"{what}: cannot write in {path.parent} ({exc.strerror or exc}); "
                            f"choose another --out") from None
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            holder = os.read(fd, 32).decode(errors="replace").strip() or "?"
            os.close(fd)
            raise UserError(f"{what}: another musclesim run (pid {holder}) is writing this results folder; "
                            f"wait for it to finish or choose another --out") from None
        try:  # the previous holder may have removed the file between our open and our lock
            same = os.stat(path).st_ino == os.fstat(fd).st_ino
        except FileNotFoundError:
            same = False
        if same:
            break
        os.close(fd)
    os.ftruncate(fd, 0)
    os.write(fd, f"{os.getpid()}\n".encode())
    _HELD[key] = [fd, 1, path]
    return key


def _release(key: str) -> None:
    held = _HELD[key]
    held[1] -= 1
    if held[1] == 0:
        del _HELD[key]
        fd, _, path = held
        Path(path).unlink(missing_ok=True)
        fcntl.flock(fd, fcntl.LOCK_UN)
        os.close(fd)


@contextlib.contextmanager
def results_lock(target: Path) -> Iterator[Path]:
    """Hold the lock of results folder ``target`` (a ``.NAME.lock`` file beside it, locked with ``flock``):
    a second run into the same folder -- another process, or this one -- is refused with
    :class:`UserError` before it touches anything. The kernel drops the lock when the holder dies,
    however it dies. Reentrant within one process; yields the resolved folder
    (:func:`resolve_out`)."""
    real = resolve_out(target)
    key = _acquire(real)
    try:
        yield real
    finally:
        _release(key)


@contextlib.contextmanager
def folders_locked(folders: Sequence[Path], what: str = "DIR") -> Iterator[None]:
    """Hold the locks of results folders ``folders`` that a command reads and rewrites in place
    (``musclesim report``): no run replaces one while it is read, and no report reads one a run is
    writing. The refusal names the folder as ``what FOLDER``."""
    with contextlib.ExitStack() as stack:
        for f in folders:
            real = Path(os.path.realpath(f))
            key = _acquire(real, what=f"{what} {f}")
            stack.callback(_release, key)
        yield


def _inside(path: Path, folder: Path) -> bool:
    p, f = os.path.realpath(path), os.path.realpath(folder)
    return p == f or p.startswith(f.rstrip(os.sep) + os.sep)


def refuse_input_as_output(output: Path, inputs: Iterable[Path], what: str) -> None:
    """An input can never be an output: :class:`UserError` if file ``output`` (the option ``what``)
    is one of the files the command reads, or a folder that holds one."""
    for f in inputs:
        if _inside(f, output):
            same = os.path.realpath(f) == os.path.realpath(output)
            raise UserError(f"{what} {output}: {'is' if same else 'holds'} the input {f}, which this command reads; "
                            f"writing there would {'overwrite' if same else 'delete'} it: choose another {what}")


class ResultsDir:
    """A results folder built atomically.

    Use as a context manager::

        with ResultsDir(target, force=False) as tmp:   # checks target before anything is written
            ...write into tmp...
        # on a clean exit tmp is renamed to target; on any exception (Ctrl-C included) it is removed

    ``target`` must be absent, an empty folder, or -- with ``force`` -- a previous musclesim results
    folder (one that holds a summary.json); anything else is refused with :class:`UserError`
    before anything is created. A symbolic link is followed. The folder's lock
    (:func:`results_lock`) is held from construction to the end of the ``with`` block; temporary
    folders left by a killed run into the same target are removed on entry.
    """

    def __init__(self, target: Path, *, force: bool = False, log: Callable[[str], None] | None = None,
                 inputs: Sequence[Path] = ()):
        self.given = Path(target)
        self.inputs = [Path(p) for p in inputs]  # files the command reads: never inside what it replaces
        self.target = resolve_out(target)
        self.force = force
        self.tmp: Path | None = None
        self.log = log or (lambda msg: print(msg, file=sys.stderr))
        self._lock = _acquire(self.target)
        try:
            self.check()
        except BaseException:
            _release(self._lock)
            raise

    def check(self) -> None:
        """Refuse an ``--out`` that cannot be written or replaced (a :class:`UserError` naming it)."""
        t, given = self.target, self.given
        refuse_input_as_output(given, self.inputs, "--out")
        if t.exists() and not t.is_dir():
            raise UserError(f"--out {given}: exists and is not a folder; choose another --out")
        if t.is_dir() and os.path.ismount(t):
            raise UserError(f"--out {given}: is a mount point, which cannot be replaced by a rename; give a "
                            f"folder inside it")
        if _is_nonempty_dir(t):
            if not self.force:
                raise UserError(f"--out {given}: folder exists and is not empty; pass --force to replace it "
                                f"or choose another --out")
            if not (t / "summary.json").is_file():
                raise UserError(f"--out {given}: not a musclesim results folder (no summary.json); refusing to "
                                f"replace it even with --force")
            locked = _unremovable(t)
            if locked is not None:  # else it would be renamed aside and then not removed: a hidden leftover
                raise UserError(f"--out {given}: cannot be replaced: {locked} is read-only for you (its files "
                                f"cannot be removed); make the folder writable (chmod -R u+w {given}) or choose "
                                f"another --out")
        parent = t.parent if str(t.parent) else Path(".")
        probe = parent
        while not probe.exists():
            probe = probe.parent
        if not probe.is_dir() or not os.access(probe, os.W_OK | os.X_OK):
            raise UserError(f"--out {given}: cannot write in {probe} (permission denied); choose another --out")

    def _remove_stale(self) -> None:
        """Temporary folders of killed runs into this target (we hold its lock: no live run owns them)."""
        t = self.target
        stale = [p for pat in (".partial-*", ".old-*") for p in t.parent.glob(f".{glob.escape(t.name)}{pat}")
                 if p.is_dir() and not p.is_symlink()]
        for p in stale:
            shutil.rmtree(p, ignore_errors=True)
        if stale:
            self.log(f"musclesim: removed {len(stale)} temporary folder(s) of an earlier run into {self.given} "
                     f"that was killed: {shorten(p.name for p in stale)}")

    def __enter__(self) -> Path:
        parent = self.target.parent
        try:
            parent.mkdir(parents=True, exist_ok=True)
            self._remove_stale()
            self.tmp = Path(tempfile.mkdtemp(prefix=f".{self.target.name}.partial-{os.getpid()}-", dir=parent))
        except OSError as exc:
            _release(self._lock)
            raise UserError(f"--out {self.given}: cannot create it ({exc.strerror or exc}); "
                            f"choose another --out") from None
        return self.tmp

    def __exit__(self, exc_type, exc, tb) -> bool:
        assert self.tmp is not None
        try:
            if exc_type is not None:
                shutil.rmtree(self.tmp, ignore_errors=True)
                return False
            try:
                self._commit()
            except BaseException:
                shutil.rmtree(self.tmp, ignore_errors=True)
                raise
            return False
        finally:
            _release(self._lock)

    def _commit(self) -> None:
        assert self.tmp is not None
        t = self.target
        self.check()  # the target may have changed while we ran
        old = None
        if t.exists():
            if _is_nonempty_dir(t):
                old = t.with_name(f".{t.name}.old-{os.getpid()}")
                os.replace(t, old)
            else:
                t.rmdir()
        os.replace(self.tmp, t)
        os.chmod(t, 0o755 & ~_umask())
        if old is not None:
            shutil.rmtree(old, ignore_errors=True)


def _unremovable(folder: Path) -> Path | None:
    """The first folder in the tree ``folder`` whose entries this user cannot remove (no write or
    search permission on it), or None when the whole tree can be removed."""
    for root, dirs, _ in os.walk(folder, followlinks=False):
        if not os.access(root, os.W_OK | os.X_OK):
            return Path(root)
        dirs[:] = [d for d in dirs if not os.path.islink(os.path.join(root, d))]
    return None


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


def markdown_table(columns: Sequence[str], rows: Iterable[Sequence[Any]]) -> str:
    """A Markdown table (the docs' generated tables, reports); cells are written with ``str``, so
    format numbers before passing them."""
    out = ["| " + " | ".join(columns) + " |", "|" + "---|" * len(columns)]
    out += ["| " + " | ".join(str(c) for c in row) + " |" for row in rows]
    return "\n".join(out)
