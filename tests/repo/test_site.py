"""The course site's equation map, without building the site.

``docs/_ext/hkrl_pages.py`` generates the equation-map page (MyST Markdown) from the registry when
the site is built.  Here its text is generated directly and read back:

* every registered label has one row, naming its function and linking its tests and its
  notebook section;
* each section link is ``notebooks/<notebook>#<anchor>`` where the notebook exists and the anchor
  is the heading anchor (GitHub-style slug, as ``myst_heading_anchors`` makes it) of a heading of
  that notebook that names ``Eq. (<label>)``;
* each test link points to a target defined on the page, for a test function that exists;
* a section whose heading is gone is an error, and a repeated heading gets MyST's ``-1`` anchor.

The full build (``python -m sphinx -W docs docs/_build/html``) and the browser check
(``docs/_tools/check_site.py``) are a separate step of ``.ci/run``.
"""

from __future__ import annotations

import importlib.util
import json
import re
from pathlib import Path

import pytest
from conftest import ROOT

from hkrl_edu.equations import EQUATIONS

PAGES_PY = ROOT / "docs" / "_ext" / "hkrl_pages.py"


def _load_pages():
    spec = importlib.util.spec_from_file_location("hkrl_pages", PAGES_PY)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


pages = _load_pages()


def slug(title: str) -> str:
    """GitHub's heading anchor: lowercase, spaces to hyphens, other non-word characters dropped."""
    return re.sub(r"[^\w\- ]", "", title.lower()).replace(" ", "-")


def notebook_anchors(path: Path) -> dict[str, str]:
    """anchor -> heading text, for every markdown heading of a notebook (first occurrence)."""
    nb = json.loads(path.read_text(encoding="utf-8"))
    out: dict[str, str] = {}
    for cell in nb["cells"]:
        if cell["cell_type"] != "markdown":
            continue
        for line in "".join(cell["source"]).splitlines():
            m = re.match(r"^#{1,6}\s+(.*?)\s*$", line)
            if m:
                out.setdefault(slug(m.group(1)), m.group(1))
    return out


@pytest.fixture(scope="module")
def source() -> str:
    return pages.equation_map_source(ROOT)


def _rows(source: str) -> dict[str, str]:
    rows = {}
    for line in source.splitlines():
        m = re.match(r"^\| \(([^)]+)\) \|", line)
        if m:
            assert m.group(1) not in rows, f"Eq. ({m.group(1)}) has two rows"
            rows[m.group(1)] = line
    return rows


def test_slug_matches_myst_when_installed():
    myst_slugs = pytest.importorskip("myst_parser.slugs")
    for title in ("Eq. (1): control command", "Eq. (dC0): bias update", "Eq. (s): output function",
                  "Fig. 4: learning to walk, with noise and with the homeokinetic probe"):
        assert slug(title) == myst_slugs.github_slugify(title) == pages.github_slug(title)


def test_every_label_has_a_row_with_function_and_test(source):
    rows = _rows(source)
    assert list(rows) == list(EQUATIONS), "rows must be the registry's labels, in its order"
    targets = set(re.findall(r"^\((eqtest-[a-z0-9-]+)\)=$", source, flags=re.M))
    tests_text = {p.name: p.read_text(encoding="utf-8") for p in (ROOT / "tests").rglob("test_*.py")}
    for label, row in rows.items():
        eq = EQUATIONS[label]
        assert f"{{py:func}}`~{eq.name}`" in row, f"Eq. ({label}): row does not name {eq.name}"
        mod, qual = eq.func.__module__, eq.func.__qualname__
        assert f'href="_modules/{mod.replace(".", "/")}.html#{qual}"' in row, \
            f"Eq. ({label}): no source link"
        refs = re.findall(r"\{ref\}`(\w+) <(eqtest-[a-z0-9-]+)>`", row)
        assert refs, f"Eq. ({label}): no test linked"
        for name, target in refs:
            assert target in targets, f"Eq. ({label}): test link {target} has no target on the page"
            assert any(re.search(rf"^def {name}\(", text, flags=re.M)
                       for text in tests_text.values()), f"Eq. ({label}): no test {name}"


def test_the_tests_code_is_included_from_existing_files(source):
    includes = re.findall(r"^```\{literalinclude\} \.\./(\S+)\n:pyobject: (\w+)$", source, flags=re.M)
    assert includes, "the page includes no test code"
    for path, name in includes:
        assert (ROOT / path).is_file(), f"the page includes {path}, which does not exist"
        assert re.search(rf"^def {name}\(", (ROOT / path).read_text(encoding="utf-8"), flags=re.M), \
            f"{path} has no test {name}"


def test_every_label_links_its_notebook_section(source):
    rows = _rows(source)
    for label in EQUATIONS:
        links = re.findall(r"\]\(notebooks/([\w.-]+\.ipynb)#([\w-]+)\)", rows[label])
        assert links, f"Eq. ({label}): no link to a notebook section"
        for notebook, anchor in links:
            path = ROOT / "notebooks" / notebook
            assert path.is_file(), f"Eq. ({label}) links notebooks/{notebook}, which does not exist"
            anchors = notebook_anchors(path)
            assert anchor in anchors, (f"Eq. ({label}): #{anchor} is not a heading anchor of "
                                       f"{notebook} (it has {sorted(anchors)})")
            assert f"Eq. ({label})" in anchors[anchor], \
                f"Eq. ({label}) links the section {anchors[anchor]!r} of {notebook}"


def _fake_root(tmp_path: Path, headings: list[str]) -> Path:
    nb = {"cells": [{"cell_type": "markdown", "metadata": {}, "source": f"## {h}\n\ntext"}
                    for h in headings], "metadata": {}, "nbformat": 4, "nbformat_minor": 5}
    (tmp_path / "notebooks").mkdir()
    (tmp_path / "notebooks" / "01_x.ipynb").write_text(json.dumps(nb), encoding="utf-8")
    return tmp_path


def test_section_link_anchor_and_errors(tmp_path):
    root = _fake_root(tmp_path, ["Eq. (1): control command", "Notes", "Notes"])
    assert pages.section_link("01_x.ipynb: Eq. (1): control command", root) == (
        "01_x.ipynb", "Eq. (1): control command", "eq-1-control-command")
    assert [a for _l, _t, a in pages.notebook_headings(root / "notebooks" / "01_x.ipynb")] == [
        "eq-1-control-command", "notes", "notes-1"]
    with pytest.raises(ValueError, match="section must be a heading of notebooks/01_x.ipynb"):
        pages.section_link("01_x.ipynb: Eq. (1): the control command", root)


def test_site_index_lists_the_equation_map_and_the_notebooks():
    index = (ROOT / "docs" / "index.md").read_text(encoding="utf-8")
    entries = set(re.findall(r"^([\w/.-]+)\s*$", index, flags=re.M))
    assert "equation_map" in entries
    for path in sorted((ROOT / "notebooks").glob("*.ipynb")):
        assert f"notebooks/{path.stem}" in entries, f"the site's index does not list {path.name}"
