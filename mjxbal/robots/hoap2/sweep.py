"""The `hoap2` sweep: pushes on the chest of the standing robot (right arm held, no
board), the ankle strategy alone against ankle + hip, the hip strategy by the
joint-space rule and by Reaction Null Space (SPEC, "The impulse sweep").

The controllers are scripted (nothing is trained): one cell is the same push run three
times in one vmapped program, the env's action choosing the balance (0, 1, 2). A cell is
survived when the robot has not fallen `horizon` s after the push."""
from __future__ import annotations

from typing import Any

import jax
import jax.numpy as jnp
import numpy as np

from mjxbal import envs
from mjxbal.envs.hoap2.env import Hoap2Task
from mjxbal.envs.push import PushTask
from mjxbal.loops.rollout import constant, rollout
from mjxbal.robots.hoap2.settings import Hoap2SweepSettings
from mjxbal.runner import grid
from mjxbal.runner.pieces import Runner
from mjxbal.runner.sweep import Column, SweepResult

CONTROLLERS = ("ankle", "ankle_hip", "ankle_rns")
LABELS = {"ankle": "ankle strategy", "ankle_hip": "ankle + hip (joint-space rule)",
          "ankle_rns": "ankle + hip (Reaction Null Space)"}


class Hoap2Sweep:
    """The `hoap2` robot's `SweepSpec`."""

    robot = "hoap2"
    controllers = CONTROLLERS
    labels = LABELS
    note = "(N·s; pushes on the chest)"
    metric_names: tuple[str, ...] = ()

    def __init__(self, settings: Hoap2SweepSettings):
        self.s = s = settings
        self.env = envs.make("hoap2", episode_time=s.push_time + s.push_duration + s.horizon)
        self.mj_model = self.env.mj_model   # what a clip draws
        self.chunk = self.block_cells = s.chunk
        self.devices = s.devices

    def train(self, runner: Runner, key: jax.Array) -> tuple[Any, dict[str, Any]]:
        del runner, key
        return jnp.zeros(()), {"env_steps": 0}

    def evaluate_cell(self, shared: Any, task: PushTask, key: jax.Array,
                      index: jax.Array) -> dict[str, Any]:
        """The same push under each balance strategy."""
        del shared, index
        push = PushTask.make(task.direction, task.impulse, self.s.push_time,
                             self.s.push_duration)
        out = jax.vmap(lambda hip: rollout(self.env, constant(hip), key,
                                           Hoap2Task.make(push=push), self.env.max_steps))(
            jnp.arange(len(CONTROLLERS), dtype=jnp.int32))
        return {c: jax.tree.map(lambda x, i=i: x[i], out) for i, c in enumerate(CONTROLLERS)}

    def cell_env_steps(self) -> int:
        return len(CONTROLLERS) * self.env.max_steps

    def steps(self, result: SweepResult) -> tuple[int, int]:
        env_steps = self.s.cells * self.cell_env_steps()
        return env_steps, env_steps * self.env.n_substeps

    def columns(self, result: SweepResult) -> list[Column]:
        best = {c: [float(v) for v in grid.largest_survived(result.survived(c),
                                                             result.impulses)]
                for c in CONTROLLERS}
        top = float(result.impulses[-1])
        short = {"ankle": "ankle", "ankle_hip": "ankle+hip", "ankle_rns": "ankle+RNS"}
        return ([Column(f"{c}_impulse", best[c], short[c], ".2f", LABELS[c])
                 for c in CONTROLLERS]
                + [Column("any_at_max", [bool(max(v) >= top) for v in
                                         zip(*best.values(), strict=True)])])

    def meta(self, result: SweepResult) -> dict[str, Any]:
        w = np.asarray(result.outcomes["ankle_hip"].metrics["peak_hip_weight"])
        v = np.asarray(result.outcomes["ankle_rns"].metrics["peak_hip_weight"])
        return {"hip_engaged_cells": int((w > 0.5).sum()),
                "rns_engaged_cells": int((v > 0.5).sum()), "push_time_s": self.s.push_time,
                "push_duration_s": self.s.push_duration, "horizon_s": self.s.horizon}


def make_spec(settings: Hoap2SweepSettings) -> Hoap2Sweep:
    return Hoap2Sweep(settings)
