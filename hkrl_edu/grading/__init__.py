r"""Course assignments: check a student's equation, make student notebooks, grade a class.

The package, one module per concern:

``check``
    :func:`check` (``check("3", actor_update)`` in a notebook) and :func:`check_cases` (the
    reference notebooks' hidden tests): the student's function runs in a sandbox process where
    ``hkrl_edu`` cannot be imported, its outputs come back as arrays and are compared with the
    registered reference here.  Points are split over case families (one sample, batch, edge
    cases); a check that earns nothing raises :class:`CheckFailed`.
``cases``, ``cases_rl``, ``cases_hk``
    The seeded inputs of every equation, by family, and the tolerance of each
    (:data:`~hkrl_edu.grading.cases.TOLERANCES`); :func:`hidden_rng`, the generator of the hidden
    tests (the course secret's while grading, a public practice seed elsewhere).
``similarity``
    Flags for the teacher: a function equal to the reference up to names and layout.
``mistakes``, ``compare``
    Known mistakes and their hints; the comparison and its messages.
``notebooks``
    :func:`make_assignment` (student notebooks) and the nbgrader metadata of the reference
    notebooks (:func:`~hkrl_edu.grading.notebooks.nbgrader_metadata`).
``grade``, ``gradebook``
    :func:`grade` (one submission, with the hidden tests of ``source``) and a class at once (a
    gradebook CSV and a messages file); the CLI handlers.
``policy``
    :data:`POINTS`, :data:`HIDDEN_POINTS`, the grading seed and the course secret.
``_runner``, ``_sandbox``
    The sandbox: the student's process and the grader's side of its pipes.

``docs/teaching.md`` is the instructor's guide.
"""

from hkrl_edu.grading.cases import TOLERANCES, Case, hidden_rng
from hkrl_edu.grading.check import (
    CheckFailed,
    CheckResult,
    FamilyResult,
    check,
    check_cases,
    show,
)
from hkrl_edu.grading.grade import GradeReport, grade
from hkrl_edu.grading.gradebook import cli_grade, cli_make, write_gradebook, write_messages
from hkrl_edu.grading.notebooks import exercise_cells, make_assignment, student_source
from hkrl_edu.grading.policy import GRADE_SEED, HIDDEN_POINTS, POINTS, parse_points

__all__ = [
    "GRADE_SEED",
    "HIDDEN_POINTS",
    "POINTS",
    "TOLERANCES",
    "Case",
    "CheckFailed",
    "CheckResult",
    "FamilyResult",
    "GradeReport",
    "check",
    "check_cases",
    "cli_grade",
    "cli_make",
    "exercise_cells",
    "grade",
    "hidden_rng",
    "make_assignment",
    "parse_points",
    "show",
    "student_source",
    "write_gradebook",
    "write_messages",
]
