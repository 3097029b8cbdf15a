"""`hoap2`: a free-standing HOAP-2-class humanoid whose right arm is taught a
whiteboard-cleaning skill by hand while its lower body balances (SPEC section 5;
papers/hoap2-kinesthetic-teaching.txt).

Three envs over one base (`Hoap2Env`), which differ in what the right arm does and what
force acts on the hand, each a compiled program of its own:

- `Hoap2Stand` ("hoap2"): the right arm held; a push on the chest and/or a force on the
  hand growing at `task.pull` N/s. The sweep and the largest-pull test run this.
- `Hoap2Teach` ("hoap2_teach"): the demonstration. The teacher (an external force on the
  hand) pulls the sponge along `task.path` on the board while pressing it on with
  `task.force`; the arm runs the active compliance controller.
- `Hoap2Reproduce` ("hoap2_reproduce"): hybrid position/force control of a learned
  trajectory: along the board, inverse kinematics puts the sponge on `task.path`; along
  its normal the arm presses with `task.force` plus ZMP feedback (the force that brings
  the ZMP back to the soles' middle); the ankles lean the body so that it can carry the
  force (the static lean for it: the ankle regulator). The force the hand exerts is then
  estimated from the feet alone (`force_from_feet`) and compared with the board's true
  contact force.

In all three the lower body balances, and the action chooses how: `Discrete(2)`, 0 = the
ankle strategy alone, 1 = ankle + hip (`balance`). Every control step (`dt`) the env
reports obs = [sponge in the board's frame (u, v, n), the board's true normal force, the
force estimated from the feet, the ZMP and the CoM relative to the ankles' midpoint (x, y
each), the hip weight w, the forward and leftward lean]: the demonstration's record and
the figures' traces.
"""
from __future__ import annotations

import abc
import dataclasses
from typing import Any

import jax
import jax.numpy as jnp
import mujoco
from flax import struct

from mjxbal.envs import base
from mjxbal.envs.contract import Discrete, Env, Start, State, Transition, is_finite
from mjxbal.envs.hoap2 import arm as hoap2_arm
from mjxbal.envs.hoap2.arm import ArmGains
from mjxbal.envs.hoap2.balance import GRAVITY, BalanceGains, ankle_mid, hip_weight, lean, lower_body
from mjxbal.envs.hoap2.model import SOLE_AHEAD, Hoap2Model
from mjxbal.envs.push import PushTask, push_force

OBS_NAMES = ("u", "v", "n", "force_true", "force_feet", "zmp_x", "zmp_y", "com_x", "com_y",
             "hip_weight", "lean_fwd", "lean_left")
FAR_BOARD = (5.0, 0.0, 0.3, 0.0)   # out of reach: no board


@struct.dataclass
class Hoap2Task:
    """One episode: a push on the chest, a force on the hand growing at `pull` N/s (3,),
    the board's pose (x, y, z of its face's origin, yaw), and a path on it (P, 3: u, v,
    n) with its normal force (P,) taking `duration` s."""

    push: PushTask
    pull: jax.Array
    board: jax.Array
    path: jax.Array
    force: jax.Array
    duration: jax.Array

    @classmethod
    def make(cls, push: PushTask | None = None, pull: Any = (0.0, 0.0, 0.0),
             board: Any = FAR_BOARD, path: Any = None, force: Any = None,
             duration: Any = 1.0) -> "Hoap2Task":
        f = lambda x: jnp.asarray(x, jnp.float32)  # noqa: E731
        path = jnp.zeros((2, 3)) if path is None else path
        force = jnp.zeros(f(path).shape[0]) if force is None else force
        return cls(push=PushTask.make() if push is None else push, pull=f(pull),
                   board=f(board), path=f(path), force=f(force), duration=f(duration))


@dataclasses.dataclass(frozen=True)
class Hoap2Config:
    control_dt: float = 0.02
    episode_time: float = 3.0
    max_steps: int | None = None      # control steps: overrides episode_time when given
    max_tilt: float = 1.0          # rad of pelvis tilt that counts as a fall
    zmp_feedback: float = 1.0      # share of the ZMP-recentring force added, reproducing
    balance: BalanceGains = BalanceGains()
    arm: ArmGains = ArmGains()


class Hoap2Env(Env[Hoap2Task]):
    """What the three `hoap2` envs share: the model, the lower body's balance, the
    sensing, the push and the fall test. A subclass gives the right arm's torques and
    the force on the hand (`arm_torques`, `hand_force`)."""

    name = "hoap2"
    config_type = Hoap2Config
    action_spec = Discrete(2)      # 0: ankle strategy alone, 1: ankle + hip
    observation_size = len(OBS_NAMES)
    metric_names = ("peak_hip_weight",)

    def __init__(self, config: Hoap2Config = Hoap2Config()):
        self.config = config
        self.robot = r = Hoap2Model()
        self.mj_model, self.model = r.mj_model, r.model
        self.set_timing(config.control_dt, config.episode_time, config.max_steps)
        d = mujoco.MjData(self.mj_model)
        d.qpos[:] = r.qpos_stance
        mujoco.mj_forward(self.mj_model, d)
        self.standing = base.put_data(self.mj_model, d)

    def default_task(self) -> Hoap2Task:
        return Hoap2Task.make()

    # ---- sensing ---------------------------------------------------------------
    def force_from_feet(self, data, board: jax.Array) -> jax.Array:
        """The normal force the hand exerts on the board, from the feet alone: the
        quasi-static moment balance about the ZMP (weight times the CoM's offset from
        the ZMP toward the board = force times the hand's height)."""
        r = self.robot
        com, _ = r.com(data)
        p, _ = r.zmp(data)
        height = jnp.maximum(r.sponge(data)[2], 0.05)
        return r.mass * GRAVITY * jnp.dot(com[:2] - p, _into(board)) / height

    def observe(self, data, task: Hoap2Task, w: jax.Array) -> jax.Array:
        r = self.robot
        mid = ankle_mid(r, data)
        com, _ = r.com(data)
        p, _ = r.zmp(data)
        angle, _, _ = lean(r, data)
        return jnp.concatenate([hoap2_arm.to_board(r.sponge(data), task.board),
                                jnp.stack([r.board_contact_force(data),
                                           self.force_from_feet(data, task.board)]),
                                p - mid[:2], com[:2] - mid[:2], w[None], angle])

    # ---- control ---------------------------------------------------------------
    def _press(self, task: Hoap2Task, t: jax.Array) -> jax.Array:
        return hoap2_arm.path_at(task.force[:, None], task.duration, t)[0][0]

    def lean_offset(self, data, task: Hoap2Task, t: jax.Array) -> jax.Array | None:
        """Where the ankles hold the lean, (2,) rad forward and leftward; None: the
        stance's own."""
        return None

    @abc.abstractmethod
    def arm_torques(self, data, task: Hoap2Task, t: jax.Array) -> jax.Array:
        """The right arm's actuator torques."""

    @abc.abstractmethod
    def hand_force(self, data, task: Hoap2Task, t: jax.Array) -> jax.Array:
        """The external force (3,) on the hand, N, world frame."""

    def _ctrl(self, data, task: Hoap2Task, hip: jax.Array, t: jax.Array) -> jax.Array:
        c, r = self.config, self.robot
        tau, _ = lower_body(r, data, c.balance, hip, self.lean_offset(data, task, t))
        tau = tau.at[r.arm_act].set(self.arm_torques(data, task, t))
        return jnp.clip(tau, -9.0, 9.0)

    def _before(self, task: Hoap2Task, hip: jax.Array):
        r = self.robot

        def before(d, k):
            t = k.astype(jnp.float32) * self.sim_dt
            tau = self._ctrl(d, task, hip, t)
            xfrc = jnp.zeros_like(d.xfrc_applied)
            xfrc = xfrc.at[r.chest, :3].set(push_force(task.push, k, self.sim_dt))
            xfrc = xfrc.at[r.hand_body, :3].add(self.hand_force(d, task, t))
            return d.replace(ctrl=tau, xfrc_applied=xfrc)
        return before

    # ---- env API ---------------------------------------------------------------
    def reset_env(self, key: jax.Array, task: Hoap2Task) -> Start:
        """Standing in the stance, the board placed where the task says."""
        del key
        pos, quat = hoap2_arm.board_pose(task.board)
        m = self.robot.board_mocap
        data = self.standing.replace(mocap_pos=self.standing.mocap_pos.at[m].set(pos),
                                     mocap_quat=self.standing.mocap_quat.at[m].set(quat))
        return Start(data=data, obs=self.observe(data, task, jnp.zeros(())))

    def step_env(self, state: State, action: jax.Array, task: Hoap2Task) -> Transition:
        """One control period of the controllers at the physics rate, the hip strategy
        on where `action` is 1; a fall (a failure body at the floor or the pelvis tilted
        past `max_tilt`) ends the episode."""
        hip = action.astype(jnp.float32)
        data = base.substeps(self.model, state.data, self.n_substeps, self._before(task, hip),
                             state.step * self.n_substeps)
        r = self.robot
        w = hip_weight(r, data, self.config.balance, hip)
        tilt = jnp.abs(base.tilt_angles(data.xmat[r.pelvis])).max()
        fell = (r.failure_gap(data) <= 0.0) | (tilt > self.config.max_tilt)
        peak = jnp.maximum(state.metrics["peak_hip_weight"], jnp.where(is_finite(data), w, 0.0))
        return Transition(data=data, obs=self.observe(data, task, w), reward=1.0 - fell,
                          failure=fell, metrics={"peak_hip_weight": peak})


class Hoap2Stand(Hoap2Env):
    """Standing, the right arm held, pushed on the chest and/or pulled on the hand."""

    def arm_torques(self, data, task: Hoap2Task, t: jax.Array) -> jax.Array:
        return hoap2_arm.hold(self.robot, data, self.config.arm)

    def hand_force(self, data, task: Hoap2Task, t: jax.Array) -> jax.Array:
        return task.pull * t


class Hoap2Teach(Hoap2Env):
    """The demonstration: the teacher's force on the compliant arm along the path."""

    name = "hoap2_teach"

    def arm_torques(self, data, task: Hoap2Task, t: jax.Array) -> jax.Array:
        return hoap2_arm.compliant(self.robot, data, self.config.arm)

    def hand_force(self, data, task: Hoap2Task, t: jax.Array) -> jax.Array:
        local, local_vel = hoap2_arm.path_at(task.path, task.duration, t)
        _, axes = hoap2_arm.board_frame(task.board)
        return hoap2_arm.teacher_force(self.robot, data, self.config.arm,
                                       hoap2_arm.from_board(local, task.board),
                                       axes @ local_vel, self._press(task, t), axes[:, 2])


class Hoap2Reproduce(Hoap2Env):
    """Reproduction by hybrid position/force control, the ankles leaning for the force."""

    name = "hoap2_reproduce"

    def lean_offset(self, data, task: Hoap2Task, t: jax.Array) -> jax.Array:
        """The ankle regulator's static lean, at which the weight's moment about the
        soles' middle balances the reference force at the hand's height."""
        r = self.robot
        _, _, com_height = lean(r, data)
        offset = self._press(task, t) * r.sponge(data)[2] / (r.mass * GRAVITY)
        return jnp.stack([jnp.arctan2(offset, com_height), 0.0])

    def hand_command(self, data, task: Hoap2Task, t: jax.Array) -> jax.Array:
        """The normal force the arm presses with: the reference plus ZMP feedback (a ZMP
        off the soles' middle toward the board asks for the force that would bring it
        back, which keeps the lean balanced while the reference changes)."""
        r = self.robot
        p, _ = r.zmp(data)
        into = _into(task.board)
        mid = ankle_mid(r, data)[:2] + SOLE_AHEAD * into
        error = jnp.dot(p - mid, into)
        extra = self.config.zmp_feedback * r.mass * GRAVITY * error / r.sponge(data)[2]
        return jnp.maximum(self._press(task, t) + extra, 0.0)

    def arm_torques(self, data, task: Hoap2Task, t: jax.Array) -> jax.Array:
        local, local_vel = hoap2_arm.path_at(task.path, task.duration, t)
        return hoap2_arm.hybrid(self.robot, data, self.config.arm, local, local_vel,
                                self.hand_command(data, task, t), task.board)

    def hand_force(self, data, task: Hoap2Task, t: jax.Array) -> jax.Array:
        return jnp.zeros(3)


def _into(board: jax.Array) -> jax.Array:
    """The horizontal unit vector (2,) from the robot into the board's face."""
    _, axes = hoap2_arm.board_frame(board)
    return -axes[:2, 2]

