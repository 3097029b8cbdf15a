"""The `hoap2` right arm's three controllers, the whiteboard's frame, and the teacher.

- `hold`: the arm held in the stance (the sweep's pushes).
- `compliant`: the paper's active compliance for kinesthetic teaching: torque-mode
  compensation of the joints' viscous friction with velocity feedback (a fraction of the
  damping, so the arm stays stable), low gains, no gravity compensation; the joints'
  static friction keeps the arm where the teacher leaves it.
- `reach`: differential inverse kinematics of the sponge (damped least squares on its
  3 x 4 Jacobian) toward a point, then a joint PD to the IK solution, joint speeds
  capped at the servos' 5 rad/s.
- `hybrid`: the reproduction's hybrid position/force control: `reach` along the board
  (its torques' force along the board's normal taken out), a force along its normal.

The board's frame (right-handed): origin on its face, axes u (along the face,
horizontal, to the robot's right as it faces the board), v (up) and n (out of the face,
toward the robot); a point in that frame is (u, v, n), so a sponge
touching the board has n equal to its radius.
"""
from __future__ import annotations

import dataclasses

import jax
import jax.numpy as jnp

from mjxbal.envs.hoap2.model import Hoap2Model

BOARD_HALF_THICKNESS = 0.01
SERVO_SPEED = 5.0   # rad/s


@dataclasses.dataclass(frozen=True)
class ArmGains:
    """Gains of the right arm (N·m/rad, N·m·s/rad) and the teacher (N/m, N·s/m)."""

    hold_kp: float = 20.0
    hold_kd: float = 0.3
    compensation: float = 0.8      # share of the viscous friction compensated
    velocity_feedback: float = 0.01  # N·m·s/rad of damping added back while teaching
    ik_damping: float = 0.02       # m, damped least squares
    ik_lead: float = 0.05          # s of reference velocity fed forward into the IK step
    reach_kp: float = 40.0
    reach_kd: float = 0.4
    normal_damping: float = 40.0   # N·s/m along the board's normal, reproducing
    teacher_kp: float = 300.0      # the teacher's hand: a spring-damper to the path ...
    teacher_kd: float = 12.0       # ... in the board's plane, plus the press along -n


def board_frame(board: jax.Array) -> tuple[jax.Array, jax.Array]:
    """The origin (3,) and axes (3, 3: columns u, v, n) of a board at
    `board` = (x, y, z, yaw): its face's origin, turned by yaw about the vertical."""
    c, s = jnp.cos(board[3]), jnp.sin(board[3])
    u = jnp.stack([s, -c, 0.0])
    v = jnp.array([0.0, 0.0, 1.0])
    n = jnp.stack([-c, -s, 0.0])
    return board[:3], jnp.stack([u, v, n], axis=1)


def board_pose(board: jax.Array) -> tuple[jax.Array, jax.Array]:
    """The mocap position and quaternion that put the board's face at `board`."""
    origin, axes = board_frame(board)
    centre = origin - axes[:, 2] * BOARD_HALF_THICKNESS
    half = board[3] / 2.0
    return centre, jnp.stack([jnp.cos(half), 0.0, 0.0, jnp.sin(half)])


def board_from_touches(points: jax.Array) -> jax.Array:
    """The board's pose (x, y, z, yaw) from three points (3, 3, world) the sponge touched
    on its face: the first is the face's origin, the normal is that of their plane,
    turned toward the robot (the world's origin side) and made horizontal (the board
    stands upright)."""
    normal = jnp.cross(points[1] - points[0], points[2] - points[0])
    normal = normal * jnp.sign(jnp.dot(normal, -points[0]))
    yaw = jnp.arctan2(-normal[1], -normal[0])
    return jnp.concatenate([points[0], yaw[None]])


def to_board(point: jax.Array, board: jax.Array) -> jax.Array:
    origin, axes = board_frame(board)
    return axes.T @ (point - origin)


def from_board(local: jax.Array, board: jax.Array) -> jax.Array:
    origin, axes = board_frame(board)
    return origin + axes @ local


def path_at(path: jax.Array, duration: jax.Array, t: jax.Array) -> tuple[jax.Array, jax.Array]:
    """The point of a sampled path (P, D) at time t (linear between samples, held
    after the end) and its velocity."""
    n = path.shape[0]
    s = jnp.clip(t / duration, 0.0, 1.0) * (n - 1)
    i = jnp.clip(jnp.floor(s).astype(jnp.int32), 0, n - 2)
    a = s - i
    point = (1.0 - a) * path[i] + a * path[i + 1]
    moving = (t < duration).astype(path.dtype)
    return point, moving * (path[i + 1] - path[i]) * (n - 1) / duration


def hold(model: Hoap2Model, data, gains: ArmGains) -> jax.Array:
    """Torques (4,) holding the arm in the stance."""
    q = data.qpos[model.act_q[model.arm_act]]
    qd = data.qvel[model.arm_dof]
    return gains.hold_kp * (model.q_stance[model.arm_act] - q) - gains.hold_kd * qd


def compliant(model: Hoap2Model, data, gains: ArmGains) -> jax.Array:
    """Torques (4,) of the teaching controller: viscous friction compensated, a little
    velocity feedback, nothing else."""
    qd = data.qvel[model.arm_dof]
    return (gains.compensation * model.arm_damping - gains.velocity_feedback) * qd


def reach(model: Hoap2Model, data, gains: ArmGains, target: jax.Array,
          target_vel: jax.Array) -> jax.Array:
    """Torques (4,) moving the sponge toward `target` (world, m) at `target_vel`."""
    jac = model.arm_jacobian(data)
    err = target - model.sponge(data) + gains.ik_lead * target_vel
    step = jac.T @ jnp.linalg.solve(jac @ jac.T + gains.ik_damping ** 2 * jnp.eye(3), err)
    limit = SERVO_SPEED * gains.ik_lead
    step = step * jnp.minimum(1.0, limit / (jnp.abs(step).max() + 1e-9))
    qd = data.qvel[model.arm_dof]
    return gains.reach_kp * step - gains.reach_kd * qd


def hybrid(model: Hoap2Model, data, gains: ArmGains, local: jax.Array,
           local_vel: jax.Array, press: jax.Array, board: jax.Array) -> jax.Array:
    """Torques (4,) of the reproduction's hybrid control: position along the board (the
    IK of `reach` on the error projected onto the board's plane) and force along its
    normal (J^T of `press` N into the board, with damping of the normal speed)."""
    _, axes = board_frame(board)
    normal = axes[:, 2]
    sponge = model.sponge(data)
    error = from_board(local, board) - sponge
    in_plane = error - jnp.dot(error, normal) * normal
    vel = axes @ local_vel
    tau = reach(model, data, gains, sponge + in_plane, vel - jnp.dot(vel, normal) * normal)
    # the selection: the reach's torques keep only their force along the board's plane
    # (and their null-space part); a joint PD would otherwise press or pull of its own
    jac = model.arm_jacobian(data)
    to_force = jnp.linalg.solve(jac @ jac.T + 1e-8 * jnp.eye(3), jac)   # (J^T)^+
    along = to_force @ tau
    tau = tau - jac.T @ (jnp.dot(along, normal) * normal)
    speed_n = jnp.dot(sponge_velocity(model, data), normal)
    force = -(press + gains.normal_damping * speed_n) * normal
    return tau + jac.T @ force


def teacher_force(model: Hoap2Model, data, gains: ArmGains, target: jax.Array,
                  target_vel: jax.Array, press: jax.Array, normal: jax.Array) -> jax.Array:
    """The teacher's force (3,) on the hand: a spring-damper pulling the sponge to the
    path point in the board's plane, and `press` N into the board (along -normal)."""
    sponge = model.sponge(data)
    vel = sponge_velocity(model, data)
    pull = gains.teacher_kp * (target - sponge) + gains.teacher_kd * (target_vel - vel)
    tangential = pull - jnp.dot(pull, normal) * normal
    return tangential - press * normal


def sponge_velocity(model: Hoap2Model, data) -> jax.Array:
    """World velocity (3,) of the sponge site (the hand body's velocity at the site)."""
    body = model.hand_body
    ang, lin = data.cvel[body, :3], data.cvel[body, 3:]
    root = data.subtree_com[model.mj_model.body_rootid[body]]
    return lin + jnp.cross(ang, model.sponge(data) - root)
