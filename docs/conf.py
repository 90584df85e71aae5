"""Sphinx configuration of the eadrl documentation (``scripts/docs.sh`` builds it to ``docs/_build/html``)."""

from __future__ import annotations

import os
import sys
from pathlib import Path

DOCS = Path(__file__).resolve().parent
sys.path.insert(0, str(DOCS / "_ext"))  # the project's own small extension (eadrl_docs)
sys.path.insert(0, str(DOCS.parent))  # the checkout's eadrl, also without an install
os.environ.setdefault("MPLBACKEND", "Agg")

import eadrl  # noqa: E402

project = "eadrl"
author = "eadrl developers"
copyright = "eadrl developers"
version = release = eadrl.__version__

extensions = [
    "sphinx.ext.autodoc",
    "sphinx.ext.autosummary",
    "sphinx.ext.napoleon",
    "sphinx.ext.viewcode",
    "myst_parser",
    "eadrl_docs",
]
source_suffix = {".rst": "restructuredtext", ".md": "markdown"}
exclude_patterns = ["_build"]
templates_path = ["_templates"]

html_theme = "furo"
html_title = f"eadrl {release}"
html_static_path: list[str] = []

autosummary_generate = True
autodoc_default_options = {
    "members": True,
    "show-inheritance": True,
    # a package's __all__ re-exports its modules' names: document each where it is defined, once
    "ignore-module-all": True,
}
autodoc_member_order = "bysource"
autodoc_typehints = "signature"
napoleon_google_docstring = True
napoleon_numpy_docstring = False
# gymnasium's and stable-baselines3's docstrings belong to their own documentation (and are not all valid reST)
autodoc_inherit_docstrings = False

# Markdown pages (RESULTS.md, BENCHMARKS.md and docs/reliability.md): anchors for their headings
myst_heading_anchors = 4
# RESULTS.md goes from "##" sections straight to "####" tables; the page renders the same either way
suppress_warnings = ["myst.header"]
# quotes and ellipses only: "--" in the CLI's help texts stays two hyphens
smartquotes_action = "qe"
