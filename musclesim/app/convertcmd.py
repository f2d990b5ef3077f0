"""``musclesim convert IN -o OUT --kind KIND``: MuJoCo's muscles of a model as musclesim plugin muscles.

``IN`` is an MJCF file or, when the ``myo_sim`` package is installed, one of its model names.
``--kind`` is a muscle kind for every muscle or a TOML file: top-level ``NAME = "KIND"`` entries
(``"*"`` for every muscle not named; ``"mujoco"`` keeps MuJoCo's muscle) and an optional
``[overrides.NAME]`` table of parameter values per muscle (or ``[overrides."*"]``). The output is
written atomically and never replaces an existing file without ``--force``.
"""

from __future__ import annotations

import argparse
import tomllib
from pathlib import Path
from typing import Any

from ..io import UserError, atomic_write_text, read_text

__all__ = ["add_parser", "run", "read_kinds"]


def add_parser(sub) -> None:
    """Add the ``convert`` command to the sub-parsers ``sub``."""
    from ..muscles import KINDS

    c = sub.add_parser("convert", help="turn a MuJoCo model's <muscle> actuators into musclesim plugin muscles")
    c.add_argument("input", metavar="IN", help="an MJCF file, or a myo_sim model name (myoelbow, myoarm, ...) "
                                                "when MyoSuite's myo-sim package is installed")
    c.add_argument("-o", "--out", type=Path, required=True, metavar="OUT.xml", help="the converted model")
    c.add_argument("--kind", default="hill_expanded", metavar="KIND|FILE.toml",
                   help=f"muscle kind for every muscle ({', '.join(KINDS)}; default hill_expanded), or a TOML "
                        "file of NAME = \"KIND\" entries (\"*\": the rest; \"mujoco\": keep MuJoCo's muscle) and "
                        "[overrides.NAME] tables of parameter values")
    c.add_argument("--substeps", default="auto", metavar="auto|N",
                   help="muscle sub-steps per MuJoCo step (default auto: the kind's accurate step)")
    c.add_argument("--force", action="store_true", help="replace OUT if it exists")
    c.add_argument("--quiet", action="store_true", help="do not print what was mapped per muscle")


def read_kinds(path: Path) -> tuple[dict[str, str], dict[str, dict[str, Any]]]:
    """The kinds per muscle and the overrides of a ``--kind`` TOML file."""
    try:
        data = tomllib.loads(read_text(path))
    except tomllib.TOMLDecodeError as exc:
        raise UserError(f"{path}: not valid TOML: {exc}") from None
    overrides = data.pop("overrides", {})
    if not isinstance(overrides, dict) or not all(isinstance(v, dict) for v in overrides.values()):
        raise UserError(f"{path}: 'overrides' must be tables [overrides.NAME] of parameter = value")
    kinds = {}
    for name, kind in data.items():
        if not isinstance(kind, str):
            raise UserError(f"{path}: key '{name}' = {kind!r}: expected a kind name (a string), or a table "
                            f"[overrides.{name}]")
        kinds[name] = kind
    if not kinds:
        raise UserError(f"{path}: no NAME = \"KIND\" entry (use \"*\" = \"huxley\" for every muscle)")
    return kinds, overrides


def run(a: argparse.Namespace) -> int:
    """Run ``musclesim convert``; returns the exit status."""
    from ..sim.convert import convert_with_report, source_spec  # imports mujoco: after gl.configure()

    out = Path(a.out)
    if out.is_dir():
        raise UserError(f"-o {out}: is a folder; give a file name")
    if out.exists() and not a.force:
        raise UserError(f"-o {out}: exists; add --force to replace it")
    if not out.parent.is_dir():
        raise UserError(f"-o {out}: folder {out.parent} does not exist")
    substeps: Any = a.substeps
    if substeps != "auto":
        try:
            substeps = int(substeps)
        except ValueError:
            raise UserError(f"--substeps {a.substeps}: allowed values are 'auto' or an integer in [1, 10000]") from None
    kind: Any = a.kind
    overrides: dict = {}
    if a.kind.lower().endswith(".toml") or Path(a.kind).is_file():
        if not Path(a.kind).is_file():
            raise UserError(f"--kind {a.kind}: no such file")
        kind, overrides = read_kinds(Path(a.kind))
    spec = source_spec(a.input)
    converted, mappings = convert_with_report(spec, kind, overrides, substeps=substeps)
    try:
        converted.compile()  # a bad substeps count or override fails here, before anything is written
    except ValueError as exc:
        raise UserError(f"{a.input}: the converted model does not compile: {' '.join(str(exc).split())}") from None
    atomic_write_text(out, converted.to_xml())
    if not a.quiet:
        for m in mappings:
            print("\n".join(m.lines()))
    kinds = sorted({m.kind for m in mappings})
    print(f"{out}: {len(mappings)} muscle(s) converted ({', '.join(kinds) or 'none'}); "
          f"{len(spec.actuators) - len(mappings)} actuator(s) left as they were")
    return 0
