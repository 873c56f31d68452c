"""The package's structure: no private numpy API, modules of a readable size (in code lines), and a
map of the modules in docs/architecture.md that stays true."""

from __future__ import annotations

import re
from pathlib import Path

from conftest import ROOT

PACKAGE = ROOT / "hkrl_edu"


def _modules() -> list[Path]:
    return sorted(p for p in PACKAGE.rglob("*.py") if "__pycache__" not in p.parts)


def _rel(path: Path) -> str:
    return path.relative_to(ROOT).as_posix()


# ------------------------------------------------------------------------------------------------
# No private numpy API

#: ``numpy._core``, ``np.linalg._umath_linalg``, ``from numpy.linalg import _umath_linalg``, and the
#: two extension modules by name wherever they appear.
PRIVATE_NUMPY = re.compile(
    r"\b(?:numpy|np)(?:\.[A-Za-z0-9]+)*\._[A-Za-z]"
    r"|\bfrom\s+numpy[\w.]*\s+import\s+(?:\(\s*)?(?:[\w\s,]*,\s*)?_[A-Za-z]"
    r"|_umath_linalg|_multiarray_umath"
)


def test_the_pattern_finds_private_numpy_uses():
    for bad in ("from numpy.linalg import _umath_linalg", "np.linalg._umath_linalg.solve",
                "from numpy._core._multiarray_umath import __cpu_dispatch__",
                "import numpy.lib._utils_impl", "from numpy.linalg import inv, _umath_linalg"):
        assert PRIVATE_NUMPY.search(bad), bad
    for good in ("np.linalg.solve(A, b)", "np.__version__", "from numpy.lib import introspect",
                 "np.show_config(mode='dicts')", "x = np.maximum(a, -c)"):
        assert not PRIVATE_NUMPY.search(good), good


def test_the_package_uses_no_private_numpy_module():
    """Only numpy's public API: private modules change between numpy releases without notice."""
    found = [f"{_rel(p)}:{i}: {line.strip()}" for p in _modules()
             for i, line in enumerate(p.read_text(encoding="utf-8").splitlines(), 1)
             if PRIVATE_NUMPY.search(line)]
    assert not found, "private numpy API used:\n" + "\n".join(found)


# ------------------------------------------------------------------------------------------------
# Size: a module reads in one sitting, a function on one screen

#: No module over this many code lines (docstrings, comments and blank lines not counted) unless
#: it is named below.
MAX_MODULE_LINES = 500
#: Modules allowed more, each with its own limit and the reason (docs/architecture.md, "Size").
MODULE_EXCEPTIONS: dict[str, tuple[int, str]] = {}
#: Not measured while another piece of work rewrites it.
NOT_MEASURED = ()

#: No function or method over this many code lines unless named below.
MAX_FUNCTION_LINES = 80
FUNCTION_EXCEPTIONS: dict[str, str] = {}


def _docstring_lines(tree) -> set:
    """The line numbers of every module, class and function docstring in ``tree``."""
    import ast

    lines = set()
    for node in ast.walk(tree):
        if isinstance(node, (ast.Module, ast.ClassDef, ast.FunctionDef, ast.AsyncFunctionDef)):
            first = node.body[0] if node.body else None
            if (isinstance(first, ast.Expr) and isinstance(first.value, ast.Constant)
                    and isinstance(first.value.value, str)):
                lines.update(range(first.lineno, first.end_lineno + 1))
    return lines


def code_lines(source: str, lo: int = 1, hi: int | None = None) -> int:
    """Lines of code in ``source`` (lines ``lo`` to ``hi``): not blank, not a comment, not part of
    a docstring."""
    import ast

    doc = _docstring_lines(ast.parse(source))
    lines = source.splitlines()
    hi = len(lines) if hi is None else hi
    return sum(1 for i in range(lo, hi + 1)
               if (s := lines[i - 1].strip()) and not s.startswith("#") and i not in doc)


def test_code_lines_count_neither_docstrings_nor_comments():
    src = ('"""Module\ndocstring."""\n\nimport os  # a comment\n\n\ndef f(x):\n'
           '    """One\n    two."""\n    # only a comment\n    s = """not a docstring\n"""\n'
           '    return x\n')
    assert code_lines(src) == 5  # import, def, the two lines of s, return
    assert code_lines(src, 6, 8) == 1


def _measured(path: Path) -> bool:
    rel = _rel(path)
    return not any(rel == n or (n.endswith("/") and rel.startswith(n)) for n in NOT_MEASURED)


def test_no_module_is_over_about_500_code_lines():
    too_long = []
    for path in filter(_measured, _modules()):
        n = code_lines(path.read_text(encoding="utf-8"))
        limit = MODULE_EXCEPTIONS.get(_rel(path), (MAX_MODULE_LINES, ""))[0]
        if n > limit:
            too_long.append(f"{_rel(path)}: {n} code lines > {limit}")
    assert not too_long, ("split these (or name them in MODULE_EXCEPTIONS with a reason, and in "
                          "docs/architecture.md):\n" + "\n".join(too_long))


def test_module_exceptions_are_still_needed():
    for rel, (limit, reason) in MODULE_EXCEPTIONS.items():
        n = code_lines((ROOT / rel).read_text(encoding="utf-8"))
        assert MAX_MODULE_LINES < n <= limit and reason, f"{rel}: {n} code lines; drop or tighten it"


def _functions(path: Path):
    import ast

    source = path.read_text(encoding="utf-8")
    tree = ast.parse(source)

    def walk(node, prefix=""):
        for child in ast.iter_child_nodes(node):
            if isinstance(child, (ast.FunctionDef, ast.AsyncFunctionDef)):
                yield prefix + child.name, code_lines(source, child.lineno, child.end_lineno)
                yield from walk(child, prefix + child.name + ".")
            elif isinstance(child, ast.ClassDef):
                yield from walk(child, prefix + child.name + ".")

    yield from walk(tree)


def test_no_function_is_over_about_80_code_lines():
    too_long = [f"{_rel(p)}::{name}: {n} code lines" for p in filter(_measured, _modules())
                for name, n in _functions(p)
                if n > MAX_FUNCTION_LINES and f"{_rel(p)}::{name}" not in FUNCTION_EXCEPTIONS]
    assert not too_long, ("shorten these (or name them in FUNCTION_EXCEPTIONS with a reason):\n"
                          + "\n".join(too_long))


# ------------------------------------------------------------------------------------------------
# docs/architecture.md lists every module


def _architecture_tree() -> dict[str, str]:
    """path -> description of every file in the tree block of docs/architecture.md."""
    text = (ROOT / "docs" / "architecture.md").read_text(encoding="utf-8")
    block = text.split("## The tree", 1)[1].split("```", 2)[1]
    entries, stack = {}, []
    for line in block.splitlines():
        if not line.strip():
            continue
        depth = (len(line) - len(line.lstrip(" "))) // 2
        name, _, description = line.strip().partition(" ")
        del stack[depth:]
        if name.endswith("/"):
            stack.append(name)
        else:
            entries["".join(stack) + name] = description.strip()
    return entries


def test_architecture_md_lists_every_module_with_a_line_and_nothing_else():
    listed = _architecture_tree()
    modules = {_rel(p) for p in _modules()}
    assert not modules - set(listed), f"add to docs/architecture.md: {sorted(modules - set(listed))}"
    gone = sorted(p for p in listed if not (ROOT / p).exists())
    assert not gone, f"docs/architecture.md lists files that do not exist: {gone}"
    assert all(listed[m] for m in modules), "every module needs its line"
    assert "urdf/hexapod.urdf" in listed and "hkrl_edu/equation_map.json" in listed


def test_architecture_md_names_the_size_exceptions():
    text = (ROOT / "docs" / "architecture.md").read_text(encoding="utf-8")
    size = text.split("## Size", 1)[1]
    for rel in list(MODULE_EXCEPTIONS) + list(NOT_MEASURED):
        assert f"`{rel.removeprefix('hkrl_edu/')}`" in size, rel


# ------------------------------------------------------------------------------------------------
# Speed in benchmarks/, studies of results in analysis/

def test_benchmarks_hold_only_bench_scripts_and_analysis_the_studies():
    """benchmarks/ measures speed (``bench_*.py``, their numbers written to docs/); the reports,
    studies and renderings of results folders live in analysis/."""
    bench = sorted(p.name for p in (ROOT / "benchmarks").glob("*.py"))
    assert bench and all(n.startswith("bench_") for n in bench), bench
    studies = sorted(p.name for p in (ROOT / "analysis").glob("*.py"))
    assert not [n for n in studies if n.startswith("bench_")], studies
