"""One table per push (`robots.ars.per_push`, the ARS paper's protocol) on the slider,
where the answer is known: a 6 N·s push slides the free block 0.6 m, past its 0.45 m
limit, and the braked one 0.27 m, so a table learned on that push alone must learn to
brake, and its learning curve must show it."""
import jax
import jax.numpy as jnp
import numpy as np

from mjxbal.agents import Discretiser, QLearningConfig
from mjxbal.envs.push import PushTask
from mjxbal.loops.rollout import constant, rollout
from mjxbal.robots.ars import per_push


def _env():
    from toyrobot.env import ScoredSliderEnv, SliderTask

    return ScoredSliderEnv(), SliderTask.make(PushTask.make(impulse=6.0))


def test_a_table_learned_on_its_own_push_learns_to_brake():
    env, task = _env()
    disc = Discretiser.make([-0.5, -3.0], [0.5, 3.0], 6)
    cells = 8
    tasks = jax.tree.map(lambda x: jnp.broadcast_to(x, (cells,)), task)
    keys = jax.random.split(jax.random.PRNGKey(0), cells)
    points, every = 4, 10

    @jax.jit
    def learn(tasks, keys):
        carry = per_push.init(env, disc, tasks, keys, points, q_init=0.0)
        return jax.lax.fori_loop(0, points, lambda i, c: per_push.segment(
            env, disc, QLearningConfig(), c, tasks, keys, i, every, chunk=cells, devices=1),
            carry)

    free = rollout(env, constant(0), jax.random.PRNGKey(1), task, env.max_steps)
    assert float(free.failed) == 1.0        # arms held, so to speak: it slides too far
    carry = learn(tasks, keys)
    survived = np.asarray(carry.survived)
    assert survived.shape == (cells, points)
    assert survived[:, -1].mean() >= 0.75, survived
    assert survived[:, -1].mean() > survived[:, 0].mean() or survived[:, 0].all()
    episodes = np.asarray(carry.episodes)
    assert (np.diff(episodes, axis=1) >= every).all()   # a fall only ends one sooner
