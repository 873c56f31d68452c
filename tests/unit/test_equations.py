"""The equation registry: every registered function names its equation and is tested; the registry
fills itself on import, and its table (function, test, notebook section) is the same from any
working directory and from an installed copy of the package."""

import contextlib
import inspect
import io
import json
import shutil
import subprocess
import sys
from pathlib import Path

import pytest
from conftest import ROOT

from hkrl_edu import equations
from hkrl_edu.equations import (
    EQUATIONS,
    PAPER_ORDER,
    build_map,
    equation,
    equation_map,
    find_tests,
    show,
)

SECTION2 = {"1", "2", "3", "4", "11", "12", "s", "sigma", "noise"}


def test_registry_has_section_2_and_4_labels():
    assert SECTION2 <= set(EQUATIONS)


def _fresh_python(code: str, cwd: Path, env_path: Path | None = None) -> str:
    env = None
    if env_path is not None:
        import os

        env = dict(os.environ, PYTHONPATH=str(env_path))
    out = subprocess.run([sys.executable, "-c", code], cwd=cwd, env=env, capture_output=True,
                         text=True, timeout=120)
    assert out.returncode == 0, out.stderr
    return out.stdout


@pytest.mark.parametrize("first", ["hkrl_edu.equations", "hkrl_edu.actor_critic",
                                   "hkrl_edu.homeokinesis", "hkrl_edu.ngnet"])
def test_registry_is_filled_on_import_without_a_call(first, tmp_path):
    """Whatever module a fresh interpreter imports first, EQUATIONS is a plain dict holding every
    label in paper order: importing the package imports the modules that register them."""
    code = (f"import {first}\n"
            "from hkrl_edu.equations import EQUATIONS\n"
            "print(type(EQUATIONS).__name__)\n"
            "print(' '.join(EQUATIONS))\n")
    kind, labels = _fresh_python(code, tmp_path).splitlines()
    assert kind == "dict" and labels.split() == list(PAPER_ORDER)


def test_every_registered_function_docstring_names_its_equation():
    for label, eq in EQUATIONS.items():
        doc = inspect.getdoc(eq.func)
        assert doc and doc.startswith(f"Eq. ({label}):"), (label, eq.name)
        assert eq.latex.strip(), label
        assert "Parameters" in doc, f"{eq.name} documents no parameters"


def test_every_registered_equation_has_a_marked_test():
    tests = find_tests(ROOT)
    missing = [lab for lab in EQUATIONS if lab not in tests]
    assert not missing, f"equations without a @pytest.mark.equation test: {missing}"


def test_decorator_rejects_missing_or_wrong_docstring():
    with pytest.raises(ValueError, match="docstring must begin"):
        @equation("zz-test", "x")
        def f():  # pragma: no cover
            pass

    with pytest.raises(ValueError, match="docstring must begin"):
        @equation("zz-test", "x")
        def g():  # pragma: no cover
            """Eq. (3): wrong label."""

    assert "zz-test" not in EQUATIONS


def test_duplicate_label_from_another_function_is_refused():
    with pytest.raises(ValueError, match="already registered"):
        @equation("3", "x")
        def other():  # pragma: no cover
            """Eq. (3): an impostor."""


def test_show_gives_formula_and_source():
    eq = show("3")
    md = eq._repr_markdown_()
    assert "def actor_update" in md and eq.latex in md
    with pytest.raises(ValueError, match="label must be one of"):
        show("99")


@pytest.mark.parametrize("label", ["dC", "dC0"])
def test_show_dC_displays_the_default_timing_and_notes_the_paper_form(label):
    """show() displays g, g', x at t (z_t, the default timing), then the paper's t-2 form."""
    eq = show(label)
    md = eq._repr_markdown_()
    shown = md.split("$$")[1]
    assert "g_t" in shown and "g'_t" in shown and "z_t = C_t x_t" in shown
    assert "t-2" not in shown and "g_{t-2}" in eq.latex  # the registered LaTeX is the paper's
    if label == "dC":
        assert "x_t^\\top" in shown
    assert md.index(shown) < md.index(eq.latex), "the paper's form comes after the default"
    assert 'timing="paper"' in md and "index slip" in md
    assert eq.shown_latex in str(eq) and eq.latex in str(eq)


def test_show_of_other_equations_is_the_registered_latex():
    for label, eq in EQUATIONS.items():
        if label not in ("dC", "dC0"):
            assert eq.shown_latex == eq.latex, label


# ----------------------------------------------------------------------------------------------
# the committed map (hkrl_edu/equation_map.json)


def test_equation_map_file_is_in_step_with_tests_and_notebooks():
    """hkrl_edu/equation_map.json equals what tests/ and notebooks/ give now."""
    expected, current = build_map(ROOT), equation_map()
    if current != expected:
        diff = sorted(lab for lab in set(expected) | set(current)
                      if expected.get(lab) != current.get(lab))
        pytest.fail(f"hkrl_edu/equation_map.json is stale for labels {diff} (a marked test, a "
                    f"notebook heading or a registered function changed). Regenerate it from the "
                    f"repository root with:\n    {equations.REGENERATE_MAP}")
    # exactly the file write_map would produce (formatting included)
    assert equations.MAP_FILE.read_text(encoding="utf-8") == equations._dump(expected)


def test_equation_map_has_every_label_with_a_test_and_a_section():
    mapping = equation_map()
    assert list(mapping) == list(EQUATIONS)
    for label, entry in mapping.items():
        assert entry["function"] == EQUATIONS[label].name
        assert entry["tests"] and entry["sections"], label


def test_build_map_refuses_a_folder_without_tests_and_notebooks(tmp_path):
    with pytest.raises(ValueError, match="root must be a source checkout"):
        build_map(tmp_path)


def _cli_table(cwd: Path) -> str:
    from hkrl_edu.cli import main

    buf = io.StringIO()
    with contextlib.chdir(cwd), contextlib.redirect_stdout(buf):
        assert main(["equations", "--markdown"]) == 0
    return buf.getvalue()


def test_table_is_the_same_from_any_directory(tmp_path):
    (tmp_path / "tests").mkdir()  # a folder that looks like another checkout changes nothing
    here = _cli_table(ROOT)
    assert _cli_table(tmp_path) == here == _cli_table(ROOT / "notebooks")
    rows = [line for line in here.splitlines()[2:] if line.strip()]
    assert len(rows) == len(EQUATIONS)
    for line in rows:
        test, section = (c.strip() for c in line.rstrip(" |").split(" | ")[-2:])
        assert test != "-" and section != "-", f"an empty column: {line}"


def test_table_from_a_copy_of_the_package_without_the_checkout(tmp_path):
    """As in an installed wheel: the package (its .py files and equation_map.json) alone, imported
    from another directory, prints the same table."""
    dst = tmp_path / "site" / "hkrl_edu"
    shutil.copytree(ROOT / "hkrl_edu", dst, ignore=shutil.ignore_patterns("__pycache__"))
    work = tmp_path / "work"
    work.mkdir()
    code = ("import hkrl_edu.equations as e, sys\n"
            "assert e.source_root() is None, e.source_root()\n"
            "sys.stdout.write(e.table(markdown=True))\n")
    out = _fresh_python(code, work, env_path=tmp_path / "site")
    assert out == equations.table(markdown=True)
    assert json.loads((dst / "equation_map.json").read_text()) == equation_map()


def test_table_lists_every_label():
    text = equations.table()
    for label, eq in EQUATIONS.items():
        assert eq.name in text


def test_plain_table_fits_a_100_column_terminal_and_keeps_every_test():
    text = equations.table()
    assert max(len(line) for line in text.splitlines()) <= 100
    flat = " ".join(text.split())
    for entry in equations.equation_map().values():
        for test in entry.get("tests", []):
            module, _, name = test.partition("::")
            assert f"{module}::" in flat and name in flat, test
