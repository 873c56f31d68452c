"""The behaviour learned in a checkpoint, as a GIF (``hkrl-edu video TASK --checkpoint PATH``).

A checkpoint ``RESULTS/parts/<controller>_<first>-<last>.ckpt`` holds the rows (runs of the
hexapod, experiments of the pendulum) of one job; ``RESULTS/<task>.config.json``, two folders up,
holds the configuration that made them.  From these the learner of one row is rebuilt
(``cfg.learner(controller, 1)`` and ``set_state`` of the row) and drives the task for a few
seconds, drawn frame by frame (:func:`hkrl_edu.hexapod.video`,
:func:`hkrl_edu.render.animate_pendulum`).

Which policy is shown (:data:`POLICIES`, named in the GIF's title):

* ``"training"`` (the default): the command as in training, Eq. (1) ``u = s(A(x) + sigma n)``
  for rl and Eq. (5) ``u = s(A(x) + sigma K(x))`` for hk, sigma from the critic's value (Eq.
  sigma), the probe from the row's own random stream, with **learning off** (actor, critic,
  C, C0 and D frozen at the checkpoint).  It is the default because it is what Fig. 2 and Fig. 4
  measured: every trial of a run is played with the probe in the loop.
* ``"actor"``: the actor alone, ``u = s(A(x))`` (sigma = 0), the deterministic part of the policy.

Frozen or learning makes little difference at the end of a run: at the 3-run set's final
checkpoints (trial 4000) ``python analysis/probe_anatomy.py [--frozen]`` measures 0.109 m/s frozen
against 0.104 learning for hk run 1, 0.069 / 0.073 for hk run 2, 0.017 / 0.019 for hk run 0 and
0.042 / 0.039 for rl run 0 (docs/results.md, "The learned motions"); early in a run the
homeokinetic probe's motion depends more on its ongoing learning.
"""

from __future__ import annotations

import json
import os
from pathlib import Path

import numpy as np

from hkrl_edu._streams import row_seed
from hkrl_edu._validate import check_int, check_positive
from hkrl_edu.actor_critic import command
from hkrl_edu.agents import CONTROLLERS
from hkrl_edu.experiments.checkpoints import checkpoint_rows, stack_rows

__all__ = ["POLICIES", "load_checkpoint", "checkpoint_policy", "hexapod_video", "pendulum_video"]

#: The policies a checkpoint video can show, and how its title names them.
POLICIES = {
    "training": "training command {formula}, learning off",
    "actor": "actor alone s(A(x)), sigma = 0",
}
_PROBE = {"rl": "s(A + sigma n)", "hk": "s(A + sigma K(x))"}
#: The GIF settings of the checkpoint videos: about 1 MB for a 10 s clip.
HEXAPOD_GIF = {"fps": 12.5, "colours": 64, "render_width": 320, "render_height": 240}
PENDULUM_GIF = {"fps": 25, "colours": 16}


def load_checkpoint(path: str | os.PathLike, task: str):
    """``(cfg, controller, rows)`` of the job checkpoint ``path`` of a ``task`` run.

    ``rows`` maps each row index to its state (:func:`~hkrl_edu.experiments.checkpoint_rows`);
    ``cfg`` is rebuilt from ``<task>.config.json`` two folders up (fields the config class no
    longer has are ignored, fields it gained take their defaults).
    """
    from hkrl_edu.experiments.fig2 import PendulumConfig
    from hkrl_edu.experiments.fig4 import HexapodConfig

    classes = {"hexapod": HexapodConfig, "pendulum": PendulumConfig}
    if task not in classes:
        raise ValueError(f"task must be one of {sorted(classes)}, got {task!r}")
    path = Path(path)
    if not path.is_file():
        raise ValueError(f"checkpoint must be an existing file RESULTS/parts/NAME.ckpt, got "
                         f"{str(path)!r}")
    controller = path.stem.split("_", 1)[0]
    if controller not in CONTROLLERS:
        raise ValueError(f"checkpoint must be named <controller>_<rows>.ckpt with controller one "
                         f"of {CONTROLLERS}, got {path.name!r}")
    cfg_path = path.resolve().parent.parent / f"{task}.config.json"
    if not cfg_path.is_file():
        raise ValueError(f"checkpoint must lie in RESULTS/parts/ of a {task} run, with "
                         f"RESULTS/{task}.config.json; {str(cfg_path)!r} does not exist "
                         f"(got checkpoint {str(path)!r})")
    cfg = classes[task].from_dict(json.loads(cfg_path.read_text()))  # nested or flat keys
    return cfg, controller, checkpoint_rows(path)


def _row(rows: dict, index: int | None, name: str, path) -> tuple:
    """``(index, row)``: the row asked for, or the checkpoint's first one."""
    if index is None:
        index = min(rows)
    index = check_int(name, index, lo=0)
    if index not in rows:
        raise ValueError(f"{name} must be one of the checkpoint's {sorted(rows)} "
                         f"({Path(path).name}), got {index!r}")
    return index, rows[index]


def _learner(cfg, controller: str, index: int, row: dict):
    """The learner of row ``index`` as the checkpoint left it (batch 1)."""
    learner = cfg.learner(controller, 1, seeds=[row_seed(cfg.seed, index,
                                                         CONTROLLERS.index(controller))])
    state = row["learner"]
    # rows of job checkpoints are per-row trees (no batch axis); the older one-run-per-file
    # checkpoints hold the state of a batch of one already
    batched = np.ndim(state["ac"]["V_prev"]) == 1
    learner.set_state(state if batched else stack_rows([state]))
    return learner


def checkpoint_policy(learner, policy: str = "training"):
    """``act(obs) -> u``, the command of one row (batch 1) for the observation ``obs`` (D,).

    ``"training"``: :meth:`Learner.step` with ``learn=False, learn_probe=False``, the first call
    after :meth:`Learner.start_trial` (as a trial starts in the experiments); ``"actor"``:
    ``u = s(A(x))``, Eq. (1) with sigma = 0.  ``u`` has the task's command shape, () or (m,).
    """
    if policy not in POLICIES:
        raise ValueError(f"policy must be one of {sorted(POLICIES)}, got {policy!r}")
    learner.start_trial()
    zero = np.zeros(1)

    def act(obs):
        x = np.asarray(obs, dtype=float)[None]
        if policy == "actor":
            ac = learner.ac
            return command(ac.actor(ac.features(learner.sensors.net_input(x))), 0.0, 0.0,
                           ac.params.u_max)[0]
        return learner.step(x, zero, learn=False, learn_probe=False)[0]

    return act


def _title(checkpoint, controller: str, name: str, index: int, row: dict, policy: str) -> list:
    """The caption's first lines: the results folder, the row and its trials, the policy."""
    results = Path(checkpoint).resolve().parent.parent.name
    what = POLICIES[policy].format(formula=_PROBE[controller])
    return [f"{results}: {controller} {name} {index} at trial {row['trial']}", what]


def hexapod_video(checkpoint, out, *, run: int | None = None, policy: str = "training",
                  seconds: float = 10.0, seed: int | None = None, **gif) -> Path:
    """A GIF of the hexapod under the policy of run ``run`` of ``checkpoint``; returns its path.

    The run's own configuration sets the physics (``physics_hz``, ``control_hz``).  Start state:
    ``reset(seed=seed)``, or by default the start of the run's next trial (the reset seed
    :func:`~hkrl_edu.experiments.trial_seed` of trial ``row["trial"] + 1``, which training never
    played once the run is complete).  ``gif`` overrides :data:`HEXAPOD_GIF` (fps, colours,
    render_width, render_height).
    """
    from hkrl_edu.experiments.fig4 import trial_seed
    from hkrl_edu.hexapod import video

    cfg, controller, rows = load_checkpoint(checkpoint, "hexapod")
    run, row = _row(rows, run, "run", checkpoint)
    seconds = check_positive("seconds", seconds)
    act = checkpoint_policy(_learner(cfg, controller, run, row), policy)
    if seed is None:  # the start of the run's next trial
        start = trial_seed(cfg.seed, run, row["trial"])
    else:
        start = check_int("seed", seed, lo=0)
    settings = {**HEXAPOD_GIF, **gif}
    return video(out, seconds=seconds, seed=start, policy=lambda t, obs: act(obs),
                 title=_title(checkpoint, controller, "run", run, row, policy),
                 physics_hz=cfg.physics_hz, control_hz=cfg.control_hz, **settings)


def pendulum_video(checkpoint, out, *, experiment: int | None = None, policy: str = "training",
                   seconds: float = 10.0, seed: int | None = None, **gif) -> Path:
    """A GIF of the pendulum under the policy of experiment ``experiment`` of ``checkpoint``.

    Start state: hanging at rest (theta = pi, omega = 0), the whole swing-up; with ``seed`` a
    random start angle as in training (``reset(seed=seed)``).  A trial that ends inside the clip
    (after its 20 s, or after an over-rotation's penalty second) is followed by a new one from a
    random start.  The title gives the time spent up (``|theta| < pi/4``, the t_up of Fig. 2) in the
    clip's first trial.  ``gif`` overrides :data:`PENDULUM_GIF` (fps, colours).  Returns the path.
    """
    from hkrl_edu.pendulum import UP_ANGLE, PendulumSwingUp
    from hkrl_edu.render import animate_pendulum

    cfg, controller, rows = load_checkpoint(checkpoint, "pendulum")
    index, row = _row(rows, experiment, "experiment", checkpoint)
    seconds = check_positive("seconds", seconds)
    learner = _learner(cfg, controller, index, row)
    act = checkpoint_policy(learner, policy)
    env = PendulumSwingUp(params=cfg.params(), dt=cfg.dt, trial_duration=cfg.trial_duration)
    if seed is None:
        obs, _ = env.reset(seed=0, options={"state": (np.pi, 0.0)})
    else:
        obs, _ = env.reset(seed=check_int("seed", seed, lo=0))
    n = max(1, round(seconds / env.dt))
    thetas, us = np.empty(n), np.empty(n)
    first = None  # (t_up, duration) of the clip's first trial
    for k in range(n):
        u = float(np.clip(act(obs), -1.0, 1.0))
        obs, _r, terminated, truncated, _info = env.step(np.array([u], dtype=np.float32))
        thetas[k], us[k] = env.state[0], u
        if terminated or truncated:
            first = first or (env.t_up, env.time)
            obs, _ = env.reset()
            act = checkpoint_policy(learner, policy)
    t_up, duration = first or (env.t_up, env.time)
    title = _title(checkpoint, controller, "experiment", index, row, policy)
    title += [f"up (|theta| < 45 deg) {t_up:.1f} s of {duration:.1f} s"]
    settings = {**PENDULUM_GIF, **gif}
    return animate_pendulum(thetas, env.dt, out, l=cfg.l, up_angle=UP_ANGLE, commands=us,
                            title="\n".join(title), **settings)
