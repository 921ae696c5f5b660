"""Sphinx configuration of phasescrew's documentation (built by .ci/run: ``python -m sphinx -W -n -b html docs OUT``).

Pages are MyST Markdown; the API reference is autodoc with napoleon (numpydoc sections). The figures quoted
from the committed reports are generated at build time from reports/*.json by ``_ext/phasescrew_reports.py``.
"""

from __future__ import annotations

import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE / "_ext"))
sys.path.insert(0, str(HERE.parent / "src"))          # document the checkout's sources, installed or not

from phasescrew._version import __version__

project = "phasescrew"
author = "The phasescrew developers"
copyright = "2026, The phasescrew developers"
version = release = __version__

extensions = [
    "myst_parser",
    "sphinx.ext.autodoc",
    "sphinx.ext.napoleon",
    "sphinx.ext.intersphinx",
    "sphinx.ext.mathjax",
    "phasescrew_reports",
    "phasescrew_refs",
    "phasescrew_sections",
]
source_suffix = {".md": "markdown", ".rst": "restructuredtext"}
root_doc = "index"
exclude_patterns = ["_build", "_generated/**", "README.md"]
myst_enable_extensions = ["colon_fence", "deflist", "dollarmath"]
myst_heading_anchors = 3

html_theme = "furo"
html_title = f"phasescrew {release}"
# The committed reports, HTML and plots, served beside the pages (the gallery links them): reports/X -> X.
html_extra_path = ["_generated/extra"]
(HERE / "_generated" / "extra").mkdir(parents=True, exist_ok=True)   # filled at builder-inited

autodoc_member_order = "bysource"
autodoc_typehints = "description"
autodoc_default_options = {"members": True, "show-inheritance": False}
napoleon_google_docstring = False
napoleon_numpy_docstring = True
napoleon_use_rtype = False
napoleon_preprocess_types = True

intersphinx_mapping = {
    "python": ("https://docs.python.org/3", None),
    "numpy": ("https://numpy.org/doc/stable", None),
}
# No network in CI's docs build is needed: intersphinx inventories are optional (a missing one is a warning
# that -W would turn into an error), so they are only fetched when PHASESCREW_DOCS_INTERSPHINX=1.
import os

if os.environ.get("PHASESCREW_DOCS_INTERSPHINX") != "1":
    intersphinx_mapping = {}

nitpicky = True
# External names that cannot resolve without intersphinx (the build works offline), and numpy's typing
# aliases, which autodoc prints from annotations but no inventory documents as classes.
nitpick_ignore_regex = [
    ("py:class", r"numpy\..*"),
    ("py:class", r"np\..*"),
    ("py:class", r"(collections\.abc|typing)\..*"),
    ("py:class", r"os\.PathLike"),
    ("py:class", r"(Path|pathlib\.Path|Enum|enum\.Enum|str|int|float|bool|dict|list|tuple|object|type|None)"),
    ("py:class", r"(ArrayLike|NDArray|Sequence|Mapping|Iterable|Callable|Any)"),
    ("py:exc", r"(ValueError|OSError|AssertionError|KeyError|TypeError|RuntimeError|NotImplementedError)"),
    ("py:obj", r"(typing|collections\.abc)\..*"),
    ("py:class", r"pytest\..*"),
    ("py:class", r"hypothesis\..*"),                   # the strategies' return annotations
    ("py:class", r"(sequence|array|array_like|callable|ndarray)"),   # numpydoc's type words in Parameters sections
    ("py:class", r"_pytest\..*"),
]
