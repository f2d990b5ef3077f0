"""Sphinx configuration of the musclesim documentation site (built by ``bash scripts/docs.sh``).

The source folder is ``docs/``; this configuration lives in ``docs/_sphinx/`` (``sphinx-build -c``)
because ``docs/`` itself ships as package data (the model card travels with the package and into
every results folder) and a ``conf.py`` there would be installed as a module.

Why Sphinx with MyST rather than MkDocs: the API reference comes from the docstrings with
``sphinx.ext.autodoc`` and is cross-checked by ``-n`` (nitpicky: every reference must resolve),
the existing Markdown pages (``docs/models.md``, ``docs/coupling.md``) are read as they are by
myst-parser, and the ``$...$`` math of the model card renders with MathJax. The generated pages
(CLI, scenarios, environments, tutorials) are written by :mod:`musclesim_docs` before reading.
"""

from __future__ import annotations

import os
import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))

import musclesim  # noqa: E402

project = "musclesim"
author = "the musclesim authors"
copyright = "the musclesim authors, Apache-2.0"
release = version = musclesim.__version__

extensions = ["myst_parser", "sphinx.ext.autodoc", "sphinx.ext.napoleon", "sphinx.ext.mathjax",
              "musclesim_docs"]
root_doc = "index"
source_suffix = {".md": "markdown", ".rst": "restructuredtext"}
exclude_patterns = ["_build", "_sphinx", "tutorials", "_generated/*.md", "_generated/tutorials/*/**", "images"]  # _generated/*.md: {include}d

myst_enable_extensions = ["dollarmath", "amsmath", "colon_fence", "deflist"]
myst_heading_anchors = 4
myst_dmath_double_inline = True
suppress_warnings = ["myst.header"]   # the model card starts sections at ### under a ## (kept as written)

autodoc_default_options = {"members": True, "undoc-members": True, "show-inheritance": True}
autodoc_member_order = "bysource"
autodoc_typehints = "signature"
autodoc_preserve_defaults = False
napoleon_google_docstring = True
napoleon_numpy_docstring = False
napoleon_use_param = False   # "x (m): ..." keeps its unit as text, not as a class reference
napoleon_use_rtype = False
napoleon_use_ivar = True
add_module_names = False

nitpicky = True
# No network at build time, so no intersphinx inventories: references into third-party packages
# (numpy, mujoco, dm_control, ...) cannot resolve and are the only ones let through. Every
# reference into musclesim must resolve.
_THIRD_PARTY = r"(np|numpy|numpy\.typing|npt|mujoco|dm_control|dm_env|gymnasium|gym|scipy|matplotlib|numba|" \
               r"dask|distributed|tqdm|pyarrow|imageio|threadpoolctl|argparse|pathlib|typing|collections|" \
               r"concurrent|multiprocessing|subprocess|contextlib|dataclasses|enum|io|os|ctypes|abc|tomllib|" \
               r"datetime|types|json|logging|importlib|shutil|tempfile|signal|threading|functools|_thread|builtins|specs|control|" \
               r"base|rewards|containers)(\..*)?"
nitpick_ignore_regex = [(r"py:.*", _THIRD_PARTY),
                        (r"py:.*", r"(Path|Mapping|Sequence|Iterable|Iterator|Callable|Any|ArrayLike|NDArray|"
                                   r"MjModel|MjData|MjvScene|Environment|Physics|Task|TimeStep|BoundedArray|"
                                   r"Array|RandomState|Generator|Future|Client|ModuleType|TextIO|IO|"
                                   r"PathLike|Self|Literal|ClassVar|Protocol|TypeAlias|Namespace|"
                                   r"ArgumentParser|Popen|Lock|Event|Pool|Enum|IntEnum)(\[.*\])?"),
                        # napoleon reads the unit in "x (m): ..." as a type; a unit or a phrase is no class
                        # Gymnasium's own attributes of an Env; builtins
                        (r"py:(attr|meth)", r"(render_mode|observation_space|action_space|np_random_seed|np_random)"),
                        (r"py:func", r"(open|print|repr|len|pickle\..*)"),
                        # private names are not part of the reference
                        (r"py:.*", r"(.*\.)?_.*"),
                        # type variables (T, R) of generic signatures
                        (r"py:class", r"(.*\.)?[A-Z]"),
                        (r"py:class", r"(m|m/s|s|N|N/m|N m|rad|rad/s|Hz|1|-|kg|.*\s.*|.*[\[\]'].*)")]

# "--executor" stays two hyphens and quotes stay straight: a reader copies commands off these pages
smartquotes = False

html_theme = "furo"
html_title = f"musclesim {release}"
# responsive tables and code: long cells wrap, wide tables and code blocks scroll inside the page
html_static_path = ["_static"]
html_css_files = ["musclesim.css"]

# musclesim_docs: tutorials at reduced fidelity when MUSCLESIM_DOCS_QUICK=1 (the test's build)
musclesim_docs_quick = os.environ.get("MUSCLESIM_DOCS_QUICK", "") not in ("", "0")
