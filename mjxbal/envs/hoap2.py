"""`hoap2`: a free-standing HOAP-2-class humanoid whose right arm is taught a
whiteboard-cleaning skill by hand while its lower body balances (SPEC section 5;
papers/hoap2-kinesthetic-teaching.txt).

The env has three modes (`Hoap2Config.mode`, one compiled program each):

- "stand": the right arm held; a push on the chest and/or a force on the hand growing
  at `task.pull` N/s; the lower body balances (ankle strategy, plus the hip strategy
  where `task.hip` is 1). The sweep and the largest-pull test run this.
- "teach": the demonstration. The teacher (an external force on the hand) pulls the
  sponge along `task.path` on the board while pressing it on with `task.force`; the arm
  runs the active compliance controller, the lower body balances.
- "reproduce": hybrid position/force control of a learned trajectory: along the board,
  inverse kinematics puts the sponge on `task.path`; along its normal the arm presses
  with `task.force` plus ZMP feedback (the force that brings the ZMP back to the soles'
  middle); the ankles lean the body so that it can carry the force (the static lean
  for it: the ankle regulator); the lateral axis keeps the ankle strategy. The force the
  hand exerts is then estimated from the feet alone (`force_from_feet`) and compared with
  the board's true contact force.

Every control step (`control_dt`) the env reports obs = [sponge in the board's frame
(u, v, n), the board's true normal force, the force estimated from the feet, the ZMP and
the CoM relative to the ankles' midpoint (x, y each), the hip weight w, the forward and
leftward lean]: the demonstration's record and the figures' traces.
"""
from __future__ import annotations

import dataclasses
from typing import Any

import jax
import jax.numpy as jnp
import mujoco
from flax import struct

from mjxbal.envs import base, hoap2_arm
from mjxbal.envs.contract import State
from mjxbal.envs.hoap2_arm import ArmGains
from mjxbal.envs.hoap2_balance import GRAVITY, BalanceGains, ankle_mid, hip_weight, lean, lower_body
from mjxbal.envs.hoap2_model import SOLE_AHEAD, Hoap2Model
from mjxbal.envs.push import PushTask, push_force

MODES = ("stand", "teach", "reproduce")
OBS_NAMES = ("u", "v", "n", "force_true", "force_feet", "zmp_x", "zmp_y", "com_x", "com_y",
             "hip_weight", "lean_fwd", "lean_left")
FAR_BOARD = (5.0, 0.0, 0.3, 0.0)   # out of reach: no board


@struct.dataclass
class Hoap2Task:
    """One episode: a push on the chest, the hip strategy on (1) or off (0), a force on
    the hand growing at `pull` N/s (3,), the board's pose (x, y, z of its face's
    origin, yaw), and a path on it (P, 3: u, v, n) with its normal force (P,) taking
    `duration` s."""

    push: PushTask
    hip: jax.Array
    pull: jax.Array
    board: jax.Array
    path: jax.Array
    force: jax.Array
    duration: jax.Array

    @classmethod
    def make(cls, push: PushTask | None = None, hip: Any = 1.0, pull: Any = (0.0, 0.0, 0.0),
             board: Any = FAR_BOARD, path: Any = None, force: Any = None,
             duration: Any = 1.0) -> "Hoap2Task":
        f = lambda x: jnp.asarray(x, jnp.float32)  # noqa: E731
        path = jnp.zeros((2, 3)) if path is None else path
        force = jnp.zeros(f(path).shape[0]) if force is None else force
        return cls(push=PushTask.make() if push is None else push, hip=f(hip), pull=f(pull),
                   board=f(board), path=f(path), force=f(force), duration=f(duration))


@dataclasses.dataclass(frozen=True)
class Hoap2Config:
    mode: str = "stand"
    control_dt: float = 0.02
    episode_time: float = 3.0
    max_tilt: float = 1.0          # rad of pelvis tilt that counts as a fall
    zmp_feedback: float = 1.0      # share of the ZMP-recentring force added, reproducing
    balance: BalanceGains = BalanceGains()
    arm: ArmGains = ArmGains()


class Hoap2Env:
    """The `hoap2` env (meets `contract.Env`); `task` is a `Hoap2Task`."""

    name = "hoap2"
    num_actions = 1
    observation_size = len(OBS_NAMES)
    metric_names = ("peak_hip_weight",)

    def __init__(self, config: Hoap2Config = Hoap2Config()):
        if config.mode not in MODES:
            raise ValueError(f"unknown hoap2 mode {config.mode!r}; known: {', '.join(MODES)}")
        self.config = config
        self.robot = r = Hoap2Model()
        self.mj_model, self.model, self.dt = r.mj_model, r.model, r.dt
        self.n_substeps = int(round(config.control_dt / self.dt))
        self.max_steps = int(round(config.episode_time / config.control_dt))
        d = mujoco.MjData(self.mj_model)
        d.qpos[:] = r.qpos_stance
        mujoco.mj_forward(self.mj_model, d)
        self.standing = base.put_data(self.mj_model, d)

    @property
    def control_dt(self) -> float:
        return self.config.control_dt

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
    def _lean_for_force(self, data, task: Hoap2Task, t: jax.Array) -> jax.Array:
        """The forward lean (rad, a `lean_offset`): the ankle regulator's static lean, at
        which the weight's moment about the soles' middle balances the reference force
        at the hand's height."""
        r = self.robot
        _, _, com_height = lean(r, data)
        offset = self._press(task, t) * r.sponge(data)[2] / (r.mass * GRAVITY)
        return jnp.stack([jnp.arctan2(offset, com_height), 0.0])

    def _hand_force_command(self, data, task: Hoap2Task, t: jax.Array) -> jax.Array:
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

    def _press(self, task: Hoap2Task, t: jax.Array) -> jax.Array:
        return hoap2_arm.path_at(task.force[:, None], task.duration, t)[0][0]

    def _ctrl(self, data, task: Hoap2Task, t: jax.Array) -> jax.Array:
        c, r = self.config, self.robot
        offset = self._lean_for_force(data, task, t) if c.mode == "reproduce" else None
        tau, _ = lower_body(r, data, c.balance, task.hip, offset)
        if c.mode == "stand":
            arm = hoap2_arm.hold(r, data, c.arm)
        elif c.mode == "teach":
            arm = hoap2_arm.compliant(r, data, c.arm)
        else:
            local, local_vel = hoap2_arm.path_at(task.path, task.duration, t)
            arm = hoap2_arm.hybrid(r, data, c.arm, local, local_vel,
                                   self._hand_force_command(data, task, t), task.board)
        tau = tau.at[r.arm_act].set(arm)
        return jnp.clip(tau, -9.0, 9.0)

    def _hand_force(self, data, task: Hoap2Task, t: jax.Array) -> jax.Array:
        if self.config.mode != "teach":
            return task.pull * t
        local, local_vel = hoap2_arm.path_at(task.path, task.duration, t)
        press = self._press(task, t)
        _, axes = hoap2_arm.board_frame(task.board)
        return hoap2_arm.teacher_force(self.robot, data, self.config.arm,
                                       hoap2_arm.from_board(local, task.board),
                                       axes @ local_vel, press, axes[:, 2])

    def _before(self, task: Hoap2Task):
        r = self.robot

        def before(d, k):
            t = k.astype(jnp.float32) * self.dt
            tau = self._ctrl(d, task, t)
            xfrc = jnp.zeros_like(d.xfrc_applied)
            xfrc = xfrc.at[r.chest, :3].set(push_force(task.push, k, self.dt))
            xfrc = xfrc.at[r.hand_body, :3].add(self._hand_force(d, task, t))
            return d.replace(ctrl=tau, xfrc_applied=xfrc)
        return before

    # ---- env API ---------------------------------------------------------------
    def reset(self, key: jax.Array, task: Hoap2Task) -> State:
        """Standing in the stance, the board placed where the task says."""
        del key
        pos, quat = hoap2_arm.board_pose(task.board)
        m = self.robot.board_mocap
        data = self.standing.replace(mocap_pos=self.standing.mocap_pos.at[m].set(pos),
                                     mocap_quat=self.standing.mocap_quat.at[m].set(quat))
        zero = jnp.zeros((), jnp.float32)
        return State(data=data, obs=self.observe(data, task, zero), reward=zero, done=zero,
                     failed=zero, nonfinite=zero, step=jnp.zeros((), jnp.int32),
                     metrics={"peak_hip_weight": zero})

    def step(self, state: State, action: jax.Array, task: Hoap2Task) -> State:
        """One control period of the controllers at the physics rate; a fall (a failure
        body at the floor, the pelvis tilted past `max_tilt`, or non-finite physics)
        ends the episode."""
        del action
        data = base.substeps(self.model, state.data, self.n_substeps, self._before(task),
                             state.step * self.n_substeps)
        finite = base.is_finite(data)
        r = self.robot
        w = hip_weight(r, data, self.config.balance, task.hip)
        tilt = jnp.abs(base.tilt_angles(data.xmat[r.pelvis])).max()
        fell = (r.failure_gap(data) <= 0.0) | (tilt > self.config.max_tilt) | ~finite
        obs = jnp.where(finite, self.observe(data, task, w), 0.0)
        step = state.step + 1
        failed = jnp.maximum(state.failed, fell.astype(jnp.float32))
        done = jnp.maximum(failed, (step >= self.max_steps).astype(jnp.float32))
        peak = jnp.maximum(state.metrics["peak_hip_weight"], jnp.where(finite, w, 0.0))
        return State(data=data, obs=obs, reward=1.0 - failed, done=done, failed=failed,
                     nonfinite=jnp.maximum(state.nonfinite, (~finite).astype(jnp.float32)),
                     step=step, metrics={"peak_hip_weight": peak}, info=state.info)


def _into(board: jax.Array) -> jax.Array:
    """The horizontal unit vector (2,) from the robot into the board's face."""
    _, axes = hoap2_arm.board_frame(board)
    return -axes[:2, 2]


def make(**overrides: Any) -> Hoap2Env:
    """The `hoap2` env; keyword arguments override `Hoap2Config` fields."""
    return Hoap2Env(dataclasses.replace(Hoap2Config(), **overrides))
