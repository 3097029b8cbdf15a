"""The `darwin` MJCF loaded for the env: the stance the gait starts from, feet welded to
the ground when asked, and the sensors and kinematic queries the env reads."""
from __future__ import annotations

from typing import Any

import jax
import jax.numpy as jnp
import mujoco
import numpy as np

from mjxbal.envs import base
from mjxbal.envs.darwin.gait import GaitParams, foot_positions, leg_targets

LEGS = tuple(f"{side}_{j}" for side in ("left", "right") for j in
             ("hip_yaw", "hip_roll", "hip_pitch", "knee", "ankle_pitch", "ankle_roll"))
UPPER = tuple(f"{side}_{j}" for side in ("left", "right")
              for j in ("shoulder_pitch", "shoulder_roll", "elbow")) + ("head_pan", "head_tilt")
# arms a little out and bent, head level: the pose the DARwIn walking demo holds
UPPER_POSE = (0.0, 0.15, -0.5, 0.0, -0.15, -0.5, 0.0, 0.0)
FAILURE_BODIES = ("head", "left_calf", "right_calf", "left_lower_arm", "right_lower_arm")
SOLE_GEOMS = tuple(f"{side}_{c}" for side in ("left", "right")
                   for c in ("toe_in", "toe_out", "heel_in", "heel_out"))
ANKLE_TO_SOLE = 0.0335
# The CM-730's accelerometer: 10-bit ADC counts, 512 = 0 g, over -4 g .. +4 g
ADC_COUNTS = 1024
ACC_RANGE = 4.0 * 9.81                       # m/s² at either end
ACC_LSB = 2.0 * ACC_RANGE / ADC_COUNTS       # m/s² per count


def stance_angles() -> np.ndarray:
    """The 20 servo angles (actuator order) of the gait's stance, offset 0."""
    legs = leg_targets(jnp.zeros(()), GaitParams(scale=0.0), jnp.zeros(()), jnp.zeros(2),
                       jnp.zeros(2))
    return np.concatenate([np.asarray(legs), UPPER_POSE])


def _lock(spec: mujoco.MjSpec, joint: str, angle: float) -> None:
    """Turn `joint`'s body by `angle` about the joint's axis and remove the joint and its
    servo: the body is then rigid in that pose (every joint here sits at its body's
    origin)."""
    j = spec.joint(joint)
    body = j.parent
    turn = np.zeros(4)
    mujoco.mju_axisAngle2Quat(turn, np.asarray(j.axis, float), angle)
    quat = np.zeros(4)
    mujoco.mju_mulQuat(quat, np.asarray(body.quat, float), turn)
    body.quat = quat
    spec.delete(spec.actuator(joint))
    spec.delete(j)


def _compile(welded: str | None) -> mujoco.MjModel:
    """The MJCF as it is, or with both feet welded where they stand (no sole contacts)
    and every servo but the two `welded` pitch joints ("hip" or "ankle") locked in the
    stance: the paper's learning set-up, an inverted pendulum on those joints."""
    spec = mujoco.MjSpec.from_file(base.asset_path("darwin.xml"))
    if welded:
        keep = {f"{side}_{welded}_pitch" for side in ("left", "right")}
        for name, angle in zip(LEGS + UPPER, stance_angles(), strict=True):
            if name not in keep:
                _lock(spec, name, float(angle))
        left, _ = foot_positions(jnp.zeros(()), GaitParams(scale=0.0))
        for side, sign in (("left", 1.0), ("right", -1.0)):
            eq = spec.add_equality()
            eq.type = mujoco.mjtEq.mjEQ_WELD
            eq.objtype = mujoco.mjtObj.mjOBJ_BODY
            eq.name1, eq.name2 = f"{side}_foot", "world"
            # the world's pose in the foot's frame (the foot stands flat, unturned)
            hip_y = float(spec.body(f"{side}_pelvis").pos[1])
            foot = np.array([0.0, hip_y + sign * float(left[1]), ANKLE_TO_SOLE])
            eq.data = [0, 0, 0, *(-foot), 1, 0, 0, 0, 1] + [0.0] * (len(eq.data) - 11)
        for name in SOLE_GEOMS:
            spec.geom(name).contype = 0
        # one physics step per 10 ms reading: the pendulum needs no finer step, and
        # these phases are the study's longest runs
        spec.option.timestep = 0.01
    return spec.compile()


def _turn_about_y(point: jax.Array, pivot: jax.Array, angle: jax.Array) -> jax.Array:
    """`point` turned by `angle` about the y-parallel line through `pivot` (+ turns z
    toward x)."""
    c, s = jnp.cos(angle), jnp.sin(angle)
    rel = point - pivot
    return pivot + jnp.stack([c * rel[0] + s * rel[2], rel[1], -s * rel[0] + c * rel[2]])


def _has_joint(m: mujoco.MjModel, name: str) -> bool:
    return mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, name) >= 0


class DarwinModel:
    """The compiled model and the queries on its data the env needs."""

    def __init__(self, welded: str | None = None):
        m = self.mj_model = _compile(welded)
        self.torso = m.body("torso").id
        names = LEGS + UPPER
        # which of the 20 servo targets the model's actuators take, in their order
        self.present = np.array([names.index(m.actuator(i).name) for i in range(m.nu)])
        self.act_qadr = np.array([m.jnt_qposadr[m.actuator_trnid[i, 0]] for i in range(m.nu)])
        ankles = [f"{s}_ankle_pitch" for s in ("left", "right")]
        self.ankle_qadr = (np.array([m.jnt_qposadr[m.joint(n).id] for n in ankles])
                           if all(_has_joint(m, n) for n in ankles) else None)
        self.stance = jnp.asarray(stance_angles(), jnp.float32)
        self.upper_body = jnp.asarray(UPPER_POSE, jnp.float32)
        self.failure_bodies = np.array([m.body(n).id for n in FAILURE_BODIES])
        adr = lambda n: int(m.sensor_adr[m.sensor(n).id])  # noqa: E731
        self._acc, self._gyro = adr("accelerometer"), adr("gyro")
        self.lean = float(GaitParams().hip_pitch_offset)
        self._rest = base.put_data(m, mujoco.MjData(m))

    # ---- the start -------------------------------------------------------------
    def start(self, offset: jax.Array, on_hips: bool, gait: GaitParams | None = None,
              ground_tilt: jax.Array | float = 0.0, hinge_x: jax.Array | float = 0.0) -> Any:
        """Data of the gait's stance (feet flat at x = 0, torso leaning forward by the
        hip pitch offset) with the body turned forward by `offset` about the hip axis
        (`on_hips`) or the ankle axis, the whole standing on a surface inclined by
        `ground_tilt` (rad, + toes up) about the line x = `hinge_x`. Joint angles are
        the caller's to set."""
        gait = GaitParams() if gait is None else gait
        ankle, _ = foot_positions(jnp.zeros(()), gait)
        pelvis = jnp.stack([-ankle[0], 0.0, ANKLE_TO_SOLE - ankle[2]])
        pivot = pelvis if on_hips else jnp.array([0.0, 0.0, ANKLE_TO_SOLE])
        hinge = jnp.stack([jnp.asarray(hinge_x, jnp.float32), 0.0, 0.0])
        turned = _turn_about_y(_turn_about_y(pelvis, pivot, offset), hinge, -ground_tilt)
        half = 0.5 * (gait.hip_pitch_offset + offset - ground_tilt)
        quat = jnp.stack([jnp.cos(half), 0.0, jnp.sin(half), 0.0])
        qpos = self._rest.qpos.at[0:3].set(turned).at[3:7].set(quat)
        return self._rest.replace(qpos=qpos)

    def with_joints(self, qpos: jax.Array, angles: jax.Array) -> jax.Array:
        """`qpos` with the model's servo joints at their entries of the 20 `angles`."""
        return qpos.at[self.act_qadr].set(angles[self.present])

    # ---- sensing ---------------------------------------------------------------
    def accelerometer(self, d: Any) -> jax.Array:
        """The accelerometer's reading (3,), m/s², as the real sensor gives it: whole ADC
        counts (`ACC_LSB` each, clipped to its range). Round-off in the physics then
        moves a reading only where it crosses a count's edge, as on the robot."""
        counts = jnp.round(d.sensordata[self._acc:self._acc + 3] / ACC_LSB)
        return jnp.clip(counts, -ADC_COUNTS // 2, ADC_COUNTS // 2 - 1) * ACC_LSB

    def gyro(self, d: Any) -> jax.Array:
        """(roll rate, pitch rate) of the torso, rad/s, + tipping right / forward."""
        return d.sensordata[self._gyro:self._gyro + 2]

    def pitch_from_accelerometer(self, acc: jax.Array) -> jax.Array:
        """Body pitch (rad, + forward) from the accelerometer's X and Z axes, relative to
        the stance's lean: the reading at rest is gravity's reaction, (-g sin p, 0,
        g cos p) for a torso pitched forward by p."""
        return jnp.arctan2(-acc[0], acc[2]) - self.lean

    def body_angles(self, d: Any) -> jax.Array:
        """(roll, pitch) of the torso from its stance orientation, + right / forward."""
        forward, left = base.tilt_angles(d.xmat[self.torso])
        return jnp.stack([-left, forward - self.lean])

    def tilt(self, d: Any) -> jax.Array:
        """Angle (rad) of the torso's z axis from its stance direction."""
        z = d.xmat[self.torso][:, 2]
        up = jnp.array([np.sin(self.lean), 0.0, np.cos(self.lean)])
        return jnp.arccos(jnp.clip(z @ up, -1.0, 1.0))

    def ankle_pitch(self, d: Any) -> jax.Array:
        """Mean measured ankle pitch of both legs (rad); the stance's where they are locked."""
        if self.ankle_qadr is None:
            return self.ankle_pitch_of(self.stance)
        return d.qpos[self.ankle_qadr].mean()

    @staticmethod
    def ankle_pitch_of(angles: jax.Array) -> jax.Array:
        return 0.5 * (angles[4] + angles[10])

    def failure_points(self, d: Any) -> jax.Array:
        """Points (n, 3) that must stay above the terrain: head, knees, hands."""
        return d.xipos[self.failure_bodies]

    def pelvis_x(self, d: Any) -> jax.Array:
        return d.xpos[self.torso, 0]
