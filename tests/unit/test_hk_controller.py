"""hkrl_edu.hk_controller: the on-line homeokinetic controller's trial boundary and its
divergence report (the controller's learning step is tested in test_homeokinesis.py and
test_safeguards.py beside it)."""

from __future__ import annotations

import numpy as np
import pytest

from hkrl_edu.hk_controller import HomeokineticController
from hkrl_edu.hk_params import DivergenceError, HomeokineticParams


def _warmed(timing: str, seed: int = 3) -> tuple[HomeokineticController, np.ndarray]:
    """A controller of 3 rows after 6 learning steps on random sensor values, and those values."""
    rng = np.random.default_rng(seed)
    c = HomeokineticController(3, 2, (3,), HomeokineticParams(timing=timing, eps_C=0.1, model_input="y"))
    xs = np.tanh(rng.standard_normal((9, 3, 3)))
    u = None
    for x in xs[:6]:
        u = np.tanh(c.step(x, u_prev=u))
    return c, xs


@pytest.mark.parametrize("timing", ["lpz", "paper"])
def test_begin_trial_is_reset_history_then_a_step_that_learns_nothing(timing):
    """begin_trial(x, rows) leaves the rows given as reset_history + step(x, learn=False) would,
    history one and two steps old included, and the next two learning steps then agree to the
    last bit; the other rows keep their state bit for bit."""
    a, xs = _warmed(timing)
    b, _ = _warmed(timing)
    before = a.get_state()
    rows = np.array([True, False, True])
    Ka = a.begin_trial(xs[6], rows)
    b.reset_history(rows)
    Kb = b.step(xs[6], learn=~rows)  # the other rows: in a, they do not step at all
    after_a, after_b = a.get_state(), b.get_state()
    for k in after_a:
        np.testing.assert_array_equal(after_a[k][rows], after_b[k][rows], err_msg=k)
        np.testing.assert_array_equal(after_a[k][~rows], before[k][~rows], err_msg=k)
    np.testing.assert_array_equal(Ka[rows], Kb[rows])
    assert not Ka[~rows].any()
    # the new trials go on identically: the same learning from the same history
    a.set_state({k: np.where(rows.reshape((3,) + (1,) * (v.ndim - 1)), v, after_b[k])
                 for k, v in after_a.items()})
    for x in xs[7:]:
        np.testing.assert_array_equal(a.step(x), b.step(x))
    np.testing.assert_array_equal(a.C, b.C)


def test_a_singular_loop_is_reported_in_its_own_rows():
    """Exact mode: when R R^T is singular in one row only, the error names that row, not the
    well-conditioned ones (the rows with cond(C D) of 1e15 or more, or not finite)."""
    C = np.array([np.eye(2), np.zeros((2, 2)), 0.5 * np.eye(2)])  # row 1: R = C D = 0
    c = HomeokineticController(2, 2, (3,), HomeokineticParams(mode="exact", model_input="y"), C_init=C)
    x = np.array([[0.1, -0.2], [0.3, 0.1], [-0.2, 0.2]])
    c.step(x)
    with pytest.raises(DivergenceError, match=r"singular.* in rows \[1\];"):
        c.step(0.5 * x)
