"""hkrl_edu: Homeokinetic Reinforcement Learning (Smith & Herrmann, 2011), equation by equation.

Modules follow the paper: :mod:`hkrl_edu.actor_critic` and :mod:`hkrl_edu.ngnet` (Section 2 and
4, Eq. 1-4, 11, 12), :mod:`hkrl_edu.noise` (coloured probing noise), :mod:`hkrl_edu.homeokinesis`
(Section 3, Eq. 5-10) and :mod:`hkrl_edu.hk_controller` (its on-line learner),
:mod:`hkrl_edu.pendulum` and :mod:`hkrl_edu.hexapod` (the two tasks), :mod:`hkrl_edu.agents` and
:mod:`hkrl_edu.experiments` (Fig. 2 and Fig. 4).  ``docs/architecture.md`` maps every module.

Importing the package registers the two tasks with gymnasium:
``gymnasium.make("hkrl_edu/PendulumSwingUp-v0")`` and ``gymnasium.make("hkrl_edu/Hexapod-v1")``
(or, without importing hkrl_edu first, ``gymnasium.make("hkrl_edu:hkrl_edu/Hexapod-v1")``).
"""

__version__ = "0.1.0"

#: The Gymnasium ids of the two tasks (docs/design.md) and the classes they make.
GYM_ENVS = {
    "hkrl_edu/PendulumSwingUp-v0": "hkrl_edu.pendulum:PendulumSwingUp",
    "hkrl_edu/Hexapod-v1": "hkrl_edu.hexapod:HexapodEnv",
}


def register_envs() -> None:
    """Register :data:`GYM_ENVS` with gymnasium (done on import when gymnasium is installed).

    The envs end their trials themselves (truncation at the trial length), so no ``TimeLimit`` is
    added; the env modules (and pybullet) are imported only when ``gymnasium.make`` is called.
    """
    from gymnasium.envs.registration import register, registry

    for env_id, entry_point in GYM_ENVS.items():
        if env_id not in registry:
            register(id=env_id, entry_point=entry_point)


register_envs()

# the modules that register the paper's equations: importing them fills hkrl_edu.equations.EQUATIONS
from hkrl_edu import actor_critic, homeokinesis, ngnet, noise  # noqa: E402,F401
