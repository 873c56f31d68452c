"""The project stands alone: its code, tests and documents point at no file outside the
repository (the team's notes) and at no issue number."""

from __future__ import annotations

import re

from conftest import ROOT

#: The team's notes, which a user of the repository does not have, and issue numbers.
_NOTES = "|".join(n + r"\.md" for n in ("DESIGN", "REFERENCE", "PENDULUM", "HEXAPOD", "PAPER"))
OUTSIDE = re.compile(rf"\b(?:{_NOTES})\b|\bshar" r"ed/|\b[Ii]ssues? #?[0-9]+")

#: Owned by other pieces of work, which keep their own rule: the grading package and its tests.
NOT_CHECKED = ("hkrl_edu/grading/", "tests/test_grading_", "tests/_grading_support.py")


def _texts():
    files = [*ROOT.glob("hkrl_edu/**/*.py"), *ROOT.glob("tests/**/*.py"),
             *(ROOT / p for p in ("docs/derivation.md", "docs/design.md", "docs/architecture.md",
                                  "results/README.md"))]
    for path in sorted(files):
        rel = path.relative_to(ROOT).as_posix()
        if "__pycache__" not in rel and not rel.startswith(NOT_CHECKED):
            yield rel, path.read_text(encoding="utf-8")
    # docs/results.md without its analysis plans (the plans are frozen as committed)
    text = (ROOT / "docs" / "results.md").read_text(encoding="utf-8")
    kept = [part for part in re.split(r"(?m)^(?=## )", text) if "analysis plan" not in
            part.split("\n", 1)[0]]
    yield "docs/results.md", "".join(kept)


def test_the_pattern_finds_outside_references():
    for bad in ("see DE" "SIGN.md", "(REFER" "ENCE.md 8.1)", "sha" "red/notes", "is" "sue 14"):
        assert OUTSIDE.search(bad), bad
    for good in ("docs/design.md", "DESIGNS", "tissue 3", "the issue"):
        assert not OUTSIDE.search(good), good


def test_no_reference_outside_the_repository():
    found = [f"{rel}:{text[:m.start()].count(chr(10)) + 1}: {m.group(0)}"
             for rel, text in _texts() for m in OUTSIDE.finditer(text)]
    assert not found, "references outside the repository:\n" + "\n".join(found)
