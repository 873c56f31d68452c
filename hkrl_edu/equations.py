"""The equation registry: one paper equation, one function.

Every function that implements an equation of *Homeokinetic Reinforcement Learning* (Smith &
Herrmann, 2011) is decorated with ``@equation(label, latex)``.  The decorator records the function in
:data:`EQUATIONS` and checks that the docstring's first line begins with ``Eq. (label):``.
:data:`EQUATIONS` is a plain dict in the paper's order, filled as the modules that register
equations are imported; importing the package imports them (no call needed).  Notebooks call :func:`show` to display the formula
next to the code that computes it; ``hkrl-edu equations`` prints the whole table.

The table's test and notebook columns come from ``hkrl_edu/equation_map.json``, a data file inside
the package, so the table is the same from any working directory and from an installed wheel.  It is
generated from the source checkout's ``tests/`` and ``notebooks/`` by :func:`write_map`
(``hkrl-edu equations --update-map``); a test fails when it is out of step with them.

Labels: the numbered equations are ``"1"`` ... ``"12"``; the unnumbered ones are ``"J"`` (loop
Jacobian), ``"nu"`` (shift), ``"E"`` (E = nu^T nu), ``"dC"``, ``"dC0"`` (controller updates), ``"dD"``
(model learning, not in the paper), ``"s"`` (output function), ``"sigma"`` (probe-strength schedule)
and ``"noise"`` (coloured probing noise).
"""

from __future__ import annotations

import inspect
import json
import re
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

__all__ = ["Equation", "EQUATIONS", "equation", "show", "table", "PAPER_ORDER",
           "equation_map", "build_map", "write_map", "MAP_FILE"]

#: Labels in the order the paper introduces them; :data:`EQUATIONS` is listed in this order.
PAPER_ORDER = (
    "1", "2", "3", "4", "s", "sigma", "noise",
    "5", "6", "7", "dD", "8", "9", "J", "nu", "10", "E", "dC", "dC0",
    "11", "12",
)

#: Modules that register equations; ``hkrl_edu/__init__.py`` imports them.
EQUATION_MODULES = (
    "hkrl_edu.actor_critic",
    "hkrl_edu.ngnet",
    "hkrl_edu.noise",
    "hkrl_edu.homeokinesis",
)

#: The generated map label -> function, tests, notebook sections (:func:`write_map`).
MAP_FILE = Path(__file__).resolve().parent / "equation_map.json"
#: How to regenerate :data:`MAP_FILE`, from the source checkout.
REGENERATE_MAP = "hkrl-edu equations --update-map"

#: What :func:`show` displays for the rules whose printed time indices differ from the code's default
#: timing (``timing="lpz"``): the rule with the indices the code uses, and a note on the paper's form.
#: The registered LaTeX (:attr:`Equation.latex`) stays the paper's printed form.
DEFAULT_TIMING_DISPLAY = {
    "dC": (
        r"\frac{1}{\varepsilon_C}\Delta C_t = \chi_t\left(D_t \nu_{t-1}\right)^\top"
        r" - 2\left(\chi_t \circ g_t \circ \left(g'_t\right)^{-1} \circ \eta_t\right) x_t^\top,"
        r"\quad \chi_t = \left(R_t^\top\right)^{-1}\nu_{t-1},\ R_t = C_t D_t,"
        r"\ g_t = g(z_t),\ z_t = C_t x_t + C_{0,t}"
    ),
    "dC0": (
        r"\frac{1}{\varepsilon_C}\Delta C_{0,t} = "
        r"-2\left(\chi_t \circ g_t \circ \left(g'_t\right)^{-1} \circ \eta_t\right),"
        r"\quad g_t = g(z_t),\ z_t = C_t x_t + C_{0,t}"
    ),
}
#: The note :func:`show` adds under :data:`DEFAULT_TIMING_DISPLAY` (markdown; the paper's form follows).
TIMING_NOTE = " ".join(r"""
    Shown with the indices of the package's default timing (`timing="lpz"`): the update made after
    observing $x_{t+1}$ uses $\eta_t$ from $\xi_{t+1}$ (Eq. 9), $\nu_{t-1} = J_t^{-1}\eta_t$
    (Eq. nu), and $g$, $g'$ and $x$ at $z_t = C_t x_t + C_{0,t}$, the input that produced the command
    $u_t$. The paper prints the rule for the step before, with $\eta_{t-1}$ and $\nu_{t-2}$, but
    takes $g$, $g'$ and $x$ at $t-2$, one step older than the input $z_{t-1}$ that produced
    $u_{t-1}$. `docs/derivation.md` (section 4, Deviation 1) reads that $t-2$ as an index slip;
    `HomeokineticController(timing="paper")` runs the printed indices. The paper's form:
""".split())


@dataclass(frozen=True)
class Equation:
    """One registered equation: its label, its LaTeX and the function that computes it."""

    label: str
    latex: str
    func: Callable

    @property
    def name(self) -> str:
        """Dotted path of the implementing function, e.g. ``hkrl_edu.actor_critic.actor_update``."""
        return f"{self.func.__module__}.{self.func.__qualname__}"

    @property
    def summary(self) -> str:
        """The first docstring line, without the ``Eq. (label):`` prefix."""
        first = (inspect.getdoc(self.func) or "").splitlines()[0]
        return first.split(":", 1)[1].strip() if ":" in first else first

    @property
    def shown_latex(self) -> str:
        """The LaTeX :func:`show` displays: the code's default time indices where they differ from
        the paper's printed ones (:data:`DEFAULT_TIMING_DISPLAY`), else :attr:`latex`."""
        return DEFAULT_TIMING_DISPLAY.get(self.label, self.latex)

    def source(self) -> str:
        """The source code of the implementing function."""
        return inspect.getsource(self.func)

    def _repr_markdown_(self) -> str:
        out = f"**Eq. ({self.label})** `{self.name}`\n\n$$\n{self.shown_latex}\n$$\n\n"
        if self.label in DEFAULT_TIMING_DISPLAY:
            out += f"{TIMING_NOTE}\n\n$$\n{self.latex}\n$$\n\n"
        return out + f"```python\n{self.source()}```\n"

    def __str__(self) -> str:
        out = f"Eq. ({self.label})  {self.shown_latex}\n\n"
        if self.label in DEFAULT_TIMING_DISPLAY:
            out += f"{TIMING_NOTE}\n    {self.latex}\n\n"
        return out + self.source()


#: Ordered mapping label -> :class:`Equation`, in the paper's order (:data:`PAPER_ORDER`).  A plain
#: dict, filled by the ``@equation`` decorators as the equation modules are imported; importing
#: the package imports them all (``hkrl_edu/__init__.py``), so it is complete before any use.
EQUATIONS: dict[str, Equation] = {}


def _register(eq: Equation) -> None:
    """Add ``eq`` and keep :data:`EQUATIONS` in the paper's order."""
    EQUATIONS[eq.label] = eq
    rank = {lab: i for i, lab in enumerate(PAPER_ORDER)}
    items = sorted(EQUATIONS.items(), key=lambda kv: (rank.get(kv[0], len(rank)), kv[0]))
    EQUATIONS.clear()
    EQUATIONS.update(items)


_DOC_RE = re.compile(r"^Eq\. \((?P<label>[^)]+)\):")


def equation(label: str, latex: str) -> Callable[[Callable], Callable]:
    """Register the decorated function as the implementation of equation ``label``.

    Parameters
    ----------
    label : str
        The paper's equation number (``"3"``) or one of the unnumbered labels listed in the module
        docstring.
    latex : str
        The equation in LaTeX, in the paper's notation.

    Raises
    ------
    ValueError
        If the label is already registered by another function, or if the docstring's first line
        does not begin with ``Eq. (label):``.
    """
    if not isinstance(label, str) or not label:
        raise ValueError(f"label must be a non-empty string, got {label!r}")

    def register(func: Callable) -> Callable:
        doc = inspect.getdoc(func) or ""
        match = _DOC_RE.match(doc)
        if match is None or match.group("label") != label:
            raise ValueError(
                f"{func.__qualname__}: docstring must begin with 'Eq. ({label}):', got "
                f"{doc.splitlines()[0] if doc else 'no docstring'!r}"
            )
        old = EQUATIONS.get(label)
        if old is not None and (old.func.__module__, old.func.__qualname__) != (
            func.__module__, func.__qualname__
        ):
            raise ValueError(f"equation {label!r} is already registered by {old.name}")
        _register(Equation(label, latex, func))
        func.equation_label = label
        return func

    return register


def show(label: str) -> Equation:
    """Return the registered equation ``label``; in a notebook it renders as formula plus source.

    ``print(show("3"))`` gives the same as plain text.  For dC and dC0 the formula is shown with
    the time indices the code uses by default, followed by a note and the paper's printed form.
    """
    if label not in EQUATIONS:
        raise ValueError(f"label must be one of {list(EQUATIONS)}, got {label!r}")
    return EQUATIONS[label]


# ----------------------------------------------------------------------------------------------
# the map label -> tests, notebook sections (generated from the source checkout)


def source_root() -> Path | None:
    """The source checkout this package was imported from (with tests/ and notebooks/), or None.

    The package's parent directory, never the working directory: in an installed wheel it is
    site-packages, which has neither, and the map comes from :data:`MAP_FILE` alone.
    """
    root = Path(__file__).resolve().parent.parent
    if (root / "tests").is_dir() and (root / "notebooks").is_dir():
        return root
    return None


def find_tests(root: Path | None = None) -> dict[str, list[str]]:
    """Map label -> test functions marked ``@pytest.mark.equation("label")`` under ``root/tests``."""
    root = root or source_root()
    found: dict[str, list[str]] = {}
    if root is None:
        return found
    pat = re.compile(r"mark\.equation\(\s*((?:\"[^\"]+\"\s*,?\s*)+)\)\s*\n(?:\s*@.*\n)*\s*def (\w+)")
    # tests/ and its folders (unit/, experiments/, repo/, ...); file names are unique across them
    for path in sorted((root / "tests").rglob("test_*.py"), key=lambda p: p.name):
        text = path.read_text(encoding="utf-8")
        for m in pat.finditer(text):
            for lab in re.findall(r"\"([^\"]+)\"", m.group(1)):
                found.setdefault(lab, []).append(f"{path.name}::{m.group(2)}")
    return found


def find_sections(root: Path | None = None) -> dict[str, list[str]]:
    """Map label -> notebook headings containing ``Eq. (label)`` under ``root/notebooks``."""
    root = root or source_root()
    found: dict[str, list[str]] = {}
    if root is None:
        return found
    for path in sorted((root / "notebooks").glob("*.ipynb")):
        nb = json.loads(path.read_text(encoding="utf-8"))
        for cell in nb.get("cells", []):
            if cell.get("cell_type") != "markdown":
                continue
            text = "".join(cell.get("source", ""))
            for line in text.splitlines():
                if line.lstrip().startswith("#"):
                    for lab in re.findall(r"Eq\. \(([^)]+)\)", line):
                        found.setdefault(lab, []).append(f"{path.name}: {line.strip('# ').strip()}")
    return found


def build_map(root: Path | None = None) -> dict[str, dict[str, object]]:
    """The map label -> {"function", "tests", "sections"} from the registry and a source checkout.

    Parameters
    ----------
    root : Path, optional
        The checkout holding ``tests/`` and ``notebooks/``; default :func:`source_root`.

    Raises
    ------
    ValueError
        If there is no source checkout (e.g. inside an installed wheel).
    """
    root = Path(root) if root is not None else source_root()
    if root is None or not (root / "tests").is_dir() or not (root / "notebooks").is_dir():
        raise ValueError(
            f"root must be a source checkout with tests/ and notebooks/, got {root}; the map is "
            f"generated from the repository, an installed package reads {MAP_FILE.name}")
    tests, sections = find_tests(root), find_sections(root)
    return {lab: {"function": eq.name, "tests": tests.get(lab, []),
                  "sections": sections.get(lab, [])}
            for lab, eq in EQUATIONS.items()}


def _dump(mapping: dict) -> str:
    return json.dumps(mapping, indent=1, ensure_ascii=False) + "\n"


def write_map(root: Path | None = None, path: Path | None = None) -> Path:
    """Regenerate :data:`MAP_FILE` from the source checkout (``hkrl-edu equations --update-map``)."""
    path = Path(path) if path is not None else MAP_FILE
    path.write_text(_dump(build_map(root)), encoding="utf-8")
    return path


def equation_map() -> dict[str, dict[str, object]]:
    """The committed map label -> {"function", "tests", "sections"} (:data:`MAP_FILE`).

    Read from the package itself, so it is the same from any working directory and inside an
    installed wheel.  Empty if the file is missing.
    """
    try:
        return json.loads(MAP_FILE.read_text(encoding="utf-8"))
    except FileNotFoundError:
        return {}


def table(markdown: bool = False, width: int = 100) -> str:
    """The registry as a table: label, function, test(s), notebook section(s) (from :data:`MAP_FILE`);
    as plain text, one block per equation wrapped to ``width`` columns."""
    mapping = equation_map()
    rows = []
    for lab, eq in EQUATIONS.items():
        entry = mapping.get(lab, {})
        rows.append((lab, eq.name, ", ".join(entry.get("tests", [])) or "-",
                     "; ".join(entry.get("sections", [])) or "-", eq.latex))
    if markdown:
        out = ["| label | formula | function | test | notebook section |", "|---|---|---|---|---|"]
        for lab, name, tst, sec, latex in rows:
            out.append(f"| {lab} | ${latex}$ | `{name}` | {tst} | {sec} |")
        return "\n".join(out) + "\n"
    # plain text for a terminal: one block per equation, wrapped to ``width`` columns
    import textwrap

    out = []
    for lab, name, tst, sec, _ in rows:
        out.append(f"{lab:6} {name}")
        by_file: dict = {}
        for t in tst.split(", "):
            f, _, fn = t.partition("::")
            by_file.setdefault(f, []).append(fn)
        tests = "; ".join(f"{f}:: {', '.join(fns)}" if any(fns) else f
                          for f, fns in by_file.items())
        for key, text in (("test", tests), ("notebook", sec)):
            out += textwrap.wrap(text, width, initial_indent=f"{'':7}{key + ':':10}",
                                 subsequent_indent=" " * 17, break_on_hyphens=False,
                                 break_long_words=False)
    return "\n".join(out)
