"""Points, seeds and time limits: the numbers an instructor may change, in one place.

Points
    An equation's check is worth :data:`POINTS` ``[label]`` (default 3), split equally over its case
    families (one sample, batch, edge cases: 1 point each by default); its hidden tests, when the
    reference notebooks have them, are worth :data:`HIDDEN_POINTS` ``[label]`` (default 1).  The
    reference notebooks' nbgrader metadata carries the same numbers (``tests/test_grading_nbgrader.py``
    keeps them in step), so nbgrader and ``hkrl-edu assignment grade`` give the same points.
    Override them for one run with ``--points`` or the environment variable ``HKRL_EDU_POINTS``
    (``"dC=6,dC.hidden=2"`` or a JSON file).

Seeds
    A student's ``check`` draws its cases with seed 0; grading (``hkrl-edu assignment grade``, and
    ``nbgrader autograde``, which sets ``NBGRADER_EXECUTION=autograde``) with :data:`GRADE_SEED`, or
    with the environment variable ``HKRL_EDU_GRADE_SEED``: set it to a private number so that no
    student can compute the graded cases in advance.
"""

from __future__ import annotations

import json
import os
from pathlib import Path

from hkrl_edu.equations import PAPER_ORDER

#: Points of each equation's check, split equally over its case families.
POINTS: dict[str, float] = {label: 3.0 for label in PAPER_ORDER}
#: Points of each equation's hidden tests (they run when the reference notebooks are given).
HIDDEN_POINTS: dict[str, float] = {label: 1.0 for label in PAPER_ORDER}

#: Seed of the graded cases (a student's own ``check`` uses seed 0).
GRADE_SEED = 2011

#: Seconds one check may spend on one family of cases (a student's ``check``; the grader's
#: ``--timeout`` defaults to 120).
CHECK_TIMEOUT = 20.0

POINTS_ENV = "HKRL_EDU_POINTS"
SEED_ENV = "HKRL_EDU_GRADE_SEED"
SOURCE_ENV = "HKRL_EDU_SOURCE"


def grading_seed() -> int:
    """:data:`GRADE_SEED`, or ``HKRL_EDU_GRADE_SEED`` if set."""
    text = os.environ.get(SEED_ENV, "").strip()
    if not text:
        return GRADE_SEED
    try:
        return int(text)
    except ValueError:
        raise ValueError(f"{SEED_ENV} must be a whole number, got {text!r}") from None


def autograding() -> bool:
    """True inside ``nbgrader autograde`` (it sets ``NBGRADER_EXECUTION=autograde``)."""
    return os.environ.get("NBGRADER_EXECUTION", "") == "autograde"


def parse_points(points) -> tuple[dict[str, float], dict[str, float]]:
    """``(check points, hidden-test points)`` from a dict, a ``"dC=6,dC.hidden=2"`` string or the
    path of a JSON file ``{"dC": 6, "dC.hidden": 2}``.

    Raises
    ------
    ValueError
        On an unknown label, a weight that is not a number >= 0, or an unreadable file.
    """
    if isinstance(points, dict):
        items = list(points.items())
    else:
        text = str(points).strip()
        if text.endswith(".json") or Path(text).is_file():
            try:
                data = json.loads(Path(text).read_text(encoding="utf-8"))
            except (OSError, ValueError) as exc:
                raise ValueError(f"points must be a readable JSON file of label -> weight, got "
                                 f"{text!r}: {exc}") from exc
            if not isinstance(data, dict):
                raise ValueError(f"points file {text!r} must hold a JSON object label -> weight")
            items = list(data.items())
        else:
            items = []
            for part in filter(None, (p.strip() for p in text.split(","))):
                if "=" not in part:
                    raise ValueError(f"points must look like 'dC=6,dC.hidden=2', got {text!r}")
                k, v = part.split("=", 1)
                items.append((k.strip(), v.strip()))
    check, hidden = {}, {}
    for key, value in items:
        label, _, kind = str(key).partition(".")
        if label not in PAPER_ORDER or kind not in ("", "hidden"):
            raise ValueError(f"points: a key must be a label of {list(PAPER_ORDER)}, optionally "
                             f"with '.hidden', got {key!r}")
        try:
            w = float(value)
        except (TypeError, ValueError):
            w = float("nan")
        if not w >= 0 or w == float("inf"):
            raise ValueError(f"points: the weight of {key!r} must be a number >= 0, got {value!r}")
        (hidden if kind else check)[label] = w
    return check, hidden


def points_in_force(override=None) -> tuple[dict[str, float], dict[str, float]]:
    """:data:`POINTS` and :data:`HIDDEN_POINTS` with ``HKRL_EDU_POINTS`` and then ``override``
    (anything :func:`parse_points` reads) laid over them."""
    check, hidden = dict(POINTS), dict(HIDDEN_POINTS)
    for layer in (os.environ.get(POINTS_ENV) or None, override):
        if layer is not None:
            c, h = parse_points(layer)
            check.update(c)
            hidden.update(h)
    return check, hidden
