"""The reference notebooks' nbgrader metadata, and make_assignment()."""

from __future__ import annotations

import json

import nbformat
import pytest
from _grading_support import NOTEBOOKS, notebook

from hkrl_edu.cli import main as cli_main
from hkrl_edu.equations import EQUATIONS
from hkrl_edu.grading import exercise_cells, make_assignment, policy, student_source
from hkrl_edu.grading.notebooks import REFERENCE_ONLY, cell_roles, hidden_code, nbgrader_metadata

REFS = sorted(NOTEBOOKS.glob("*.ipynb"))


def test_the_metadata_of_the_reference_notebooks_is_in_step_with_the_points():
    """Every cell with a role carries nbgrader's metadata, the points are POINTS and
    HIDDEN_POINTS; no other cell has any.  (To update: notebooks.nbgrader_metadata.)"""
    for path in REFS:
        nb = nbformat.read(path, as_version=4)
        want = nbgrader_metadata(nb, path.stem, policy.POINTS, policy.HIDDEN_POINTS)
        got = {i: c.metadata["nbgrader"] for i, c in enumerate(nb.cells) if "nbgrader" in c.metadata}
        assert got == want, path.name


def test_every_equation_has_a_hidden_show_cell_an_exercise_a_check_and_hidden_tests():
    roles: dict[str, list[str]] = {}
    for path in REFS:
        for _, role, label in cell_roles(nbformat.read(path, as_version=4)):
            if label:
                roles.setdefault(label, []).append(role)
    assert sorted(roles) == sorted(EQUATIONS)
    for label, got in roles.items():
        want = ["show", "exercise", "check", "hidden"]
        if label == "2":  # the basis has its own exercise cell
            want = ["show", "exercise", "exercise", "check", "hidden"]
        assert got == want, (label, got)


@pytest.fixture
def refdir(tmp_path):
    d = tmp_path / "reference"
    src = nbformat.read(NOTEBOOKS / "03_pendulum.ipynb", as_version=4)
    nb = nbformat.v4.new_notebook(metadata=src.metadata)
    nb.cells = src.cells
    d.mkdir()
    nbformat.write(nb, d / "03_pendulum.ipynb")
    return d


def test_make_stubs_solutions_and_empties_the_show_and_hidden_cells(refdir, tmp_path, capsys):
    out = tmp_path / "student"
    assert make_assignment(refdir, out) == [out / "03_pendulum.ipynb"]
    printed = capsys.readouterr().out
    # the setup's show import, 2 show cells, 2 hidden tests and 2 reference-only cells; no note
    assert "2 exercises, 2 solution regions stubbed, 7 hidden regions removed" in printed
    assert "note:" not in printed and "warning:" not in printed, printed
    nb = nbformat.read(out / "03_pendulum.ipynb", as_version=4)
    nbformat.validate(nb)
    text = (out / "03_pendulum.ipynb").read_text()
    assert "BEGIN SOLUTION" not in text and "HIDDEN" not in text
    code = "\n".join(c.source for c in nb.cells if c.cell_type == "code")
    assert "show" not in code and "hidden_rng" not in code and "check_cases" not in code
    for _, label, src in exercise_cells(nb):
        name = EQUATIONS[label].func.__name__
        assert f"def {name}(" in src and "    raise NotImplementedError()" in src
        assert "return" not in src
    ref = nbformat.read(refdir / "03_pendulum.ipynb", as_version=4)
    # the autograded show, hidden-test and reference-only cells stay, empty, with their metadata:
    # nbgrader autograde fills them again, so that a student's hidden points count under nbgrader too
    assert len(nb.cells) == len(ref.cells)
    emptied = [c.metadata["nbgrader"]["grade_id"] for c in nb.cells
               if c.cell_type == "code" and not c.source.strip()]
    assert emptied == ["show_11", "hidden_11", "show_12", "hidden_12", "reference_03_pendulum_1",
                       "reference_03_pendulum_2"]
    setup = next(c for c in nb.cells if c.metadata.get("nbgrader", {}).get("grade_id") == "setup_03_pendulum")
    assert "from hkrl_edu.grading import check" in setup.source and "show" not in setup.source
    assert any(c.source == 'check("11", td_error_euler)' for c in nb.cells)
    for cell in nb.cells:
        if cell.cell_type == "code":
            assert cell.outputs == [] and cell.execution_count is None


def test_make_is_deterministic_and_a_fixed_point_on_student_notebooks(refdir, tmp_path):
    a, b, c = tmp_path / "a", tmp_path / "b", tmp_path / "c"
    make_assignment(refdir, a, verbose=False)
    make_assignment(refdir, b, verbose=False)
    assert (a / "03_pendulum.ipynb").read_bytes() == (b / "03_pendulum.ipynb").read_bytes()
    make_assignment(a, c, verbose=False)
    assert (a / "03_pendulum.ipynb").read_bytes() == (c / "03_pendulum.ipynb").read_bytes()
    raw = json.loads((refdir / "03_pendulum.ipynb").read_text())
    raw["nbformat_minor"] = 4
    for cell in raw["cells"]:
        cell.pop("id", None)
    (tmp_path / "old").mkdir()
    (tmp_path / "old" / "x.ipynb").write_text(json.dumps(raw))
    make_assignment(tmp_path / "old", tmp_path / "d", verbose=False)
    make_assignment(tmp_path / "old", tmp_path / "e", verbose=False)
    assert (tmp_path / "d" / "x.ipynb").read_bytes() == (tmp_path / "e" / "x.ipynb").read_bytes()


def test_make_refuses_to_write_into_the_source_and_rejects_bad_markers(refdir, tmp_path, capsys):
    before = (refdir / "03_pendulum.ipynb").read_bytes()
    for out in (refdir, refdir / "student", refdir / "." / "x" / ".."):
        with pytest.raises(ValueError, match="must not be the source folder or inside it"):
            make_assignment(refdir, out, verbose=False)
    assert (refdir / "03_pendulum.ipynb").read_bytes() == before
    assert cli_main(["assignment", "make", str(refdir), "--out", str(refdir / "x")]) == 2
    assert "must not be the source folder" in capsys.readouterr().err
    with pytest.raises(ValueError, match="not found"):
        make_assignment(tmp_path / "nope", tmp_path / "out")
    (tmp_path / "empty").mkdir()
    with pytest.raises(ValueError, match="no notebooks"):
        make_assignment(tmp_path / "empty", tmp_path / "out")
    with pytest.raises(ValueError, match="not closed"):
        student_source("def f():\n    ### BEGIN SOLUTION\n    return 1\n")
    with pytest.raises(ValueError, match="without a matching BEGIN"):
        student_source("x = 1\n### END HIDDEN TESTS\n")
    with pytest.raises(ValueError, match="inside a solution region"):
        student_source("### BEGIN SOLUTION\n### BEGIN HIDDEN TESTS\n")
    notebook(tmp_path / "warn" / "w.ipynb", ["# Exercise: Eq. (99)\ndef f():\n    pass"])
    make_assignment(tmp_path / "warn", tmp_path / "w_out")
    assert "Eq. (99) is not a registered label" in capsys.readouterr().out


def test_student_source_keeps_indentation_and_text_without_markers():
    src = ("def f(x):\n    '''doc'''\n    ### BEGIN SOLUTION\n    y = x\n    return y\n"
           "    ### END SOLUTION")
    assert student_source(src) == "def f(x):\n    '''doc'''\n    raise NotImplementedError()"
    assert student_source("a = 1\n### BEGIN HIDDEN TESTS\nassert a\n### END HIDDEN TESTS\nb = 2") == (
        "a = 1\nb = 2")
    assert student_source("plain\ntext") == "plain\ntext"
    assert student_source("### BEGIN SOLUTION\nanswer\n### END SOLUTION\n", markdown=True) == (
        "YOUR ANSWER HERE\n")


# -- no reference in a student notebook -------------------------------------------------------

#: The package's modules that hold a graded equation, the registry with its show(), and the
#: learners built from them: a student notebook imports none of them, nor the package itself.
FORBIDDEN = ({eq.func.__module__ for eq in EQUATIONS.values()}
             | {"hkrl_edu.equations", "hkrl_edu.agents", "hkrl_edu.hk_controller"})


def _reference_uses(src: str) -> list[str]:
    """What a code cell imports or uses of the reference, found independently of make's own
    check: imports of FORBIDDEN modules (or of a registered function or show, from anywhere in the
    package), a plain ``import hkrl_edu...`` (which binds the whole package), and calls of show."""
    import ast
    import importlib

    text = "\n".join("#" + ln if ln.lstrip().startswith(("%", "!")) else ln for ln in src.split("\n"))
    tree = ast.parse(text)
    funcs = {eq.func.__name__ for eq in EQUATIONS.values()} | {"show", "EQUATIONS"}
    found = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            found += [a.name for a in node.names if a.name.split(".")[0] == "hkrl_edu"
                      and (a.asname is None or a.name in FORBIDDEN)]
        elif isinstance(node, ast.ImportFrom) and (node.module or "").startswith("hkrl_edu"):
            for a in node.names:
                full = f"{node.module}.{a.name}"
                obj = getattr(importlib.import_module(node.module), a.name, None)
                if (node.module in FORBIDDEN or full in FORBIDDEN or a.name in funcs
                        or getattr(obj, "__module__", None) in FORBIDDEN):
                    found.append(full)
        elif isinstance(node, ast.Call) and getattr(node.func, "id", None) == "show":
            found.append("show()")
    return found


def test_no_student_notebook_imports_a_reference_function_or_show(tmp_path, capsys):
    """Every notebook that `hkrl-edu assignment make notebooks/` writes; notebooks 01-03 lose no
    cell for it (their worked examples run on the student's own functions, and what needs the
    package's learners is a reference-only cell)."""
    assert cli_main(["assignment", "make", str(NOTEBOOKS), "--out", str(tmp_path)]) == 0
    out = capsys.readouterr().out
    written = sorted(tmp_path.glob("*.ipynb"))
    with_exercises = [p.name for p in REFS if exercise_cells(nbformat.read(p, as_version=4))]
    assert [p.name for p in written] == with_exercises and len(written) >= 3
    for p in REFS:
        if p.name not in with_exercises:
            assert f"skipped {p.name}  (no exercises: not an assignment)" in out
    for path in written:
        for i, cell in enumerate(nbformat.read(path, as_version=4).cells):
            if cell.cell_type == "code":
                assert not _reference_uses(cell.source), (path.name, i, _reference_uses(cell.source))
    notes = [ln for ln in out.splitlines() if "left out" in ln]
    assert not notes and "note:" not in out and "warning:" not in out, out


def test_make_removes_reference_imports_and_leaves_out_the_cells_that_use_them(tmp_path, capsys):
    src = tmp_path / "src"
    notebook(src / "n.ipynb", [
        "%matplotlib inline\nimport numpy as np\nfrom hkrl_edu import actor_critic as ac, pendulum as pend\n"
        "import hkrl_edu.ngnet\nfrom hkrl_edu.homeokinesis import probe\n"
        "from hkrl_edu.grading import check\nfrom hkrl_edu.equations import show, PAPER_ORDER",
        "## Eq. (s)",
        "print(ac.s(0.5))",                       # uses the reference: left out
        "env = pend.PendulumParams()",            # the task, not an equation: kept
        "# Exercise: Eq. (s)\ndef s(x):\n    ### BEGIN SOLUTION\n    return x\n    ### END SOLUTION",
        'check("s", s)',
        "y = probe(np.zeros(2), np.eye(2), np.zeros(2))",
        "assert ac.s(0.0) == 0",                  # an autograded test cell: kept, with a warning
    ])
    raw = nbformat.read(src / "n.ipynb", as_version=4)
    raw.cells[7].metadata["nbgrader"] = {"grade": True, "grade_id": "t", "locked": True,
                                         "points": 1.0, "schema_version": 3, "solution": False,
                                         "task": False}
    nbformat.write(raw, src / "n.ipynb")
    make_assignment(src, tmp_path / "out")
    lines = capsys.readouterr().out
    nb = nbformat.read(tmp_path / "out" / "n.ipynb", as_version=4)
    setup = nb.cells[0].source
    assert "from hkrl_edu import pendulum as pend" in setup and "from hkrl_edu.grading import check" in setup
    for gone in ("actor_critic", "ngnet", "homeokinesis", "equations", "show"):
        assert gone not in setup, setup
    assert nb.cells[2].cell_type == "markdown" and "`ac`" in nb.cells[2].source
    assert nb.cells[3].source == "env = pend.PendulumParams()"
    assert nb.cells[6].cell_type == "markdown" and "`probe`" in nb.cells[6].source
    assert "n.ipynb, cell 2: left out (it uses the package's `ac`)" in lines
    assert "n.ipynb, cell 7: an autograded test cell that uses the package's `ac`: kept" in lines
    assert len(nb.cells) == 8 and nb.cells[7].source == "assert ac.s(0.0) == 0"
    for cell in nb.cells[:7]:
        if cell.cell_type == "code":
            assert not _reference_uses(cell.source), cell.source
    with pytest.raises(ValueError, match="no assignment"):
        notebook(tmp_path / "plain" / "p.ipynb", ["import numpy as np"])
        make_assignment(tmp_path / "plain", tmp_path / "o2")


def test_the_worked_examples_run_on_the_student_s_functions():
    """In notebooks 01-03 a worked example follows its equation's hidden tests and calls the
    exercise functions, never the package (the reference notebook's solutions stand in for them);
    a reference-only cell is empty in what students get, and is not looked at."""
    import ast

    assert [p.name for p in REFS[1:4]] == ["01_continuous_rl.ipynb", "02_homeokinesis.ipynb",
                                           "03_pendulum.ipynb"]
    for path in REFS[1:4]:
        nb = nbformat.read(path, as_version=4)
        defined: set[str] = set()
        for cell in nb.cells:
            if cell.cell_type != "code":
                continue
            src = "\n".join("#" + ln if ln.startswith("%") else ln for ln in cell.source.split("\n"))
            tree = ast.parse(src)
            names = {n.name for n in tree.body if isinstance(n, ast.FunctionDef)}
            if exercise_cells(nbformat.v4.new_notebook(cells=[cell])):
                defined |= names
                continue
            if hidden_code(cell.source).startswith(REFERENCE_ONLY):
                assert not student_source(cell.source).strip(), cell.source[:80]
                continue
            used = {n.id for n in ast.walk(tree) if isinstance(n, ast.Name)}
            graded = {eq.func.__name__ for eq in EQUATIONS.values()} | {"ngnet_basis"}
            assert not (used & graded) - defined - names, (path.name, cell.source[:80])
            # what a student sees of the cell (also in nbgrader's release) uses no reference
            assert not _reference_uses(student_source(cell.source)), cell.source[:80]


#: Formulas an exercise docstring may give: definitions of its inputs, not of its result.
INPUT_DEFINITIONS = {"8": ["M(u) = D u + D0"]}


def test_exercise_docstrings_state_the_contract_not_the_formula():
    """Inputs, shapes and meaning: no numpy call, no matrix product or power, and no result written
    as arithmetic of the inputs (Eq. (4)'s once read "delta = r - V / tau + dV/dt")."""
    import ast
    import re

    formula = re.compile(r"\b[A-Za-z_]\w*(\([^)]*\))?\s*=\s*[^,;=]*?[A-Za-z0-9_)]\s*[-+*/]\s*[A-Za-z0-9_(]")
    seen = 0
    for path in REFS:
        for _, label, src in exercise_cells(nbformat.read(path, as_version=4)):
            for node in ast.walk(ast.parse(src)):
                if not isinstance(node, ast.FunctionDef):
                    continue
                doc = ast.get_docstring(node) or ""
                for allowed in INPUT_DEFINITIONS.get(label, []):
                    doc = doc.replace(allowed, "")
                seen += 1
                assert "np." not in doc and "@" not in doc and "**" not in doc, (label, doc)
                assert not formula.search(doc), (label, formula.search(doc).group(0), doc)
    assert seen == len(EQUATIONS) + 1  # and Eq. (2)'s basis
    assert formula.search("delta = r - V / tau + dV/dt") and not formula.search("x_hat - x, u")
