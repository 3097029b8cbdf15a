"""Monte Carlo control on an env with discrete actions and a reward only at the end of
an episode (the arm's hammering): a whole run as one scan, in resumable segments, for
one run or a sharded group (vmapped over seeds and tasks, e.g. velocity windows).

Every control step of every run is one scan step: a run whose episode ends restarts at
once, and the table update at the episode's end touches only the visited cells (a
masked scatter), never the whole table. A run freezes once it has `max_episodes`
episodes or, with `stop_when_learned`, once its last `streak` episodes all succeeded
(the paper's "learned": 100 in a row inside the window)."""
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
from mjxbal.batching import sharded_vmap, tree_where
from mjxbal.envs.contract import Env
from mjxbal.loops.autoreset import auto_reset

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
                     visit_steps=put(c.visit_steps, c.env_state.step),
                     visits=c.visits + add.astype(jnp.int32),
                     dropped=c.dropped + (add & (c.visits >= VISITS)).astype(jnp.int32))


def _record(c: TrainCarry, nxt: Any, done: jax.Array, success: jax.Array) -> Episodes:
    e, ep = c.episodes, jnp.minimum(c.episodes_done, c.episodes.reward.shape[0] - 1)
    put = lambda arr, v: arr.at[ep].set(jnp.where(done, v, arr[ep]))  # noqa: E731
    return Episodes(reward=put(e.reward, nxt.reward), length=put(e.length, nxt.step),
                    success=put(e.success, success),
                    values={m: put(v, nxt.metrics[m]) for m, v in e.values.items()})


def _train_step(env: Env, disc: Discretiser, config: MCConfig, task: Any, success_metric: str,
                streak: int, live: jax.Array, c: TrainCarry, key: jax.Array) -> TrainCarry:
    """One control step: act, remember the visit, step; at an episode's end update the
    table along the visits, record the episode and restart."""
    k_act, k_reset = jax.random.split(key)
    cell = disc(c.env_state.obs)
    action = qlearning.act(c.q, cell, k_act, montecarlo.epsilon(config, c.episodes_done))
    c = _remember(c, cell, action)
    nxt = env.step(c.env_state, action, task)
    done = (nxt.done > 0) & live
    alpha = jnp.where(done, montecarlo.step_size(config, nxt.reward, c.previous_reward), 0.0)
    returns = montecarlo.visit_returns(config, c.visit_steps, nxt.step - 1, nxt.reward)
    valid = (jnp.arange(VISITS) < jnp.minimum(c.visits, VISITS)) & done
    q = montecarlo.update(c.q, c.visit_cells, c.visit_actions, returns, valid, alpha)
    success = nxt.metrics[success_metric] > 0
    run = jnp.where(done, jnp.where(success, c.streak + 1, 0), c.streak)
    learned = jnp.where((c.learned_at < 0) & done & (run >= streak), c.episodes_done + 1,
                        c.learned_at)
    restart, _ = auto_reset(env, nxt, k_reset, task, ended=done)
    return c.replace(q=q, env_state=restart, episodes=_record(c, nxt, done, success),
                     episodes_done=c.episodes_done + done.astype(jnp.int32),
                     previous_reward=jnp.where(done, nxt.reward, c.previous_reward),
                     streak=run, learned_at=learned, visits=jnp.where(done, 0, c.visits))


def train_segment(env: Env, disc: Discretiser, config: MCConfig, carry: TrainCarry, task: Any,
                  num_steps: int, max_episodes: int, success_metric: str, streak: int = 100,
                  stop_when_learned: bool = True) -> TrainCarry:
    """`num_steps` more control steps, masked no-ops once the run is over. Step t draws
    from `fold_in(loop_key, t)`, so segments of any length give the same run."""

    def body(c: TrainCarry, _: None) -> tuple[TrainCarry, None]:
        live = c.episodes_done < max_episodes
        if stop_when_learned:
            live = live & (c.learned_at < 0)
        new = _train_step(env, disc, config, task, success_metric, streak, live, c,
                          jax.random.fold_in(c.loop_key, c.tick))
        # the table and the episode records are exempt from the freeze: their writes are
        # already masked (alpha 0, no episode end), and a select over them would copy
        # them whole every step
        out = tree_where(live, new.replace(q=c.q, episodes=c.episodes), c)
        out = out.replace(q=new.q, episodes=new.episodes, tick=c.tick + 1)
        return out, None

    carry, _ = jax.lax.scan(body, carry, None, length=num_steps)
    return carry


# ---- groups of runs: one sharded, vmapped program, run in segments ---------------------
def group_start(env: Env, disc: Discretiser, max_episodes: int, rows: int, devices: int = 0,
                q_init: float = 0.0) -> Any:
    """A function (keys (rows,), tasks (rows, ...)) -> the batched carry of fresh runs."""
    one = functools.partial(train_start, env, disc, max_episodes=max_episodes, q_init=q_init)
    return sharded_vmap(one, rows, devices)


def group_segment(env: Env, disc: Discretiser, config: MCConfig, num_steps: int,
                  max_episodes: int, success_metric: str, rows: int, devices: int = 0,
                  streak: int = 100) -> Any:
    """A function (batched carry, tasks) -> the carry `num_steps` control steps later."""
    one = functools.partial(train_segment, env, disc, config, num_steps=num_steps,
                            max_episodes=max_episodes, success_metric=success_metric,
                            streak=streak)
    return sharded_vmap(one, rows, devices)


def group_finished(carry: TrainCarry, max_episodes: int) -> bool:
    """Whether every run of a batched carry is over (its episodes, or learned)."""
    over = (np.asarray(carry.episodes_done) >= max_episodes) | (np.asarray(carry.learned_at) >= 0)
    return bool(over.all())
