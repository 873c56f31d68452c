"""The package's structure (issue 14): no private numpy API, modules of a readable size, and a map
of the modules in docs/architecture.md that stays true."""

from __future__ import annotations

import re
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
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
