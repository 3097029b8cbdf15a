"""`loops.trials` on a known answer: a corridor where the goal is a few steps away, so
the fewest steps of every trial is known; the learner's trial lengths fall to it, its
records are the trials it ran, and the deployed policy holds at the goal."""
import jax
import jax.numpy as jnp
import numpy as np

from mjxbal.agents import Discretiser, qlearning
from mjxbal.agents.qlearning import QLearningConfig
from mjxbal.envs.contract import State
from mjxbal.loops import trials

CELLS = 9
GOAL = 4


class Corridor:
    """Cells 0..8, the goal in the middle; actions 0 stay, 1 right, 2 left; the task is
    the start cell. Reward +10 at the goal, -1 otherwise."""

    num_actions = 3
    max_steps = 100

    def reset(self, key, task):
        del key
        zero = jnp.zeros((), jnp.float32)
        return State(data=(), obs=jnp.stack([task.astype(jnp.float32)]), reward=zero,
                     done=zero, failed=zero, nonfinite=zero, step=jnp.zeros((), jnp.int32),
                     metrics={"goal": zero})

    def step(self, state, action, task):
        del task
        move = jnp.select([action == 1, action == 2], [1.0, -1.0], 0.0)
        cell = jnp.clip(state.obs[0] + move, 0, CELLS - 1)
        goal = (cell == GOAL).astype(jnp.float32)
        step = state.step + 1
        return state.replace(obs=jnp.stack([cell]), reward=jnp.where(goal > 0, 10.0, -1.0),
                             done=jnp.maximum(goal, (step >= self.max_steps) * 1.0),
                             step=step, metrics={"goal": goal})


def _start(key):
    """A start cell away from the goal: 0-3 or 5-8."""
    c = jax.random.randint(key, (), 0, CELLS - 1)
    return jnp.where(c >= GOAL, c + 1, c)


def test_trial_lengths_fall_to_the_fewest_steps():
    env = Corridor()
    disc = Discretiser.make([-0.5], [CELLS - 0.5], CELLS)
    config = QLearningConfig(alpha=0.5, gamma=0.9, epsilon=0.05)
    q0 = qlearning.init_uniform(jax.random.PRNGKey(1), CELLS, 2)
    goal = lambda s: s.metrics["goal"] > 0  # noqa: E731

    def run(key):
        c = trials.trials_start(env, q0, key, _start, 80)
        return trials.trials_segment(env, disc, config, c, 4000, _start, goal, 50, (1, 2))

    out = jax.jit(jax.vmap(run))(jax.random.split(jax.random.PRNGKey(0), 8))
    lengths = np.asarray(out.lengths)
    assert (np.asarray(out.trial) == 80).all() and (lengths > 0).all()
    assert np.asarray(out.reached).mean() > 0.95
    fewest = np.mean([abs(c - GOAL) for c in range(CELLS) if c != GOAL])   # 2.5
    assert lengths[:, :5].mean() > 1.5 * fewest
    assert lengths[:, -20:].mean() < 1.3 * fewest
    # every step was taken from some state, the goal cell never (a trial ends there)
    assert np.asarray(out.visits).sum() == lengths.sum()
    assert (np.asarray(out.visits)[:, GOAL] == 0).all()
    # greedy: right (column 0) left of the goal, left (column 1) right of it
    greedy = np.asarray(out.q).argmax(-1)
    np.testing.assert_array_equal(greedy[:, :GOAL], 0)
    np.testing.assert_array_equal(greedy[:, GOAL + 1:], 1)


def test_deployed_policy_holds_at_the_goal_and_maps_its_columns():
    disc = Discretiser.make([-0.5], [CELLS - 0.5], CELLS)
    q = jnp.zeros((CELLS, 2)).at[:, 1].set(1.0)          # column 1 best everywhere
    policy = trials.deployed_policy(q, disc, (GOAL,), actions=(1, 2))
    act = lambda cell: int(policy.act((), jnp.array([float(cell)]), None)[0])  # noqa: E731
    assert act(GOAL) == 0                                 # hold
    assert act(0) == 2 and act(8) == 2                    # column 1 is env action 2
