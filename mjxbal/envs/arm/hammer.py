"""`arm`: the low-inertia, backdrivable 3-DOF arm hammering a nail (SPEC section 4;
papers/backdrivable-arm-hammer-whiteboard.txt, section V-A).

The end effector, carrying a 0.5 kg weight, starts at rest at (x, z) = (0.1, 0.5) (the
paper puts it there by position control) and must reach the nail region around
(-0.5, 0.05) moving down at a speed inside the task's velocity window. The agent's four
actions switch a constant torque on motor 1 (shoulder pitch) and motor 2 (the belt-
driven elbow) on or off: action a gives motor 1 bit 0 and motor 2 bit 1, so action 0
is both off. Observations are [shoulder pitch, elbow pitch, their rates] (the paper's
state). There is no gravity or friction compensation anywhere.

Two choices the paper leaves open are the task's, so that runs of both readings share
one program: what the velocity window is on (`window_on`: the end effector's z velocity
in m/s, which the paper names twice, or a motor's rate in rad/s, the unit it writes:
the shoulder's or the belt-driven elbow motor's, signed negative in the strike's sense,
since the paper's sign convention is not given and the strike turns both motors
forwards here) and how the energy term of Table III is added (`energy_per_change`: the
paper's eq. 2, -(V1 T1 + V2 T2) in W summed each time the discretised state changes on
the paper's 12-bin grid, no dt; or the work integrated, power x dt, in J). The episode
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
METRICS = ("table", "reached", "in_window", "arrival_velocity", "ee_velocity", "energy",
           "work", "state_changes")
WINDOW_ON = ("end effector z (m/s)", "shoulder motor (rad/s)", "elbow motor (rad/s)")


@struct.dataclass
class HammerTask:
    """The velocity window a strike must hit at arrival, what it is on (an index into
    WINDOW_ON) and how the energy term is added (1: per change of the discretised state,
    the paper's eq. 2; 0: integrated work)."""

    window_low: jax.Array
    window_high: jax.Array
    window_on: jax.Array
    energy_per_change: jax.Array

    @classmethod
    def make(cls, low: Any = -4.25, high: Any = -3.75, window_on: Any = 0,
             energy_per_change: Any = 1.0) -> "HammerTask":
        return cls(jnp.asarray(low, jnp.float32), jnp.asarray(high, jnp.float32),
                   jnp.asarray(window_on, jnp.int32), jnp.asarray(energy_per_change, jnp.float32))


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
    obs_low: tuple[float, ...] = (0.5, -1.0, -15.0, -15.0)   # the state grid's range
    obs_high: tuple[float, ...] = (3.5, 3.0, 15.0, 15.0)
    bins: int = 12                    # the paper's bins per state variable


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
        return Start(data=data, obs=self._observe(data))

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
        obs = self._observe(data)
        power = self.motor_rates(data.qvel) @ torques
        changed = jnp.any(self.state_cell(obs) != self.state_cell(state.obs))
        term = jnp.where(task.energy_per_change > 0, jnp.where(changed, power, 0.0),
                         power * self.dt)
        m = state.metrics
        counts = {"energy": m["energy"] - term, "work": m["work"] - power * self.dt,
                  "state_changes": m["state_changes"] + changed}
        return self._score(state, data, obs, counts, task)

    def motor_rates(self, qvel: jax.Array) -> jax.Array:
        """(motor 1, motor 2) rates: the elbow motor turns with the forearm's absolute
        angle (the belt from the shoulder)."""
        return jnp.stack([qvel[1], qvel[1] + qvel[2]])

    def state_cell(self, obs: jax.Array) -> jax.Array:
        """The cell of each state variable on the paper's grid (`bins` per variable)."""
        c = self.config
        low, high = jnp.asarray(c.obs_low), jnp.asarray(c.obs_high)
        return jnp.clip(jnp.floor((obs - low) / (high - low) * c.bins), 0, c.bins - 1)

    def _observe(self, data: Any) -> jax.Array:
        return jnp.concatenate([data.qpos[1:3], data.qvel[1:3]])

    def _score(self, state: State, data: Any, obs: jax.Array, counts: dict[str, jax.Array],
               task: HammerTask) -> Transition:
        """The arrival test: the nail region reached (inside the window or not), the
        table touched or the step cap passed without it (a miss); Table III's rewards."""
        c = self.config
        pos = data.sensordata[self.ee_pos:self.ee_pos + 3]
        vz = data.sensordata[self.ee_vel + 2]
        speed = jnp.concatenate([vz[None], -self.motor_rates(data.qvel)])[task.window_on]
        reached = (jnp.hypot(pos[0] - c.target[0], pos[2] - c.target[1]) < c.target_radius)
        table = pos[2] < 0.0
        missed = (table & ~reached) | ((state.step + 1 >= self.max_steps) & ~reached)
        in_window = reached & (speed >= task.window_low) & (speed <= task.window_high)
        hit_reward = (jnp.where(in_window, c.reward_in_window, c.reward_outside_window)
                      + counts["energy"])
        reward = jnp.where(reached, hit_reward, jnp.where(missed, c.reward_missed, 0.0))
        metrics = {"table": table & ~reached, "reached": reached, "in_window": in_window,
                   "arrival_velocity": jnp.where(reached, speed, 0.0),
                   "ee_velocity": jnp.where(reached, vz, 0.0), **counts}
        return Transition(data=data, obs=obs, reward=reward, failure=missed, metrics=metrics,
                          end=reached)
