"""The `hoap2` sweep: pushes on the chest of the standing robot (right arm held, no
board), the ankle strategy alone against ankle + hip (SPEC, "The impulse sweep").

Both controllers are scripted (nothing is trained): one cell is the same push run twice
in one vmapped program, with the env's action (the hip strategy's switch) off and on. A cell is survived
when the robot has not fallen `horizon` s after the push."""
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

CONTROLLERS = ("ankle", "ankle_hip")
LABELS = {"ankle": "ankle strategy", "ankle_hip": "ankle + hip strategy"}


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
        """The same push with the hip strategy off and on."""
        del shared, index
        push = PushTask.make(task.direction, task.impulse, self.s.push_time,
                             self.s.push_duration)
        out = jax.vmap(lambda hip: rollout(self.env, constant(hip), key,
                                           Hoap2Task.make(push=push), self.env.max_steps))(
            jnp.array([0, 1], jnp.int32))
        pick = lambda i: jax.tree.map(lambda x: x[i], out)  # noqa: E731
        return {"ankle": pick(0), "ankle_hip": pick(1)}

    def cell_env_steps(self) -> int:
        return len(CONTROLLERS) * self.env.max_steps

    def steps(self, result: SweepResult) -> tuple[int, int]:
        env_steps = self.s.cells * self.cell_env_steps()
        return env_steps, env_steps * self.env.n_substeps

    def columns(self, result: SweepResult) -> list[Column]:
        ankle, hip = (grid.largest_survived(result.survived(c), result.impulses)
                      for c in CONTROLLERS)
        top = float(result.impulses[-1])
        floats = lambda x: [float(v) for v in x]  # noqa: E731
        return [Column("ankle_impulse", floats(ankle), "ankle", ".2f", LABELS["ankle"]),
                Column("ankle_hip_impulse", floats(hip), "ankle+hip", ".2f",
                       LABELS["ankle_hip"]),
                Column("any_at_max", [bool(max(a, b) >= top) for a, b in
                                      zip(ankle, hip, strict=True)])]

    def meta(self, result: SweepResult) -> dict[str, Any]:
        w = np.asarray(result.outcomes["ankle_hip"].metrics["peak_hip_weight"])
        return {"hip_engaged_cells": int((w > 0.5).sum()), "push_time_s": self.s.push_time,
                "push_duration_s": self.s.push_duration, "horizon_s": self.s.horizon}


def make_spec(settings: Hoap2SweepSettings) -> Hoap2Sweep:
    return Hoap2Sweep(settings)
