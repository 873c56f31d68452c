r"""The paper's two learners, composed from the registered equations only.

* ``rl`` -- Doya's continuous actor-critic probed by coloured noise, Eq. (1):
  :math:`u = s(A(x) + \sigma n)`, with :math:`n` the Ornstein-Uhlenbeck probe (Eq. noise).
* ``hk`` -- the same actor-critic probed by the homeokinetic controller, Eq. (5):
  :math:`u = s(A(x) + \sigma K(x))`, :math:`K(x) = g(Cx + C_0)` learned by Eq. (dC), (dC0), (dD).
  The same :math:`\sigma` (Eq. sigma) weighs both probes, and the actor update of Eq. (3)
  correlates :math:`\delta` with the probe actually applied, :math:`n \to K(x)` (docs/derivation.md, item 25).

One :class:`Learner` serves both tasks; a task supplies only its *sensor maps* (what the NGnets and
the homeokinetic controller see): :class:`PendulumSensors` and :class:`HexapodSensors`.

The per-step protocol (one call of :meth:`Learner.step` per control step, whole batch at once):

1. learn from the transition just completed: TD error (Eq. 11) of ``(x_{t-1}, u_{t-1}) -> x_t``
   with reward ``r_t``, critic (Eq. 12) and actor (Eq. 3) on the previous step's basis and probe;
   for ``hk`` also the controller (dC, dC0) and model (dD) updates inside
   :meth:`HomeokineticController.step`;
2. start new trials in the rows given (no update ever spans two trials);
3. choose the next command: sigma from V (Eq. sigma), the probe, Eq. (1)/(5).
"""

from __future__ import annotations

import numpy as np

from hkrl_edu._numerics import wrap_angle
from hkrl_edu._streams import RowStreams
from hkrl_edu.actor_critic import ActorCritic, ActorCriticParams, command
from hkrl_edu.hk_controller import HomeokineticController, HomeokineticParams
from hkrl_edu.ngnet import Grid
from hkrl_edu.noise import TAU_N, ColouredNoise

__all__ = ["CONTROLLERS", "Learner", "PendulumSensors", "HexapodSensors"]

#: The two probes of the paper.
CONTROLLERS = ("rl", "hk")


class PendulumSensors:
    """Sensor maps of the pendulum (observation ``(B, 2)`` = wrapped theta from upright, omega).

    * NGnets see ``(theta, omega)`` directly (periodic theta; Grid.pendulum).
    * The homeokinetic controller sees ``x = (phi / pi, omega / omega_scale)`` with
      ``phi = wrap(theta - pi)``, the angle from the *hanging* position, so that the wrap-around cut
      lies at the top and tanh is not saturated (docs/design.md, "Sensors").
    """

    n_sensors = 2
    n_motors = 1

    def __init__(self, omega_scale: float = 2 * np.pi):
        self.omega_scale = float(omega_scale)

    def net_input(self, obs):
        return obs

    def hk_input(self, obs):
        x = np.empty(np.shape(obs)[:-1] + (2,))
        # phi = wrap(theta - pi), the angle from the hanging position; x = (phi / pi, omega / scale)
        x[..., 0] = wrap_angle(obs[..., 0] - np.pi) / np.pi
        x[..., 1] = obs[..., 1] / self.omega_scale
        return x


class HexapodSensors:
    """Sensor maps of the hexapod (observation ``(B, 24)`` = 12 angles, then 12 angular velocities).

    * Per-axis NGnets see ``(theta_a, omega_a)`` for each of the 12 axes: ``(B, 12, 2)``.
    * The homeokinetic controller (n = m = 12) sees the angles scaled by their joint limits,
      ``x_a = theta_a / limit_a`` in [-1, 1] (LpzRobots' servo sensors live in [-1, 1]).
    """

    n_motors = 12
    n_sensors = 12

    def __init__(self, limits):
        self.limits = np.asarray(limits, dtype=float)

    def net_input(self, obs):
        # a view, (..., 24) -> (..., 2, 12) -> (..., 12, 2): angle and velocity of each axis
        obs = np.asarray(obs)
        return obs[..., :24].reshape(obs.shape[:-1] + (2, 12)).swapaxes(-1, -2)

    def hk_input(self, obs):
        return obs[..., :12] / self.limits


class Learner:
    """A batch of actor-critic learners with a coloured-noise (``rl``) or homeokinetic (``hk``) probe.

    Rows are independent experiments: each has its own random stream (the coloured noise for
    ``rl``, the sensor noise for ``hk``), and a trial boundary in one row touches no other row, so
    a row's numbers do not depend on the batch it shares (docs/design.md, "Randomness and
    batches"; tests/experiments/test_experiments.py checks batches of 1, 3 and 8 against each other).

    Parameters
    ----------
    controller : {"rl", "hk"}
        Which probe.
    grid : Grid
        NGnet geometry (Eq. 2) for actor and critic.
    sensors : PendulumSensors or HexapodSensors
        The task's sensor maps.
    batch : int
        Number of independent learners (experiments) B.
    ac : ActorCriticParams, optional
        The actor-critic's parameters (dt, tau, eta_A, eta_C, sigma0, V0, V1, u_max, kappa);
        default ``ActorCriticParams()``.
    tau_n : float
        Correlation time of the coloured noise in s (``rl``); default
        :data:`hkrl_edu.noise.TAU_N`.
    hk : HomeokineticParams, optional
        The homeokinetic controller's parameters (``hk``); default ``HomeokineticParams()``.
    seeds : sequence of B seeds (int or SeedSequence), optional
        Row i's random stream is ``numpy.random.default_rng(seeds[i])``; default ``range(B)``.
    block : int, default 1000
        Standard-normal draws per generator call and row (performance only; see
        :class:`~hkrl_edu._streams.RowStreams`).
    """

    def __init__(self, controller: str, grid: Grid, sensors, batch: int, *,
                 ac: ActorCriticParams | None = None, tau_n: float = TAU_N,
                 hk: HomeokineticParams | None = None, seeds=None, block: int = 1000):
        if controller not in CONTROLLERS:
            raise ValueError(f"controller must be one of {CONTROLLERS}, got {controller!r}")
        self.controller = controller
        self.sensors = sensors
        self.batch = int(batch)
        self.ac = ActorCritic(grid, (self.batch,), ac)
        m = sensors.n_motors
        self.out_shape = (self.batch,) if m == 1 else (self.batch, m)
        if controller == "rl":
            self.noise = ColouredNoise(self.out_shape, dt=self.ac.params.dt, tau_n=tau_n)
            self.hk = None
            size = m
        else:
            self.noise = None
            self.hk = HomeokineticController(sensors.n_sensors, m, (self.batch,), hk)
            size = sensors.n_sensors if self.hk.sensor_noise > 0 else 0
        seeds = range(self.batch) if seeds is None else list(seeds)
        if len(seeds) != self.batch:
            raise ValueError(f"seeds must hold one seed per row ({self.batch}), got {len(seeds)}")
        self.streams = RowStreams(seeds, size, block)
        self.u_prev = np.zeros(self.out_shape)  # normalised command of the previous step

    def _draw(self, rows=None):
        """The next standard normals of each row's stream, (B, m) for rl or (B, n) for hk."""
        return self.streams.draw(rows) if self.streams.size else None

    def step(self, obs, reward, *, learn=True, learn_probe=True, new_trial=None, obs_new=None):
        """One control step of the paper's loop: learn from the transition that ended in ``obs``,
        then return the next command.

        Parameters
        ----------
        obs : ndarray, shape (B, obs_dim)
            The state reached, x_t.
        reward : ndarray, shape (B,)
            r_t for reaching it.
        learn, learn_probe : bool or bool array (B,)
            Whether the actor-critic / the homeokinetic controller learn from this transition (the
            pendulum freezes the probe's learning in its over-rotation penalty).
        new_trial : bool array (B,), optional
            Rows whose trial ends with ``obs``: after learning from it, their histories are cleared
            and their next command is computed on ``obs_new`` (the new trial's first state). The
            other rows are not touched by this.
        obs_new : ndarray, shape (B, obs_dim), optional
            Observation to act on in the ``new_trial`` rows (defaults to ``obs``).

        Returns
        -------
        ndarray, shape (B,) or (B, m)
            Normalised command u_t in (-1, 1) (Eq. 1, which is Eq. 5 for the homeokinetic probe).
        """
        ac = self.ac
        # observe x_t: its NGnet features b(x_t) (Eq. 2) and value V(x_t)
        b = ac.features(self.sensors.net_input(obs))
        V = ac.value(b)
        # TD error (11) of x_{t-1} -> x_t; critic (12) and actor (3) on the previous step's basis
        ac.learn(V, reward, learn)
        # the probe: coloured noise (Eq. noise), or K(x_t) (Eq. 6) after the homeokinetic
        # controller has learned from the same transition (Eq. dC, dC0, dD)
        n = self._probe(obs, learn_probe)
        if new_trial is not None and np.asarray(new_trial).any():
            rows = np.asarray(new_trial, dtype=bool)
            b, V, n = self._begin_trial(rows, obs if obs_new is None else obs_new, b, V, n)
        # the command (1), u = s(A(x_t) + sigma n); with n = K(x_t) it is Eq. (5)
        u = command(ac.actor(b), n, ac.per_output(ac.sigma(V)), ac.params.u_max)
        ac.remember(b, V, n)
        self.u_prev = u
        return u

    def _probe(self, obs, learn_probe):
        if self.noise is not None:
            return self.noise.step(N=self._draw().reshape(self.out_shape))
        u_prev = self.u_prev.reshape(self.batch, -1)
        K = self.hk.step(self.sensors.hk_input(obs), u_prev=u_prev, learn=learn_probe,
                         noise=self._draw())
        return K.reshape(self.out_shape)

    def _begin_trial(self, rows, obs, b, V, n):
        """Features, value and probe of the new trials' first states, in ``rows`` only.

        Nothing is learned; the weights used are those after this step's update, which in the
        rows given is the last update of the trial just ended.
        """
        ac = self.ac
        ac.reset_history(rows)
        b_new = ac.features(self.sensors.net_input(obs))
        fr = rows.reshape(rows.shape + (1,) * (b.ndim - 1))
        b = np.where(fr, b_new, b)
        V = np.where(rows, ac.value(b_new), V)
        pr = rows.reshape(rows.shape + (1,) * (n.ndim - 1))
        if self.hk is not None:
            K = self.hk.begin_trial(self.sensors.hk_input(obs), rows, noise=self._draw(rows))
            n = np.where(pr, K.reshape(self.out_shape), n)
        else:
            N = self._draw(rows)[rows].reshape((int(rows.sum()),) + self.out_shape[1:])
            n = np.where(pr, self.noise.reset(rows=rows, N=N), n)
        return b, V, n

    def start_trial(self, rows=None):
        """Clear the one-step histories of ``rows`` (all if None); redraw their noise."""
        self.ac.reset_history(rows)
        if self.hk is not None:
            self.hk.reset_history(rows)
        else:
            r = np.ones(self.batch, dtype=bool) if rows is None else np.asarray(rows, dtype=bool)
            N = self._draw(r)[r].reshape((int(r.sum()),) + self.out_shape[1:])
            self.noise.reset(rows=r, N=N)  # each row's stationary draw from its own stream

    # -- checkpoints ----------------------------------------------------------------------------
    def get_state(self) -> dict:
        state = {"ac": self.ac.get_state(), "u_prev": self.u_prev.copy(),
                 "streams": self.streams.get_state()}
        if self.hk is not None:
            state["hk"] = self.hk.get_state()
        else:
            state["noise"] = self.noise.get_state()
        return state

    def set_state(self, state: dict) -> None:
        self.ac.set_state(state["ac"])
        self.u_prev = np.array(state["u_prev"])
        self.streams.set_state(state["streams"])
        if self.hk is not None:
            self.hk.set_state(state["hk"])
        else:
            self.noise.set_state(state["noise"])
