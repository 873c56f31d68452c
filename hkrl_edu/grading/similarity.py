"""Flags for the teacher: a submitted function that is the reference up to names and layout, or
exercise code that reaches for the package.

No grader can stop a student who copies the open-source package into a cell; it can say so.
:func:`flags` compares each graded function's syntax tree with the package's implementation (and
with the reference notebook's solution, when given), after removing the docstring, comments,
annotations, decorators and layout and renaming every local name in order of first appearance
(the arguments first): a copy with other variable names is flagged, and so is a function whose
returned expression (of at least :data:`MIN_RETURN_NODES` nodes) is the reference's, statements
before it left out; an independent solution of the same formula usually is not (other operations
or order), but a short formula may coincide.  Flags go into the report and the gradebook; they change no points.
"""

from __future__ import annotations

import ast
import builtins
import inspect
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


#: A returned expression of at least this many syntax nodes that equals the reference's is a
#: copy even when the statements before it differ (an argument check left out).
MIN_RETURN_NODES = 12


def canonical(func_node: ast.FunctionDef) -> str:
    """The layout- and name-free form of a function definition."""
    return forms(func_node)[0]


def forms(func_node: ast.FunctionDef) -> tuple[str, str | None]:
    """``(whole function, its last returned expression or None)``, layout- and name-free (the
    arguments are named first, so a return that uses them reads the same in both)."""
    tree = _Canon().visit(ast.parse(ast.unparse(func_node)).body[0])
    whole = ast.dump(tree, annotate_fields=False, include_attributes=False)
    rets = [n for n in tree.body if isinstance(n, ast.Return) and n.value is not None]
    if not rets or sum(1 for _ in ast.walk(rets[-1].value)) < MIN_RETURN_NODES:
        return whole, None
    return whole, "return " + ast.dump(rets[-1].value, annotate_fields=False,
                                       include_attributes=False)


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
                if name in refs and any(f in refs[name] for f in forms(node) if f):
                    out.append(f"Eq. ({label}): {name} is the reference implementation up to "
                               "names and layout (a copy?)")
    return list(dict.fromkeys(out))
