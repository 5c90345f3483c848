"""Sphinx configuration of the hydromech documentation.

Build:  python -m sphinx -W --keep-going -b html docs docs/_build/html
Check:  python -m sphinx -W --keep-going -b doctest -d docs/_build/doctrees docs docs/_build/doctest
"""
import os
import sys

import matplotlib

matplotlib.use("Agg")

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)
sys.path[:0] = [os.path.join(HERE, "_ext"), os.path.join(ROOT, "src"),
                os.path.join(ROOT, "examples")]

import hydromech  # noqa: E402

project = "hydromech"
author = "the hydromech developers"
copyright = "hydromech developers, MIT licence"
version = release = hydromech.__version__

extensions = [
    "myst_parser",
    "sphinx.ext.autodoc",
    "sphinx.ext.doctest",
    "sphinx.ext.mathjax",
    "hm_exec",
    "hm_components",
    "hm_gallery",
]
source_suffix = {".rst": "restructuredtext", ".md": "markdown"}
exclude_patterns = ["_build", "_generated/figures", "Thumbs.db", ".DS_Store", "*.png"]
myst_enable_extensions = ["dollarmath", "colon_fence"]
myst_heading_anchors = 3

# a cross-reference that does not resolve is an error (the build runs with -W); what lives
# outside hydromech (numpy, sympy, fmpy, ...) has no inventory offline and is not checked
nitpicky = True
nitpick_ignore_regex = [
    (r"py:.*", r"(np|numpy|sp|sympy|scipy|fmpy|dask|distributed|networkx|nx|matplotlib|"
               r"pathlib|os|collections|typing|concurrent)\..*"),
    (r"py:.*", r"(ndarray|array_like|callable|optional|Path|PathLike|Figure|Expr|Symbol|Eq|"
               r"Client|Executor|Matrix)"),
]

autodoc_member_order = "bysource"
autodoc_typehints = "description"
autodoc_typehints_description_target = "documented_params"
# no napoleon: the docstrings are plain reST prose ("name [unit]: meaning" paragraphs), not
# Google/NumPy sections, and napoleon would read "L/(1 + L): ..." of a property as its type

# only the {doctest}/{testcode} blocks of the how-tos are tested; the ">>>" sketches inside
# docstrings are illustrations, not tests
doctest_test_doctest_blocks = ""
doctest_global_setup = """
import os, tempfile
import numpy as np
import hydromech
_hm_doctest_dir = tempfile.mkdtemp(prefix="hm_doctest_")
os.chdir(_hm_doctest_dir)
"""



def _plain_bars(app, what, name, obj, options, lines):
    """The docstrings write |x| for magnitudes, which reST reads as a substitution: escape."""
    for i, line in enumerate(lines):
        lines[i] = line.replace("|", "\\|")


def setup(app):
    app.connect("autodoc-process-docstring", _plain_bars)


hm_examples_dir = os.path.join(ROOT, "examples")

html_theme = "alabaster"
html_title = f"hydromech {release}"
html_static_path = ["_static"]
html_css_files = ["hydromech.css"]
html_theme_options = {"page_width": "1100px", "sidebar_width": "230px",
                      "description": "virtual servo-hydraulic test rigs as FMI 2.0 FMUs"}
html_sidebars = {"**": ["about.html", "navigation.html", "searchbox.html"]}

# MathJax renders the component equations; Debian's libjs-mathjax (installed by .ci/docs)
# is used when HYDROMECH_DOCS_LOCAL_MATHJAX=1 (an offline check of the pages), else the CDN
_MATHJAX = "/usr/share/javascript/mathjax/MathJax.js"
if os.environ.get("HYDROMECH_DOCS_LOCAL_MATHJAX") == "1" and os.path.isfile(_MATHJAX):
    mathjax_path = "file://" + _MATHJAX + "?config=TeX-AMS-MML_HTMLorMML"
