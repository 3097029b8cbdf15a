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
from mjxbal.envs.arm import PITCH_AXIS_HEIGHT, UPPER_ARM
from mjxbal.envs.contract import State

TOOL = 0.29 + 0.02 + 0.015   # m from the elbow to the eraser's face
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


class WhiteboardEnv:
    """The erasing env (meets `contract.Env`; continuous action, `num_actions` 0)."""

    name = "arm_whiteboard"
    observation_size = len(STATE_NAMES)
    action_size = 4
    num_actions = 0
    metric_names: tuple[str, ...] = ()

    def __init__(self, config: WhiteboardConfig = WhiteboardConfig()):
        self.config = config
        self.mj_model, self.model = base.load_model("arm_whiteboard.xml")
        m = self.mj_model
        self.dt = float(m.opt.timestep)
        self.n_substeps = round(config.control_dt / self.dt)
        self.max_steps = round(config.episode_time / config.control_dt)
        self.sensor = m.site("ft_sensor").id
        self.force_adr = int(m.sensor_adr[m.sensor("ft_force").id])
        self.torque_adr = int(m.sensor_adr[m.sensor("ft_torque").id])
        d = mujoco.MjData(m)
        d.qpos[1:3] = pitch_ik(BOARD_X - 0.02, config.height)  # 2 cm off the board
        mujoco.mj_forward(m, d)
        self.standing = base.put_data(m, d)

    @property
    def control_dt(self) -> float:
        return self.config.control_dt

    def default_task(self) -> WipeTask:
        return WipeTask.make()

    def observe(self, data: Any) -> jax.Array:
        """The paper's x (see STATE_NAMES)."""
        force_world = data.site_xmat[self.sensor] @ data.sensordata[self.force_adr:self.force_adr + 3]
        torque = data.sensordata[self.torque_adr:self.torque_adr + 3]
        return jnp.concatenate([data.qpos[:3], data.qfrc_actuator[:3], torque,
                                force_world[:1]]).astype(jnp.float32)

    def reset(self, key: jax.Array, task: WipeTask) -> State:
        del key, task
        zero = jnp.zeros((), jnp.float32)
        return State(data=self.standing, obs=self.observe(self.standing), reward=zero, done=zero,
                     failed=zero, nonfinite=zero, step=jnp.zeros((), jnp.int32))

    def yaw(self, task: WipeTask, physics_step: jax.Array) -> jax.Array:
        t = physics_step.astype(jnp.float32) * self.dt
        return task.yaw_amplitude * jnp.sin(2 * jnp.pi * task.yaw_frequency * t)

    def step(self, state: State, action: jax.Array, task: WipeTask) -> State:
        """One command period: the PD on the target angles plus the torques, the yaw on
        its sinusoid."""
        c = self.config

        def before(d, k):
            tau = c.kp * (action[:2] - d.qpos[1:3]) - c.kd * d.qvel[1:3] + action[2:]
            return d.replace(ctrl=jnp.stack([tau[0] - tau[1], tau[1], self.yaw(task, k)]))

        data = base.substeps(self.model, state.data, self.n_substeps, before,
                             state.step * self.n_substeps)
        finite = base.is_finite(data)
        step = state.step + 1
        f = lambda x: jnp.asarray(x, jnp.float32)  # noqa: E731
        done = (~finite) | (step >= self.max_steps)
        return State(data=data, obs=jnp.where(finite, self.observe(data), 0.0), reward=f(0.0),
                     done=f(done), failed=f(~finite),
                     nonfinite=jnp.maximum(state.nonfinite, f(~finite)), step=step)


def make(**overrides: Any) -> WhiteboardEnv:
    """The whiteboard env; keyword arguments override `WhiteboardConfig` fields."""
    return WhiteboardEnv(dataclasses.replace(WhiteboardConfig(), **overrides))
