"""Episodic tabular Q-learning for one learner, trial after trial, with every trial's
length recorded: the protocol of papers that plot "steps to reach the goal per trial"
(the `darwin` slope paper's Fig. 4). vmap `trials_segment` over runs for a group of
independent learners (seeds), each with its own table.

A trial ends when the goal is reached (a terminal state: no bootstrap from it), on a
failure, or after `max_trial_steps` (cut off: bootstrapped as usual); the next starts
at once from `env.reset` with a new task from `task_fn`. The table's columns stand for
the env actions listed in `actions` (all of them by default), so a learner may use a
subset of an env's actions."""
from __future__ import annotations

from typing import Any, Callable, Sequence

import jax
import jax.numpy as jnp
from flax import struct

from mjxbal.agents import qlearning
from mjxbal.agents.discretise import Discretiser
from mjxbal.agents.qlearning import QLearningConfig
from mjxbal.batching import tree_where
from mjxbal.envs.contract import Env
from mjxbal.loops.autoreset import auto_reset
from mjxbal.loops.rollout import Policy

TaskFn = Callable[[jax.Array], Any]       # key -> a fresh trial's task
GoalFn = Callable[[Any], jax.Array]       # env State -> True where the goal is reached


@struct.dataclass
class TrialCarry:
    """One learner between segments: its table, the running trial, and per trial the
    control steps it took (`lengths`, 0 = not run yet) and whether it reached the goal."""

    q: jax.Array
    state: Any
    task: Any
    key: jax.Array
    trial: jax.Array          # trials completed (int32)
    steps: jax.Array          # steps into the running trial (int32)
    lengths: jax.Array        # (max_trials,) int32
    reached: jax.Array        # (max_trials,) float32
    visits: jax.Array         # (num_states,) int32: steps taken from each state


def trials_start(env: Env, q: jax.Array, key: jax.Array, task_fn: TaskFn,
                 max_trials: int) -> TrialCarry:
    """A learner with table `q` at the start of its first trial."""
    k_task, k_reset, k_run = jax.random.split(key, 3)
    task = task_fn(k_task)
    zero = jnp.zeros((), jnp.int32)
    return TrialCarry(q=q, state=env.reset(k_reset, task), task=task, key=k_run,
                      trial=zero, steps=zero, lengths=jnp.zeros(max_trials, jnp.int32),
                      reached=jnp.zeros(max_trials, jnp.float32),
                      visits=jnp.zeros(q.shape[0], jnp.int32))


def trials_segment(env: Env, disc: Discretiser, config: QLearningConfig, carry: TrialCarry,
                   num_steps: int, task_fn: TaskFn, goal: GoalFn, max_trial_steps: int,
                   actions: Sequence[int] | None = None) -> TrialCarry:
    """`num_steps` control steps of epsilon-greedy Q-learning; a learner that has run
    all its trials stays as it is."""
    env_action = jnp.asarray(tuple(range(env.num_actions)) if actions is None else actions,
                             jnp.int32)
    max_trials = carry.lengths.shape[0]

    def body(c: TrialCarry, _):
        key, k_act, k_task, k_reset = jax.random.split(c.key, 4)
        s = disc(c.state.obs)
        column = qlearning.act(c.q, s, k_act, config.epsilon)
        nxt = env.step(c.state, env_action[column], c.task)
        reached = goal(nxt)
        terminal = (reached | (nxt.failed > 0)).astype(jnp.float32)
        q = qlearning.update(c.q, s, column, nxt.reward, disc(nxt.obs), terminal, config)
        steps = c.steps + 1
        ended = (nxt.done > 0) | reached | (steps >= max_trial_steps)
        slot = jnp.minimum(c.trial, max_trials - 1)
        lengths = jnp.where(ended, c.lengths.at[slot].set(steps), c.lengths)
        reached_rec = jnp.where(ended, c.reached.at[slot].set(reached.astype(jnp.float32)),
                                c.reached)
        state, task = auto_reset(env, nxt, k_reset, c.task, task_fn(k_task), ended)
        out = TrialCarry(q=q, state=state, task=task, key=key,
                         trial=c.trial + ended.astype(jnp.int32),
                         steps=jnp.where(ended, 0, steps), lengths=lengths,
                         reached=reached_rec, visits=c.visits.at[s].add(1))
        return tree_where(c.trial >= max_trials, c.replace(key=key), out), None

    carry, _ = jax.lax.scan(body, carry, None, length=num_steps)
    return carry


def deployed_policy(q: jax.Array, disc: Discretiser, goal_states: Sequence[int],
                    actions: Sequence[int] | None = None, hold: int = 0) -> Policy:
    """The learned table's greedy policy as a robot would run it after learning: the
    goal states end a trial (the table holds nothing learned there), so in them the
    robot takes `hold` (the env's "do nothing")."""
    env_action = jnp.asarray(tuple(range(q.shape[-1])) if actions is None else actions,
                             jnp.int32)
    goals = jnp.asarray(goal_states, jnp.int32)

    def act(memory, obs, key):
        del key
        s = disc(obs)
        a = jnp.where((s == goals).any(), hold, env_action[qlearning.greedy(q, s)])
        return a.astype(jnp.int32), memory

    return Policy(act=act)
