"""A bench module's two functions for a robot whose bench work is one episode per env
(`darwin`'s walks, `hoap2`'s pushed stances): the loop the throughput bench times and
the states native MuJoCo replays, both from the robot's `episode(env, key, n_control)`."""
from __future__ import annotations

from typing import Any, Callable

import jax

from mjxbal import envs
from mjxbal.batching import sharded_vmap
from mjxbal.loops.rollout import Trace, recording

Episode = Callable[[Any, jax.Array, int], Trace]
Replayed = Callable[[Any, jax.Array, int, Callable[[Any], Any]], Any]
TrainingLoop = Callable[[int, int, int, int], tuple[Callable[[jax.Array], Any], Any]]


def replayed(episode: Episode) -> Replayed:
    """`replayed(env, key, n_control, record)`: `record` of the state before each control
    step of one world's `episode` (frozen once it ended, as MJX steps it on)."""
    def run(env: Any, key: jax.Array, n_control: int, record: Callable[[Any], Any]) -> Any:
        with recording(record):
            return episode(env, key, n_control).frames

    return run


def training_loop(robot: str, episode: Episode, metric: str) -> TrainingLoop:
    """`training_loop(batch, n_control, chunk, devices) -> (fn(key), env)`: `batch`
    episodes of `n_control` control steps, spread over the devices in vmapped chunks;
    each returns its end step plus the episode's `metric`, so that XLA keeps the physics
    (a bare step counter would let it drop the stepping)."""
    def loop(batch: int, n_control: int, chunk: int, devices: int
             ) -> tuple[Callable[[jax.Array], Any], Any]:
        env = envs.make(robot, max_steps=n_control)

        def one(key):
            trace = episode(env, key, n_control)
            return trace.end_step + trace.metrics[metric]

        runs = sharded_vmap(one, chunk, devices)
        return (lambda key: runs(jax.random.split(key, batch))), env

    return loop
