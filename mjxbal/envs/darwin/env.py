"""`darwin`: a DARwIn-OP-class humanoid on the coupled-oscillator gait, whose body pitch
a learner keeps upright by turning the ankles (or, feet welded, the hips) through the
gait's `pitch_offset` (SPEC section 3; papers/darwin-op-slope-qlearning.txt).

Each control step is the paper's RL period: 15 accelerometer readings, one every 10 ms,
averaged into the body pitch that the learner sees; the gait and its gyro feedback run
at the physics rate in between. Observation: [body pitch (rad, + forward, 0 = the
gait's upright stance), pitch_offset (rad), then the 15 ankle pitch readings of the
period (rad, the mean of both ankles, for plotting the servo trace)]. Actions:
0 = hold the offset (the gait alone), 1 = offset + `offset_step`, 2 = offset - step,
within +-`offset_limit` (the paper's two actions are 1 and 2).

The task (`DarwinTask`) carries the push, the gait's parameters, the terrain and the
start's offset, all arrays, so a grid of slopes x seeds x controllers is one program.
"""
from __future__ import annotations

import dataclasses
from typing import Any

import jax
import jax.numpy as jnp
import numpy as np
from flax import struct

from mjxbal import physics
from mjxbal.batching import tied
from mjxbal.envs import base
from mjxbal.envs.contract import Discrete, Env, Start, State, Transition, is_finite
from mjxbal.envs.darwin.gait import GaitParams, leg_targets
from mjxbal.envs.darwin.model import DarwinModel
from mjxbal.envs.darwin.terrain import Terrain, board_angle, gap, set_terrain
from mjxbal.envs.push import PushTask, apply_body_force, push_force

OFFSET_JOINTS = ("ankle", "hip")
READINGS = 15   # accelerometer readings averaged per RL step


@struct.dataclass
class DarwinTask:
    """One episode: a push on the torso, the gait, the terrain and the start's
    pitch offset (rad; the body starts turned by it about the joints it drives), and
    `finish_x` (m): the pelvis passing it counts as having walked the course."""

    push: PushTask
    gait: GaitParams
    terrain: Terrain
    start_offset: jax.Array
    finish_x: jax.Array

    @classmethod
    def make(cls, push: PushTask | None = None, gait: GaitParams | None = None,
             terrain: Terrain | None = None, start_offset: Any = 0.0,
             finish_x: Any = 1e3) -> "DarwinTask":
        f = lambda x: jnp.asarray(x, jnp.float32)  # noqa: E731
        gait = GaitParams() if gait is None else gait
        return cls(push=PushTask.make() if push is None else push,
                   gait=jax.tree.map(f, gait),
                   terrain=Terrain.flat() if terrain is None else terrain,
                   start_offset=f(start_offset), finish_x=f(finish_x))


@dataclasses.dataclass(frozen=True)
class DarwinConfig:
    """Task settings. The RL period (15 readings x 10 ms), the offset's +-20 degree
    limit and the rewards are the paper's; the 1 degree step is ours (the paper gives
    none): one action moves the body to the neighbouring state of a 1 degree grid."""

    control_dt: float = 0.15
    reading_dt: float = 0.01
    episode_time: float = 10.0
    max_steps: int | None = None      # control steps: overrides episode_time when given
    offset_step: float = float(np.deg2rad(1.0))
    offset_limit: float = float(np.deg2rad(20.0))
    upright_band: float = float(np.deg2rad(0.5))  # |pitch| below it is "upright"
    reward_goal: float = 100.0
    reward_step: float = -1.0
    end_at_goal: bool = False      # the learning phases end a trial at upright
    offset_joint: str = "ankle"    # or "hip" (the welded-feet learning phase)
    welded: bool = False           # feet welded, all but the offset's joints locked
    fall_angle: float = 1.0        # rad of torso tilt from its stance: fallen
    servo_speed: float = 5.5       # rad/s, MX-28 no-load speed


class DarwinEnv(Env[DarwinTask]):
    """The `darwin` env; `task` is a `DarwinTask`; the action is `Discrete(3)` (hold,
    raise or lower the pitch offset)."""

    name = "darwin"
    config_type = DarwinConfig
    action_spec = Discrete(3)
    observation_size = 2 + READINGS
    metric_names: tuple[str, ...] = ("goal", "finished", "distance")

    def __init__(self, config: DarwinConfig = DarwinConfig()):
        if config.offset_joint not in OFFSET_JOINTS:
            raise ValueError(f"offset_joint must be one of {OFFSET_JOINTS}, "
                             f"got {config.offset_joint!r}")
        self.config = config
        self.robot = robot = DarwinModel(config.offset_joint if config.welded else None)
        self.mj_model = robot.mj_model
        self.model = base.put_model(robot.mj_model)
        self.set_timing(config.control_dt, config.episode_time, config.max_steps)
        self.failure_reward = config.reward_step
        self.per_reading = round(config.reading_dt / self.sim_dt)
        if self.n_substeps != READINGS * self.per_reading:
            raise ValueError(f"control_dt {config.control_dt} must be {READINGS} readings "
                             f"of {config.reading_dt} s, each whole {self.sim_dt} s steps")
        self.on_hips = config.offset_joint == "hip"

    def default_task(self) -> DarwinTask:
        """Stepping in place on flat ground, unpushed."""
        return DarwinTask.make()

    # ---- pieces ------------------------------------------------------------------
    def _targets(self, d: Any, time: jax.Array, task: DarwinTask, offset: jax.Array
                 ) -> jax.Array:
        """All 20 servo targets: the gait's legs with its feedback, arms and neck held."""
        gyro = self.robot.gyro(d)
        legs = leg_targets(time, task.gait, offset, gyro, self.robot.body_angles(d),
                           self.on_hips)
        return jnp.concatenate([legs, self.robot.upper_body])

    def _physics(self, data: Any, task: DarwinTask, offset: jax.Array, first: jax.Array
                 ) -> tuple[Any, jax.Array, jax.Array]:
        """One RL period of physics: the gait at every step, a reading every 10 ms.
        Returns the data, the summed accelerometer readings and the ankle readings."""
        max_move = self.config.servo_speed * self.sim_dt

        def body(carry, k):
            d, acc = carry
            step = first + k
            time = step.astype(jnp.float32) * self.sim_dt
            target = self._targets(d, time, task, offset)[self.robot.present]
            d = d.replace(ctrl=d.ctrl + jnp.clip(target - d.ctrl, -max_move, max_move))
            d = apply_body_force(d, self.robot.torso, push_force(task.push, step, self.sim_dt))
            d = set_terrain(d, task.terrain, time)
            d = physics.step(self.model, d)
            read = (k + 1) % self.per_reading == 0
            acc = acc + jnp.where(read, self.robot.accelerometer(d), 0.0)
            return (d, acc), self.robot.ankle_pitch(d)

        carry = tied((data, jnp.zeros(3)), (data, task, offset, first))   # one batching pass
        (data, acc), ankles = jax.lax.scan(body, carry,
                                           jnp.arange(self.n_substeps, dtype=jnp.int32))
        return data, acc, ankles[self.per_reading - 1::self.per_reading]

    def _observe(self, pitch: jax.Array, offset: jax.Array, ankles: jax.Array) -> jax.Array:
        return jnp.concatenate([jnp.stack([pitch, offset]), ankles]).astype(jnp.float32)

    # ---- env API -----------------------------------------------------------------
    def reset_env(self, key: jax.Array, task: DarwinTask) -> Start:
        """The gait's stance with the body turned by `task.start_offset` about the
        joints the offset drives (the feet stay where they stand), standing on the board
        as it lies at t = 0 when the ground does not reach the start."""
        del key
        offset = jnp.clip(task.start_offset, -self.config.offset_limit,
                          self.config.offset_limit)
        t = task.terrain
        on_board = t.ground_edge < 0.0             # the feet start on the board
        tilt = jnp.where(on_board, board_angle(t, jnp.zeros(())), 0.0)
        data = self.robot.start(offset, self.on_hips, task.gait, tilt, t.board_hinge)
        data = set_terrain(data, task.terrain, jnp.zeros(()))
        target = self._targets(data, jnp.zeros(()), task, offset)
        data = data.replace(ctrl=target[self.robot.present],
                            qpos=self.robot.with_joints(data.qpos, target))
        ankles = jnp.full(READINGS, self.robot.ankle_pitch_of(target))
        return Start(data=data, obs=self._observe(offset, offset, ankles),
                     info={"offset": offset.astype(jnp.float32)})

    def step_env(self, state: State, action: jax.Array, task: DarwinTask) -> Transition:
        """One RL period: move the offset by the action, run the physics, read the
        averaged body pitch, and score it."""
        c = self.config
        delta = jnp.select([action == 1, action == 2], [c.offset_step, -c.offset_step], 0.0)
        offset = jnp.clip(state.info["offset"] + delta, -c.offset_limit, c.offset_limit)
        data, acc, ankles = self._physics(state.data, task, offset,
                                          state.step * self.n_substeps)
        finite = is_finite(data)
        obs = self._observe(self.robot.pitch_from_accelerometer(acc), offset, ankles)
        time = (state.step + 1).astype(jnp.float32) * self.dt
        points = self.robot.failure_points(data)
        fallen = (self.robot.tilt(data) > c.fall_angle) | (gap(task.terrain, time, points) < 0.0).any()
        goal = (jnp.abs(obs[0]) < c.upright_band) & finite
        distance = jnp.where(finite, self.robot.pelvis_x(data), 0.0)
        finished = (distance >= task.finish_x) & ~fallen & finite
        metrics = {"goal": jnp.maximum(state.metrics["goal"], goal.astype(jnp.float32)),
                   "finished": jnp.maximum(state.metrics["finished"], finished.astype(jnp.float32)),
                   "distance": distance}
        return Transition(data=data, obs=obs, reward=jnp.where(goal, c.reward_goal, c.reward_step),
                          failure=fallen, metrics=metrics,
                          info={"offset": offset.astype(jnp.float32)}, end=c.end_at_goal & goal)


__all__ = ["DarwinConfig", "DarwinEnv", "DarwinTask", "Terrain"]
