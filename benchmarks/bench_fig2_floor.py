"""How low can a numpy learner step go?  Fig. 2's ratio for three implementations of the rl step.

    python benchmarks/bench_fig2_floor.py [--steps 2000] [--repeats 3]

The goal for Fig. 2 is a loop at most 2.0x the integration-only loop over the same steps
(``bench_learners.py --fig2-ratio``).  This script asks whether any numpy code can meet it, by
running the same Fig. 2 loop (B = 50 pendulums, ``PendulumSwingUpBatch``) with five learners:

``package``
    :class:`hkrl_edu.agents.Learner` (rl), as Fig. 2 runs it.
``lean``
    The same arithmetic written as one flat function: no equation functions, no validation beyond
    one finiteness check, no masks, no trial boundaries.  Over the steps before the first trial
    ends it gives the package's commands and weights bit for bit (checked, and printed); after
    that it goes on without resets, which costs the same.  This is the floor of any code that
    keeps the package's numbers (and so the hexapod's, which share every line of it).
``ideal``
    Bits free: fused and unsafe.  The 1-D factors without the max shift, a rounding wrap, the
    critic and actor weights stacked into one array (one matrix product for V and A, one update),
    pre-drawn noise, no checks at all.  This is a floor for numpy code at all; it is not a
    candidate for the package (an underflow gives 0/0, a bad input goes unnoticed).

``ideal+hk`` is ``ideal`` with the package's homeokinetic controller as its probe instead of the
noise: the hk learner's step contains the whole actor-critic step plus the controller's, so its
floor lies above rl's.  ``ideal+ideal hk`` replaces that controller too, by the pendulum's robust
homeokinetic step (one motor, two sensors: every matrix product written out as sums of columns,
the clips and the regularised g' of the robust mode kept, no checks, no trial boundaries): the
floor of the hk learner in numpy.

Each learner's loop and the integration-only loop (a fresh env replaying its commands) run side by
side, best of ``--repeats``, in the CPU time of this process.  Numbers are written to
docs/benchmarks.md by hand, with the load.
"""

from __future__ import annotations

import argparse
import copy
import os
import time

import numpy as np
from bench_learners import _pendulum_start, replay_pendulum

from hkrl_edu.experiments import PendulumConfig
from hkrl_edu.hk_params import (
    ROBUST_C0_CLIP,
    ROBUST_C_CLIP,
    ROBUST_D0_CLIP,
    ROBUST_D_CLIP,
    ROBUST_ETA_CLIP,
    ROBUST_NU_CLIP,
    ROBUST_Z_CLIP,
)
from hkrl_edu.noise import TAU_N, coloured_noise_step

TWO_PI = 2.0 * np.pi
B = 50


class Lean:
    """The package's rl step (Learner.step with every row learning), the same operations inlined."""

    def __init__(self, learner):
        ac = learner.ac
        self.p = p = ac.params
        self.c, self.w = ac.grid._stacked  # centres (2, 15), widths (2, 1)
        self.w_V, self.w_A = ac.w_V.copy(), ac.w_A.copy()
        self.b_prev, self.V_prev, self.n_prev = ac.b_prev.copy(), ac.V_prev.copy(), ac.p_prev.copy()
        self.valid = bool(ac.valid.all())
        self.n = learner.noise.value.copy()
        self.streams = copy.deepcopy(learner.streams)
        self.tau_n = learner.noise.tau_n
        self.gain = 1.0 - p.dt / p.tau
        self.cC, self.cA = p.eta_C * p.dt, p.eta_A * p.dt
        self.dw = np.empty_like(self.w_V)

    def step(self, obs, r):
        p = self.p
        if not (np.isfinite(obs).all() and np.isfinite(r).all()):
            raise ValueError("obs and r must be finite")
        # Eq. (2): 1-D factors with the shifted exponents, wrapped angle differences
        diff = obs[..., None] - self.c
        m = np.fmod(diff[:, 0, :] + np.pi, TWO_PI)
        diff[:, 0, :] = np.where(m < 0.0, m + TWO_PI, m) - np.pi
        q = diff / self.w
        sq = q * q
        a = np.exp(np.minimum.reduce(np.ascontiguousarray(np.moveaxis(sq, -1, 0)), axis=0)[..., None]
                   - sq)
        f = a / a.sum(axis=-1, keepdims=True)
        b = np.einsum("...i,...j->...ij", f[:, 0], f[:, 1]).reshape(len(obs), -1)
        V = np.einsum("...k,...k->...", self.w_V, b)
        if self.valid:
            # Eq. (11), (12), (3)
            delta = r + (self.gain * V - self.V_prev) / p.dt
            self.w_V += np.multiply(self.cC * delta[:, None], self.b_prev, out=self.dw)
            self.w_A += np.multiply(self.cA * (delta * self.n_prev)[:, None], self.b_prev, out=self.dw)
        self.n = coloured_noise_step(self.n, self.streams.draw()[:, 0], p.dt, self.tau_n)
        A = np.einsum("...k,...k->...", self.w_A, b)
        sigma = p.sigma0 * np.minimum(np.maximum((p.V1 - V) / (p.V1 - p.V0), 0.0), 1.0)
        u = p.u_max * ((2.0 / np.pi) * np.arctan(0.5 * np.pi * (A + sigma * self.n)))
        self.b_prev, self.V_prev, self.n_prev, self.valid = b, V, self.n, True
        return u


class Ideal:
    """A fused, unchecked rl step with free bits (see the module's docstring); ``hk``: the
    package's homeokinetic controller as the probe instead of the coloured noise."""

    def __init__(self, learner, hk=None, steps=2000):
        p = self.p = learner.ac.params
        c, w = learner.ac.grid._stacked
        self.c, self.iw = c, 1.0 / w
        K = learner.ac.grid.size
        self.W = np.zeros((B, 2, K))  # critic and actor weights, stacked
        self.b_prev, self.V_prev, self.n_prev = np.zeros((B, K)), np.zeros(B), np.zeros(B)
        self.first = True
        self.hk, self.sensors = hk, learner.sensors
        self.N = np.random.default_rng(0).standard_normal((steps + 1, B))
        self.k = 0
        self.n = np.zeros(B)
        a = np.exp(-p.dt / TAU_N)
        self.a, self.bn = a, np.sqrt(1.0 - a * a)
        self.g, self.idt = (1.0 - p.dt / p.tau) / p.dt, 1.0 / p.dt
        self.coef = np.empty((B, 2))
        self.cC, self.cA = p.eta_C * p.dt, p.eta_A * p.dt
        self.u = np.zeros(B)

    def step(self, obs, r):
        p = self.p
        q = obs[..., None] - self.c
        q[:, 0] -= TWO_PI * np.rint(q[:, 0] * (1.0 / TWO_PI))
        q *= self.iw
        a = np.exp(-(q * q))
        a /= a.sum(-1, keepdims=True)
        b = np.einsum("bi,bj->bij", a[:, 0], a[:, 1]).reshape(len(obs), -1)
        VA = (self.W @ b[:, :, None])[..., 0]
        V, A = VA[:, 0], VA[:, 1]
        if not self.first:
            delta = r + self.g * V - self.idt * self.V_prev
            self.coef[:, 0] = self.cC * delta
            self.coef[:, 1] = self.cA * delta * self.n_prev
            self.W += self.coef[:, :, None] * self.b_prev[:, None, :]
        if self.hk is None:
            self.n = self.a * self.n + self.bn * self.N[self.k]
            self.k += 1
        elif isinstance(self.hk, IdealHK):
            self.n = self.hk.step(obs, self.u)
        else:
            self.n = self.hk.step(self.sensors.hk_input(obs), u_prev=self.u[:, None])[:, 0]
        sigma = np.clip((p.V1 - V) * (p.sigma0 / (p.V1 - p.V0)), 0.0, p.sigma0)
        self.u = (2.0 / np.pi) * np.arctan((0.5 * np.pi) * (A + sigma * self.n))
        self.b_prev, self.V_prev, self.n_prev, self.first = b, V, self.n, False
        return self.u


class IdealHK:
    """The pendulum's homeokinetic probe (m = 1, n = 2, robust mode, model input u, timing "lpz")
    with every product written out and no checks; the same rules as the package's controller."""

    def __init__(self, learner):
        hk = learner.hk
        self.eC, self.eD, self.lD, self.lR = hk.eps_C, hk.eps_D, hk.lambda_D, hk.lambda_R
        self.clips = (ROBUST_Z_CLIP, ROBUST_ETA_CLIP, ROBUST_NU_CLIP, ROBUST_C_CLIP,
                      ROBUST_C0_CLIP, ROBUST_D_CLIP, ROBUST_D0_CLIP)
        self.C = hk.C[:, 0, :].copy()        # (B, 2): the one row of C
        self.C0 = hk.C0[:, 0].copy()         # (B,)
        self.D = hk.D[:, :, 0].copy()        # (B, 2): the one column of D
        self.D0 = hk.D0.copy()               # (B, 2)
        # the history of the learner's first step
        self.x_prev, self.z_prev, self.y_prev = hk.x_prev.copy(), hk.z_prev[:, 0].copy(), hk.y_prev[:, 0].copy()
        self.first = not hk.valid.all()
        self.scale = 1.0 / learner.sensors.omega_scale

    def step(self, obs, u_prev):
        zc, ec, nc, cc, c0c, dc, d0c = self.clips
        x = np.empty((B, 2))
        phi = obs[:, 0] - np.pi
        x[:, 0] = (phi - TWO_PI * np.rint(phi * (1.0 / TWO_PI))) * (1.0 / np.pi)
        x[:, 1] = obs[:, 1] * self.scale
        if not self.first:
            C, D = self.C, self.D
            xi = D * u_prev[:, None] + self.D0 - x                    # Eq. (7)
            eta = (D * xi).sum(1) / ((D * D).sum(1) + self.lD)        # Eq. (9)
            zz = np.clip(self.z_prev, -zc, zc) - np.clip(eta, -ec, ec)
            e = np.exp(-2.0 * np.abs(zz))
            gp = np.maximum(4.0 * e / ((1.0 + e) * (1.0 + e)), 1e-12)  # LpzRobots' g'(z, eta)
            r = (C * D).sum(1)                                        # R = C D, a scalar
            chi = eta / gp / (r * r + self.lR)
            nu = np.clip(r * chi, -nc, nc)
            w = chi * self.y_prev * eta / gp
            dC = self.eC * (chi[:, None] * (D * nu[:, None]) - 2.0 * w[:, None] * self.x_prev)
            self.C = C + np.clip(dC, -cc, cc)
            self.C0 = self.C0 + np.clip(-2.0 * self.eC * w, -c0c, c0c)
            self.D = D + np.clip(-self.eD * xi * u_prev[:, None], -dc, dc)
            self.D0 = self.D0 + np.clip(-0.2 * self.eD * xi, -d0c, d0c)
        z = (self.C * x).sum(1) + self.C0                            # Eq. (6)
        K = np.tanh(z)
        self.x_prev, self.z_prev, self.y_prev, self.first = x, z, K, False
        return K


def _stepper(kind, env, learner, rngs, steps):
    """``act(obs, r, done, info) -> u``: the learner of ``kind`` after one env step, with the
    done rows reset (the package's learner also starts their trials)."""
    if kind == "package":
        def act(obs, r, done, info):
            return learner.step(obs, r, learn_probe=~info["penalised"], new_trial=done,
                                obs_new=env.reset(rngs, rows=done) if done.any() else None)
        return act
    probe = {"ideal": None, "ideal+hk": learner.hk}.get(kind)
    if kind == "ideal+ideal hk":
        probe = IdealHK(learner)
    lrn = Lean(learner) if kind == "lean" else Ideal(learner, probe, steps)

    def act(obs, r, done, info):
        if done.any():
            env.reset(rngs, rows=done)
        return lrn.step(obs, r)
    return act


def measure(kind: str, steps: int, repeats: int) -> dict:
    """Best CPU time per control step (us) of the loop with ``kind``'s learner and of the
    integration-only loop replaying its commands; with ``kind="lean"`` also whether it matched
    the package bit for bit up to the first trial end."""
    best_full = best_env = np.inf
    bitwise = None
    for _ in range(repeats):
        cfg = PendulumConfig()
        env, learner, rngs, u = _pendulum_start(cfg, "hk" if "hk" in kind else "rl", B)
        act = _stepper(kind, env, learner, rngs, steps)
        commands = []
        c0 = time.process_time()
        for _ in range(steps):
            commands.append(u)
            obs, r, done, info = env.step(u)
            u = act(obs, r, done, info)
        best_full = min(best_full, time.process_time() - c0)
        best_env = min(best_env, replay_pendulum(cfg, commands)[1])
    if kind == "lean":
        bitwise = _lean_matches()
    return {"full": best_full / steps * 1e6, "env": best_env / steps * 1e6,
            "ratio": best_full / best_env, "bitwise": bitwise}


def _lean_matches() -> tuple[bool, int]:
    """Lean against the package, step by step, until the first trial ends: (all equal, steps)."""
    env, learner, rngs, u = _pendulum_start(PendulumConfig(), "rl", B)
    lean = Lean(learner)
    same, n = True, 0
    while True:
        obs, r, done, info = env.step(u)
        if done.any():
            return same, n
        u = learner.step(obs, r, learn_probe=~info["penalised"], new_trial=done)
        same &= bool(np.array_equal(u, lean.step(obs, r)) and np.array_equal(learner.ac.w_A, lean.w_A)
                     and np.array_equal(learner.ac.w_V, lean.w_V))
        n += 1


def _ideal_hk_matches(steps: int = 500) -> float:
    """IdealHK against the package's controller on the same sensor and command sequence (random
    pendulum states, commands in (-1, 1)): the largest difference of the probes (in (-1, 1))."""
    _, learner, _, _ = _pendulum_start(PendulumConfig(), "hk", B)
    ideal, hk = IdealHK(learner), learner.hk
    rng = np.random.default_rng(1)
    u, worst = np.zeros(B), 0.0
    for _ in range(steps):
        obs = np.stack([rng.uniform(-np.pi, np.pi, B), rng.uniform(-8, 8, B)], axis=-1)
        k_pkg = hk.step(learner.sensors.hk_input(obs), u_prev=u[:, None])[:, 0]
        k_ideal = ideal.step(obs, u)
        worst = max(worst, float(np.max(np.abs(k_pkg - k_ideal))))
        u = np.tanh(rng.standard_normal(B))
    return worst


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--steps", type=int, default=2000, help="control steps per loop")
    ap.add_argument("--repeats", type=int, default=3, help="repeats (best kept)")
    args = ap.parse_args(argv)
    load0 = os.getloadavg()
    print("| learner | loop, CPU (us per step) | integration-only loop, CPU (us) | ratio |")
    print("|---|---|---|---|")
    notes = []
    for kind in ("package", "lean", "ideal", "ideal+hk", "ideal+ideal hk"):
        m = measure(kind, args.steps, args.repeats)
        print(f"| {kind} | {m['full']:.0f} | {m['env']:.0f} | {m['ratio']:.2f}x |", flush=True)
        if m["bitwise"] is not None:
            notes.append(f"lean against the package: bitwise {m['bitwise'][0]} over the "
                         f"{m['bitwise'][1]} steps before the first trial end")
    notes.append(f"ideal hk against the package's controller: largest difference of the probes "
                 f"(which lie in (-1, 1)) over 500 random steps {_ideal_hk_matches():.1e}")
    print()
    print("; ".join(notes))
    print(f"B = {B}, {args.steps} steps, best of {args.repeats}; load average "
          f"{'/'.join(f'{v:.2f}' for v in load0)} before, "
          f"{'/'.join(f'{v:.2f}' for v in os.getloadavg())} after, {os.cpu_count()} CPUs")


if __name__ == "__main__":
    main()
