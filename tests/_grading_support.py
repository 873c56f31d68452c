"""Shared material of the grading tests: independent student-style solutions of every exercise,
and small reference notebooks that follow the exercise convention."""

from __future__ import annotations

import inspect
import textwrap
from pathlib import Path

import nbformat
from conftest import ROOT

from hkrl_edu.equations import EQUATIONS

NOTEBOOKS = ROOT / "notebooks"

# Independent, student-style solutions of every exercise (plain numpy, written from the
# docstrings): check() accepts any correct implementation, not only the reference's arithmetic.
STUDENT_SOLUTIONS = '''
import numpy as np


def command(A, n, sigma, u_max=1.0):
    return u_max * 2 / np.pi * np.arctan(np.pi / 2 * (A + sigma * n))


def ngnet_basis(x, mu, rho):
    d = (np.asarray(x)[..., None, :] - mu) / np.asarray(rho)[..., None, :]
    e = -0.5 * np.einsum("...kd,...kd->...k", d, d)
    a = np.exp(e - np.max(e, axis=-1, keepdims=True))
    return a / np.sum(a, axis=-1, keepdims=True)


def ngnet(w, b):
    return np.sum(w * b, axis=-1)


def actor_update(delta, n, dA_dw, eta_A, dt):
    return eta_A * dt * np.expand_dims(delta * n, -1) * dA_dw


def td_error(r, V, V_dot, tau):
    return r - V / tau + V_dot


def s(x):
    return 2 / np.pi * np.arctan(np.pi * np.asarray(x) / 2)


def probe_strength(V, sigma0, V0, V1):
    return sigma0 * np.minimum(1, np.maximum(0, (V1 - V) / (V1 - V0)))


def coloured_noise_step(n, N, dt, tau_n=0.1):
    a = np.exp(-dt / tau_n)
    return a * n + np.sqrt(1 - a ** 2) * N


def motor_command(A, K, sigma):
    return 2 / np.pi * np.arctan(np.pi / 2 * (A + sigma * K))


def probe(x, C, C0):
    return np.tanh(np.einsum("...ij,...j->...i", C, x) + C0)


def model_prediction(u, D, D0):
    return np.einsum("...ij,...j->...i", D, u) + D0


def model_update(xi, u, eps_D=0.1, eps_D0=None):
    if eps_D0 is None:
        eps_D0 = 0.2 * eps_D
    return -eps_D * np.einsum("...i,...j->...ij", xi, u), -eps_D0 * xi


def motor_error_residual(u, eta, xi, D, D0):
    M = lambda v: np.einsum("...ij,...j->...i", D, v) + D0
    return M(u + eta) - M(u) - xi


def motor_error(xi, D, lambda_D=1e-6):
    Dt = np.swapaxes(D, -1, -2)
    A = Dt @ D + lambda_D * np.eye(D.shape[-1])
    return (np.linalg.inv(A) @ Dt @ xi[..., None])[..., 0]


def loop_jacobian(gp, C, D):
    return gp[..., :, None] * (C @ D)


def shift(eta, J):
    return (np.linalg.inv(J) @ eta[..., None])[..., 0]


def error_from_eta(eta, J):
    JJt = J @ np.swapaxes(J, -1, -2)
    return np.einsum("...i,...ij,...j->...", eta, np.linalg.inv(JJt), eta)


def error_from_shift(nu):
    return np.einsum("...i,...i->...", nu, nu)


def controller_update(chi, nu, eta, g, gp, x, D, eps_C=0.1):
    Dnu = np.einsum("...ij,...j->...i", D, nu)
    w = chi * g / gp * eta
    outer = lambda a, b: np.einsum("...i,...j->...ij", a, b)
    return eps_C * (outer(chi, Dnu) - 2 * outer(w, x))


def bias_update(chi, eta, g, gp, eps_C=0.1):
    return -2 * eps_C * chi * g / gp * eta


def td_error_euler(r, V, V_prev, dt, tau):
    return r + ((1 - dt / tau) * V - V_prev) / dt


def critic_update(delta, dV_dw_prev, eta_C, dt):
    delta = np.asarray(delta)
    d = delta.reshape(delta.shape + (1,) * (np.ndim(dV_dw_prev) - delta.ndim))
    return eta_C * dt * d * dV_dw_prev
'''


def students() -> dict:
    ns: dict = {}
    exec(STUDENT_SOLUTIONS, ns)
    return ns


def define(name: str, body: str):
    """A function from source text (for the in-process target of the hint tests)."""
    import numpy as np

    ns: dict = {"np": np}
    exec(textwrap.dedent(body), ns)
    return ns[name]


def exercise(label: str, body: str) -> str:
    """An exercise cell for ``label`` whose solution region holds ``body``."""
    func = EQUATIONS[label].func
    sig = str(inspect.signature(func)).replace(": 'float'", "")
    body = textwrap.indent(textwrap.dedent(body).strip("\n"), "    ")
    return (f"# Exercise: Eq. ({label})\ndef {func.__name__}{sig}:\n"
            f'    """{EQUATIONS[label].summary}"""\n'
            f"    ### BEGIN SOLUTION\n{body}\n    ### END SOLUTION")


def notebook(path: Path, cells: list[str]) -> Path:
    """A notebook of code cells (a string) and markdown cells (a string starting with '## ')."""
    nb = nbformat.v4.new_notebook()
    nb.cells = [nbformat.v4.new_markdown_cell(c) if c.startswith("## ") else
                nbformat.v4.new_code_cell(c) for c in cells]
    nb.metadata["kernelspec"] = {"name": "python3", "display_name": "Python 3",
                                 "language": "python"}
    path.parent.mkdir(parents=True, exist_ok=True)
    nbformat.write(nb, path)
    return path


def submission(path: Path, exercises: dict[str, str]) -> Path:
    """A student notebook: the exercise cells (label -> cell source, or solution body), each
    followed by its check cell."""
    cells = ["import numpy as np\nfrom hkrl_edu.grading import check"]
    for label, src in exercises.items():
        cells.append(src if src.lstrip().startswith("# Exercise") or src.startswith("#")
                     else exercise(label, src))
        cells.append(f'check("{label}", {EQUATIONS[label].func.__name__})')
    return notebook(path, cells)
