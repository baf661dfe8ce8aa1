"""Sphinx configuration of the tcpa-fmi documentation (MyST Markdown pages, API reference from the docstrings).

Build: ``python -m sphinx -W --keep-going -b html docs docs/_build/html`` (``.ci/run`` runs it).  The build
imports the package but needs neither the built FMUs nor the network.
"""

from __future__ import annotations

import datetime
import sys
from pathlib import Path

import tcpa_fmi

sys.path.insert(0, str(Path(__file__).parent / "_ext"))

project = "tcpa-fmi"
author = "tcpa-fmi authors"
copyright = f"{datetime.date.today().year}, {author}"
release = tcpa_fmi.__version__
version = release

extensions = [
    "myst_parser",
    "sphinx.ext.autodoc",
    "sphinx.ext.autosummary",
    "sphinx.ext.mathjax",
    "numpydoc",
    "sphinxarg.ext",
    "plain_docstrings",
]

source_suffix = {".md": "markdown", ".rst": "restructuredtext"}
root_doc = "index"
exclude_patterns = ["_build", "Thumbs.db", ".DS_Store"]
templates_path = ["_templates"]

myst_enable_extensions = ["colon_fence", "dollarmath"]
myst_heading_anchors = 3

autosummary_generate = True
autodoc_default_options = {"members": True, "show-inheritance": True}
autodoc_member_order = "bysource"
autodoc_typehints = "none"
numpydoc_show_class_members = False
numpydoc_class_members_toctree = False

html_theme = "alabaster"
html_static_path: list[str] = []
html_title = f"tcpa-fmi {release}"
