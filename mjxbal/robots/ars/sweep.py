"""The `ars` sweep: the lower-body controller alone (arms held) against the arm rotation
strategy learned by tabular Q-learning, over the grid of push directions and impulses.

Two training protocols:
- `shared` (default): one Q-table learned by many envs in parallel over random pushes
  (direction uniform on the circle, impulse uniform on [0, max]), then evaluated
  greedily on the whole grid. One controller for every push, as a robot would carry,
  and its cost does not grow with the grid.
- `per-push`: the paper's protocol, one Q-table learned per (direction, impulse) cell
  with a single env, evaluated on its own cell.
"""
from __future__ import annotations

from functools import partial
from typing import Any, Callable

import jax
import jax.numpy as jnp
import numpy as np

from mjxbal import envs
from mjxbal.agents import Discretiser, QLearningConfig
from mjxbal.envs.ars import SOLE_GEOMS
from mjxbal.envs.capture import lip_bound
from mjxbal.envs.push import PushTask
from mjxbal.loops import qlearning as ql
from mjxbal.loops.rollout import rollout
from mjxbal.robots.ars.settings import ArsSweepSettings
from mjxbal.runner import grid
from mjxbal.runner.pieces import Runner
from mjxbal.runner.sweep import Column, SweepResult

CONTROLLERS = ("baseline", "ars")
LABELS = {"baseline": "lower body only (arms held)", "ars": "with ARS (Q-learning)"}


def random_push(max_impulse: float) -> Callable[[jax.Array], PushTask]:
    """A sampler of training pushes: direction uniform on the circle, impulse uniform
    on [0, max_impulse]."""
    def sample(key: jax.Array) -> PushTask:
        k_dir, k_imp = jax.random.split(key)
        return PushTask.make(jax.random.uniform(k_dir, maxval=2 * jnp.pi),
                             jax.random.uniform(k_imp, maxval=max_impulse))
    return sample


def discretiser(env: Any, bins: int) -> Discretiser:
    """A grid of `bins` cells per feature over the env's state scale."""
    scale = np.asarray(env.config.state_scale, np.float32)
    return Discretiser.make(-scale, scale, bins)


class ArsSweep:
    """The `ars` robot's `SweepSpec`."""

    robot = "ars"
    controllers = CONTROLLERS
    note = "(N·s; paper: ratio 1.01-1.14)"

    def __init__(self, settings: ArsSweepSettings):
        self.s = s = settings.resolved()
        self.env = envs.make("ars")
        self.metric_names = self.env.metric_names
        self.disc = discretiser(self.env, s.bins)
        self.qcfg = QLearningConfig()
        # Pessimistic start: an untried arm action is taken to be as bad as an immediate
        # fall, so the learned policy leaves "arms held" only where trying did better.
        self.q_init = self.env.config.reward_fail
        self.per_push = s.policy == "per-push"
        # shared: both controllers of a cell run as one vmapped pair
        self.chunk = s.chunk if self.per_push else max(1, s.chunk // 2)
        self.block_cells = self.chunk
        self.devices = s.devices

    def _episode_steps(self) -> int:
        return self.s.episodes * self.env.max_steps

    def train(self, runner: Runner, key: jax.Array) -> tuple[Any, dict[str, Any]]:
        """shared: Q-learning in segments of one episode length, checkpointed; per-push:
        nothing yet (each cell learns its own table), only the cells' training keys."""
        s, env = self.s, self.env
        if self.per_push:
            return jax.random.split(key, s.cells), {}
        task_fn = random_push(s.max_impulse)
        k_init, k_loop = jax.random.split(key)
        carry = jax.jit(partial(ql.train_init, env, self.disc, task_fn=task_fn,
                                num_envs=s.envs, q_init=self.q_init))(k_init)

        def segment(carry, i):
            return ql.train_segment(env, self.disc, self.qcfg, carry,
                                    jax.random.fold_in(k_loop, i), task_fn, env.max_steps,
                                    chunk_size=s.chunk, devices=s.devices)

        runner.log(f"shared Q-learning: {s.envs} envs, {s.episodes} segments of "
                   f"{env.max_steps} steps")
        carry = runner.sequence("train", "train segment", segment, carry, s.episodes,
                                s.envs * env.max_steps)
        stats = {"train_episodes": int(carry.stats.episodes),
                 "train_failures": int(carry.stats.failures)}
        runner.log(f"trained: {stats['train_episodes']} episodes, "
                   f"{stats['train_failures']} ended in a fall")
        return carry.q, stats

    def evaluate_cell(self, shared: Any, task: PushTask, key: jax.Array,
                      index: jax.Array) -> dict[str, Any]:
        """Arms held and the greedy table on one push (per-push: the cell's own table,
        learned here first)."""
        env, extra = self.env, {}
        q = shared
        if self.per_push:
            q, stats = ql.train_q(env, self.disc, self.qcfg, shared[index], lambda _: task, 1,
                                  self._episode_steps(), chunk_size=1, q_init=self.q_init,
                                  devices=1)
            extra = {"train_episodes": stats.episodes}
        both = jax.vmap(lambda use_q: rollout(env, ql.table_or_baseline(q, self.disc, use_q),
                                              key, task, env.max_steps))(
            jnp.array([False, True]))
        pick = lambda i: jax.tree.map(lambda x: x[i], both)  # noqa: E731
        return {"baseline": pick(0), "ars": pick(1)} | extra

    def cell_env_steps(self) -> int:
        return self.env.max_steps * 2 + (self._episode_steps() if self.per_push else 0)

    def _train_env_steps(self) -> int:
        cells = self.s.cells if self.per_push else self.s.envs
        return cells * self._episode_steps()

    def steps(self, result: SweepResult) -> tuple[int, int]:
        env_steps = self._train_env_steps() + 2 * self.s.cells * self.env.max_steps
        return env_steps, env_steps * self.env.n_substeps

    def columns(self, result: SweepResult) -> list[Column]:
        imps = result.impulses
        base, ars = (grid.largest_survived(result.survived(c), imps) for c in CONTROLLERS)
        bound = lip_bound(self.env.mj_model, list(SOLE_GEOMS), "trunk", result.directions_deg)
        top = imps[-1]
        return [
            Column("baseline_impulse", [float(b) for b in base], "baseline",
                   polar_label=LABELS["baseline"]),
            Column("ars_impulse", [float(a) for a in ars], "ars", polar_label=LABELS["ars"]),
            Column("ratio", [round(float(a / b), 4) if b > 0 else None
                             for a, b in zip(ars, base, strict=True)], "ratio", ".3f"),
            Column("capture_point_bound", [round(float(x), 2) for x in bound], "LIP bound"),
            Column("baseline_at_max", [bool(b >= top) for b in base]),
            Column("ars_at_max", [bool(a >= top) for a in ars]),
        ]

    def meta(self, result: SweepResult) -> dict[str, Any]:
        episodes = result.trained.get("train_episodes")
        if self.per_push:
            episodes = int(np.asarray(result.outcomes["train_episodes"]).sum())
        return {"train_episodes": episodes,
                "survived_above_first_failure": {
                    c: grid.survived_above_first_failure(result.survived(c)).tolist()
                    for c in CONTROLLERS}}


def make_spec(settings: ArsSweepSettings) -> ArsSweep:
    return ArsSweep(settings)
