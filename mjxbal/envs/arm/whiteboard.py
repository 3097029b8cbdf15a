"""`arm` erasing a whiteboard (SPEC section 4; papers/backdrivable-arm-hammer-whiteboard.txt,
section V-B): the shoulder yaw follows a sinusoid (a position servo) while the shoulder
and elbow pitch, torque-driven, must keep the eraser pressed on the vertical board.

The state is the paper's x: joint angles (yaw, shoulder pitch, elbow pitch), the joint
torques the motors exert, the wrist sensor's torque (3, in its frame) and the force the
eraser presses on the board (the sensor force's component along the board normal, N).
The action is the paper's u: target angles (shoulder, elbow pitch) and joint torques
(shoulder, elbow pitch), which a joint-space PD plus the torques turns into motor
commands at the physics rate: motor 2 drives the elbow through the belt, so motor 1
gives the shoulder torque less the elbow's. There is no reward: the task is measured.
"""
from __future__ import annotations

import dataclasses
from typing import Any

import jax
import jax.numpy as jnp
import mujoco
import numpy as np
from flax import struct

from mjxbal.envs import base
from mjxbal.envs.arm.hammer import PITCH_AXIS_HEIGHT, UPPER_ARM
from mjxbal.envs.contract import Box, Env, Start, State, Transition

TOOL = 0.29 + 0.02 + 0.015   # m from the elbow to the eraser's face
PEAK_TORQUE = 24.8           # N·m, the motors' peak
# u = (shoulder, elbow target angle, rad; shoulder, elbow torque, N·m), within the
# shoulder's working range, the elbow joint's range and the motors' peak torque
ACTION_LOW = (-1.57, -2.8, -PEAK_TORQUE, -PEAK_TORQUE)
ACTION_HIGH = (1.57, 2.8, PEAK_TORQUE, PEAK_TORQUE)
BOARD_X = 0.35               # m: the board's plane
STATE_NAMES = ("yaw", "shoulder_pitch", "elbow_pitch", "yaw_torque", "shoulder_torque",
               "elbow_torque", "sensor_torque_x", "sensor_torque_y", "sensor_torque_z",
               "normal_force")


@struct.dataclass
class WipeTask:
    """The yaw sweep: amplitude (rad) and frequency (Hz)."""

    yaw_amplitude: jax.Array
    yaw_frequency: jax.Array

    @classmethod
    def make(cls, amplitude: Any = 0.3, frequency: Any = 0.33) -> "WipeTask":
        return cls(jnp.asarray(amplitude, jnp.float32), jnp.asarray(frequency, jnp.float32))


@dataclasses.dataclass(frozen=True)
class WhiteboardConfig:
    """The command period is the paper's; the rest is ours."""

    control_dt: float = 0.003     # s
    episode_time: float = 3.0     # s
    max_steps: int | None = None      # control steps: overrides episode_time when given
    kp: float = 30.0              # N·m/rad of the joint-space PD on the target angles
    kd: float = 1.0               # N·m·s/rad
    height: float = 0.3           # m: where on the board the eraser works


def pitch_ik(radial: Any, z: Any) -> tuple[Any, Any]:
    """(shoulder, elbow) pitch putting the eraser's face at `radial` m from the yaw axis
    and `z` m high, elbow bent counter-clockwise (numpy or JAX)."""
    lib = jnp if isinstance(radial, jax.Array) or isinstance(z, jax.Array) else np
    dz = z - PITCH_AXIS_HEIGHT
    c = (radial * radial + dz * dz - UPPER_ARM ** 2 - TOOL ** 2) / (2 * UPPER_ARM * TOOL)
    elbow = lib.arccos(lib.clip(c, -1.0, 1.0))
    shoulder = lib.arctan2(dz, radial) - lib.arctan2(TOOL * lib.sin(elbow),
                                                     UPPER_ARM + TOOL * lib.cos(elbow))
    return shoulder, elbow


class WhiteboardEnv(Env[WipeTask]):
    """The erasing env; `task` is a `WipeTask`; the action is the paper's u, continuous
    (4,): target angles then torques of the shoulder and elbow pitch (clipped to
    `action_spec`'s bounds)."""

    name = "arm_whiteboard"
    config_type = WhiteboardConfig
    observation_size = len(STATE_NAMES)
    action_spec = Box((4,), ACTION_LOW, ACTION_HIGH)
    metric_names: tuple[str, ...] = ()

    def __init__(self, config: WhiteboardConfig = WhiteboardConfig()):
        self.config = config
        self.mj_model, self.model = base.load_model("arm_whiteboard.xml")
        m = self.mj_model
        self.set_timing(config.control_dt, config.episode_time, config.max_steps)
        self.sensor = m.site("ft_sensor").id
        self.force_adr = int(m.sensor_adr[m.sensor("ft_force").id])
        self.torque_adr = int(m.sensor_adr[m.sensor("ft_torque").id])
        d = mujoco.MjData(m)
        d.qpos[1:3] = pitch_ik(BOARD_X - 0.02, config.height)  # 2 cm off the board
        mujoco.mj_forward(m, d)
        self.standing = base.put_data(m, d)

    def default_task(self) -> WipeTask:
        return WipeTask.make()

    def observe(self, data: Any) -> jax.Array:
        """The paper's x (see STATE_NAMES)."""
        force_world = data.site_xmat[self.sensor] @ data.sensordata[self.force_adr:self.force_adr + 3]
        torque = data.sensordata[self.torque_adr:self.torque_adr + 3]
        return jnp.concatenate([data.qpos[:3], data.qfrc_actuator[:3], torque,
                                force_world[:1]]).astype(jnp.float32)

    def reset_env(self, key: jax.Array, task: WipeTask) -> Start:
        del key, task
        return Start(data=self.standing, obs=self.observe(self.standing))

    def yaw(self, task: WipeTask, physics_step: jax.Array) -> jax.Array:
        t = physics_step.astype(jnp.float32) * self.sim_dt
        return task.yaw_amplitude * jnp.sin(2 * jnp.pi * task.yaw_frequency * t)

    def step_env(self, state: State, action: jax.Array, task: WipeTask) -> Transition:
        """One command period: the PD on the target angles plus the torques, the yaw on
        its sinusoid. There is no reward and no failure but non-finite physics."""
        c = self.config
        action = jnp.clip(action, jnp.asarray(ACTION_LOW), jnp.asarray(ACTION_HIGH))

        def before(d, k):
            tau = c.kp * (action[:2] - d.qpos[1:3]) - c.kd * d.qvel[1:3] + action[2:]
            return d.replace(ctrl=jnp.stack([tau[0] - tau[1], tau[1], self.yaw(task, k)]))

        data = base.substeps(self.model, state.data, self.n_substeps, before,
                             state.step * self.n_substeps)
        return Transition(data=data, obs=self.observe(data), reward=0.0, failure=False)
