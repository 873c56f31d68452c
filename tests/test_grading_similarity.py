"""The copy flags (hkrl_edu.grading.similarity): honest solutions written in their own way are not
flagged, however short; copies of the reference, renamed and reformatted, are.  Pure syntax-tree
work, no grading run (test_grading_isolation.py runs a flagged copy through the real grader)."""

from __future__ import annotations

import functools
import inspect
import re
import textwrap
from types import SimpleNamespace

import pytest
from _grading_support import STUDENT_SOLUTIONS
from conftest import ROOT

from hkrl_edu.equations import EQUATIONS
from hkrl_edu.grading import similarity
from hkrl_edu.grading.notebooks import exercise_cells, read_notebook


def _flags(code: str, label: str, reference_code: str = "") -> list[str]:
    cell = SimpleNamespace(code=textwrap.dedent(code), labels=[label], what=f"the Eq. ({label}) cell")
    return similarity.flags([cell], [label], {label: reference_code} if reference_code else None)


@functools.lru_cache(maxsize=1)
def _notebook_solutions() -> dict[str, str]:
    out = {}
    for path in sorted((ROOT / "notebooks").glob("0[123]_*.ipynb")):
        for _, label, src in exercise_cells(read_notebook(path)):
            out[label] = out.get(label, "") + src + "\n"
    return out


def test_the_independent_student_solutions_are_not_flagged():
    """One honest solution of every exercise (tests/_grading_support.py), against the package and
    the reference notebooks' solutions: among them Eq. (J)'s ``gp[..., :, None] * (C @ D)``, which
    is the package's line character for character."""
    refs = _notebook_solutions()
    cell = SimpleNamespace(code=STUDENT_SOLUTIONS, labels=list(EQUATIONS), what="the module")
    assert similarity.flags([cell], list(EQUATIONS), refs) == []
    assert "return gp[..., :, None] * (C @ D)" in inspect.getsource(EQUATIONS["J"].func)


HONEST = {  # written from the exercise's docstring, each its own way
    "J": ["def loop_jacobian(gp, C, D):\n    return gp[..., :, None] * (C @ D)\n",
          "def loop_jacobian(gp, C, D):\n    return np.asarray(gp)[..., None] * np.matmul(C, D)\n",
          "def loop_jacobian(gp, C, D):\n    return np.einsum('...i,...ij,...jk->...ik', gp, C, D)\n",
          "def loop_jacobian(gp, C, D):\n    R = C @ D\n    return gp[..., :, None] * R\n"],
    "E": ["def error_from_shift(nu):\n    return np.sum(np.square(nu), axis=-1)\n",
          "def error_from_shift(nu):\n    nu = np.asarray(nu)\n    return np.einsum('...i,...i->...', nu, nu)\n"],
    "2": ["def ngnet(w, b):\n    return np.einsum('...k,...k->...', w, b)\n",
          "def ngnet(w, b):\n    return (np.asarray(w) * b).sum(-1)\n"],
    "nu": ["def shift(eta, J):\n    return np.linalg.solve(J, eta[..., None])[..., 0]\n"],
    "dC0": ["def bias_update(chi, eta, g, gp, eps_C=0.1):\n    return -2 * eps_C * chi * g / gp * eta\n",
            '''def bias_update(chi, eta, g, gp, eps_C=0.1):
    """The controller bias's learning step of Eq. (dC0).

    chi, eta, g, gp: (..., m) (g = g(z), gp = g'(z) > 0), eps_C: learning rate -> dC0 (..., m).
    """
    return -2.0 * eps_C * chi * g * eta / gp
'''],
}


@pytest.mark.parametrize("label", sorted(HONEST))
def test_honest_variants_written_differently_are_not_flagged(label):
    refs = _notebook_solutions()
    for code in HONEST[label]:
        assert _flags(code, label, refs[label]) == [], code


def _renamed(label: str, names: dict[str, str], keep_doc: bool, doc_word: str = "") -> str:
    """The package's function of ``label`` with local names replaced (as whole words), its
    decorator gone, its docstring kept (``doc_word`` replaced in it) or removed, and every line
    re-indented."""
    import ast

    src = inspect.getsource(EQUATIONS[label].func)
    src = src[src.index("def "):]
    node = similarity._functions(src)[EQUATIONS[label].func.__name__]
    if not keep_doc:
        node.body = node.body[1:]
    elif doc_word:
        node.body[0].value.value = re.sub(rf"\b{doc_word}\b", "zz", node.body[0].value.value)
    code = ast.unparse(node)
    for old, new in names.items():
        code = re.sub(rf"\b{old}\b", new, code)
    return code.replace("    ", "        ")  # another indentation: layout is no defence


@pytest.mark.parametrize("label, names", [
    ("dC", {"Dnu": "a", "w": "weights", "outer": "op"}),      # the longest rules
    ("9", {"Dt": "DT", "lhs": "M"}),
    ("11", {}),                                                # a one-line formula of 41 nodes
    ("12", {"d": "dd", "g": "grad"}),
    ("dD", {"xi": "xi"}),
])
def test_renamed_and_reformatted_copies_of_the_reference_are_flagged(label, names):
    code = _renamed(label, names, keep_doc=False)
    assert f"Eq. ({label})" in " ".join(_flags(code, label)), code


@pytest.mark.parametrize("label", ["J", "2", "nu", "E", "7", "5"])
def test_a_short_formula_pasted_with_the_package_s_docstring_is_flagged(label):
    """Below MIN_COPY_NODES the code alone is no evidence, but show()'s paste brings the package's
    docstring; it is flagged with names replaced in the docstring too."""
    func = EQUATIONS[label].func
    code = _renamed(label, {}, keep_doc=True)
    assert f"Eq. ({label}): {func.__name__} is the reference" in " ".join(_flags(code, label))
    word = re.findall(r"\w+", inspect.getdoc(func))[3]  # a word replaced all through the docstring
    assert f"Eq. ({label})" in " ".join(_flags(_renamed(label, {}, True, word), label))
    # the same code without the docstring is not flagged: a short formula may coincide
    assert _flags(_renamed(label, {}, keep_doc=False), label) == []
