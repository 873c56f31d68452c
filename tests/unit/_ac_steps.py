"""The actor-critic's two halves of a learner step, as the unit tests drive them by hand."""

from hkrl_edu.actor_critic import command


def observe(ac, x, r, learn=True):
    """The actor-critic's half of :meth:`Learner.step`: observe x_t, then learn (Eq. 11, 12, 3)."""
    b = ac.features(x)
    V = ac.value(b)
    return b, V, ac.learn(V, r, learn)


def act(ac, b, V, n, sigma=None):
    """The command's half: Eq. (1) with the probe ``n``, remembered for the next step."""
    sigma = ac.sigma(V) if sigma is None else sigma
    u = command(ac.actor(b), n, ac.per_output(sigma), ac.params.u_max)
    ac.remember(b, V, n)
    return u
