"""The `darwin` sweep: pushes on the torso of the robot walking on flat ground, the gait
alone against gait + the RL pitch correction.

Flat ground rather than the inclined board: on a board the gait alone already fails
at small inclinations (see the study), so a board sweep would mostly measure the slope;
on flat ground both controllers start from the same walk and the sweep asks whether the
correction also helps against pushes. The learners are trained first with the study's
protocol (welded hips, then the ankles), one per seed; the RL column is the median of
their largest impulses. Each walk starts with the first step and is pushed
`push_time` s in; it survives when it has not fallen `horizon` s after the push.
"""
from __future__ import annotations

from typing import Any

import jax
import jax.numpy as jnp
import numpy as np

from mjxbal import envs
from mjxbal.envs.darwin.env import DarwinTask
from mjxbal.envs.darwin.gait import GaitParams
from mjxbal.envs.push import PushTask
from mjxbal.loops.rollout import rollout
from mjxbal.robots.darwin import learning
from mjxbal.robots.darwin.settings import DarwinSweepSettings
from mjxbal.robots.darwin.study import STEP_LENGTH
from mjxbal.runner import grid
from mjxbal.runner.pieces import Runner
from mjxbal.runner.sweep import Column, LearningCurve, SweepResult

CONTROLLERS = ("gait", "rl")
LABELS = {"gait": "gait alone", "rl": "gait + RL correction (median over learners)"}
MAX_TRIAL_STEPS = 200
SEGMENT = 100


class DarwinSweep:
    """The `darwin` robot's `SweepSpec`."""

    robot = "darwin"
    controllers = CONTROLLERS
    labels = LABELS
    note = "(N·s; walking on flat ground)"

    def __init__(self, settings: DarwinSweepSettings):
        self.s = s = settings
        self.env = envs.make("darwin", episode_time=s.push_time + s.horizon)
        self.mj_model = self.env.mj_model   # what a clip draws
        self.metric_names: tuple[str, ...] = ()
        self.chunk = self.block_cells = s.chunk
        self.devices = s.devices

    def train(self, runner: Runner, key: jax.Array) -> tuple[Any, dict[str, Any]]:
        s = self.s
        out = learning.learn(runner, key, s.seeds, s.trials, s.transfer_trials,
                             MAX_TRIAL_STEPS, SEGMENT, min(s.chunk, 64), s.devices)
        ankle = out.ankle_lengths if out.ankle_lengths is not None else np.zeros(1)
        steps = int(out.hip_lengths.sum() + ankle.sum())
        last = out.hip_lengths[:, -min(5, s.trials):].mean()
        runner.log(f"trained {s.seeds} learners: last trials {last:.1f} steps to upright")
        trials = np.concatenate([out.hip_lengths, ankle], axis=1) if out.ankle_lengths \
            is not None else out.hip_lengths
        curve = LearningCurve.over_learners(
            trials, f"trial (1-{s.trials} on the welded hips, then the ankles)",
            "control steps to upright")
        return jnp.asarray(out.tables), {"env_steps": steps,
                                         "physics_steps": out.physics_steps,
                                         "hip_lengths": out.hip_lengths,
                                         "learning_curve": curve}

    def _task(self, push: PushTask) -> DarwinTask:
        return DarwinTask.make(push=PushTask.make(push.direction, push.impulse,
                                                  self.s.push_time, 0.1),
                               gait=GaitParams(step_length=STEP_LENGTH))

    def evaluate_cell(self, shared: Any, task: PushTask, key: jax.Array,
                      index: jax.Array) -> dict[str, Any]:
        """The gait alone and every learner's correction on one push, one vmapped set."""
        del index
        tables = jnp.concatenate([shared[:1], shared])
        use_rl = jnp.arange(tables.shape[0]) > 0
        t = self._task(task)
        out = jax.vmap(lambda q, f: rollout(self.env, learning.correction(q, f), key, t,
                                            self.env.max_steps))(tables, use_rl)
        pick = lambda sl: jax.tree.map(lambda x: x[sl], out)  # noqa: E731
        return {"gait": pick(0), "rl": pick(slice(1, None))}

    def cell_env_steps(self) -> int:
        return (1 + self.s.seeds) * self.env.max_steps

    def steps(self, result: SweepResult) -> tuple[int, int]:
        train = int(result.trained["env_steps"])
        evals = self.s.cells * self.cell_env_steps()
        return (train + evals,
                int(result.trained["physics_steps"]) + evals * self.env.n_substeps)

    def _per_seed(self, result: SweepResult) -> np.ndarray:
        survived = result.survived("rl")
        return np.stack([grid.largest_survived(survived[..., i], result.impulses)
                         for i in range(survived.shape[-1])], axis=1)

    def columns(self, result: SweepResult) -> list[Column]:
        gait = grid.largest_survived(result.survived("gait"), result.impulses)
        per_seed = self._per_seed(result)
        median = np.median(per_seed, axis=1)
        top = float(result.impulses[-1])
        floats = lambda x: [float(v) for v in x]  # noqa: E731
        return [Column("gait_impulse", floats(gait), "gait", ".2f", LABELS["gait"]),
                Column("rl_impulse", floats(median), "gait+RL", ".2f", LABELS["rl"]),
                Column("rl_best_seed_impulse", floats(per_seed.max(axis=1)), "RL best", ".2f"),
                Column("any_at_max", [bool(max(a, b) >= top) for a, b in
                                      zip(gait, per_seed.max(axis=1), strict=True)])]

    def meta(self, result: SweepResult) -> dict[str, Any]:
        lengths = np.asarray(result.trained["hip_lengths"])
        return {"rl_impulse_per_seed": self._per_seed(result).tolist(),
                "learning_last_trials_mean_steps": round(float(lengths[:, -5:].mean()), 2),
                "step_length_m": STEP_LENGTH, "push_time_s": self.s.push_time}


def make_spec(settings: DarwinSweepSettings) -> DarwinSweep:
    return DarwinSweep(settings)
