"""What the test modules share: ``ROOT``, the repository's root, for the files they read (docs,
notebooks, benchmarks, results), and :func:`analysis_module`.  ``from conftest import ROOT``
(pytest puts tests/ on sys.path, as for ``_grading_support``)."""

from __future__ import annotations

import importlib
import sys
from pathlib import Path

#: The repository's root: tests/..
ROOT = Path(__file__).resolve().parent.parent


def analysis_module(name: str):
    """The script ``analysis/<name>.py`` as a module, imported as its scripts import it (their
    folder on sys.path, for their shared helpers)."""
    if str(ROOT / "analysis") not in sys.path:
        sys.path.insert(0, str(ROOT / "analysis"))
    return importlib.import_module(name)
