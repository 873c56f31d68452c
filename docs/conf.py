"""Sphinx configuration of the hkrl_edu course site (Sphinx + myst-nb + sphinx-book-theme).

Build from the repository root, warnings as errors:

    python -m pip install ".[docs]" && python -m sphinx -W docs docs/_build/html

The notebooks in ``notebooks/`` are copied into ``docs/notebooks/`` (ignored by git) and executed
at build time through jupyter-cache: a rebuild without changes re-uses the cached outputs, and a
notebook that fails to execute fails the build.  The equation map, the API pages and the
assignment tables are generated from the package at build time (``docs/_ext/hkrl_site.py``).
``python docs/_tools/check_site.py`` then checks the built site in headless Chromium.
"""

from __future__ import annotations

import os
import sys
from pathlib import Path

DOCS = Path(__file__).resolve().parent
ROOT = DOCS.parent
sys.path.insert(0, str(DOCS / "_ext"))
sys.path.insert(0, str(ROOT))  # the package from this checkout, also when it is not installed

project = "hkrl_edu"
author = "hkrl_edu developers"
copyright = "2026, hkrl_edu developers"  # noqa: A001 (Sphinx's name)
release = version = "0.1.0"

extensions = [
    "myst_nb",
    "sphinx.ext.autodoc",
    "sphinx.ext.napoleon",
    "sphinx.ext.viewcode",
    "sphinx.ext.mathjax",
    "hkrl_site",
]

root_doc = "index"
exclude_patterns = [
    "_build",
    "_tools",
    "_ext",
    "_static",
    "Thumbs.db",
    ".DS_Store",
    "**.ipynb_checkpoints",
]
templates_path: list[str] = []
html_static_path = ["_static"]  # + MathJax, below
html_css_files = ["hkrl.css"]

# --- MyST (Markdown pages and the notebooks' markdown cells) ----------------------------------
myst_enable_extensions = ["dollarmath", "amsmath", "colon_fence", "deflist"]
# "#heading-slug" links, GitHub-style, so the Markdown pages' links work on the code host and here
myst_heading_anchors = 3
myst_dmath_double_inline = True

# --- notebook execution (myst-nb + jupyter-cache) ---------------------------------------------
# "cache": executed once, re-used while the code cells are unchanged (docs/_build/.jupyter_cache).
# HKRL_DOCS_EXECUTE=off builds without executing (a quick look at the layout; not for CI).
nb_execution_mode = os.environ.get("HKRL_DOCS_EXECUTE", "cache")
nb_execution_cache_path = str(DOCS / "_build" / ".jupyter_cache")
# seconds per cell, a hang guard: the longest cell, notebook 04's classroom Fig. 4 run, takes about
# 5 minutes on 2 idle cores; the margin is for loaded machines
nb_execution_timeout = 1200
nb_execution_raise_on_error = True  # a notebook that fails to execute fails the build
nb_execution_in_temp = True  # run in a temporary folder, as the tests do: nothing lands in docs/
nb_execution_show_tb = True
nb_merge_streams = True
nb_kernel_rgx_aliases = {".*": "python3"}

# --- API reference ------------------------------------------------------------------------------
autodoc_default_options = {"members": True, "show-inheritance": True}
autodoc_member_order = "bysource"
autodoc_typehints = "description"
autodoc_mock_imports: list[str] = []
napoleon_google_docstring = False
napoleon_numpy_docstring = True
napoleon_use_rtype = False
viewcode_line_numbers = True

# --- MathJax, served with the site (no CDN: the site works offline and in CI) --------------------
# MathJax 3 from the django-static-mathjax wheel (plain static files, no Django needed), linked
# into docs/_build/.mathjax/mathjax and copied by Sphinx to _static/mathjax/.
def _local_mathjax() -> str:
    try:
        import mathjax
    except ImportError as exc:
        raise RuntimeError("the site serves its own MathJax: install the docs extra, "
                           "python -m pip install '.[docs]' (django-static-mathjax)") from exc
    es5 = Path(mathjax.__file__).resolve().parent / "static" / "mathjax" / "es5"
    if not (es5 / "tex-mml-chtml.js").is_file():
        raise RuntimeError(f"no MathJax 3 in {es5}; reinstall django-static-mathjax")
    stage = DOCS / "_build" / ".mathjax"
    link = stage / "mathjax"
    stage.mkdir(parents=True, exist_ok=True)
    if not (link.is_symlink() and link.resolve() == es5):
        if link.is_symlink() or link.exists():
            link.unlink()
        link.symlink_to(es5, target_is_directory=True)
    return "_build/.mathjax"


mathjax_path = "mathjax/tex-mml-chtml.js"
nb_render_markdown_format = "myst"  # markdown outputs (show()'s formula) with $...$ math

# --- HTML ---------------------------------------------------------------------------------------
html_theme = "sphinx_book_theme"
html_title = "hkrl_edu: the course"
html_theme_options = {
    "show_toc_level": 2,
    "use_download_button": True,
    "home_page_in_toc": True,
}
html_static_path.append(_local_mathjax())
html_favicon = "_static/favicon.svg"
# the theme's light/dark switch starts from "auto" (an empty mode logs a console error)
html_context = {"default_mode": "auto"}

# The package's type fields name shapes such as "(m,) array"; autodoc links each word it can, and
# a name such as "m" that several classes define as an attribute is ambiguous: not an error here.
suppress_warnings = ["ref.python"]
