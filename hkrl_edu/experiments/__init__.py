"""The paper's experiments: Fig. 2 (pendulum swing-up) and Fig. 4 (hexapod walking).

Each for the two probes ``rl`` (coloured noise) and ``hk`` (homeokinetic):

* :mod:`~hkrl_edu.experiments.fig2` -- :class:`PendulumConfig`, :func:`run_pendulum`;
* :mod:`~hkrl_edu.experiments.fig4` -- :class:`HexapodConfig`, :func:`run_hexapod`;
* :mod:`~hkrl_edu.experiments.stats` -- the interval over runs and the pre-registered Fig. 4 test;
* :mod:`~hkrl_edu.experiments.config` -- the run fields both share, the learners' parameters
  nested (``ac``, ``hk``), ``--set``;
* :mod:`~hkrl_edu.experiments.runner` -- jobs, results files, resume, executors.

The results of experiment e (run r) are a function of the configuration, the seed and e (r) only:
``batch_size`` and ``workers`` change the speed, not a number (docs/design.md, "Randomness and batches").
"""

from hkrl_edu.agents import CONTROLLERS
from hkrl_edu.experiments.checkpoints import checkpoint_rows
from hkrl_edu.experiments.config import RunConfig, config_from_overrides, field_help
from hkrl_edu.experiments.fig2 import PendulumConfig, pendulum_job, run_pendulum, summarise_pendulum
from hkrl_edu.experiments.fig4 import (
    HexapodConfig,
    hexapod_job,
    run_hexapod,
    summarise_hexapod,
    trial_seed,
)
from hkrl_edu.experiments.runner import (
    load_csv,
    prepare_out,
    run_jobs,
)
from hkrl_edu.experiments.stats import fig4_test, occupancy_entropy, t_interval

__all__ = [
    "CONTROLLERS", "PendulumConfig", "run_pendulum", "summarise_pendulum", "pendulum_job",
    "HexapodConfig", "run_hexapod", "summarise_hexapod", "hexapod_job", "trial_seed",
    "t_interval", "fig4_test", "occupancy_entropy", "load_csv", "checkpoint_rows",
    "RunConfig", "config_from_overrides", "field_help", "prepare_out", "run_jobs",
]
