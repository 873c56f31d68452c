"""The on-line homeokinetic controller: Section 3's equations composed into a learner.

:class:`HomeokineticController` holds, per batch row, the controller (C, C0), the world model
(D, D0) and the short history an update needs.  Each :meth:`~HomeokineticController.step` learns
from the transition just completed (:meth:`~HomeokineticController._learn`, written as the paper's
pseudocode right after ``__init__``) and returns the probe K(x) = g(C x + C0) for the new sensor
vector.  The equations themselves are in :mod:`hkrl_edu.homeokinesis`; the parameters
(:class:`HomeokineticParams`) and the robust mode's safeguards (``ROBUST_*``, cited in
``docs/derivation.md``) in :mod:`hkrl_edu.hk_params`, re-exported here.
"""

from __future__ import annotations

import warnings

import numpy as np

from hkrl_edu._numerics import affine, clip, row_mask
from hkrl_edu._validate import as_finite, check_int
from hkrl_edu.hk_params import (
    EXACT_C_BOUND,
    ROBUST_C0_CLIP,
    ROBUST_C_CLIP,
    ROBUST_D0_CLIP,
    ROBUST_D_CLIP,
    ROBUST_LAMBDA_R,
    ROBUST_NU_CLIP,
    DivergenceError,
    DivergenceWarning,
    HomeokineticParams,
    g_prime_regularised,
)
from hkrl_edu.homeokinesis import (
    G_PRIME_FLOOR,
    bias_update,
    controller_update,
    error_from_shift,
    g,
    g_prime,
    model_prediction,
    model_update,
    motor_error,
    probe,
    response_chi_nu,
)

__all__ = ["HomeokineticController", "HomeokineticParams"]  # the second from hk_params

_STATE_KEYS = ("C", "C0", "D", "D0", "x_prev", "z_prev", "y_prev", "valid")
#: The extra state of ``timing="paper"``: the history one step older (x_{t-1}, z_{t-1}) and its mask.
_PAPER_STATE_KEYS = ("x_prev2", "z_prev2", "valid2")


class HomeokineticController:
    """The homeokinetic probe K(x) = tanh(C x + C0) with its world model, learning on line.

    Holds, per batch row, the controller (C, C0), the model (D, D0) and a one-step history (the
    previous sensor vector x, controller input z = C x + C0 and probe y = tanh(z)); with
    ``timing="paper"`` also the sensor vector and controller input one step older. Each call to
    :meth:`step` first learns from the transition just completed, then returns the probe for the
    current sensor vector.

    Parameters
    ----------
    n : int >= 1
        Number of sensors.
    m : int >= 1
        Number of motors.
    batch_shape : tuple of int, default ()
        Leading batch axes; each row learns independently.
    params : HomeokineticParams, optional
        The controller's parameters (default ``HomeokineticParams()``), validated when it is made:
        eps_C, eps_D, c_init, mode, model_input, lambda_R, lambda_D, sensor_noise, timing,
        on_divergence.  Each is also an attribute for reading (``lambda_R`` resolved for the mode).
    dtype : numpy float dtype, default float64
    C_init : array (m, n) or batch_shape + (m, n), optional
        Explicit initial C; overrides ``c_init``.

    Attributes
    ----------
    C : array batch_shape + (m, n)
    C0 : array batch_shape + (m,)
    D : array batch_shape + (n, m)
    D0 : array batch_shape + (n,)
    last_E : array batch_shape
        E = nu^T nu of the last update (NaN for rows that did not learn in the last step).
    steps : int
        Number of calls of :meth:`step` on this object (the step count in divergence messages;
        informational, not part of :meth:`get_state`).
    """

    def __init__(self, n, m, batch_shape=(), params: HomeokineticParams | None = None, *,
                 dtype=np.float64, C_init=None):
        self.n = check_int("n", n, 1)
        self.m = check_int("m", m, 1)
        if isinstance(batch_shape, (int, np.integer)) and not isinstance(batch_shape, bool):
            batch_shape = (batch_shape,)
        try:
            batch_shape = tuple(check_int("batch_shape entry", b, 1) for b in batch_shape)
        except TypeError as exc:
            raise ValueError(f"batch_shape must be a tuple of integers >= 1, got {batch_shape!r}") from exc
        self.batch_shape = batch_shape
        if params is None:
            params = HomeokineticParams()
        if not isinstance(params, HomeokineticParams):
            raise ValueError(f"params must be a HomeokineticParams, got {params!r}")
        p = self.params = params  # validated when it was made
        self.eps_C, self.eps_D, self.c_init = p.eps_C, p.eps_D, p.c_init
        self.mode, self.model_input, self.timing = p.mode, p.model_input, p.timing
        self.lambda_D, self.sensor_noise, self.on_divergence = p.lambda_D, p.sensor_noise, p.on_divergence
        default_lambda_R = ROBUST_LAMBDA_R if p.mode == "robust" else 0.0
        self.lambda_R = default_lambda_R if p.lambda_R is None else p.lambda_R
        if self.lambda_R == 0.0 and self.m > self.n:
            raise ValueError(
                f"lambda_R must be > 0 when m > n (R = C D has rank <= n = {self.n} < m = {self.m}), "
                f"got {self.lambda_R!r}"
            )
        dt = np.dtype(dtype)
        if not np.issubdtype(dt, np.floating):
            raise ValueError(f"dtype must be a floating-point dtype, got {dtype!r}")
        self.dtype = dt
        self.steps = 0  # calls of step(), for the divergence messages of mode="exact"
        self._divergence_warned = False

        B, n, m = self.batch_shape, self.n, self.m
        if C_init is None:
            C = self.c_init * np.eye(m, n, dtype=dt)
        else:
            C = as_finite("C_init", C_init, dtype=dt, shape_tail=(m, n))
        try:
            self.C = np.array(np.broadcast_to(C, B + (m, n)), dtype=dt)
        except ValueError as exc:
            raise ValueError(
                f"C_init must have shape {(m, n)} or {B + (m, n)}, got shape {C.shape}"
            ) from exc
        self.C0 = np.zeros(B + (m,), dtype=dt)
        # D = I_{n x m} (ones on the main diagonal), D0 = 0: LpzRobots' initialisation
        self.D = np.array(np.broadcast_to(np.eye(n, m, dtype=dt), B + (n, m)))
        self.D0 = np.zeros(B + (n,), dtype=dt)
        self.x_prev = np.zeros(B + (n,), dtype=dt)
        self.z_prev = np.zeros(B + (m,), dtype=dt)
        self.y_prev = np.zeros(B + (m,), dtype=dt)
        self.valid = np.zeros(B, dtype=bool)
        if self.timing == "paper":
            # the history one step older: x_{t-1}, z_{t-1} (and whether it exists)
            self.x_prev2 = np.zeros(B + (n,), dtype=dt)
            self.z_prev2 = np.zeros(B + (m,), dtype=dt)
            self.valid2 = np.zeros(B, dtype=bool)
        self.last_E = np.full(B, np.nan, dtype=dt)

    def _learn(self, x, m_prev, active):
        """One homeokinetic update on observing x = x_{t+1}, in the rows ``active``.

        Section 3 of the paper as pseudocode, one registered equation per line:

        1. prediction error  xi_{t+1} = M(m_t) - x_{t+1}               Eq. (7)
        2. motor error       eta_t = D^+ xi_{t+1}                      Eq. (9)
        3. g, g', x at the step that produced u_t (``timing``); robust mode: LpzRobots' g'(z, eta)
        4. chi, nu with R = C D, and E = nu^T nu                     response_chi_nu, Eq. (E)
        5. the increments dC, dC0 and dD, dD0                        Eq. (dC), (dC0), (dD);
           robust mode clips nu and every increment (the ``ROBUST_*`` constants)
        6. C, C0, D, D0 += their increments in the rows that learn; exact mode reports a runaway C

        ``m_t`` is the model input: the executed command u_t, or the probe y_t (``model_input``).
        """
        robust = self.mode == "robust"
        C, D = self.C, self.D
        # 1. xi_{t+1} = x_hat_{t+1} - x_{t+1}  (Eq. 7, the paper's sign: predicted minus actual)
        xi = model_prediction(m_prev, D, self.D0) - x
        # 2. eta_t = D^+ xi_{t+1}  (Eq. 9)
        eta = motor_error(xi, D, self.lambda_D)
        # 3. g, g' and x where the command was made; LpzRobots' g'(z, eta) takes eta in its sign,
        #    actual - predicted = -eta
        z_g, x_g, g_t = self._loop_point()
        gp = g_prime_regularised(z_g, -eta) if robust else g_prime(z_g)
        # 4. chi = (R R^T + lambda_R I)^{-1} G'^{-1} eta and nu = R^T chi, R = C D; E = nu^T nu
        try:
            chi, nu = response_chi_nu(eta, gp, C @ D, self.lambda_R)
        except np.linalg.LinAlgError as exc:  # R R^T + lambda_R I singular (exact mode: lambda_R = 0)
            if robust:
                raise
            raise DivergenceError(self._divergence_message(C, D, z_g, active, None)) from exc
        E = error_from_shift(nu)  # Eq. (E), from the unclipped nu
        all_active = active.all()
        # every row learns: np.where(active, E, nan) would be a copy of E (same dtype)
        self.last_E = E if all_active and isinstance(E, np.ndarray) else np.where(active, E, np.nan)
        # 5. the increments, Eq. (dC), (dC0), (dD); robust mode clips them element-wise
        if robust:
            nu = clip(nu, ROBUST_NU_CLIP)
        dC = controller_update(chi, nu, eta, g_t, gp, x_g, D, self.eps_C)
        dC0 = bias_update(chi, eta, g_t, gp, self.eps_C)
        dD, dD0 = model_update(xi, m_prev, self.eps_D)
        if robust:
            dC, dD = clip(dC, ROBUST_C_CLIP), clip(dD, ROBUST_D_CLIP)
            dC0, dD0 = clip(dC0, ROBUST_C0_CLIP), clip(dD0, ROBUST_D0_CLIP)
        # 6. C <- C + dC, C0 <- C0 + dC0, D <- D + dD, D0 <- D0 + dD0 in the rows that learn
        C_new, C0_new, D_new, D0_new = self._added(active, all_active, dC, dC0, dD, dD0)
        # exact mode has no safeguard: report a runaway C (one max per step; NaN fails the test)
        if not robust and not np.abs(C_new).max() <= EXACT_C_BOUND:
            self._diverged(C, D, z_g, active, C_new)
        self.C, self.C0, self.D, self.D0 = C_new, C0_new, D_new, D0_new

    def _loop_point(self):
        """(z, x, g(z)) of the dC rule: z_t, the step that produced u_t ("lpz"), or z_{t-1} ("paper")."""
        if self.timing == "paper":
            # the printed indices: g_{t-2}, g'_{t-2}, x_{t-2} next to eta_{t-1}, i.e. one step older
            return self.z_prev2, self.x_prev2, g(self.z_prev2)
        return self.z_prev, self.x_prev, self.y_prev  # y_prev = g(z_t) = tanh(z_t)

    def _added(self, active, all_active, dC, dC0, dD, dD0):
        """C + dC, C0 + dC0, D + dD, D0 + dD0 in the rows ``active``, the old values elsewhere."""
        if all_active:
            return self.C + dC, self.C0 + dC0, self.D + dD, self.D0 + dD0
        a = active[..., None]
        return (np.where(a[..., None], self.C + dC, self.C), np.where(a, self.C0 + dC0, self.C0),
                np.where(a[..., None], self.D + dD, self.D), np.where(a, self.D0 + dD0, self.D0))

    # ------------------------------------------------------------------------------------------
    def step(self, x, u_prev=None, learn=True, rng=None, noise=None):
        """Learn from the transition just completed, then return the probe K(x) for the new x.

        Parameters
        ----------
        x : array batch_shape + (n,)
            Current (already scaled) sensor vector x_{t+1}.
        u_prev : array batch_shape + (m,), optional
            The normalised command u_t actually executed at the previous step (Eq. 5). Required with
            ``model_input="u"`` whenever a row has the history an update needs (one step; two
            steps with ``timing="paper"``); ignored with ``model_input="y"``.
        learn : bool or boolean array of batch_shape, default True
            Rows with False skip all updates (C, C0, D, D0) this step; their history still advances.
            With ``timing="paper"`` rows without a two-step history skip them too.
        rng : numpy.random.Generator, optional
            Source of the sensor noise; required when ``sensor_noise > 0`` and ``noise`` is None.
        noise : array batch_shape + (n,), optional
            Standard-normal draws to use for the sensor noise instead of ``rng`` (the learners pass
            each row's own stream, :class:`hkrl_edu._streams.RowStreams`).

        Returns
        -------
        K : array batch_shape + (m,)
            The probe K(x_{t+1}) = tanh(C x_{t+1} + C0) (Eq. 6), computed with the updated C, C0.
        """
        self.steps += 1
        x = self._vector("x", x, self.n)
        x_owned = False  # True when x is an array of our own, not the caller's
        if self.sensor_noise > 0.0:
            x = self._noisy(x, rng, noise)
            x_owned = True
        mask = self._mask("learn", learn)
        paper = self.timing == "paper"
        # the history an update needs: one step ("lpz") or two steps ("paper")
        hist = self.valid2 if paper else self.valid
        if hist.any():
            if self.model_input == "u":
                if u_prev is None:
                    raise ValueError(
                        "u_prev must be given (the command executed at the previous step, shape "
                        f"{self.batch_shape + (self.m,)}) when model_input='u' and a history exists"
                    )
                m_prev = self._vector("u_prev", u_prev, self.m)
            else:
                m_prev = self.y_prev
            self.last_E = np.full(self.batch_shape, np.nan, dtype=self.dtype)
            if mask is None:  # all rows with a history learn, and some have one
                self._learn(x, m_prev, hist)
            else:
                active = hist & mask
                if active.any():
                    self._learn(x, m_prev, active)
        if paper:
            # shift the history: (x_t, z_t) becomes the older step (x_{t-1}, z_{t-1})
            self.x_prev2 = self.x_prev
            self.z_prev2 = self.z_prev
            self.valid2 = self.valid
        # Eq. (6) with the updated C, C0; z is kept for the next update's g, g'
        K = probe(x, self.C, self.C0)
        self.z_prev = affine(self.C, x, self.C0)
        self.x_prev = x if x_owned else x.copy()
        self.y_prev = K.copy()
        self.valid = np.ones(self.batch_shape, dtype=bool)
        return K

    def begin_trial(self, x, rows, rng=None, noise=None):
        """Start new trials in ``rows`` on the sensor vector ``x``; the other rows are untouched.

        For the rows given this is :meth:`reset_history` followed by a :meth:`step` that learns
        nothing (the new trial's first step becomes their history); the other rows keep their
        parameters, history and ``last_E`` bit for bit, so that no row's state depends on another
        row's trial boundary (docs/design.md, "Randomness and batches").

        Parameters
        ----------
        x : array batch_shape + (n,)
            Sensor vectors; only the rows in ``rows`` are read.
        rows : boolean array of batch_shape
            The rows whose trial starts.
        rng, noise
            As in :meth:`step` (sensor noise, for the rows given).

        Returns
        -------
        K : array batch_shape + (m,)
            The probe K(x) = tanh(C x + C0) (Eq. 6) in the rows given, zero elsewhere.
        """
        rows = self._mask("rows", rows)
        rows = np.ones(self.batch_shape, dtype=bool) if rows is None else rows
        x = self._vector("x", x, self.n)
        if self.sensor_noise > 0.0:
            x = self._noisy(x, rng, noise)
        self.reset_history(rows)
        K = probe(x, self.C, self.C0)
        z = affine(self.C, x, self.C0)
        r = rows[..., None]
        if self.timing == "paper":
            self.x_prev2 = np.where(r, self.x_prev, self.x_prev2)
            self.z_prev2 = np.where(r, self.z_prev, self.z_prev2)
            self.valid2 = np.where(rows, self.valid, self.valid2)  # False in the rows given
        self.x_prev = np.where(r, x, self.x_prev)
        self.z_prev = np.where(r, z, self.z_prev)
        self.y_prev = np.where(r, K, self.y_prev)
        self.valid = self.valid | rows
        self.last_E = np.where(rows, np.nan, self.last_E)
        return np.where(r, K, 0.0)

    def _noisy(self, x, rng, noise):
        """x plus sensor_noise times N(0, 1) draws, from ``noise`` if given, else from ``rng``."""
        if noise is None:
            if not isinstance(rng, np.random.Generator):
                raise ValueError(
                    f"rng must be a numpy.random.Generator when sensor_noise > 0, got {rng!r}"
                )
            noise = rng.standard_normal(x.shape)
        else:
            noise = np.asarray(noise)
            if noise.shape != x.shape:
                raise ValueError(f"noise must have shape {x.shape}, got shape {noise.shape}")
        return x + (self.sensor_noise * noise).astype(self.dtype, copy=False)

    def _vector(self, name, value, k):
        shape = self.batch_shape + (k,)
        # fast path (the hot one): an ndarray of the right dtype and shape is returned as it is, as
        # as_finite would return it, once it is checked to be finite; anything else goes the long way
        if (type(value) is np.ndarray and value.dtype == self.dtype and value.shape == shape
                and np.isfinite(value).all()):
            return value
        arr = as_finite(name, value, dtype=self.dtype)
        if arr.shape != shape:
            raise ValueError(f"{name} must have shape {self.batch_shape + (k,)}, got shape {arr.shape}")
        return arr

    def _mask(self, name, value):
        """None for "all rows", else a boolean array of batch_shape."""
        if isinstance(value, (bool, np.bool_)):
            return None if value else np.zeros(self.batch_shape, dtype=bool)
        arr = np.asarray(value)
        if arr.dtype != bool or arr.shape != self.batch_shape:
            raise ValueError(
                f"{name} must be a bool or a boolean array of shape {self.batch_shape}, "
                f"got {value!r}"
            )
        return arr

    def _divergence_message(self, C, D, z, active, C_new):
        """Name the step, the rows and the quantities of an exact-mode divergence (see _learn).

        ``C_new`` is the C the update would give, or None when the solve for chi failed.
        """
        with np.errstate(all="ignore"):
            try:
                cond = np.linalg.cond(C @ D)  # batch_shape; inf for a singular R = C D
            except np.linalg.LinAlgError:  # C or D not finite (an earlier divergence, warned)
                cond = np.full(self.batch_shape, np.nan)
            if C_new is None:
                bad = ~(cond < 1e15)
                head = (f"exact mode diverged at step {self.steps}: the loop matrix R R^T (R = C D) "
                        "is singular, so chi = (R R^T)^-1 G'^-1 eta has no solution")
            else:
                row_max = np.abs(C_new).max(axis=(-2, -1))
                bad = ~(row_max <= EXACT_C_BOUND)
                c = np.abs(C_new).max()
                size = f"{c:.3g} exceeds {EXACT_C_BOUND:.0e}" if np.isfinite(c) else f"{c} (not finite)"
                head = f"exact mode diverged at step {self.steps}: max|C| = {size}"
            bad = bad & active
            if not bad.any():
                bad = np.asarray(active)
            where = ""
            if self.batch_shape:
                rows = [int(r[0]) if len(r) == 1 else tuple(int(i) for i in r)
                        for r in np.argwhere(bad)]
                where = f" in rows {rows}"
            detail = (f"; before this update max|C| = {np.abs(C[bad]).max():.3g}, "
                      f"cond(C D) = {np.max(cond[bad]):.3g}, max|z| = {np.abs(z[bad]).max():.3g}, "
                      f"min g'(z) = {g_prime(z[bad]).min():.3g}")
        return (head + where + detail + ". Delta C contains (R R^T)^-1 G'^-1 eta, which explodes "
                "when R = C D is near-singular or tanh saturates (g'(z) near its floor "
                f"{G_PRIME_FLOOR:g}); mode='exact' has no safeguard: use mode='robust' (update "
                "clipping, lambda_R = 1e-3) or a smaller eps_C.")

    def _diverged(self, C, D, z, active, C_new):
        """Raise :class:`DivergenceError`, or warn once per controller (``on_divergence``)."""
        if self.on_divergence == "raise":
            raise DivergenceError(self._divergence_message(C, D, z, active, C_new))
        if not self._divergence_warned:
            self._divergence_warned = True
            msg = self._divergence_message(C, D, z, active, C_new)
            warnings.warn(msg, DivergenceWarning, stacklevel=4)

    def reset_history(self, rows=None):
        """Forget the history so that no update spans a trial boundary.

        With ``timing="paper"`` the two-step history is cleared too, so the first two calls of
        :meth:`step` after the reset learn nothing for these rows.

        Parameters
        ----------
        rows : None, boolean array of batch_shape, or integer index array along the first batch axis
            Rows to reset; None resets all (:func:`~hkrl_edu._numerics.row_mask`).
        """
        keep = ~row_mask(rows, self.batch_shape)
        self.valid = self.valid & keep
        if self.timing == "paper":
            self.valid2 = self.valid2 & keep

    def _state_keys(self):
        return _STATE_KEYS + _PAPER_STATE_KEYS if self.timing == "paper" else _STATE_KEYS

    def get_state(self):
        """Everything needed to resume bit-for-bit: parameters, history and its validity mask.

        Returns
        -------
        dict of str -> numpy.ndarray
            Copies of C, C0, D, D0, x_prev, z_prev, y_prev and valid; with ``timing="paper"`` also
            x_prev2, z_prev2 and valid2 (the history one step older).
        """
        return {k: np.array(getattr(self, k), copy=True) for k in self._state_keys()}

    def set_state(self, state):
        """Restore a state returned by :meth:`get_state` (copies the arrays).

        Raises
        ------
        ValueError
            If a key is missing or an array has the wrong shape or is not finite, or if the state
            holds the two-step history of ``timing="paper"`` and this controller has
            ``timing="lpz"``.
        """
        B, n, m = self.batch_shape, self.n, self.m
        shapes = {"C": B + (m, n), "C0": B + (m,), "D": B + (n, m), "D0": B + (n,),
                  "x_prev": B + (n,), "z_prev": B + (m,), "y_prev": B + (m,), "valid": B,
                  "x_prev2": B + (n,), "z_prev2": B + (m,), "valid2": B}
        keys = self._state_keys()
        missing = [k for k in keys if k not in state]
        if missing:
            raise ValueError(f"state must contain the keys {list(keys)}, missing {missing}")
        if self.timing != "paper":
            extra = [k for k in _PAPER_STATE_KEYS if k in state]
            if extra:
                raise ValueError(f"state holds the keys {extra} of timing='paper', but this "
                                 f"controller has timing={self.timing!r}")
        new = {}
        for k in keys:
            if k in ("valid", "valid2"):
                arr = np.array(state[k], dtype=bool, copy=True)
            else:
                arr = np.array(as_finite(f"state[{k!r}]", state[k], dtype=self.dtype), copy=True)
            if arr.shape != shapes[k]:
                raise ValueError(f"state[{k!r}] must have shape {shapes[k]}, got shape {arr.shape}")
            new[k] = arr
        for k, arr in new.items():
            setattr(self, k, arr)

    def __repr__(self):
        return (f"HomeokineticController(n={self.n}, m={self.m}, batch_shape={self.batch_shape}, "
                f"eps_C={self.eps_C}, eps_D={self.eps_D}, mode={self.mode!r}, "
                f"model_input={self.model_input!r}, lambda_R={self.lambda_R}, "
                f"lambda_D={self.lambda_D}, timing={self.timing!r})")
