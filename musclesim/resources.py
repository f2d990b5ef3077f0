"""Locate the MJCF models and scenario files shipped with musclesim.

They live at the top of the source tree (``models/``, ``scenarios/``) and are installed as the
package data ``musclesim.models`` / ``musclesim.scenarios``. Everything that needs one of these
files goes through :func:`model_path` or :func:`scenario_path`; nothing builds ``../`` paths.
"""

from __future__ import annotations

import importlib.resources
from pathlib import Path

__all__ = ["model_path", "scenario_path", "models_dir", "scenarios_dir", "list_models", "list_scenarios"]

_SOURCE_ROOT = Path(__file__).resolve().parent.parent


def _data_dir(kind: str) -> Path:
    try:
        found = Path(str(importlib.resources.files(f"musclesim.{kind}")))
        if found.is_dir():
            return found
    except (ModuleNotFoundError, TypeError):
        pass
    fallback = _SOURCE_ROOT / kind
    if fallback.is_dir():
        return fallback
    raise FileNotFoundError(
        f"musclesim's {kind}/ folder was not found (looked in the installed package data "
        f"'musclesim.{kind}' and in {fallback}); reinstall musclesim with 'pip install .'"
    )


def models_dir() -> Path:
    """Folder that holds the shipped ``*.xml`` MJCF models."""
    return _data_dir("models")


def scenarios_dir() -> Path:
    """Folder that holds the shipped ``*.toml`` scenario definitions."""
    return _data_dir("scenarios")


def _find(folder: Path, name: str, suffix: str, what: str) -> Path:
    file = name if name.endswith(suffix) else name + suffix
    path = folder / file
    if not path.is_file():
        available = sorted(p.stem for p in folder.glob(f"*{suffix}"))
        raise FileNotFoundError(f"no {what} named {name!r} in {folder}; available: {', '.join(available) or 'none'}")
    return path


def model_path(name: str) -> Path:
    """Path of a shipped MJCF model, e.g. ``model_path("arm_1dof_ball")``."""
    return _find(models_dir(), name, ".xml", "model")


def scenario_path(name: str) -> Path:
    """Path of a shipped scenario definition, e.g. ``scenario_path("exp1a")``."""
    return _find(scenarios_dir(), name, ".toml", "scenario")


def list_models() -> list[str]:
    return sorted(p.stem for p in models_dir().glob("*.xml"))


def list_scenarios() -> list[str]:
    return sorted(p.stem for p in scenarios_dir().glob("*.toml"))
