"""The generated docs are current, and the notation table names real code.

* ``docs/equations.md`` is exactly the output of ``hkrl-edu equations --markdown`` (the registry with
  its tests and notebook sections, read from ``hkrl_edu/equation_map.json``, which
  ``tests/unit/test_equations.py`` keeps in step with tests/ and notebooks/), so it fails as soon as an
  equation, a marked test or a notebook heading changes without regenerating both;
* ``docs/notation.md`` has a row for every symbol of the paper the code uses, with five columns, and
  every code name it gives in backticks exists.
"""

from __future__ import annotations

import contextlib
import importlib
import io
import re
from pathlib import Path

import pytest
from conftest import ROOT

REGENERATE = "hkrl-edu equations --update-map && hkrl-edu equations --markdown > docs/equations.md"


def _cli_output(argv, cwd: Path) -> str:
    from hkrl_edu.cli import main

    buf = io.StringIO()
    with contextlib.chdir(cwd), contextlib.redirect_stdout(buf):
        assert main(argv) == 0
    return buf.getvalue()


def test_equations_md_is_the_registry_table():
    path = ROOT / "docs" / "equations.md"
    assert path.exists(), f"docs/equations.md is missing; generate it from the repository root with: {REGENERATE}"
    expected = _cli_output(["equations", "--markdown"], ROOT)
    current = path.read_text(encoding="utf-8")
    if current != expected:
        old, new = current.splitlines(), expected.splitlines()
        diff = next((f"line {i + 1}:\n  file:      {a}\n  generated: {b}"
                     for i, (a, b) in enumerate(zip(old, new)) if a != b),
                    f"{len(old)} lines in the file, {len(new)} generated")
        pytest.fail(f"docs/equations.md is stale (the registry, a marked test or a notebook heading "
                    f"changed). Regenerate it from the repository root with:\n    {REGENERATE}\n"
                    f"first difference, {diff}")


def test_equations_md_lists_every_label_with_its_section():
    from hkrl_edu.equations import EQUATIONS

    text = (ROOT / "docs" / "equations.md").read_text(encoding="utf-8")
    rows = {line.split("|")[1].strip(): line for line in text.splitlines()[2:] if line.startswith("| ")}
    for label, eq in EQUATIONS.items():
        assert label in rows, f"Eq. ({label}) missing from docs/equations.md"
        assert f"`{eq.name}`" in rows[label] and f"Eq. ({label})" in rows[label], rows[label]


# ----------------------------------------------------------------------------------------------
# docs/notation.md

#: Symbols the notation table must define (the first column of some row, in plain-text spelling).
SYMBOLS = [
    "x", "u", "u_max", "s", "A(x; w^A)", "w^A", "V(x; w^V)", "w^V", "b_i(x)", "N(x)", "mu_i", "rho_i",
    "delta", "r", "tau", "eta^A", "eta^C", "sigma", "sigma_0", "V_0, V_1", "n", "tau_n", "N_t",
    "Delta t, dt", "K(x_t), y_t", "C", "C_0", "z_t", "g, g'", "G'", "M(u)", "x_hat", "D", "D_0", "xi",
    "eta", "lambda_D", "J", "R", "lambda_R", "nu", "chi", "E", "Delta C, Delta C_0",
    "Delta D, Delta D_0", "eps_C", "eps_D, eps_D0", "theta", "omega", "phi", "t_up",
]


def _notation_rows():
    text = (ROOT / "docs" / "notation.md").read_text(encoding="utf-8")
    rows = []
    for line in text.splitlines():
        if not line.startswith("| ") or line.startswith("| symbol") or set(line) <= set("|- "):
            continue
        cells = [c.strip() for c in re.split(r"(?<!\\)\|", line)[1:-1]]
        rows.append(cells)
    return rows


def test_notation_table_defines_every_symbol_with_shapes_and_code():
    rows = _notation_rows()
    assert rows, "docs/notation.md has no table rows"
    for cells in rows:
        assert len(cells) == 5 and all(cells), f"rows need symbol | meaning | pendulum | hexapod | code: {cells}"
    defined = set()
    for cells in rows:
        defined.add(cells[0])
        defined.update(part.strip() for part in cells[0].split(","))
    missing = [s for s in SYMBOLS if s not in defined]
    assert not missing, f"docs/notation.md does not define {missing}"


def _instances():
    """One instance of each class the notation table names attributes of."""
    from hkrl_edu.actor_critic import ActorCritic
    from hkrl_edu.experiments import HexapodConfig, PendulumConfig
    from hkrl_edu.hk_controller import HomeokineticController
    from hkrl_edu.ngnet import Grid
    from hkrl_edu.pendulum import PendulumParams

    grid = Grid.pendulum()
    return {"ActorCritic": ActorCritic(grid), "Grid": grid, "PendulumParams": PendulumParams(),
            "PendulumConfig": PendulumConfig(), "HexapodConfig": HexapodConfig(),
            "HomeokineticController": HomeokineticController(2, 1)}


def test_notation_code_names_exist():
    """Every backticked ``hkrl_edu.module.name`` resolves; every ``Class.attribute`` exists."""
    names = set()
    for cells in _notation_rows():
        names.update(re.findall(r"`([A-Za-z_][\w.]*)`", cells[4]))
    instances = _instances()
    env = None
    problems = []
    try:
        for name in sorted(names):
            parts = name.split(".")
            if parts[0] == "hkrl_edu":
                obj, k = None, len(parts)
                while k > 1:  # the longest importable module prefix, then attributes
                    try:
                        obj = importlib.import_module(".".join(parts[:k]))
                        break
                    except ModuleNotFoundError:
                        k -= 1
                for attr in parts[k:]:
                    obj = getattr(obj, attr, None)
                if obj is None:
                    problems.append(name)
            elif len(parts) == 2 and parts[0] in instances:
                if not hasattr(instances[parts[0]], parts[1]):
                    problems.append(name)
            elif len(parts) == 2 and parts[0] == "HexapodEnv":
                if env is None:
                    from hkrl_edu.hexapod import HexapodEnv

                    env = HexapodEnv()
                if not hasattr(env, parts[1]):
                    problems.append(name)
    finally:
        if env is not None:
            env.close()
    assert not problems, f"docs/notation.md names code that does not exist: {problems}"
