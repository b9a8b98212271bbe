"""Sphinx configuration of gtctlc's documentation (``make docs``).

Built offline: no intersphinx, MathJax 2 from the jupyter-server-mathjax package copied
into ``_static/mathjax`` (``_ext/gtctlc_pages.py``), the notebooks executed locally.
Notebook execution: ``nb_execution_mode`` is ``"cache"`` for ``make docs`` (each
notebook run once by jupyter-cache and its outputs kept in ``_build/.jupyter_cache``
until the notebook changes) and ``"off"`` in the test suite (``-D nb_execution_mode=off``).
"""

from __future__ import annotations

import os
import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE / "_ext"))

project = "gtctlc"
author = "gtctlc developers"
copyright = "2026, gtctlc developers"  # noqa: A001 (Sphinx's name)

extensions = [
    "myst_nb",
    "sphinx.ext.autodoc",
    "sphinx.ext.autosummary",
    "sphinx.ext.napoleon",
    "sphinx.ext.mathjax",
    "gtctlc_pages",
    "gtctlc_docstrings",
]

exclude_patterns = ["_build", "Thumbs.db", ".DS_Store", "generated/notebooks/.ipynb_checkpoints"]
templates_path = ["_templates"]
html_theme = "furo"
html_title = "gtctlc"
html_static_path: list[str] = []

# MyST: $…$ and $$…$$ maths, ::: fences, (label)= targets; headings linkable to depth 3.
myst_enable_extensions = ["dollarmath", "amsmath", "colon_fence", "deflist"]
myst_heading_anchors = 3
myst_update_mathjax = False  # MathJax 2 is configured below, not MathJax 3

# Maths offline: MathJax 2.7 shipped by jupyter-server-mathjax (no CDN).
mathjax_path = "mathjax/MathJax.js?config=TeX-AMS-MML_HTMLorMML-full"
mathjax2_config = {
    "tex2jax": {"inlineMath": [["\\(", "\\)"]], "displayMath": [["\\[", "\\]"]],
                "processEscapes": True},
    # the wheel ships the STIX-Web web fonts alone (as Jupyter's own MathJax config uses)
    "HTML-CSS": {"availableFonts": [], "preferredFont": None, "webFont": "STIX-Web",
                 "imageFont": None},
    "MathMenu": {"showLocale": False},
    "menuSettings": {"zoom": "None"},
}

# Notebooks: executed once and cached (make docs), or not at all (the tests).
nb_execution_mode = os.environ.get("GTCTLC_DOCS_EXECUTE", "cache")
nb_execution_timeout = 600
nb_execution_in_temp = True  # what a notebook writes stays out of the source tree
nb_execution_raise_on_error = True
nb_execution_cache_path = str(HERE / "_build" / ".jupyter_cache")
nb_merge_streams = True

# API reference: one page per module from its docstrings (Google style).
autosummary_generate = True
autosummary_ignore_module_all = True
autodoc_default_options = {"members": True, "show-inheritance": True,
                           "ignore-module-all": True}
autodoc_typehints = "description"
autodoc_member_order = "bysource"
napoleon_google_docstring = True
napoleon_numpy_docstring = False
napoleon_use_rtype = False
napoleon_use_ivar = True  # Attributes as fields: dataclass fields are documented once

# A short name in a type hint ("type", "Context") that several classes define as an
# attribute or a class is left unlinked instead of warned about (no nitpicky mode).
suppress_warnings = ["myst.header", "ref.python"]
