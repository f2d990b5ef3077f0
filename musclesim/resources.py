"""Locate the data files shipped with musclesim: MJCF models, scenario files, the model card and
measured data sets (``data/``: the cat soleus measurements of the validation scenarios).

In a source checkout they live at the top of the tree (``models/``, ``scenarios/``, ``docs/``); an
installed musclesim (wheel, ``pip install .`` or editable) carries them as the package data
``musclesim.models``, ``musclesim.scenarios``, ``musclesim.docs`` and ``musclesim.data``. Everything that needs one of
these files goes through this module; nothing builds ``../`` paths.

The data packages have no ``__init__.py`` (they are data, not code), so Python treats them as
namespace packages: :func:`importlib.resources.files` then returns a ``MultiplexedPath``, not a
``pathlib.Path``. Their folders are therefore taken from the import system's
``submodule_search_locations``, which is a list of real folders for namespace and regular packages
alike (and for setuptools' editable finder).
"""

from __future__ import annotations

import importlib.util
import platform
from importlib.metadata import PackageNotFoundError, version
from pathlib import Path

__all__ = ["model_path", "scenario_path", "doc_path", "models_dir", "scenarios_dir", "docs_dir",
           "list_models", "list_scenarios", "ensemble_path", "ENSEMBLE", "data_dir", "data_path",
           "package_versions", "VERSIONED"]

#: the table of uncertain parameters that model ensembles draw from (``scenarios/ensemble.toml``):
#: it sits beside the scenarios but is not one
ENSEMBLE = "ensemble"

_SOURCE_ROOT = Path(__file__).resolve().parent.parent


def _package_dirs(package: str) -> list[Path]:
    """The folders of (namespace or regular) package ``package``; [] when it is not installed."""
    try:
        spec = importlib.util.find_spec(package)
    except (ImportError, ValueError):
        return []
    if spec is None or spec.submodule_search_locations is None:
        return []
    return [Path(p) for p in spec.submodule_search_locations]


def _data_dir(kind: str, marker: str) -> Path:
    """The folder of data kind ``kind`` that holds at least one ``marker`` file (e.g. ``*.xml``)."""
    candidates = _package_dirs(f"musclesim.{kind}") + [_SOURCE_ROOT / kind]
    for folder in candidates:
        if folder.is_dir() and any(folder.glob(marker)):
            return folder
    looked = ", ".join(str(c) for c in candidates)
    raise FileNotFoundError(
        f"musclesim's {kind}/ data ({marker}) was not found; looked in: {looked}. The installation is "
        f"incomplete: reinstall musclesim (pip install --force-reinstall musclesim, or from a source "
        f"checkout: pip install -e .)"
    )


def models_dir() -> Path:
    """Folder that holds the shipped ``*.xml`` MJCF models and their ``*.muscles.toml`` specs."""
    return _data_dir("models", "*.xml")


def scenarios_dir() -> Path:
    """Folder that holds the shipped ``*.toml`` scenario definitions."""
    return _data_dir("scenarios", "*.toml")


def docs_dir() -> Path:
    """Folder that holds the shipped documentation (``models.md``: the model card, ``coupling.md``)."""
    return _data_dir("docs", "*.md")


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


def doc_path(name: str) -> Path:
    """Path of a shipped document, e.g. ``doc_path("models")`` (the model card)."""
    return _find(docs_dir(), name, ".md", "document")


def list_models() -> list[str]:
    """The names of the shipped MJCF models."""
    return sorted(p.stem for p in models_dir().glob("*.xml"))


def list_scenarios() -> list[str]:
    """The shipped scenario files (without :data:`ENSEMBLE`, the ensembles' parameter table)."""
    return sorted(p.stem for p in scenarios_dir().glob("*.toml") if p.stem != ENSEMBLE)


def ensemble_path() -> Path:
    """Path of the shipped ensemble parameter table (``scenarios/ensemble.toml``)."""
    return _find(scenarios_dir(), ENSEMBLE, ".toml", "ensemble table")


def data_dir() -> Path:
    """Folder that holds the shipped measured data sets (one sub-folder each, with its README.md)."""
    return _data_dir("data", "*/README.md")


def data_path(*parts: str) -> Path:
    """Path of a shipped data file, e.g. ``data_path("cat_soleus", "kirsch1994", "fig12_k.csv")``
    (a ``FileNotFoundError`` naming what is there when it is missing)."""
    path = data_dir().joinpath(*parts)
    if not path.is_file():
        parent = path.parent
        have = sorted(p.name for p in parent.iterdir()) if parent.is_dir() else []
        raise FileNotFoundError(f"no data file {'/'.join(parts)} in {data_dir()}; "
                                f"{parent} holds: {', '.join(have) or 'nothing'}")
    return path


#: the installed packages whose versions decide a run's numbers (recorded in every summary.json)
VERSIONED = ("musclesim", "mujoco", "dm_control", "numba", "llvmlite", "numpy", "scipy")


def package_versions(names: tuple[str, ...] = VERSIONED, *, python: bool = True) -> dict[str, str]:
    """``{name: installed version}`` of ``names`` ("not installed" for a missing one), then
    ``python`` (unless ``python=False``): what made a result (the tested lock, ``constraints.txt``, pins them for the main job)."""
    out = {}
    for name in names:
        try:
            out[name] = version(name)
        except PackageNotFoundError:
            out[name] = "not installed"
    if python:
        out["python"] = platform.python_version()
    return out
