"""Flags for the teacher: a submitted function that is the reference up to names and layout, or
exercise code that reaches for the package.

No grader can stop a student who copies the open-source package into a cell; it can say so.
:func:`flags` has two kinds of evidence:

* the syntax tree: each graded function is compared with the package's implementation (and with
  the reference notebook's solution, when given) after removing the docstring, comments,
  annotations, decorators and layout and renaming every local name in order of first appearance
  (the arguments first).  A copy with other variable names is flagged, and so is a function whose
  returned expression is the reference's, statements before it left out; but only where the
  compared code has at least :data:`MIN_COPY_NODES` syntax nodes.  A shorter formula (Eq. (J)'s
  ``gp[..., :, None] * (C @ D)``, 17 nodes) is what the equation and numpy's idiom dictate, and
  independent students write it the same way: its identity with the reference is no evidence;
* the docstring: the package's docstring (its words, names replaced or not: a word-sequence
  similarity of at least :data:`DOC_SIMILARITY`) is what a pasted ``show()`` brings, and an
  exercise's own docstring is not the package's; this holds at any size.

Flags go into the report and the gradebook; they change no points.
"""

from __future__ import annotations

import ast
import builtins
import inspect
import re
import textwrap

from hkrl_edu.equations import EQUATIONS

#: Words in exercise code that mean it tries to reach the package or its notebooks.
PACKAGE_WORDS = ("hkrl_edu", "site-packages", ".ipynb", "dist-packages")


class _Canon(ast.NodeTransformer):
    """Rename arguments and local names to v0, v1, ... in order of first appearance; drop
    annotations and docstrings."""

    def __init__(self):
        self.names: dict[str, str] = {}

    def _name(self, n: str) -> str:
        return self.names.setdefault(n, f"v{len(self.names)}")

    def visit_FunctionDef(self, node):
        node.name = "f"
        node.returns = None
        node.decorator_list = []
        body = node.body
        if body and isinstance(body[0], ast.Expr) and isinstance(
                getattr(body[0], "value", None), ast.Constant) and isinstance(
                body[0].value.value, str):
            body = body[1:] or [ast.Pass()]
        node.body = body
        self.generic_visit(node)
        return node

    def visit_arg(self, node):
        node.arg = self._name(node.arg)
        node.annotation = None
        return node

    def visit_Name(self, node):
        if node.id in ("np", "numpy") or hasattr(builtins, node.id):
            return node
        node.id = self._name(node.id)
        return node


#: Code compared with the reference (a whole function body, docstring excluded, or a returned
#: expression) counts as evidence only from this many syntax nodes on: below it, a formula has
#: about as few ways to be written as the equation itself.
MIN_COPY_NODES = 25

#: A submitted docstring whose words match the package's docstring this closely (difflib's ratio
#: over the word sequences) is the package's.
DOC_SIMILARITY = 0.8


def canonical(func_node: ast.FunctionDef) -> str:
    """The layout- and name-free form of a function definition (None below
    :data:`MIN_COPY_NODES`)."""
    return forms(func_node)[0]


def forms(func_node: ast.FunctionDef) -> tuple[str, str | None]:
    """``(whole function, its last returned expression)``, layout- and name-free (the arguments
    are named first, so a return that uses them reads the same in both); each None when it has
    fewer than :data:`MIN_COPY_NODES` syntax nodes."""
    tree = _Canon().visit(ast.parse(ast.unparse(func_node)).body[0])
    size = sum(1 for stmt in tree.body for _ in ast.walk(stmt))
    whole = ast.dump(tree, annotate_fields=False, include_attributes=False)
    rets = [n for n in tree.body if isinstance(n, ast.Return) and n.value is not None]
    ret = None
    if rets and sum(1 for _ in ast.walk(rets[-1].value)) >= MIN_COPY_NODES:
        ret = "return " + ast.dump(rets[-1].value, annotate_fields=False, include_attributes=False)
    return (whole if size >= MIN_COPY_NODES else None), ret


def _words(text: str | None) -> list[str]:
    return re.findall(r"\w+", (text or "").lower())


def same_docstring(func_node: ast.FunctionDef, reference_doc: str | None) -> bool:
    """Whether ``func_node``'s docstring is ``reference_doc`` (:data:`DOC_SIMILARITY`)."""
    import difflib

    ref = _words(reference_doc)
    got = _words(ast.get_docstring(func_node))
    if len(ref) < 8 or not got:
        return False
    return difflib.SequenceMatcher(None, ref, got, autojunk=False).ratio() >= DOC_SIMILARITY


def _functions(code: str) -> dict[str, ast.FunctionDef]:
    try:
        tree = ast.parse(textwrap.dedent(code))
    except (SyntaxError, ValueError):
        return {}
    return {n.name: n for n in ast.walk(tree) if isinstance(n, ast.FunctionDef)}


def reference_forms(label: str, reference_code: str = "") -> dict[str, set[str]]:
    """``{function name: {canonical forms}}`` of an equation's reference implementations: the
    package's function, and the function of the same name in ``reference_code`` (the reference
    notebook's exercise cell)."""
    from hkrl_edu.grading.cases import extra_functions

    funcs = {EQUATIONS[label].func.__name__: EQUATIONS[label].func, **extra_functions(label)}
    out: dict[str, set[str]] = {}
    ref_nb = _functions(reference_code) if reference_code else {}
    for name, func in funcs.items():
        found = out.setdefault(name, set())
        try:
            node = _functions(inspect.getsource(func)).get(func.__name__)
        except (OSError, TypeError):
            node = None
        for n in (node, ref_nb.get(name)):
            if n is not None:
                found.update(f for f in forms(n) if f)
    return out


def _reference_function(label: str, name: str):
    from hkrl_edu.grading.cases import extra_functions

    return {EQUATIONS[label].func.__name__: EQUATIONS[label].func, **extra_functions(label)}[name]


def flags(cells, labels, reference_code: dict | None = None) -> list[str]:
    """What to tell the teacher about a submission's ``cells`` (objects with ``code``, ``labels``
    and ``what``): a function of ``labels`` that equals a reference up to names and layout, and
    exercise code that names the package or a notebook (:data:`PACKAGE_WORDS`)."""
    out: list[str] = []
    reference_code = reference_code or {}
    for cell in cells:
        words = [w for w in PACKAGE_WORDS if w in cell.code]
        if words:
            out.append(f"{cell.what} names {' and '.join(repr(w) for w in words)}: it tries "
                       "to reach the package or a notebook")
    for label in labels:
        if label not in EQUATIONS:
            continue
        refs = reference_forms(label, reference_code.get(label, ""))
        for cell in cells:
            if label not in cell.labels and cell.labels != list(EQUATIONS):
                continue
            for name, node in _functions(cell.code).items():
                if name not in refs:
                    continue
                if any(f in refs[name] for f in forms(node) if f) or same_docstring(
                        node, inspect.getdoc(_reference_function(label, name))):
                    out.append(f"Eq. ({label}): {name} is the reference implementation up to "
                               "names and layout (a copy?)")
    return list(dict.fromkeys(out))
