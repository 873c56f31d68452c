"""The site's generated pages, as MyST Markdown text: the equation map, the API pages, the
assignment tables; and the copy of the notebooks into the site's source tree.

Plain Python (no Sphinx import), so that ``tests/repo/test_site.py`` can read the equation map's
source without building the site.  ``hkrl_site.py`` (the Sphinx extension beside this file) puts
the text into the build.

Anchors of notebook sections are MyST's heading anchors (``myst_heading_anchors``, GitHub-style
slugs): ``## Eq. (1): control command`` in ``01_continuous_rl.ipynb`` is
``notebooks/01_continuous_rl.ipynb#eq-1-control-command``.  The build checks each link
(a missing anchor is a warning, and ``-W`` makes it an error).
"""

from __future__ import annotations

import importlib
import json
import pkgutil
import re
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
#: Where the build-time copies of ``notebooks/*.ipynb`` go (ignored by git).
NOTEBOOK_COPY_DIR = "notebooks"
#: The notebooks that are assignments: the ones with exercise cells.
EXERCISE_RE = re.compile(r"^# Exercise: Eq\. \(([^)]+)\)\s*$")

_GITHUB_CLEAN = re.compile(r"[^\w\u4e00-\u9fff\- ]")


# ----------------------------------------------------------------------------------------------
# notebooks: headings, anchors, copies


def github_slug(title: str) -> str:
    """GitHub-style slug, as MyST's ``myst_heading_anchors``: lowercase, spaces to hyphens, every
    other character that is not a word character or a hyphen dropped."""
    return _GITHUB_CLEAN.sub("", title.lower().replace(" ", "-"))


def _heading_text(markdown: str) -> str:
    """A heading's text as MyST slugs it: math dropped, links and emphasis reduced to their text."""
    text = re.sub(r"\$[^$]*\$", "", markdown)
    text = re.sub(r"!?\[([^\]]*)\]\([^)]*\)", r"\1", text)
    text = text.replace("**", "").replace("`", "")
    return text.strip()


def _cells(nb_path: Path) -> list[dict]:
    nb = json.loads(Path(nb_path).read_text(encoding="utf-8"))
    out = []
    for cell in nb.get("cells", []):
        src = cell.get("source", "")
        out.append(dict(cell, source="".join(src) if isinstance(src, list) else src))
    return out


def notebook_headings(nb_path: Path) -> list[tuple[int, str, str]]:
    """``(level, text, anchor)`` of every markdown heading of a notebook, in order; anchors are
    unique within the notebook as MyST makes them (a repeated slug gets ``-1``, ``-2``, ...)."""
    seen: set[str] = set()
    out = []
    for cell in _cells(nb_path):
        if cell.get("cell_type") != "markdown":
            continue
        fenced = False
        for line in cell["source"].splitlines():
            if line.lstrip().startswith(("```", "~~~")):
                fenced = not fenced
            if fenced:
                continue
            m = re.match(r"^ {0,3}(#{1,6})\s+(.*?)\s*#*\s*$", line)
            if not m:
                continue
            text = _heading_text(m.group(2))
            slug = github_slug(text)
            base, i = slug, 0
            while slug in seen:
                i += 1
                slug = f"{base}-{i}"
            seen.add(slug)
            out.append((len(m.group(1)), text, slug))
    return out


def section_link(section: str, root: Path = ROOT) -> tuple[str, str, str]:
    """``(notebook file, heading, anchor)`` of an equation-map section entry such as
    ``"01_continuous_rl.ipynb: Eq. (1): control command"``.

    Raises
    ------
    ValueError
        If the notebook has no heading with that text.
    """
    name, _, heading = section.partition(": ")
    for _level, text, anchor in notebook_headings(Path(root) / "notebooks" / name):
        if text == _heading_text(heading):
            return name, heading, anchor
    raise ValueError(f"section must be a heading of notebooks/{name}, got {heading!r}")


def notebook_sources(root: Path = ROOT) -> list[Path]:
    return sorted((Path(root) / "notebooks").glob("*.ipynb"))


def site_notebook(nb: dict) -> dict:
    """A notebook as the site shows it: its markdown's relative links and images (relative to
    ``notebooks/``) made relative to ``docs/notebooks/``, where the site's copy lives:
    ``../docs/figures/x.gif`` becomes ``../figures/x.gif``, ``../results/fig4/x.png``
    ``../../results/fig4/x.png``."""
    for cell in nb.get("cells", []):
        if cell.get("cell_type") == "markdown":
            src = cell.get("source", "")
            src = "".join(src) if isinstance(src, list) else src
            src = re.sub(r"\]\(\.\./(?!docs/)", "](../../", src)
            cell["source"] = src.replace("](../docs/", "](../")
    return nb


def sync_notebooks(docs: Path, root: Path = ROOT) -> list[Path]:
    """Copy ``notebooks/*.ipynb`` to ``docs/notebooks/`` for the build; a copy is rewritten only
    when its content changes (so an unchanged notebook is not re-read), and copies of deleted
    notebooks are removed.  Returns the copies."""
    dest = Path(docs) / NOTEBOOK_COPY_DIR
    dest.mkdir(exist_ok=True)
    copies = []
    for src in notebook_sources(root):
        nb = site_notebook(json.loads(src.read_text(encoding="utf-8")))
        text = json.dumps(nb, indent=1, ensure_ascii=False) + "\n"
        out = dest / src.name
        if not out.exists() or out.read_text(encoding="utf-8") != text:
            out.write_text(text, encoding="utf-8")
        copies.append(out)
    for old in dest.glob("*.ipynb"):
        if old not in copies:
            old.unlink()
    return copies


# ----------------------------------------------------------------------------------------------
# the equation map


def test_file(file: str, root: Path = ROOT) -> str:
    """The path under the repository of a test file the map names by its file name (the names
    are unique across ``tests/`` and its folders).

    Raises
    ------
    ValueError
        If no file or several files under ``tests/`` have that name.
    """
    found = sorted((Path(root) / "tests").rglob(file))
    if len(found) != 1:
        raise ValueError(f"test file must be one file under tests/, got {len(found)} named {file!r}")
    return found[0].relative_to(root).as_posix()


def test_target(test: str) -> str:
    """The page label of a test ``"test_x.py::test_name"`` on the equation map."""
    file, _, name = test.partition("::")
    return "eqtest-" + re.sub(r"[^a-z0-9]+", "-", f"{Path(file).stem}-{name}".lower()).strip("-")


def source_href(func) -> str:
    """The page of ``func``'s highlighted source that sphinx.ext.viewcode writes, with its anchor."""
    return f"_modules/{func.__module__.replace('.', '/')}.html#{func.__qualname__}"


def _cell(text: str) -> str:
    return text.replace("|", r"\|")


def equation_map_rows(root: Path = ROOT) -> list[dict]:
    """One dict per registered equation, in the paper's order: label, latex, summary, function
    (dotted name), source (viewcode href), tests, sections ``(notebook, heading, anchor)``."""
    from hkrl_edu.equations import EQUATIONS, build_map

    mapping = build_map(Path(root))
    rows = []
    for label, eq in EQUATIONS.items():
        entry = mapping.get(label, {})
        rows.append({
            "label": label,
            "latex": eq.latex,
            "summary": eq.summary,
            "function": eq.name,
            "source": source_href(eq.func),
            "tests": list(entry.get("tests", [])),
            "sections": [section_link(s, root) for s in entry.get("sections", [])],
        })
    return rows


def equation_map_source(root: Path = ROOT) -> str:
    """The equation map page (MyST Markdown), generated from :data:`hkrl_edu.equations.EQUATIONS`
    and the map of tests and notebook sections (:func:`hkrl_edu.equations.build_map`)."""
    rows = equation_map_rows(root)
    out = [
        "# The equation map",
        "",
        f"Every equation of the paper is one function of `hkrl_edu`, registered with its LaTeX by "
        f"the `@equation` decorator (`hkrl_edu.equations`). This page is generated from that "
        f"registry when the site is built: each of the {len(rows)} labels links to the notebook "
        f"section that derives it, to its function in the [API reference](api.md), to the "
        f"function's source, and to the test that checks its mathematics; the formulas and the tests' "
        f"code are [below](#the-formulas). The same table is printed by `hkrl-edu equations`.",
        "",
        "```{table}",
        ":class: hkrl-eqmap",
        ":widths: auto",
        "",
        "| Eq. | notebook section | function (API) | source | test |",
        "|---|---|---|---|---|",
    ]
    for r in rows:
        tests = "<br>".join(f"{{ref}}`{t.partition('::')[2]} <{test_target(t)}>`"
                            for t in r["tests"]) or "-"
        sections = "<br>".join(
            f"[{nb.split('_')[0]} · {_cell(heading)}]({NOTEBOOK_COPY_DIR}/{nb}#{anchor})"
            for nb, heading, anchor in r["sections"]) or "-"
        module_file = r["source"].split("#")[0].removeprefix("_modules/").replace(".html", ".py")
        out.append(
            f"| ({r['label']}) | {sections} | {{py:func}}`~{r['function']}` "
            f"| <a href=\"{r['source']}\">{module_file}</a> | {tests} |")
    out += ["```", "", "## The formulas", "",
            "As the `@equation` decorators register them, in the paper's notation "
            "(`hkrl_edu.equations.EQUATIONS[label].latex`).", ""]
    for r in rows:
        out += [f"Eq. ({r['label']}): {r['summary']}", f": $${r['latex']}$$", ""]
    out += [
        "",
        "## The tests",
        "",
        "Each test is marked `@pytest.mark.equation(\"LABEL\")` in `tests/`; "
        "`python -m pytest -m equation` runs only these.",
        "",
    ]
    seen: dict[str, list[str]] = {}
    for r in rows:
        for t in r["tests"]:
            seen.setdefault(t, []).append(r["label"])
    for test, labels in seen.items():
        file, _, name = test.partition("::")
        path = test_file(file, root)
        eqs = ", ".join(f"({lab})" for lab in labels)
        out += [
            f"({test_target(test)})=",
            f"**`{name}`** in `{path}` checks Eq. {eqs}:",
            "",
            f"```{{literalinclude}} ../{path}",
            f":pyobject: {name}",
            ":language: python",
            "```",
            "",
        ]
    return "\n".join(out) + "\n"


# ----------------------------------------------------------------------------------------------
# the API reference


def public_modules(package: str = "hkrl_edu") -> list[str]:
    """The package's public modules: every module whose dotted name has no part starting with
    ``_``, the package itself first."""
    pkg = importlib.import_module(package)
    names = [package]
    for info in pkgutil.walk_packages(pkg.__path__, prefix=package + "."):
        if any(part.startswith("_") for part in info.name.split(".")):
            continue
        names.append(info.name)
    return sorted(names, key=lambda n: (n != package, n))


def api_page_source(module: str, package: bool = False) -> str:
    """One module's API page: its docstring and members (autodoc, through ``eval-rst``: the
    directive's output is reStructuredText)."""
    return "\n".join([
        f"# `{module}`",
        "",
        "```{eval-rst}",
        f".. automodule:: {module}",
        "   :members:",
        "   :show-inheritance:",
        *(["   :ignore-module-all:"] if package else []),
        "```",
        "",
    ])


def write_api_pages(docs: Path, package: str = "hkrl_edu") -> list[str]:
    """Write ``docs/api/<module>.md`` for every public module (only those whose text changed);
    remove the pages of modules that no longer exist.  Returns the module names."""
    dest = Path(docs) / "api"
    dest.mkdir(exist_ok=True)
    modules = public_modules(package)
    wanted = set()
    for mod in modules:
        path = dest / f"{mod}.md"
        is_pkg = hasattr(importlib.import_module(mod), "__path__")
        text = api_page_source(mod, package=is_pkg)
        wanted.add(path)
        if not path.exists() or path.read_text(encoding="utf-8") != text:
            path.write_text(text, encoding="utf-8")
    for old in dest.glob("*.md"):
        if old not in wanted:
            old.unlink()
    return modules


# ----------------------------------------------------------------------------------------------
# the assignments


def exercises(nb_path: Path) -> list[str]:
    """The labels of a notebook's exercise cells (``# Exercise: Eq. (LABEL)``), in order."""
    out = []
    for cell in _cells(nb_path):
        if cell.get("cell_type") == "code":
            first = cell["source"].splitlines()[0] if cell["source"] else ""
            m = EXERCISE_RE.match(first)
            if m:
                out.append(m.group(1))
    return out


def assignment_table(notebook: str, root: Path = ROOT) -> str:
    """The table of one assignment (a reference notebook with exercises): each equation, the
    function the student writes, its points, the notebook section and the hints the grader gives
    for known mistakes; then the gradebook's columns and the total."""
    from hkrl_edu.equations import EQUATIONS
    from hkrl_edu.grading import HIDDEN_POINTS, POINTS
    from hkrl_edu.grading.mistakes import MISTAKES

    nb_path = Path(root) / "notebooks" / notebook
    labels = exercises(nb_path)
    if not labels:
        raise ValueError(f"notebook must have exercise cells, got none in notebooks/{notebook}")
    headings = {lab: (text, anchor) for _lvl, text, anchor in notebook_headings(nb_path)
                for lab in re.findall(r"Eq\. \(([^)]+)\)", text)}
    out = ["| Eq. | the student writes | check | hidden tests | section | hints for known mistakes |",
           "|---|---|---|---|---|---|"]
    total = 0.0
    for lab in labels:
        eq = EQUATIONS[lab]
        pts, hidden = POINTS.get(lab, 0.0), HIDDEN_POINTS.get(lab, 0.0)
        total += pts + hidden
        text, anchor = headings.get(lab, (f"Eq. ({lab})", ""))
        link = f"[{_cell(text)}](../{NOTEBOOK_COPY_DIR}/{notebook}#{anchor})" if anchor else "-"
        hints = [h for key, entries in MISTAKES.items() if key.split(":")[0] == lab
                 for h, _f in entries]
        hint_text = "<br>".join(f"*{_cell(h)}*" for h in hints) or "-"
        out.append(f"| ({lab}) | `{eq.func.__name__}` | {pts:g} | {hidden:g} | {link} "
                   f"| {hint_text} |")
    from hkrl_edu.equations import PAPER_ORDER

    in_order = sorted(labels, key=PAPER_ORDER.index)  # the gradebook's column order
    columns = ", ".join(["`student`", *(f"`eq_{lab}`" for lab in in_order), "`total`",
                         "`max_total`"])
    out += ["", f"Points: **{total:g}** in all ({len(labels)} equations). "
                f"The gradebook of this assignment alone begins with the columns {columns}.", ""]
    return "\n".join(out)


def assignment_notebooks(root: Path = ROOT) -> list[str]:
    """The reference notebooks that are assignments (have exercise cells)."""
    return [p.name for p in notebook_sources(root) if exercises(p)]
