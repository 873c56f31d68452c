r"""Reference notebooks -> student notebooks, and the nbgrader metadata of the reference notebooks.

The convention, in each equation's section of a reference notebook (``docs/teaching.md``):

* a code cell ``show("LABEL")`` inside a hidden-tests region: the package's code, shown in the
  reference notebook and removed from the student's, which keeps the formula (in the markdown);
  :func:`make_assignment` then drops ``show`` from the student version's imports;
* the exercise cell, first line ``# Exercise: Eq. (LABEL)``, defining the registered function (and,
  for Eq. (2), ``ngnet_basis``) with its body between ``### BEGIN SOLUTION`` / ``### END SOLUTION``;
* the check cell ``check("LABEL", NAME)``;
* a hidden-tests cell: ``check_cases(...)`` between ``### BEGIN HIDDEN TESTS`` / ``### END HIDDEN
  TESTS``.

These are nbgrader's markers, and :func:`nbgrader_metadata` gives each of these cells nbgrader's
metadata (solution cell; autograded test cells with points and grade_id; locked cells), so that
``nbgrader generate_assignment`` and ``nbgrader autograde`` work on the reference notebooks as they
are.  :func:`make_assignment` does what ``generate_assignment`` does, without nbgrader.
"""

from __future__ import annotations

import hashlib
import json
import re
from pathlib import Path

from hkrl_edu.equations import EQUATIONS

SOLUTION_BEGIN = "### BEGIN SOLUTION"
SOLUTION_END = "### END SOLUTION"
HIDDEN_BEGIN = "### BEGIN HIDDEN TESTS"
HIDDEN_END = "### END HIDDEN TESTS"

EXERCISE_RE = re.compile(r"^\s*#\s*Exercise:\s*Eq\.\s*\(\s*([^)\s]+)\s*\)")
SHOW_RE = re.compile(r'^show\("([^"]+)"\)$')
CHECK_RE = re.compile(r'^check\("([^"]+)",\s*(\w+)\)$')


def _marker(line: str, marker: str) -> bool:
    return line.strip().startswith(marker)


def student_source(source: str, *, markdown: bool = False, where: str = "cell") -> str:
    """The student version of one cell's source.

    Each solution region, the marker lines included, becomes ``raise NotImplementedError()`` at the
    indentation of its ``### BEGIN SOLUTION`` line (``YOUR ANSWER HERE`` in a markdown cell); each
    hidden-tests region, markers included, is removed.  Text without markers is returned unchanged.

    Raises
    ------
    ValueError
        On a region that is not closed, or an END marker without BEGIN, naming ``where``.
    """
    out: list[str] = []
    state = None  # None, "solution" or "hidden"
    for no, line in enumerate(source.splitlines(keepends=True), 1):
        if state is None:
            if _marker(line, SOLUTION_BEGIN):
                indent = line[: len(line) - len(line.lstrip())]
                stub = "YOUR ANSWER HERE" if markdown else "raise NotImplementedError()"
                out.append(indent + stub + "\n")
                state = "solution"
            elif _marker(line, HIDDEN_BEGIN):
                state = "hidden"
            elif _marker(line, SOLUTION_END) or _marker(line, HIDDEN_END):
                raise ValueError(f"{where}: line {no}: {line.strip()!r} without a matching BEGIN "
                                 "marker")
            else:
                out.append(line)
        else:
            if _marker(line, SOLUTION_END if state == "solution" else HIDDEN_END):
                state = None
            elif _marker(line, SOLUTION_BEGIN) or _marker(line, HIDDEN_BEGIN):
                region = "solution" if state == "solution" else "hidden-tests"
                raise ValueError(f"{where}: line {no}: {line.strip()!r} inside a {region} region")
    if state is not None:
        marker = SOLUTION_END if state == "solution" else HIDDEN_END
        raise ValueError(f"{where}: a {state} region is not closed by {marker!r}")
    text = "".join(out)
    if source and not source.endswith("\n") and text.endswith("\n"):
        text = text[:-1]
    return text


def hidden_code(source: str) -> str:
    """The lines inside the hidden-tests regions of a cell, dedented."""
    import textwrap

    inside, buf = False, []
    for ln in source.splitlines():
        if _marker(ln, HIDDEN_BEGIN):
            inside = True
        elif _marker(ln, HIDDEN_END):
            inside = False
        elif inside:
            buf.append(ln)
    return textwrap.dedent("\n".join(buf)) + "\n" if buf else ""


class Node(dict):
    """A notebook, cell or metadata dict with attribute access (``nb.cells``, ``cell.source``),
    like nbformat's NotebookNode; plain JSON is read and written here because importing nbformat
    (its JSON-schema validator) takes over a second, for every command."""

    def __getattr__(self, name):
        try:
            return self[name]
        except KeyError:
            raise AttributeError(name) from None

    def __setattr__(self, name, value):
        self[name] = value


def _node(obj):
    if isinstance(obj, dict):
        return Node((k, _node(v)) for k, v in obj.items())
    if isinstance(obj, list):
        return [_node(v) for v in obj]
    return obj


def read_notebook(path):
    """A v4 notebook as :class:`Node` s, each cell's source one string.  Cells without an id get a
    deterministic one (nbformat would pick a random one, which would make ``make``'s output
    differ from run to run).

    Raises
    ------
    ValueError
        If the file is not JSON or not a v4 notebook.
    """
    nb = _node(json.loads(Path(path).read_text(encoding="utf-8")))
    if not isinstance(nb, dict) or nb.get("nbformat") != 4 or not isinstance(nb.get("cells"), list):
        raise ValueError(f"{Path(path).name} is not a version 4 notebook")
    for i, cell in enumerate(nb.cells):
        if not isinstance(cell, dict) or "cell_type" not in cell:
            raise ValueError(f"{Path(path).name}: cell {i} is not a notebook cell")
        cell["source"] = _source(cell)
        cell.setdefault("metadata", Node())
        if "id" not in cell:
            text = f"{Path(path).name}:{i}:{cell['source']}"
            cell["id"] = hashlib.sha1(text.encode()).hexdigest()[:12]
    if nb.get("nbformat_minor", 0) < 5:
        nb["nbformat_minor"] = 5
    return nb


def write_notebook(nb, path) -> None:
    """Write ``nb`` as nbformat does (sorted keys, indent 1, sources as lists of lines)."""
    out = json.loads(json.dumps(nb))
    for cell in out["cells"]:
        cell["source"] = _lines(cell.get("source", ""))
        for o in cell.get("outputs", []):
            if isinstance(o.get("text"), str):
                o["text"] = _lines(o["text"])
    text = json.dumps(out, sort_keys=True, indent=1, ensure_ascii=False)
    with open(path, "w", encoding="utf-8", newline="\n") as fh:
        fh.write(text + "\n")


def _lines(text):
    return text.splitlines(keepends=True) if isinstance(text, str) else text


def _source(cell) -> str:
    src = cell.get("source", "")
    return "".join(src) if isinstance(src, list) else src


def exercise_cells(nb) -> list[tuple[int, str, str]]:
    """``(cell index, label, source)`` of each code cell whose first non-blank line is
    ``# Exercise: Eq. (LABEL)``."""
    out = []
    for i, cell in enumerate(nb["cells"]):
        if cell.get("cell_type") != "code":
            continue
        src = _source(cell)
        m = EXERCISE_RE.match(next((ln for ln in src.splitlines() if ln.strip()), ""))
        if m:
            out.append((i, m.group(1), src))
    return out


# -- nbgrader metadata ----------------------------------------------------------------------------


def _meta(grade_id: str, *, grade=False, solution=False, locked=False, points=None) -> dict:
    meta = {"grade": grade, "grade_id": grade_id, "locked": locked, "schema_version": 3,
            "solution": solution, "task": False}
    if grade:
        meta["points"] = float(points or 0.0)
    return meta


#: The first line of a hidden region that makes its cell a reference-only cell (a demonstration
#: that runs the package's own learners: the student version keeps the cell, emptied).
REFERENCE_ONLY = "# Reference notebook only"


def cell_roles(nb) -> list[tuple[int, str, str]]:
    """``(cell index, role, label)`` of the cells the convention gives a role: ``setup`` (the
    import cell of ``hkrl_edu.grading``), ``show``, ``exercise``, ``check``, ``hidden`` and
    ``reference`` (a hidden region opening with :data:`REFERENCE_ONLY`; no label)."""
    roles, label = [], None
    for i, cell in enumerate(nb["cells"]):
        if cell.get("cell_type") != "code":
            continue
        src = _source(cell)
        visible = student_source(src, where=f"cell {i}").strip()
        m_ex = EXERCISE_RE.match(next((ln for ln in src.splitlines() if ln.strip()), ""))
        m_show = SHOW_RE.match(student_source(src.replace(HIDDEN_BEGIN, "").replace(
            HIDDEN_END, ""), where=f"cell {i}").strip())
        m_check = CHECK_RE.match(visible)
        if m_ex:
            label = m_ex.group(1)
            roles.append((i, "exercise", label))
        elif m_show and not visible:
            roles.append((i, "show", m_show.group(1)))
        elif m_check:
            roles.append((i, "check", m_check.group(1)))
        elif HIDDEN_BEGIN in src and not visible and hidden_code(src).startswith(REFERENCE_ONLY):
            roles.append((i, "reference", ""))
        elif HIDDEN_BEGIN in src and not visible and label is not None:
            roles.append((i, "hidden", label))
        elif label is None and "from hkrl_edu.grading import" in src:
            roles.append((i, "setup", ""))
    return roles


def nbgrader_metadata(nb, name: str, points: dict, hidden_points: dict) -> dict[int, dict]:
    """``{cell index: nbgrader metadata}`` for the cells of :func:`cell_roles` (``name``: the
    notebook's stem, for the setup cell's grade_id)."""
    out = {}
    stem, n_ref = name, 0
    for i, role, label in cell_roles(nb):
        if role == "setup":
            # with a hidden region (show's import) it must be a test cell for nbgrader to remove it
            hidden = HIDDEN_BEGIN in _source(nb["cells"][i])
            out[i] = _meta(f"setup_{name}", grade=hidden, locked=True, points=0.0)
        elif role == "reference":
            n_ref += 1
            out[i] = _meta(f"reference_{stem}_{n_ref}", grade=True, locked=True, points=0.0)
        elif role == "show":
            out[i] = _meta(f"show_{label}", grade=True, locked=True, points=0.0)
        elif role == "exercise":
            m = re.search(r"^def (\w+)\(", _source(nb["cells"][i]), re.MULTILINE)
            name = m.group(1) if m else ""
            main = label not in EQUATIONS or name == EQUATIONS[label].func.__name__
            out[i] = _meta(f"exercise_{label}" + ("" if main else f"_{name}"), solution=True)
        elif role == "check":
            out[i] = _meta(f"check_{label}", grade=True, locked=True, points=points[label])
        else:
            out[i] = _meta(f"hidden_{label}", grade=True, locked=True, points=hidden_points[label])
    return out


# -- make -----------------------------------------------------------------------------------------


def _student_notebook(nb, where: str):
    counts = {"solutions": 0, "hidden": 0, "exercises": len(exercise_cells(nb)), "dropped": 0}
    kept = []
    for i, cell in enumerate(nb.cells):
        src = _source(cell)
        counts["solutions"] += sum(1 for ln in src.splitlines() if _marker(ln, SOLUTION_BEGIN))
        n_hidden = sum(1 for ln in src.splitlines() if _marker(ln, HIDDEN_BEGIN))
        counts["hidden"] += n_hidden
        cell["source"] = student_source(src, markdown=cell.get("cell_type") == "markdown",
                                        where=f"{where}, cell {i}")
        if n_hidden and not cell["source"].strip():
            counts["dropped"] += 1  # a cell that was only hidden code (show, hidden tests)
            if not cell.get("metadata", {}).get("nbgrader", {}).get("grade"):
                continue
            # an autograded test cell stays, empty, as nbgrader's generate_assignment keeps it:
            # nbgrader autograde fills it again from the source, so its points are not lost
        if cell.get("cell_type") == "code":
            cell["outputs"] = []
            cell["execution_count"] = None
            cell.get("metadata", {}).pop("execution", None)
        kept.append(cell)
    nb.cells = kept
    counts["left_out"] = _strip_reference(nb, where)
    return nb, counts


def reference_modules() -> frozenset[str]:
    """The modules a student notebook may not import: those of the registered equations
    (``actor_critic``, ``ngnet``, ``noise``, ``homeokinesis``), the registry and its ``show``
    (``equations``), the learners composed of them (``agents``, ``hk_controller``) and the
    package itself (``import hkrl_edu`` reaches every module as an attribute)."""
    mods = {eq.func.__module__ for eq in EQUATIONS.values()}
    return frozenset(mods | {"hkrl_edu", "hkrl_edu.equations", "hkrl_edu.agents",
                             "hkrl_edu.hk_controller"})


def _binds_reference(node, alias) -> bool:
    """Whether one name of an import statement binds a reference (:func:`reference_modules`) or
    something defined in one."""
    import sys
    import types

    refs = reference_modules()
    if node.__class__.__name__ == "Import":
        # "import hkrl_edu.x" binds hkrl_edu itself, the whole package
        return alias.name.split(".")[0] == "hkrl_edu" and (alias.asname is None or alias.name in refs)
    module = node.module or ""
    if node.level or module.split(".")[0] != "hkrl_edu":
        return False
    if module in refs and module != "hkrl_edu" or f"{module}.{alias.name}" in refs:
        return True
    # a name re-exported from elsewhere: what it is, where its module is loaded already (the
    # package's __init__ is; nothing is imported for the sake of the check)
    obj = getattr(sys.modules.get(module), alias.name, None)
    if isinstance(obj, types.ModuleType):
        return obj.__name__ in refs
    return getattr(obj, "__module__", None) in refs


def _parse_cell(src: str):
    """A code cell's syntax tree, IPython's magics and shell lines read as comments (None when it
    does not parse)."""
    import ast

    text = "\n".join("#" + ln if ln.lstrip().startswith(("%", "!")) else ln
                     for ln in src.split("\n"))
    try:
        return ast.parse(text)
    except SyntaxError:
        return None


def reference_imports(src: str) -> dict[str, str]:
    """``{name bound in the cell: what it is}`` for each import of ``src`` that binds a
    reference (:func:`reference_modules`): ``{"ac": "hkrl_edu.actor_critic", "show":
    "hkrl_edu.equations.show"}``."""
    import ast

    tree = _parse_cell(src)
    out: dict[str, str] = {}
    for node in ast.walk(tree) if tree else ():
        for a in getattr(node, "names", []) if isinstance(node, (ast.Import, ast.ImportFrom)) else []:
            if not _binds_reference(node, a):
                continue
            if isinstance(node, ast.Import):
                out[a.asname or a.name.split(".")[0]] = a.name
            else:
                out[a.asname or a.name] = f"{node.module}.{a.name}"
    return out


def _without_reference_imports(src: str) -> str:
    """``src`` with every reference binding removed from its import statements (a statement left
    without names goes)."""
    import ast

    tree = _parse_cell(src)
    if tree is None:
        return src
    lines = src.split("\n")
    for node in sorted((n for n in tree.body if isinstance(n, (ast.Import, ast.ImportFrom))),
                       key=lambda n: -n.lineno):
        keep = [a for a in node.names if not _binds_reference(node, a)]
        if len(keep) == len(node.names):
            continue
        node.names = keep
        lines[node.lineno - 1:node.end_lineno] = [ast.unparse(node)] if keep else []
    return "\n".join(lines)


def _uses(src: str, names) -> list[str]:
    """The ``names`` a cell's code reads."""
    import ast

    tree = _parse_cell(src)
    used = {n.id for n in ast.walk(tree) if isinstance(n, ast.Name)} if tree else set()
    return sorted(used & set(names))


def _strip_reference(nb, where: str) -> list[str]:
    """Make ``nb`` (a student version) import no reference: remove the reference bindings from its
    imports, and replace each other code cell that still uses one by a markdown note (an
    autograded test cell stays: its points would be lost).  Returns a line per such cell."""
    bound: dict[str, str] = {}
    for cell in nb["cells"]:
        if cell.get("cell_type") == "code":
            bound.update(reference_imports(cell["source"]))
            cell["source"] = _without_reference_imports(cell["source"])
    left_out = []
    for i, cell in enumerate(nb["cells"]):
        used = _uses(cell["source"], bound) if cell.get("cell_type") == "code" else []
        if not used:
            continue
        names = ", ".join(f"`{n}`" for n in used)
        if cell.get("metadata", {}).get("nbgrader", {}).get("grade"):  # points: it must stay
            left_out.append(f"{where}, cell {i}: an autograded test cell that uses the package's "
                            f"{names}: kept (write it without them)")
            continue
        nb["cells"][i] = Node(cell_type="markdown", id=cell.get("id", f"cell-{i}"),
                              metadata=Node(), source=(
            f"*The reference notebook runs code here that uses the package's implementation "
            f"({names}); a student notebook holds none, so it is left out. Once your exercises "
            "pass, try it with your own functions.*"))
        left_out.append(f"{where}, cell {i}: left out (it uses the package's {names})")
    return left_out


def _is_within(child: Path, parent: Path) -> bool:
    try:
        child.relative_to(parent)
        return True
    except ValueError:
        return False


def _notebook_files(source) -> tuple[list[Path], Path]:
    src = Path(source)
    if not src.exists():
        raise ValueError(f"source must be a folder of .ipynb notebooks, got {str(src)!r} "
                         "(not found)")
    if src.is_file() and src.suffix != ".ipynb":
        raise ValueError(f"source must be a folder of .ipynb notebooks, got {str(src)!r}")
    files = [src] if src.is_file() else sorted(p for p in src.glob("*.ipynb") if p.is_file())
    if not files:
        raise ValueError(f"source must be a folder of .ipynb notebooks, got {str(src)!r} "
                         "(no notebooks)")
    return files, (src.parent if src.is_file() else src).resolve()


def make_assignment(source_dir, out_dir, *, verbose: bool = True) -> list[Path]:
    """Write a student version of every assignment in ``source_dir`` (each ``.ipynb`` with at least
    one exercise cell) to ``out_dir``; a notebook without exercises is no assignment, and is
    skipped with a line saying so.

    Solution regions become ``raise NotImplementedError()`` stubs (the ``def`` line and docstring
    stay, so the signature is the reference's); hidden-test regions are removed, and a cell that
    held only hidden code (the ``show`` cells with the package's code, the hidden tests, the
    reference-only cells) is emptied: kept, with its nbgrader metadata, when it is an autograded
    test cell (nbgrader autograde fills it again, so that its points count), dropped otherwise;
    outputs and execution counts are cleared.  A student version imports no reference
    (:func:`reference_modules`): such imports are removed, and a cell that still uses one is
    replaced by a note (one line each on stdout).  Running it twice gives byte-identical files,
    and running it on student notebooks changes nothing.

    Raises
    ------
    ValueError
        If the source does not exist or holds no notebook with an exercise, if ``out_dir`` is
        the source folder or inside it, or if a notebook's markers are unbalanced.
    """
    files, src_dir = _notebook_files(source_dir)
    out = Path(out_dir)
    if _is_within(out.resolve(), src_dir):
        raise ValueError(f"--out must not be the source folder or inside it (it would overwrite the"
                         f" solutions), got out={str(out)!r}, source={str(source_dir)!r}")
    notebooks = [(path, read_notebook(path)) for path in files]
    if not any(exercise_cells(nb) for _, nb in notebooks):
        raise ValueError(f"source holds no assignment (no '# Exercise: Eq. (LABEL)' cell), got "
                         f"{str(source_dir)!r}")
    out.mkdir(parents=True, exist_ok=True)
    written = []
    for path, nb in notebooks:
        if not exercise_cells(nb):
            if verbose:
                print(f"skipped {path.name}  (no exercises: not an assignment)")
            continue
        nb, counts = _student_notebook(nb, where=path.name)
        target = out / path.name
        write_notebook(nb, target)
        written.append(target)
        if verbose:
            print(f"wrote {target}  ({counts['exercises']} exercises, {counts['solutions']} "
                  f"solution regions stubbed, {counts['hidden']} hidden regions removed)")
            for line in counts["left_out"]:
                print(f"  note: {line}")
            _warn_convention(nb, path.name)
    return written


def _warn_convention(nb, name: str) -> None:
    """Print a warning for exercise cells that do not follow the convention."""
    by_label: dict[str, list[tuple[int, str]]] = {}
    for i, label, src in exercise_cells(nb):
        by_label.setdefault(label, []).append((i, src))
    for label, found in by_label.items():
        i = found[0][0]
        if label not in EQUATIONS:
            print(f"  warning: {name}, cell {i}: Eq. ({label}) is not a registered label")
            continue
        fname = EQUATIONS[label].func.__name__
        if not any(re.search(rf"^def {re.escape(fname)}\(", src, re.MULTILINE) for _, src in found):
            print(f"  warning: {name}, cell {i}: the Eq. ({label}) exercise does not define "
                  f"{fname}()")
