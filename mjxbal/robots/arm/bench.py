"""The `arm` loop the bench times: Monte Carlo hammering runs under the faithful reading
(a decision per state change), trained as the study trains them: one batch whose tables
are updated only where an episode ended."""
from __future__ import annotations

from typing import Any, Callable

import jax
import jax.numpy as jnp

from mjxbal import envs
from mjxbal.agents import Discretiser, qlearning
from mjxbal.agents.montecarlo import MCConfig
from mjxbal.loops import mc
from mjxbal.loops.autoreset import restarting


def replayed(env: Any, key: jax.Array, n_control: int, record: Callable[[Any], Any]) -> Any:
    """`record` of one world's states as the runs step them (fresh episodes where one
    ended), a run at its start choosing (epsilon-greedy about action 0 at the first
    episode's epsilon, a decision every control step): the physics native replays."""
    epsilon = MCConfig().epsilon_scale
    act = lambda obs, k: qlearning.explore(jnp.int32(0), env.num_actions, k, epsilon)  # noqa: E731
    return restarting(env, act, lambda k: env.default_task(), key, n_control, record)


def training_loop(batch: int, n_control: int, chunk: int, devices: int
                  ) -> tuple[Callable[[jax.Array], Any], Any]:
    """`batch` runs for `n_control` control steps, spread over the devices in chunks."""
    env = envs.make("arm")
    disc = Discretiser.make(env.config.obs_low, env.config.obs_high, env.config.bins)
    rows = lambda tree: jax.tree.map(lambda x: jnp.broadcast_to(x, (batch,) + jnp.shape(x)),  # noqa: E731
                                     tree)
    tasks, configs = rows(env.default_task()), rows(MCConfig(decide_on_change=1.0))
    start = mc.group_start(env, disc, 10_000, chunk, devices)
    segment = mc.group_segment(env, disc, n_control, 10_000, "in_window", chunk, devices)

    def run(key: jax.Array) -> Any:
        carry = segment(start(jax.random.split(key, batch), tasks), tasks, configs)
        # what the physics decided (a bare step counter would let XLA drop the physics)
        return carry.q.sum(axis=(1, 2)) + carry.episodes_done

    return run, env
