"""What the test modules share: ``ROOT``, the repository's root, for the files they read (docs,
notebooks, benchmarks, results).  ``from conftest import ROOT`` (pytest puts tests/ on sys.path,
as for ``_grading_support``)."""

from __future__ import annotations

from pathlib import Path

#: The repository's root: tests/..
ROOT = Path(__file__).resolve().parent.parent
