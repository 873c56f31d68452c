"""The notebooks: they run, they mirror the equation registry one-to-one, and they follow the
exercise convention that ``hkrl_edu.grading`` relies on.

* every notebook executes top to bottom without error (nbclient, kernel ``python3``, in a temporary
  working directory so nothing is written next to the notebooks), with a per-cell hang guard (no
  timed assertion);
* every registered equation has exactly one markdown heading containing ``Eq. (LABEL)`` across all
  notebooks, no heading names another label or two labels, and no other heading contains ``Eq. (``;
* every equation section has the formula, ``show("LABEL")``, one ``# Exercise: Eq. (LABEL)`` cell
  defining the registered function's name with its signature and a solution region, and right after
  it ``check("LABEL", NAME)``;
* the notebooks are committed without outputs or execution counts.
"""

from __future__ import annotations

import ast
import inspect
import json
import re
from pathlib import Path

import pytest
from conftest import ROOT

from hkrl_edu.equations import EQUATIONS, find_sections

NB_DIR = ROOT / "notebooks"
NOTEBOOKS = sorted(NB_DIR.glob("*.ipynb"))
EXPECTED = [
    "00_overview.ipynb", "01_continuous_rl.ipynb", "02_homeokinesis.ipynb", "03_pendulum.ipynb",
    "04_hexapod.ipynb", "05_beyond.ipynb",
]
#: A hang guard, not a speed claim (s): nbclient stops a cell that runs longer.  The longest cell
#: is notebook 04's classroom Fig. 4 run, 1 run x 300 trials of 10 s per controller, about 5 min on
#: 2 idle cores (docs/results.md, "Fig. 4, the whole claim", section 4); the margin is for loaded
#: machines.  How long the notebooks take is measured, not asserted (docs/benchmarks.md).
CELL_TIMEOUT = 1200
KERNEL = "python3"
#: Names under which the notebooks import the package; exercise solutions may not use them.
PACKAGE_NAMES = {"hkrl_edu", "ac", "hk", "ng", "noise", "pend", "hx", "show", "check"}

EQ_RE = re.compile(r"Eq\. \(([^)]+)\)")
EXERCISE_RE = re.compile(r"^# Exercise: Eq\. \(([^)]+)\)$")
SOLUTION_BEGIN = "    ### BEGIN SOLUTION"
SOLUTION_END = "    ### END SOLUTION"


def _cells(path: Path) -> list[dict]:
    nb = json.loads(path.read_text(encoding="utf-8"))
    cells = []
    for cell in nb["cells"]:
        src = cell.get("source", "")
        cells.append(dict(cell, source="".join(src) if isinstance(src, list) else src))
    return cells


def _headings(text: str) -> list[tuple[int, str]]:
    """(level, text) of each markdown heading line."""
    out = []
    for line in text.splitlines():
        m = re.match(r"^\s*(#{1,6})\s+(.*)$", line)
        if m:
            out.append((len(m.group(1)), m.group(2).strip()))
    return out


def _sections() -> dict[str, list[tuple[str, list[dict]]]]:
    """label -> [(notebook name, cells of the section)]: from its heading to the next heading of
    the same or a higher level."""
    found: dict[str, list] = {}
    for path in NOTEBOOKS:
        current = None
        for cell in _cells(path):
            if cell["cell_type"] == "markdown":
                hs = _headings(cell["source"])
                if hs:
                    level, text = hs[0]
                    labels = EQ_RE.findall(text)
                    if labels:
                        current = (level, [])
                        found.setdefault(labels[0], []).append((path.name, current[1]))
                    elif current is not None and level <= current[0]:
                        current = None
            if current is not None:
                current[1].append(cell)
    return found


# ----------------------------------------------------------------------------------------------
# structure (fast)


def test_the_notebooks_are_the_expected_six():
    assert [p.name for p in NOTEBOOKS] == EXPECTED


def test_one_section_per_registered_equation():
    """find_sections (the registry's view) and the registry agree one-to-one."""
    registry = EQUATIONS
    sections = find_sections(ROOT)
    missing = [lab for lab in registry if lab not in sections]
    extra = {lab: where for lab, where in sections.items() if lab not in registry}
    duplicated = {lab: where for lab, where in sections.items() if len(where) > 1}
    assert not missing, f"registered equations without a notebook section: {missing}"
    assert not extra, f"notebook sections naming no registered equation: {extra}"
    assert not duplicated, f"equations with more than one notebook section: {duplicated}"


def test_headings_name_at_most_their_own_equation():
    """A heading names one equation; 'Eq. (' appears in no other heading, in any notebook."""
    for path in NOTEBOOKS:
        for cell in _cells(path):
            if cell["cell_type"] != "markdown":
                continue
            for _, text in _headings(cell["source"]):
                if "Eq. (" in text:
                    labels = EQ_RE.findall(text)
                    assert len(labels) == 1 and text.count("Eq. (") == 1, (
                        f"{path.name}: heading {text!r} must name exactly one equation")


def test_every_section_has_formula_show_exercise_and_check():
    registry = EQUATIONS
    sections = _sections()
    for label, eq in registry.items():
        assert len(sections.get(label, [])) == 1, f"Eq. ({label}): {sections.get(label)}"
        name, cells = sections[label][0]
        where = f"{name}, Eq. ({label})"
        head = cells[0]
        assert head["cell_type"] == "markdown" and "$$" in head["source"], (
            f"{where}: the section must open with markdown containing the formula in $$ ... $$")
        codes = [c for c in cells if c["cell_type"] == "code"]
        assert codes and re.sub(r"^### (BEGIN|END) HIDDEN TESTS$", "", codes[0]["source"], flags=re.M).strip() == f'show("{label}")', (
            f"{where}: the first code cell must be show({label!r})")

        func = eq.func
        exercises = [i for i, c in enumerate(codes)
                     if EXERCISE_RE.match(c["source"].splitlines()[0] if c["source"] else "")]
        assert len(exercises) == 1, f"{where}: expected one '# Exercise: Eq. ({label})' cell"
        i = exercises[0]
        src = codes[i]["source"]
        assert EXERCISE_RE.match(src.splitlines()[0]).group(1) == label, f"{where}: wrong label"
        tree = ast.parse(src)
        defs = [n for n in tree.body if isinstance(n, ast.FunctionDef)]
        assert [d.name for d in defs] == [func.__name__], (
            f"{where}: the exercise must define exactly {func.__name__}(), got {[d.name for d in defs]}")
        assert not any(isinstance(n, (ast.Import, ast.ImportFrom)) for n in ast.walk(tree)), (
            f"{where}: exercise cells use only numpy (imported at the top), no imports")
        used = {n.id for n in ast.walk(tree) if isinstance(n, ast.Name)}
        assert not used & PACKAGE_NAMES, (
            f"{where}: the reference solution must not call the package ({used & PACKAGE_NAMES})")
        # the registered signature: parameter names, kinds and defaults (but numpy's ``out=None``
        # output buffer, a speed option of the package's learners, not part of the equation)
        expected = [(p.name, p.default) for p in inspect.signature(func).parameters.values()
                    if (p.name, p.default) != ("out", None)]
        args = defs[0].args
        names = [a.arg for a in args.args]
        defaults = [ast.literal_eval(d) for d in args.defaults]
        got = list(zip(names, [inspect.Parameter.empty] * (len(names) - len(defaults)) + defaults))
        assert got == expected and not args.vararg and not args.kwarg and not args.kwonlyargs, (
            f"{where}: signature {got} differs from the registered {expected}")
        lines = src.splitlines()
        assert lines.count(SOLUTION_BEGIN) == 1 and lines.count(SOLUTION_END) == 1, (
            f"{where}: one solution region between {SOLUTION_BEGIN.strip()!r} and {SOLUTION_END.strip()!r}")
        assert lines.index(SOLUTION_BEGIN) < lines.index(SOLUTION_END) - 1, f"{where}: empty solution"
        assert i + 1 < len(codes) and codes[i + 1]["source"].strip() == (
            f'check("{label}", {func.__name__})'), f"{where}: the exercise must be followed by check()"


def test_notebooks_are_committed_without_outputs():
    for path in NOTEBOOKS:
        for k, cell in enumerate(_cells(path)):
            if cell["cell_type"] == "code":
                assert cell.get("outputs") == [] and cell.get("execution_count") is None, (
                    f"{path.name}: cell {k} has outputs or an execution count; strip them")


def test_kernel_colab_cell_and_scale_switch():
    for path in NOTEBOOKS:
        nb = json.loads(path.read_text(encoding="utf-8"))
        assert nb["metadata"]["kernelspec"]["name"] == KERNEL, path.name
        codes = [c for c in _cells(path) if c["cell_type"] == "code"]
        assert "import google.colab" in codes[0]["source"] and "try:" in codes[0]["source"], (
            f"{path.name}: the first code cell must be the Colab install cell")
        switches = [c for c in codes if re.search(r'^(PAPER_SCALE = False\b|SCALE = "classroom")',
                                                  c["source"], re.MULTILINE)]
        if path.name in ("03_pendulum.ipynb", "04_hexapod.ipynb", "05_beyond.ipynb"):
            assert len(switches) == 1, (f"{path.name}: one cell must set SCALE = \"classroom\" "
                                        "(or PAPER_SCALE = False)")


# ----------------------------------------------------------------------------------------------
# execution


#: The three notebooks that take most of a minute or more (the pendulum's, 42 s on a clean clone on
#: 2 cores on 2026-12-24, the hexapod's, about 6 min with its classroom run, and the variants'):
#: they run with ``-m slow``, and the
#: course site's build in .ci/run executes every notebook anyway (a cell that fails, or an assert
#: in it, fails the build), so CI executes all six on every run.  The default suite keeps the
#: three short ones (00-02).
SLOW_NOTEBOOKS = ("03_pendulum", "04_hexapod", "05_beyond")


@pytest.mark.parametrize("path", [pytest.param(p, marks=pytest.mark.slow)
                                  if p.stem in SLOW_NOTEBOOKS else p for p in NOTEBOOKS],
                         ids=[p.stem for p in NOTEBOOKS])
def test_notebook_executes(path, tmp_path):
    nbformat = pytest.importorskip("nbformat")
    nbclient = pytest.importorskip("nbclient")
    nb = nbformat.read(path, as_version=4)
    client = nbclient.NotebookClient(nb, timeout=CELL_TIMEOUT, kernel_name=KERNEL,
                                     resources={"metadata": {"path": str(tmp_path)}})
    client.execute()  # raises CellExecutionError, naming the cell, on any error (or a hang)
    for cell in nb.cells:
        if cell.cell_type != "code":
            continue
        for out in cell.get("outputs", []):
            assert out.get("output_type") != "error", f"{path.name}: {cell.source[:80]!r} failed"
        if cell.source.startswith("check("):
            text = " ".join(str(v) for o in cell.outputs for v in o.get("data", {}).values())
            assert text and "FAILED" not in text and "passed=False" not in text, (
                f"{path.name}: {cell.source} did not pass: {text[:500]}")
    assert not list(path.parent.glob("*.csv")), "a notebook wrote results next to the notebooks"


# ----------------------------------------------------------------------------------------------
# the notebooks' helpers


def test_nbplots_finite_difference_and_autocorrelation():
    import numpy as np

    from hkrl_edu.nbplots import autocorrelation, finite_difference

    A = np.array([[1.0, 2.0, -1.0], [0.5, 0.0, 3.0]])
    x = np.array([0.3, -0.2, 0.7])
    np.testing.assert_allclose(finite_difference(lambda v: A @ v, x), A, atol=1e-8)
    np.testing.assert_allclose(finite_difference(np.sin, x), np.diag(np.cos(x)), atol=1e-8)
    # an AR(1) sequence with coefficient a has autocorrelation a^k
    rng = np.random.default_rng(1)
    a, n = 0.8, np.zeros((20_000, 8))
    for t in range(1, len(n)):
        n[t] = a * n[t - 1] + np.sqrt(1 - a * a) * rng.standard_normal(8)
    np.testing.assert_allclose(autocorrelation(n[100:], 5), a ** np.arange(6), atol=0.02)


def _segments_display(ax):
    """Every line segment of ``ax`` (plotted lines and annotation arrows) in display coordinates."""
    import numpy as np

    segs = []
    for line in ax.get_lines():
        xy = ax.transData.transform(np.column_stack(line.get_data()))
        segs += list(zip(xy[:-1], xy[1:]))
    for ann in ax.texts:
        if getattr(ann, "arrow_patch", None) is not None:
            segs.append(tuple(ax.transData.transform([ann.xyann, ann.xy])))
    return segs


def test_fig1_sketch_labels_sit_beside_the_arrows_and_name_every_signal():
    """Fig. 1: no signal label touches a line or an arrow; the model is fed u_t, the critic r_t."""
    import numpy as np

    from hkrl_edu.plotting import sensorimotor_loop

    ax = sensorimotor_loop()
    fig = ax.figure
    fig.canvas.draw()
    renderer = fig.canvas.get_renderer()
    labels = [t for t in ax.texts if getattr(t, "arrow_patch", None) is None
              and t.get_bbox_patch() is None and t.get_text()]
    names = {t.get_text() for t in labels}
    for needed in ("$x_t$", "$r_t$", "$u_t$", "$\\delta_t$", "$n_t = K(x_t)$", "$\\hat x_{t+1}$"):
        assert needed in names, f"Fig. 1 has no label {needed!r}: {sorted(names)}"
    boxes = [t for t in ax.patches]
    assert len(boxes) == 6, "world, critic, actor, HK, error, model"
    segs = _segments_display(ax)
    for t in labels:
        bb = t.get_window_extent(renderer)
        for a, b in segs:
            pts = np.linspace(a, b, 200)
            inside = ((pts[:, 0] > bb.x0) & (pts[:, 0] < bb.x1) & (pts[:, 1] > bb.y0)
                      & (pts[:, 1] < bb.y1))
            assert not inside.any(), f"label {t.get_text()!r} lies on a line of Fig. 1"
    # the model box receives an arrow (u_t) and the critic box one from above (r_t)
    model = next(p for p in ax.patches if p.get_x() > 8.0)
    ends = [ann.xy for ann in ax.texts if getattr(ann, "arrow_patch", None) is not None]
    mx1 = model.get_x() + model.get_width()
    assert any(mx1 <= x <= mx1 + 0.2 for x, _ in ends), "no arrow into the model from the right (u_t)"
    import matplotlib.pyplot as plt

    plt.close(fig)


def test_nbplots_label_their_axes_and_keep_legends_off_the_data():
    import matplotlib.pyplot as plt
    import numpy as np

    from hkrl_edu.hexapod import AXIS_LIMITS, AXIS_NAMES
    from hkrl_edu.nbplots import curves, field, occupancy_map, traces
    from hkrl_edu.ngnet import Grid

    x = np.linspace(0, 1, 50)
    ax = curves(x, {"a": x, "b": x ** 2}, xlabel="t (s)", ylabel="y (m)")
    ax.figure.canvas.draw()
    leg = ax.get_legend().get_window_extent()
    assert leg.x0 >= ax.get_window_extent().x1, "the curves legend must sit outside the axes"
    plt.close(ax.figure)

    ax = field(lambda X, Y: X * Y, (-1, 1), (-1, 1), xlabel="a", ylabel="b", clabel="f (J)")
    assert [a.get_ylabel() for a in ax.figure.axes if a is not ax] == ["f (J)"]
    plt.close(ax.figure)

    fig = traces(x, {"E (J)": x}, refs={"E (J)": {"upright": 0.5}}, yscale={"E (J)": "symlog"})
    assert fig.axes[0].get_yscale() == "symlog"
    assert [t.get_text() for t in fig.axes[0].get_legend().get_texts()] == ["upright"]
    plt.close(fig)

    counts = np.random.default_rng(0).poisson(3.0, size=(12, 225))
    fig = occupancy_map(counts, grid=Grid.hexapod(AXIS_LIMITS), axis_names=AXIS_NAMES)
    panels, cbar = fig.axes[:12], fig.axes[-1]
    assert "visits" in cbar.get_ylabel()
    assert all(a.get_xlabel() == "angle (rad)" for a in panels[6:])
    assert panels[0].get_ylabel() == "angular velocity (rad/s)"
    x0, x1 = panels[0].get_xlim()
    assert np.isclose(x1 - x0, 2 * AXIS_LIMITS[0] * 15 / 14), "the lift axis spans +-pi/8 plus half a cell"
    plt.close(fig)


def test_student_notebooks_show_formulas_but_no_reference_source(tmp_path):
    # the student version shows each equation's formula, never its code
    from hkrl_edu.cli import main

    assert main(["assignment", "make", str(ROOT / "notebooks"), "--out", str(tmp_path)]) == 0
    students = sorted(tmp_path.glob("*.ipynb"))
    # the assignments: every notebook with an exercise cell
    def has_exercise(path) -> bool:
        cells = json.loads(path.read_text(encoding="utf-8"))["cells"]
        return any(c["cell_type"] == "code" and c["source"]
                   and EXERCISE_RE.match("".join(c["source"]).splitlines()[0]) for c in cells)

    assert [p.name for p in students] == [p.name for p in NOTEBOOKS if has_exercise(p)]
    for path in students:
        for cell in json.loads(path.read_text(encoding="utf-8"))["cells"]:
            src = "".join(cell["source"])
            if cell["cell_type"] != "code":
                continue
            assert "getsource" not in src and ".source()" not in src, (path.name, src[:120])
            # show(label) renders formula plus source: only its formula (.latex) may be used
            assert not re.search(r"\bshow\([^)]*\)(?!\.latex)", src), (path.name, src[:120])
