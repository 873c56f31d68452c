"""Sphinx extension of the hkrl_edu site: the pages generated from the package at build time.

* ``config-inited``: copies ``notebooks/*.ipynb`` to ``docs/notebooks/`` and writes one API page
  per public module to ``docs/api/`` (both ignored by git; only changed files are rewritten, so
  the cached build stays cached);
* ``source-read``: fills ``equation_map.md`` with the map generated from the registry, the
  assignment pages' ``<!-- hkrl:assignment-table NOTEBOOK -->`` markers with their tables, and
  appends to the index's ``<!-- hkrl:more-pages -->`` toctree any top-level page no toctree of
  the index names (so that a new page is part of the site, not an orphan);
* ``autodoc-process-docstring``: an equation's function shows the formula of its decorator;
* a transform turns an image standing alone in a paragraph into a figure whose caption is the
  image's alt text (so the Markdown pages read the same on the code host, with captions here);
* ``missing-reference`` and ``build-finished``: the equation map's function links must resolve
  and its source links must reach a block of sphinx.ext.viewcode's pages, else a warning (an
  error under ``-W``).
"""

from __future__ import annotations

import logging as _logging
import os
import re
from pathlib import Path

import hkrl_pages
from docutils import nodes
from sphinx.application import Sphinx
from sphinx.transforms import SphinxTransform
from sphinx.util import logging

logger = logging.getLogger(__name__)

MAP_DOC = "equation_map"
TABLE_MARK = re.compile(r"<!--\s*hkrl:assignment-table\s+(\S+)\s*-->")
MORE_MARK = "<!-- hkrl:more-pages -->"
#: Pages that benchmarks/*.py write, starting at "##": the title the site gives each.
WRITTEN_BY_SCRIPTS = {
    "benchmarks_pendulum": "Benchmark: the pendulum integrator",
    "benchmarks_hexapod": "Benchmark: the hexapod environment",
    "benchmarks_learners": "Benchmark: the learners' cost per step",
}


class DocstringMarkup(_logging.Filter):
    """Holds back docutils' markup complaints about the package's docstrings.

    The docstrings are written for ``help()``: plain text with ASCII formulas (``|z|``, ``a * b``,
    Markdown-style tables), which reStructuredText reads as substitutions, emphasis or line
    blocks.  Their complaints, for the docstrings read in this build (a fresh build reads them
    all), are written to ``docs/_build/docstring_markup.txt`` instead of failing the build; every
    other warning still does.  ``HKRL_DOCS_STRICT_DOCSTRINGS=1`` counts
    them as warnings again.
    """

    def __init__(self) -> None:
        super().__init__()
        self.held: list[str] = []

    def filter(self, record: _logging.LogRecord) -> bool:
        location = str(getattr(record, "location", "") or "")
        if getattr(record, "type", "") == "docutils" and "docstring of hkrl_edu." in location:
            self.held.append(f"{location}: {record.getMessage()}")
            return False
        return True


def _hold_docstring_markup(app: Sphinx) -> None:
    if os.environ.get("HKRL_DOCS_STRICT_DOCSTRINGS") == "1":
        return
    held = DocstringMarkup()
    for handler in _logging.getLogger("sphinx").handlers:
        if handler.level >= _logging.WARNING:  # the warning handler: first, before it counts
            handler.filters.insert(0, held)
    app.hkrl_docstring_markup = held


def _report_docstring_markup(app: Sphinx, exc) -> None:
    held = getattr(app, "hkrl_docstring_markup", None)
    if held is None:
        return
    path = Path(app.outdir).parent / "docstring_markup.txt"
    path.write_text("".join(f"{line}\n" for line in held.held), encoding="utf-8")
    if held.held:
        logger.info("%d markup problems in hkrl_edu's docstrings, not counted as warnings: %s",
                    len(held.held), path)


def _prepare(app: Sphinx, config) -> None:
    srcdir = Path(app.srcdir)
    hkrl_pages.sync_notebooks(srcdir)
    hkrl_pages.write_api_pages(srcdir)


def _depend_on_sources(app: Sphinx) -> None:
    """Re-read the current generated page when the notebooks, tests or package change."""
    root = hkrl_pages.ROOT
    paths = [*hkrl_pages.notebook_sources(root), *sorted((root / "tests").rglob("test_*.py")),
             *sorted((root / "hkrl_edu").rglob("*.py")), root / "hkrl_edu" / "equation_map.json",
             Path(hkrl_pages.__file__), Path(__file__)]  # and the generators themselves
    for path in paths:
        app.env.note_dependency(str(path))


def _fill(app: Sphinx, docname: str, source: list[str]) -> None:
    if docname == MAP_DOC:
        source[0] = hkrl_pages.equation_map_source()
        _depend_on_sources(app)
    elif docname.startswith("assignments/") and TABLE_MARK.search(source[0]):
        source[0] = TABLE_MARK.sub(lambda m: hkrl_pages.assignment_table(m.group(1)), source[0])
        _depend_on_sources(app)
    elif docname == "equations" and not source[0].lstrip().startswith("#"):
        # docs/equations.md is exactly `hkrl-edu equations --markdown` (a test keeps it so): the
        # site gives it a title
        source[0] = ("# The registry as a table\n\n`hkrl-edu equations --markdown`; the "
                     "[equation map](equation_map.md) links each row.\n\n" + source[0])
    elif docname in WRITTEN_BY_SCRIPTS and source[0].lstrip().startswith("## "):
        # the benchmark scripts write these pages as sections (## ...); the site gives each a title
        source[0] = f"# {WRITTEN_BY_SCRIPTS[docname]}\n\n" + source[0]
    elif docname == app.config.root_doc and MORE_MARK in source[0]:
        named = set(re.findall(r"^([\w/.-]+)\s*$", source[0], flags=re.M))
        pages = sorted(p.stem for p in Path(app.srcdir).glob("*.md")
                       if p.stem != app.config.root_doc and p.stem not in named)
        source[0] = source[0].replace(MORE_MARK, "\n".join(pages))


def _outdated(app: Sphinx, env, added, changed, removed) -> list[str]:
    """The index is re-read on every build: its last toctree lists the pages no toctree names,
    which a new page changes without touching the index."""
    return [app.config.root_doc]


def _equation_math(app: Sphinx, what: str, name: str, obj, options, lines: list[str]) -> None:
    """Put the registered LaTeX under the first line of an equation function's docstring."""
    label = getattr(obj, "equation_label", None)
    if what != "function" or label is None:
        return
    from hkrl_edu.equations import EQUATIONS

    eq = EQUATIONS.get(label)
    if eq is None or eq.func is not obj:
        return
    lines[1:1] = ["", ".. math::", "", f"   {eq.latex}", ""]


class ImplicitFigures(SphinxTransform):
    """A paragraph holding only images (one per line) becomes one figure per image, captioned by
    the image's alt text.  Images inside tables, lists and links stay as they are."""

    default_priority = 400

    def apply(self, **kwargs) -> None:
        for para in list(self.document.findall(nodes.paragraph)):
            if not isinstance(para.parent, (nodes.section, nodes.document)):
                continue
            kids = [k for k in para.children
                    if not (isinstance(k, nodes.Text) and not k.astext().strip())]
            if not kids or not all(isinstance(k, nodes.image) for k in kids):
                continue
            figures = []
            for img in kids:
                alt = img.get("alt", "").strip()
                if not alt:
                    figures = []
                    break
                fig = nodes.figure("", img.deepcopy(), nodes.caption(alt, alt))
                fig.source, fig.line = para.source, para.line
                self.document.set_id(fig)
                figures.append(fig)
            if figures:
                para.replace_self(figures)


def _missing(app: Sphinx, env, node, contnode):
    if env.docname == MAP_DOC and node.get("refdomain") == "py":
        logger.warning("equation map: %s is not in the API reference", node.get("reftarget"),
                       location=node)
    return None


def _check_sources(app: Sphinx, exc) -> None:
    if exc is not None or app.builder.format != "html":
        return
    out = Path(app.outdir)
    for row in hkrl_pages.equation_map_rows():
        page, _, anchor = row["source"].partition("#")
        path = out / page
        if not path.exists() or f'id="{anchor}"' not in path.read_text(encoding="utf-8"):
            logger.warning("equation map: Eq. (%s) links to %s, which viewcode did not write",
                           row["label"], row["source"])


def setup(app: Sphinx) -> dict:
    _hold_docstring_markup(app)
    app.connect("config-inited", _prepare)
    app.connect("source-read", _fill)
    app.connect("env-get-outdated", _outdated)
    app.connect("autodoc-process-docstring", _equation_math)
    app.connect("missing-reference", _missing)
    app.connect("build-finished", _check_sources)
    app.connect("build-finished", _report_docstring_markup)
    app.add_transform(ImplicitFigures)
    return {"version": "1", "parallel_read_safe": True, "parallel_write_safe": True}
