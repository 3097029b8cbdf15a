"""`arm`: the low-inertia, backdrivable 3-DOF arm hammering a nail (SPEC section 4;
papers/backdrivable-arm-hammer-whiteboard.txt, section V-A).

The end effector, carrying a 0.5 kg weight, starts at rest at (x, z) = (0.1, 0.5) (the
paper puts it there by position control) and must reach the nail region around
(-0.5, 0.05) moving down at a speed inside the task's velocity window. The agent's four
actions switch a constant torque on motor 1 (shoulder pitch) and motor 2 (the belt-
driven elbow) on or off: action a gives motor 1 bit 0 and motor 2 bit 1, so action 0
is both off. Observations are [shoulder pitch, elbow pitch, their rates] (the paper's
state). There is no gravity or friction compensation anywhere.

The window is on the end effector's vertical velocity at arrival, in m/s: the paper
calls it "the z-axis velocity of the end effector" twice and writes rad/s once, and a
linear velocity of -4 m/s is what a 0.5 m arm swung down reaches here. The episode
also ends, as a miss, when the end effector goes below the table (z < 0), which the
real arm could not pass; the paper's 3000-step cap ends the rest.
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
from mjxbal.envs.contract import Discrete, Env, Start, State, Transition

UPPER_ARM, FOREARM = 0.223, 0.290   # m
PITCH_AXIS_HEIGHT = 0.055           # m above the base: the shoulder link
METRICS = ("table", "reached", "in_window", "arrival_velocity", "energy")


@struct.dataclass
class HammerTask:
    """The velocity window (m/s, end effector z at arrival) a strike must hit."""

    window_low: jax.Array
    window_high: jax.Array

    @classmethod
    def make(cls, low: Any = -4.25, high: Any = -3.75) -> "HammerTask":
        return cls(jnp.asarray(low, jnp.float32), jnp.asarray(high, jnp.float32))


@dataclasses.dataclass(frozen=True)
class ArmConfig:
    """Task settings: the paper's start, target, step cap and Table III rewards; the
    torque, the control period, the nail region's size and the observation ranges are
    ours (the paper gives none)."""

    control_dt: float = 0.003         # s: the arm's command period in the paper
    max_steps: int = 3000             # the paper's step cap
    torque: float = 4.0               # N·m when a motor is on: about the gravity torque
                                      # of the outstretched arm and its weight (3.9 N·m)
    start: tuple[float, float] = (0.1, 0.5)
    target: tuple[float, float] = (-0.5, 0.05)
    target_radius: float = 0.03       # m
    reward_in_window: float = 3000.0
    reward_outside_window: float = -10.0
    reward_missed: float = -3000.0
    obs_low: tuple[float, ...] = (0.5, -1.0, -15.0, -15.0)   # the 12-bin grid's range
    obs_high: tuple[float, ...] = (3.5, 3.0, 15.0, 15.0)


def elbow_up_ik(x: float, z: float) -> tuple[float, float]:
    """(shoulder pitch, elbow pitch) putting the end effector at (x, z), elbow bent
    counter-clockwise."""
    dz = z - PITCH_AXIS_HEIGHT
    cos_elbow = (x * x + dz * dz - UPPER_ARM ** 2 - FOREARM ** 2) / (2 * UPPER_ARM * FOREARM)
    if not -1.0 <= cos_elbow <= 1.0:
        raise ValueError(f"({x}, {z}) is out of the arm's reach")
    elbow = float(np.arccos(cos_elbow))
    shoulder = float(np.arctan2(dz, x) - np.arctan2(FOREARM * np.sin(elbow),
                                                    UPPER_ARM + FOREARM * np.cos(elbow)))
    return shoulder, elbow


def end_effector(q: Any) -> Any:
    """(x, z) of the end effector for (..., [shoulder pitch, elbow pitch, ...]) angles."""
    lib = jnp if isinstance(q, jax.Array) else np
    s, e = q[..., 0], q[..., 1]
    x = UPPER_ARM * lib.cos(s) + FOREARM * lib.cos(s + e)
    z = PITCH_AXIS_HEIGHT + UPPER_ARM * lib.sin(s) + FOREARM * lib.sin(s + e)
    return lib.stack([x, z], axis=-1)


class ArmEnv(Env[HammerTask]):
    """The hammering env; `task` is a `HammerTask`; the action is one of the 4 on/off
    combinations of the two motors (`motor_torques`), 0 = both off."""

    name = "arm"
    config_type = ArmConfig
    observation_size = 4
    action_spec = Discrete(4)
    metric_names = METRICS

    def __init__(self, config: ArmConfig = ArmConfig()):
        self.config = config
        self.mj_model, self.model = base.load_model("arm.xml")
        m = self.mj_model
        self.set_timing(config.control_dt, max_steps=config.max_steps)
        self.failure_reward = config.reward_missed
        self.ee_pos = int(m.sensor_adr[m.sensor("ee_pos").id])
        self.ee_vel = int(m.sensor_adr[m.sensor("ee_vel").id])
        d = mujoco.MjData(m)
        d.qpos[1:3] = elbow_up_ik(*config.start)
        mujoco.mj_forward(m, d)
        self.standing = base.put_data(m, d)

    def default_task(self) -> HammerTask:
        return HammerTask.make()

    def reset_env(self, key: jax.Array, task: HammerTask) -> Start:
        """At rest at the start pose (nothing random: the robot is put there)."""
        del key, task
        data = self.standing
        return Start(data=data, obs=jnp.concatenate([data.qpos[1:3], data.qvel[1:3]]))

    def motor_torques(self, action: jax.Array) -> jax.Array:
        """(motor 1, motor 2) torques of a discrete action."""
        bits = jnp.stack([action % 2, action // 2]).astype(jnp.float32)
        return self.config.torque * bits

    def step_env(self, state: State, action: jax.Array, task: HammerTask) -> Transition:
        """One command period with the action's motor torques, then the arrival test."""
        torques = self.motor_torques(action)
        ctrl = jnp.concatenate([torques, jnp.zeros(1)])
        data = base.substeps(self.model, state.data, self.n_substeps,
                             lambda d, k: d.replace(ctrl=ctrl), state.step * self.n_substeps)
        qd = data.qvel
        # the elbow motor turns with the forearm's absolute angle (belt from the shoulder)
        power = qd[1] * torques[0] + (qd[1] + qd[2]) * torques[1]
        energy = state.metrics["energy"] - power * self.dt
        return self._score(state, data, energy, task)

    def _score(self, state: State, data: Any, energy: jax.Array, task: HammerTask) -> Transition:
        """The arrival test: the nail region reached (inside the window or not), the
        table touched or the step cap passed without it (a miss); Table III's rewards."""
        c = self.config
        pos = data.sensordata[self.ee_pos:self.ee_pos + 3]
        vz = data.sensordata[self.ee_vel + 2]
        reached = (jnp.hypot(pos[0] - c.target[0], pos[2] - c.target[1]) < c.target_radius)
        table = pos[2] < 0.0
        missed = (table & ~reached) | ((state.step + 1 >= self.max_steps) & ~reached)
        in_window = reached & (vz >= task.window_low) & (vz <= task.window_high)
        hit_reward = jnp.where(in_window, c.reward_in_window, c.reward_outside_window) + energy
        reward = jnp.where(reached, hit_reward, jnp.where(missed, c.reward_missed, 0.0))
        metrics = {"table": table & ~reached, "reached": reached, "in_window": in_window,
                   "arrival_velocity": jnp.where(reached, vz, 0.0), "energy": energy}
        return Transition(data=data, obs=jnp.concatenate([data.qpos[1:3], data.qvel[1:3]]),
                          reward=reward, failure=missed, metrics=metrics, end=reached)
