"""The resumable record of finished tasks (:class:`TaskRecord`) and the configuration fingerprint
that ties a record to its set-up (:func:`config_fingerprint`)."""

from __future__ import annotations

import hashlib
import json
import os
from pathlib import Path
from typing import Any

from ..io import UserError

__all__ = ["TaskRecord", "RecordError", "config_fingerprint", "CONFIG_KEY", "OPTIONS_KEY"]

CONFIG_KEY = "__config__"  # the record entry that holds the configuration fingerprint
OPTIONS_KEY = "__options__"  # the options that gave it (for the message when they differ)


def config_fingerprint(config: Any, files: tuple[str | os.PathLike, ...] = ()) -> str:
    """What :meth:`TaskRecord.bind_config` compares: the first 16 hex digits of the SHA-256 of
    ``config`` as key-sorted JSON, followed by the bytes of each of ``files`` (e.g. the input data)."""
    h = hashlib.sha256(json.dumps(config, sort_keys=True, default=str).encode())
    for f in files:
        with open(f, "rb") as fh:
            for chunk in iter(lambda: fh.read(1 << 20), b""):
                h.update(chunk)
    return h.hexdigest()[:16]


class RecordError(UserError):
    """A task record that is not what musclesim writes (edited or damaged): names the file and the line."""


#: JSON types of a result field of a record's schema (bool is not a number here)
_NUMBER = (int, float)


def _type_ok(value: Any, want: Any) -> bool:
    if want is _NUMBER or want is float:
        return isinstance(value, _NUMBER) and not isinstance(value, bool)
    return isinstance(value, want)


class TaskRecord:
    """Append-only record of finished tasks: one JSON line ``{"key": ..., "result": ...}`` each.

    Every line is flushed and fsync'ed as it is written, so a run killed at any moment keeps every
    task that finished; a torn last line (killed mid-write) is ignored on reading. Reopening the
    same file resumes: :meth:`done` holds everything recorded so far and nothing is redone.

    Reading validates every line (the record may have been edited or damaged): UTF-8 JSON objects
    with a string ``key`` and a ``result`` that is not null; ``schema`` (``{field: type}``, the
    protocol's own) is the fields every task result must have, with their types; any other line
    than a torn last one is a :class:`RecordError` naming the file and the line. ``readonly``:
    read and validate only (nothing is created or appended).
    """

    def __init__(self, path: str | os.PathLike, *, schema: dict[str, Any] | None = None, readonly: bool = False):
        self.path = Path(path)
        self.schema = dict(schema or {})
        self._done: dict[str, Any] = {}
        self._fh: Any = None
        unended, torn_bytes = False, 0
        if self.path.exists():
            data = self.path.read_bytes()
            lines = data.split(b"\n")
            unended = bool(lines) and lines[-1] != b""
            for i, raw in enumerate(lines):
                if not raw.strip():
                    continue
                last = i == len(lines) - 1
                row = self._parse(raw, i + 1, torn_ok=last)
                if row is not None:
                    self._done[row[0]] = row[1]
                elif last:
                    torn_bytes = len(raw)
        if readonly:
            return
        self.path.parent.mkdir(parents=True, exist_ok=True)
        if torn_bytes:  # drop the torn last line of a killed run, so that no damaged line stays inside
            with self.path.open("r+b") as fh:
                fh.truncate(len(data) - torn_bytes)
            unended = False
        self._fh = self.path.open("a", encoding="utf-8")
        if unended:  # a whole last line without its newline: end it so the next record has a line of its own
            self._fh.write("\n")

    def _bad(self, line: int, why: str) -> RecordError:
        return RecordError(f"{self.path} line {line}: {why}; the task record was edited or damaged: restore it, "
                           f"or rerun without --resume (which discards it)")

    def _parse(self, raw: bytes, line: int, *, torn_ok: bool) -> tuple[str, Any] | None:
        try:
            row = json.loads(raw.decode("utf-8"))
        except (UnicodeDecodeError, json.JSONDecodeError) as exc:
            if torn_ok:
                return None  # torn last line of a killed run (cut anywhere, a character's bytes too)
            if raw.startswith(b'{"key":') and not raw.rstrip().endswith(b"}"):
                return None  # a torn line that an earlier version ended with a newline: the task runs again
            why = "not UTF-8 text" if isinstance(exc, UnicodeDecodeError) else "not a JSON line"
            raise self._bad(line, why) from None
        if not isinstance(row, dict) or not isinstance(row.get("key"), str) or "result" not in row:
            raise self._bad(line, 'not a {"key": ..., "result": ...} object')
        key, result = row["key"], row["result"]
        if key.startswith("__"):
            if not isinstance(result, str):
                raise self._bad(line, f"{key} = {json.dumps(result)[:60]}: expected a string")
            return key, result
        if result is None:
            raise self._bad(line, f"task {key[:80]!r} has no result (null)")
        if self.schema:
            if not isinstance(result, dict):
                raise self._bad(line, f"task {key[:80]!r}: the result is not an object")
            for field, want in self.schema.items():
                if field not in result:
                    raise self._bad(line, f"task {key[:80]!r}: the result has no {field!r}")
                if not _type_ok(result[field], want):
                    kind = "a number" if want in (_NUMBER, float) else getattr(want, "__name__", str(want))
                    raise self._bad(line, f"task {key[:80]!r}: {field} = {json.dumps(result[field])[:60]}, "
                                          f"expected {'true or false' if want is bool else kind}")
        return key, result

    @property
    def done(self) -> dict[str, Any]:
        """The recorded results, ``{task key: result}`` (a copy)."""
        return dict(self._done)

    def __contains__(self, key: str) -> bool:
        return key in self._done

    def __len__(self) -> int:
        return len(self._done)

    def add(self, key: str, result: Any) -> None:
        """Record the result of task ``key`` durably (once; a key already recorded is ignored). A result
        of None is refused (``ValueError``): reading takes a null result for a damaged record."""
        if key in self._done:
            return
        if self._fh is None:
            raise ValueError(f"{self.path}: opened read-only")
        if result is None:  # the reader takes a null result for a damaged record (_parse)
            raise ValueError(f"task {key!r}: a result of None cannot be recorded (a null result marks a damaged "
                             f"record); return a value")
        self._fh.write(json.dumps({"key": key, "result": result}, separators=(",", ":")) + "\n")
        self._fh.flush()
        os.fsync(self._fh.fileno())
        self._done[key] = result

    def bind_config(self, fingerprint: str, what: str, *, options: str | None = None) -> None:
        """Tie the record to a configuration: a record made with another fingerprint is refused
        (a user error naming ``what`` -- e.g. "configuration of exp2a.toml" -- and both
        fingerprints), so ``--resume`` never mixes results of two set-ups. ``options``: the
        command-line options that reproduce the configuration (e.g. ``--starts 1 --seed 0``); kept
        in the record so that a refusal can say which options the stopped run had."""
        old = self._done.get(CONFIG_KEY)
        n_tasks = len([k for k in self._done if not k.startswith("__")])
        if old is None and n_tasks:
            raise RecordError(f"--resume: the record {self.path} holds {n_tasks} task(s) but no {CONFIG_KEY} line "
                              f"(the configuration it was made with), so it cannot be checked against this run; "
                              f"restore it, or rerun without --resume, which discards it")
        if old is not None and old != fingerprint:
            n = len([k for k in self._done if not k.startswith("__")])
            used = self._done.get(OPTIONS_KEY)
            how = (f"resume with the options of the stopped run ({used})" if used else
                   "resume with the options of the stopped run")
            raise UserError(f"--resume: the record {self.path} was made with another {what} "
                            f"(fingerprint {old}, now {fingerprint}); {how}, or rerun without --resume, which "
                            f"discards the {n} recorded task(s)")
        self.add(CONFIG_KEY, fingerprint)
        if options is not None:
            self.add(OPTIONS_KEY, options)

    def close(self) -> None:
        """Close the record file."""
        if self._fh is not None and not self._fh.closed:
            self._fh.close()

    def __enter__(self) -> "TaskRecord":
        return self

    def __exit__(self, *exc: Any) -> None:
        self.close()
