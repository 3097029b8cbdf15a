"""The `arm` loop the bench times: Monte Carlo hammering runs, one env each, with their
episode-end table updates."""
from __future__ import annotations

from typing import Any, Callable

import jax

from mjxbal import envs
from mjxbal.agents import Discretiser
from mjxbal.agents.montecarlo import MCConfig
from mjxbal.batching import sharded_vmap
from mjxbal.loops import mc


def training_loop(batch: int, n_control: int, chunk: int, devices: int
                  ) -> tuple[Callable[[jax.Array], Any], Any]:
    """`batch` runs for `n_control` control steps, spread over the devices in chunks."""
    env = envs.make("arm")
    disc = Discretiser.make(env.config.obs_low, env.config.obs_high, env.config.bins)
    task = env.default_task()

    def one(key):
        carry = mc.train_start(env, disc, key, task, max_episodes=10_000)
        carry = mc.train_segment(env, disc, MCConfig(), carry, task, n_control, 10_000,
                                 "in_window")
        # what the physics decided (a bare step counter would let XLA drop the physics)
        return carry.q.sum() + carry.episodes_done

    runs = sharded_vmap(one, chunk, devices)
    return (lambda key: runs(jax.random.split(key, batch))), env
