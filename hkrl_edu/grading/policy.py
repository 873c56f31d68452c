"""Points, seeds and time limits: the numbers an instructor may change, in one place.

Points
    An equation's check is worth :data:`POINTS` ``[label]`` (default 3), split equally over its case
    families (one sample, batch, edge cases: 1 point each by default); its hidden tests, when the
    reference notebooks have them, are worth :data:`HIDDEN_POINTS` ``[label]`` (default 1).  The
    reference notebooks' nbgrader metadata carries the same numbers (``tests/test_grading_nbgrader.py``
    keeps them in step), so nbgrader and ``hkrl-edu assignment grade`` give the same points.
    Override them for one run with ``--points`` or the environment variable ``HKRL_EDU_POINTS``
    (``"dC=6,dC.hidden=2"`` or a JSON file).

Seeds and the course secret
    A student's ``check`` draws its cases with seed 0 (the visible practice cases), and the
    reference notebooks' hidden tests with :data:`PRACTICE_SEED` (visible practice too: the
    package is public).  ``hkrl-edu assignment grade --secret-file FILE`` (or ``--secret TEXT``,
    ``grade(..., secret=...)``) draws every graded input, the random cases, the edge cases and the
    hidden tests, from the course secret instead (:func:`read_secret`, :func:`secret_seed`), in the
    grader's process: the student's process gets the inputs, never the secret, a seed or an
    expected value.  The secret is never read from an environment variable (the student's code in
    a notebook kernel could read it) and never written into a report.  Without a secret, grading
    uses :data:`GRADE_SEED` (or ``--seed``), which any student can reproduce.
"""

from __future__ import annotations

import hashlib
import json
import os
from pathlib import Path

from hkrl_edu.equations import PAPER_ORDER

#: Points of each equation's check, split equally over its case families.
POINTS: dict[str, float] = {label: 3.0 for label in PAPER_ORDER}
#: Points of each equation's hidden tests (they run when the reference notebooks are given).
HIDDEN_POINTS: dict[str, float] = {label: 1.0 for label in PAPER_ORDER}

#: Seed of the graded cases without a course secret (a student's own ``check`` uses seed 0).
GRADE_SEED = 2011
#: Seed of the hidden tests outside grading (the reference notebooks run as practice).
PRACTICE_SEED = 1600
#: A course secret has at least this many characters.
SECRET_MIN_CHARS = 16

#: Seconds one check may spend on one family of cases (a student's ``check``; the grader's
#: ``--timeout`` defaults to 120).
CHECK_TIMEOUT = 20.0

POINTS_ENV = "HKRL_EDU_POINTS"
SOURCE_ENV = "HKRL_EDU_SOURCE"


def grading_seed() -> int:
    """:data:`GRADE_SEED` (no environment variable: a seed there is visible to student code)."""
    return GRADE_SEED


def read_secret(secret=None, secret_file=None) -> bytes | None:
    """The course secret from ``secret`` (text or bytes) or ``secret_file`` (a file holding it;
    surrounding whitespace is ignored), or ``None`` when neither is given.

    Raises
    ------
    ValueError
        If both are given, the file cannot be read, or the secret is shorter than
        :data:`SECRET_MIN_CHARS` characters.
    """
    if secret is not None and secret_file is not None:
        raise ValueError("give the course secret once: secret or secret_file, not both")
    if secret_file is not None:
        try:
            data = Path(secret_file).read_bytes()
        except OSError as exc:
            raise ValueError(f"secret_file must be a readable file, got {str(secret_file)!r} "
                             f"({exc.strerror})") from None
        where = f"the secret file {str(secret_file)!r}"
    elif secret is not None:
        data = secret if isinstance(secret, bytes) else str(secret).encode("utf-8")
        where = "the secret"
    else:
        return None
    data = data.strip()
    if len(data) < SECRET_MIN_CHARS:
        raise ValueError(f"{where} must hold at least {SECRET_MIN_CHARS} characters (e.g. "
                         "python -c 'import secrets; print(secrets.token_hex(16))'), got "
                         f"{len(data)}")
    return data


def secret_seed(secret: bytes, purpose: str = "cases") -> int:
    """A 64-bit seed derived from the secret (SHA-256), one per ``purpose``."""
    digest = hashlib.sha256(b"hkrl-edu grading seed\0" + purpose.encode() + b"\0" + secret)
    return int.from_bytes(digest.digest()[:8], "little")


def secret_fingerprint(secret: bytes | None) -> str | None:
    """A short fingerprint of the secret for reports (which secret graded this), not the secret."""
    if secret is None:
        return None
    return hashlib.sha256(b"hkrl-edu fingerprint\0" + secret).hexdigest()[:12]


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
