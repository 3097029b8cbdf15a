"""The `nao` sweep: arms held still, the paper's ad-hoc controller and its DQN, over the
grid of horizontal pushes on the torso of the robot standing on its rounded soles.

The robot starts exactly balanced on the soles' thickest points (no start nudge), is
pushed at 0.2 s, and survives a cell when its torso stays within the fall angle for
`horizon` s. The DQN is trained first, with the paper's recipe and protocol (no pushes,
100 episodes, eps0 = 1), once per seed, as one group of runs in checkpointed segments;
its greedy target network (the paper's "final network") is evaluated on every cell,
and the table reports the median over seeds.
"""
from __future__ import annotations

from typing import Any

import jax
import jax.numpy as jnp
import numpy as np

from mjxbal import envs
from mjxbal.agents import dqn
from mjxbal.agents.dqn import DQNConfig
from mjxbal.envs.push import PushTask
from mjxbal.loops import dqn as dqn_loop
from mjxbal.loops.rollout import rollout
from mjxbal.robots.nao import policies
from mjxbal.robots.nao.settings import NaoSweepSettings
from mjxbal.runner import grid
from mjxbal.runner.dqn_groups import train_dqn_group
from mjxbal.runner.pieces import Runner
from mjxbal.runner.sweep import Column, LearningCurve, SweepResult

CONTROLLERS = ("arms_still", "adhoc", "dqn")
LABELS = {"arms_still": "arms still", "adhoc": "ad-hoc (Algorithm 1)",
          "dqn": "DQN (median over seeds)"}


class NaoSweep:
    """The `nao` robot's `SweepSpec`."""

    robot = "nao"
    controllers = CONTROLLERS
    labels = LABELS
    note = "(N·s)"

    def __init__(self, settings: NaoSweepSettings):
        self.s = s = settings
        self.dqn_env = envs.make("nao")                  # 86 ms control period, start nudge
        self.eval_env = envs.make("nao", init_rate=0.0)  # the same, started exactly balanced
        self.mj_model = self.eval_env.mj_model   # what a clip draws
        self.adhoc_env = policies.adhoc_env(init_rate=0.0)
        self.metric_names = self.eval_env.metric_names
        self.config = DQNConfig()
        self.chunk = self.block_cells = s.chunk
        self.devices = s.devices
        self.adhoc_steps = self.adhoc_env.steps_for(s.horizon)
        self.dqn_steps = self.dqn_env.steps_for(s.horizon)

    def train(self, runner: Runner, key: jax.Array) -> tuple[Any, dict[str, Any]]:
        s = self.s
        hypers = jax.vmap(lambda e: dqn.hyper(self.config, e))(jnp.ones(s.seeds, jnp.float32))
        runner.log(f"training {s.seeds} DQN runs ({s.episodes} episodes each)")
        runs = train_dqn_group(runner, self.dqn_env, self.config, hypers, key, s.episodes,
                               s.train_steps, s.segment, s.devices, "DQN")
        lengths = np.asarray(runs.episode_lengths, float)
        done = np.asarray(runs.episodes_done)
        balanced = np.array([lengths[i, :done[i]].mean() * self.dqn_env.dt
                             if done[i] else 0.0 for i in range(s.seeds)])
        runner.log(f"trained: {done.min()}-{done.max()} episodes per run, mean time "
                   f"balanced {balanced.mean():.2f} s per episode")
        per_episode = np.where(np.arange(lengths.shape[1]) < done[:, None],
                               lengths * self.dqn_env.dt, np.nan)
        curve = LearningCurve.over_learners(per_episode, "training episode",
                                            "time balanced (s)")
        return runs.target_params, {"episodes": done, "time_balanced": balanced,
                                    "env_steps": int(np.asarray(runs.env_steps).sum()),
                                    "learning_curve": curve}

    def evaluate_cell(self, shared: Any, task: PushTask, key: jax.Array,
                      index: jax.Array) -> dict[str, Any]:
        """Arms still and ad-hoc (one vmapped rollout) and every seed's greedy net."""
        del index
        both = jax.vmap(lambda flag: rollout(self.adhoc_env, policies.adhoc_or_still(flag),
                                             key, task, self.adhoc_steps))(
            jnp.array([False, True]))
        greedy = jax.vmap(lambda p: dqn_loop.greedy_rollout(
            self.eval_env, self.config, p, key, task, self.dqn_steps, keep_steps=False))(shared)
        pick = lambda i: jax.tree.map(lambda x: x[i], both)  # noqa: E731
        return {"arms_still": pick(0), "adhoc": pick(1), "dqn": greedy}

    def cell_env_steps(self) -> int:
        return 2 * self.adhoc_steps + self.s.seeds * self.dqn_steps

    def steps(self, result: SweepResult) -> tuple[int, int]:
        cells, train = self.s.cells, result.trained["env_steps"]
        physics = (train * self.dqn_env.n_substeps
                   + cells * (2 * self.adhoc_steps * self.adhoc_env.n_substeps
                              + self.s.seeds * self.dqn_steps * self.dqn_env.n_substeps))
        return train + cells * self.cell_env_steps(), physics

    def _per_seed(self, result: SweepResult) -> np.ndarray:
        survived = result.survived("dqn")
        return np.stack([grid.largest_survived(survived[..., i], result.impulses)
                         for i in range(survived.shape[-1])], axis=1)

    def columns(self, result: SweepResult) -> list[Column]:
        still, adhoc = (grid.largest_survived(result.survived(c), result.impulses)
                        for c in ("arms_still", "adhoc"))
        per_seed = self._per_seed(result)
        median, best = np.median(per_seed, axis=1), per_seed.max(axis=1)
        top = float(result.impulses[-1])
        floats = lambda x: [float(v) for v in x]  # noqa: E731
        return [
            Column("arms_still_impulse", floats(still), "arms still", ".2f",
                   LABELS["arms_still"]),
            Column("adhoc_impulse", floats(adhoc), "ad-hoc", ".2f", LABELS["adhoc"]),
            Column("dqn_impulse", floats(median), "DQN med", ".2f", LABELS["dqn"]),
            Column("dqn_best_seed_impulse", floats(best), "DQN best", ".2f"),
            Column("any_at_max", [bool(max(a, b, c) >= top)
                                  for a, b, c in zip(still, adhoc, best, strict=True)]),
        ]

    def meta(self, result: SweepResult) -> dict[str, Any]:
        t = result.trained
        return {"dqn_train_episodes_per_seed": np.asarray(t["episodes"]).tolist(),
                "dqn_train_mean_time_balanced_s": [round(float(x), 3)
                                                   for x in t["time_balanced"]],
                "dqn_impulse_per_seed": self._per_seed(result).tolist()}


def make_spec(settings: NaoSweepSettings) -> NaoSweep:
    return NaoSweep(settings)
