"""Monte Carlo control on an env with discrete actions and a reward only at the end of
an episode (the arm's hammering): a whole run as one scan, in resumable segments, for
one run or a sharded group (vmapped over seeds and tasks, e.g. velocity windows).

Every control step of every run is one scan step: a run whose episode ends restarts at
once, and the table update at the episode's end touches only the visited cells (a
masked scatter), never the whole table. A run freezes once it has `max_episodes`
episodes or, with `stop_when_learned`, once its last `streak` episodes all succeeded
(the paper's "learned": 100 in a row inside the window).

How the agent acts is the config's reading (`MCConfig`): a decision every control step,
or only when the discretised state changes (the action held in between); epsilon
compared with a random value at each decision, or once at the episode's start (the whole
episode then random or greedy)."""
from __future__ import annotations

import functools
from typing import Any

import jax
import jax.numpy as jnp
import numpy as np
from flax import struct

from mjxbal.agents import montecarlo, qlearning
from mjxbal.agents.discretise import Discretiser
from mjxbal.agents.montecarlo import MCConfig
from mjxbal.batching import sharded_batch, sharded_vmap, tree_where
from mjxbal.envs.contract import Env
from mjxbal.loops.autoreset import auto_reset

ENDED_SHARE = 16  # a step updates at most 1 run's table in 16 (episodes last ~100 steps)
VISITS = 128  # (state, action) runs remembered per episode: a ring that keeps the latest,
              # the ones nearest the reward (the earliest have returns discounted most)


@struct.dataclass
class Episodes:
    """Per-episode records (max_episodes,) each; entries past `episodes_done` are 0."""

    reward: jax.Array
    length: jax.Array
    success: jax.Array      # the env's `success_metric` at the end (e.g. in the window)
    values: dict[str, jax.Array]  # the env's other declared metrics at the end


@struct.dataclass
class TrainCarry:
    """A Monte Carlo run in progress (a pytree: checkpoint it, resume it)."""

    q: jax.Array
    env_state: Any
    loop_key: jax.Array
    tick: jax.Array
    episodes_done: jax.Array
    previous_reward: jax.Array
    streak: jax.Array          # consecutive successful episodes so far
    held_action: jax.Array     # the last decision's action
    last_cell: jax.Array       # the state cell it was made in
    explore_episode: jax.Array  # this episode's coin (epsilon drawn once per episode)
    decisions: jax.Array       # decisions made this episode: the clock returns are discounted by
    learned_at: jax.Array      # episodes when the streak first reached its length; -1: not yet
    visit_cells: jax.Array     # (VISITS,) ring of this episode's visits: state cell ...
    visit_actions: jax.Array   # ... action ...
    visit_steps: jax.Array     # ... and the step the visit began
    visits: jax.Array          # visits made this episode (the ring holds the last VISITS)
    dropped: jax.Array         # visits overwritten over the run (episodes with > VISITS)
    episodes: Episodes


def train_start(env: Env, disc: Discretiser, key: jax.Array, task: Any, max_episodes: int,
                q_init: float = 0.0) -> TrainCarry:
    """A fresh run at the start of its first episode, the table filled with `q_init`."""
    k_env, k_loop = jax.random.split(key)
    zeros_i = jnp.zeros(VISITS, jnp.int32)
    zero_i, zero_f = jnp.zeros((), jnp.int32), jnp.zeros(max_episodes, jnp.float32)
    state = env.reset(k_env, task)
    return TrainCarry(
        q=qlearning.init(disc.num_states, env.num_actions, q_init), env_state=state,
        loop_key=k_loop, tick=zero_i, episodes_done=zero_i,
        previous_reward=jnp.full((), -jnp.inf, jnp.float32), streak=zero_i,
        held_action=zero_i, last_cell=zero_i, explore_episode=jnp.zeros((), bool),
        decisions=zero_i,
        learned_at=jnp.full((), -1, jnp.int32), visit_cells=zeros_i, visit_actions=zeros_i,
        visit_steps=zeros_i, visits=zero_i, dropped=zero_i,
        episodes=Episodes(reward=zero_f, length=jnp.zeros(max_episodes, jnp.int32),
                          success=zero_f, values={m: zero_f for m in state.metrics}))


def _remember(c: TrainCarry, cell: jax.Array, action: jax.Array) -> TrainCarry:
    """Put (cell, action) in the ring as a new visit unless it continues the last one."""
    last = (c.visits - 1) % VISITS
    same = (c.visits > 0) & (c.visit_cells[last] == cell) & (c.visit_actions[last] == action)
    add = ~same
    i = c.visits % VISITS
    put = lambda buf, v: buf.at[i].set(jnp.where(add, v, buf[i]))  # noqa: E731
    return c.replace(visit_cells=put(c.visit_cells, cell), visit_actions=put(c.visit_actions, action),
                     visit_steps=put(c.visit_steps, c.decisions),
                     visits=c.visits + add.astype(jnp.int32),
                     dropped=c.dropped + (add & (c.visits >= VISITS)).astype(jnp.int32))


def _record(c: TrainCarry, nxt: Any, done: jax.Array, success: jax.Array) -> Episodes:
    e, ep = c.episodes, jnp.minimum(c.episodes_done, c.episodes.reward.shape[0] - 1)
    put = lambda arr, v: arr.at[ep].set(jnp.where(done, v, arr[ep]))  # noqa: E731
    return Episodes(reward=put(e.reward, nxt.reward), length=put(e.length, nxt.step),
                    success=put(e.success, success),
                    values={m: put(v, nxt.metrics[m]) for m, v in e.values.items()})


def _decide(disc: Discretiser, config: MCConfig, c: TrainCarry, key: jax.Array,
            k_episode: jax.Array) -> tuple[jax.Array, ...]:
    """(state cell, action, whether it is a new decision, this episode's coin) of one
    control step under the config's reading: a new epsilon-greedy decision at an
    episode's start and, deciding on change, only where the cell changed; the held
    action otherwise."""
    cell = disc(c.env_state.obs)
    first = c.env_state.step == 0
    coin = jnp.where(first, montecarlo.explores(config, c.episodes_done, k_episode),
                     c.explore_episode)
    eps = jnp.where(config.epsilon_per_episode > 0, coin.astype(jnp.float32),
                    montecarlo.epsilon(config, c.episodes_done))
    decide = (config.decide_on_change <= 0) | first | (cell != c.last_cell)
    action = jnp.where(decide, qlearning.act(c.q, cell, key, eps), c.held_action)
    return cell, action, decide, coin


def _act(env: Env, disc: Discretiser, config: MCConfig, task: Any, live: jax.Array,
         c: TrainCarry, key: jax.Array) -> tuple[TrainCarry, Any, jax.Array]:
    """One run's control step up to the env's answer: decide, remember the visit, step.
    Returns the carry with the visit, the env's next state and whether a live episode
    ended."""
    k_act, _, k_episode = jax.random.split(key, 3)
    cell, action, decide, coin = _decide(disc, config, c, k_act, k_episode)
    c = _remember(c.replace(held_action=action, last_cell=cell, explore_episode=coin),
                  cell, action)
    c = c.replace(decisions=c.decisions + decide.astype(jnp.int32))
    nxt = env.step(c.env_state, action, task)
    return c, nxt, (nxt.done > 0) & live


def _close(env: Env, success_metric: str, streak: int, task: Any, c: TrainCarry, nxt: Any,
           done: jax.Array, key: jax.Array) -> TrainCarry:
    """One run's step after the table update: the streak, the episode's record and, where
    it ended, a fresh episode."""
    _, k_reset, _ = jax.random.split(key, 3)
    success = nxt.metrics[success_metric] > 0
    run = jnp.where(done, jnp.where(success, c.streak + 1, 0), c.streak)
    learned = jnp.where((c.learned_at < 0) & done & (run >= streak), c.episodes_done + 1,
                        c.learned_at)
    restart, _ = auto_reset(env, nxt, k_reset, task, ended=done)
    return c.replace(env_state=restart, episodes=_record(c, nxt, done, success),
                     episodes_done=c.episodes_done + done.astype(jnp.int32),
                     previous_reward=jnp.where(done, nxt.reward, c.previous_reward),
                     streak=run, learned_at=learned, visits=jnp.where(done, 0, c.visits),
                     decisions=jnp.where(done, 0, c.decisions))


def _update_ended(configs: MCConfig, c: TrainCarry, nxt: Any, rows: jax.Array,
                  picked: jax.Array) -> jax.Array:
    """The batch's tables after the Monte Carlo update of the runs `rows` (K,) whose
    episodes ended (`picked`: which of the K are real): only their visits are touched,
    no table is copied."""
    config, reward = jax.tree.map(lambda x: x[rows], configs), nxt.reward[rows]
    alpha = jax.vmap(montecarlo.step_size)(config, reward, c.previous_reward[rows])
    returns = jax.vmap(montecarlo.visit_returns)(config, c.visit_steps[rows],
                                                 c.decisions[rows] - 1, reward)
    valid = (jnp.arange(VISITS) < jnp.minimum(c.visits[rows], VISITS)[:, None]) & picked[:, None]
    return montecarlo.update_rows(c.q, rows, c.visit_cells[rows], c.visit_actions[rows],
                                  returns, valid, jnp.where(picked, alpha, 0.0))


def train_segment(env: Env, disc: Discretiser, config: MCConfig, carry: TrainCarry, task: Any,
                  num_steps: int, max_episodes: int, success_metric: str, streak: int = 100,
                  stop_when_learned: bool = True) -> TrainCarry:
    """`num_steps` more control steps of one run (`train_batch` with a batch of one)."""
    one = lambda tree: jax.tree.map(lambda x: jnp.asarray(x)[None], tree)  # noqa: E731
    out = train_batch(env, disc, one(config), one(carry), one(task), num_steps, max_episodes,
                      success_metric, streak, stop_when_learned)
    return jax.tree.map(lambda x: x[0], out)


def train_batch(env: Env, disc: Discretiser, configs: MCConfig, carry: TrainCarry, tasks: Any,
                num_steps: int, max_episodes: int, success_metric: str, streak: int = 100,
                stop_when_learned: bool = True) -> TrainCarry:
    """`num_steps` more control steps of a batch of runs (every argument batched), masked
    no-ops for runs that are over. Each step updates the tables of at most one in
    `ENDED_SHARE` of the runs whose episodes ended; a run beyond that waits one step
    (its step is done again, from the same state and key, the next time). A run's step
    t draws from `fold_in(loop_key, t)` and t counts only its own steps, so a run is
    the same whatever batch, chunk or segment length it is trained in."""
    size = carry.tick.shape[0]
    ended_max = max(1, -(-size // ENDED_SHARE))
    act = jax.vmap(functools.partial(_act, env, disc))
    close = jax.vmap(functools.partial(_close, env, success_metric, streak))

    def body(c: TrainCarry, _: None) -> tuple[TrainCarry, None]:
        live = c.episodes_done < max_episodes
        if stop_when_learned:
            live = live & (c.learned_at < 0)
        keys = jax.vmap(jax.random.fold_in)(c.loop_key, c.tick)
        mid, nxt, done = act(configs, tasks, live, c, keys)
        rows = jnp.nonzero(done, size=ended_max, fill_value=0)[0]
        picked = jnp.arange(ended_max) < done.sum()
        q = _update_ended(configs, mid, nxt, rows, picked)
        chosen = jnp.zeros(size, bool).at[rows].max(picked)
        committed = live & (~done | chosen)
        new = close(tasks, mid, nxt, done & chosen, keys)
        # the tables and the episode records are exempt from the select: their writes
        # are already limited to the runs that commit, and a select would copy them whole
        out = tree_where(committed, new.replace(q=c.q, episodes=c.episodes), c)
        return out.replace(q=q, episodes=new.episodes,
                           tick=c.tick + committed.astype(jnp.int32)), None

    carry, _ = jax.lax.scan(body, carry, None, length=num_steps)
    return carry


# ---- groups of runs: one sharded, vmapped program, run in segments ---------------------
def group_start(env: Env, disc: Discretiser, max_episodes: int, rows: int, devices: int = 0,
                q_init: float = 0.0) -> Any:
    """A function (keys (rows,), tasks (rows, ...)) -> the batched carry of fresh runs."""
    one = functools.partial(train_start, env, disc, max_episodes=max_episodes, q_init=q_init)
    return sharded_vmap(one, rows, devices)


def group_segment(env: Env, disc: Discretiser, num_steps: int, max_episodes: int,
                  success_metric: str, rows: int, devices: int = 0, streak: int = 100) -> Any:
    """A function (batched carry, tasks, configs) -> the carry `num_steps` control steps
    later; each row has its own `MCConfig` (e.g. a reading of the paper per row)."""
    def block(carry: TrainCarry, tasks: Any, configs: MCConfig) -> TrainCarry:
        return train_batch(env, disc, configs, carry, tasks, num_steps=num_steps,
                           max_episodes=max_episodes, success_metric=success_metric,
                           streak=streak)
    return sharded_batch(block, rows, devices)


def group_finished(carry: TrainCarry, max_episodes: int) -> bool:
    """Whether every run of a batched carry is over (its episodes, or learned)."""
    over = (np.asarray(carry.episodes_done) >= max_episodes) | (np.asarray(carry.learned_at) >= 0)
    return bool(over.all())
