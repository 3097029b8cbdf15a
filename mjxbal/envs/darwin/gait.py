"""The `darwin` gait, beside its env (which runs it at the physics rate): the
coupled-oscillator walking gait of Ha, Tamura & Asama (the DARwIn-OP walking
engine), as the Silva et al. slope paper writes it (its eqs. 3-5), for a leg of hip yaw,
hip roll, hip pitch, knee, ankle pitch and ankle roll.

- the balance oscillator rho sin(omega t + delta) + mu moves the body over the feet:
  lateral sway (period T), vertical sway (period T/2) and a small fore-aft sway;
- a movement oscillator per foot, piecewise over the double-support ratio r (eq. 4):
  it holds during double support and swings sinusoidally in single support, so each
  foot steps forward in its own swing and slides back under the body in the other's;
  the swing foot lifts on a raised cosine;
- the feet's positions feed an analytic leg inverse kinematics (feet kept parallel to
  the ground), then the hip pitch offset leans the torso forward, the `pitch_offset`
  input turns the ankles (or, for the welded-feet phase, the hips), and the balance
  feedback kp theta + kd dtheta/dt (eq. 5) corrects knee, ankle pitch, hip roll and
  ankle roll from the gyroscope.

Every function is pure in time, sensor readings and a `GaitParams` pytree, so a batch
of gaits (walking and stepping in place, say) runs in one vmapped program. Sign
conventions are the `darwin` model's: x forward, y left, z up; a pitch joint turns
about +y (the limb below swings back), a roll joint about +x. The DARwIn framework's
pelvis-roll compensation and arm swing are left out: the paper names neither.
"""
from __future__ import annotations

import jax
import jax.numpy as jnp
import numpy as np
from flax import struct

THIGH = 0.093   # m, hip pitch axis to knee
CALF = 0.093    # m, knee to ankle
# Gyro gains of the DARwIn framework are in servo counts (0.088 deg) per gyro count
# (about 0.98 deg/s): one such unit is 0.09 rad of joint per rad/s of body rate.
GAIN_UNIT = (360.0 / 4096.0) / (1000.0 / 1024.0)


@struct.dataclass
class GaitParams:
    """Walking parameters (SI; angles in rad). Defaults are the DARwIn-OP walking
    engine's published ones (SPEC section 3); `step_length` 0 steps in place, and
    `scale` 0 stands still in the gait's stance (the welded-feet phase)."""

    period: float = 0.6                         # s per stride (two steps)
    dsp_ratio: float = 0.1                      # double-support share of the stride
    step_length: float = 0.0                    # m the body advances per step
    foot_lift: float = 0.04                     # m, swing foot's peak height
    sway_y: float = 0.02                        # m, lateral body sway amplitude
    sway_z: float = 0.005                       # m, vertical body sway amplitude
    step_fb_ratio: float = 0.28                 # fore-aft sway per unit step
    hip_pitch_offset: float = float(np.deg2rad(13.0))  # torso lean
    x_offset: float = -0.01                     # m, feet behind the hips
    y_offset: float = 0.005                     # m, extra stance width (both feet)
    z_offset: float = 0.02                      # m, hips lowered by bending the knees
    knee_gain: float = 0.3 * GAIN_UNIT          # s: rad of joint per rad/s of pitch rate
    ankle_pitch_gain: float = 0.9 * GAIN_UNIT
    hip_roll_gain: float = 0.5 * GAIN_UNIT      # s: rad of joint per rad/s of roll rate
    ankle_roll_gain: float = 1.0 * GAIN_UNIT
    kp: float = 0.0                             # ankle rad per rad of body angle (framework: 0)
    scale: float = 1.0                          # 1 walks; 0 holds the stance, no feedback


def _segments(phase: jax.Array, p: GaitParams) -> tuple[jax.Array, jax.Array]:
    """Progress (0..1) of the right foot's swing (first half of the stride) and the
    left's (second half), each clamped, from the stride phase in [0, period)."""
    t, quarter = p.period, p.dsp_ratio * p.period / 4.0
    span = t / 2.0 - 2.0 * quarter
    right = jnp.clip((phase - quarter) / span, 0.0, 1.0)
    left = jnp.clip((phase - t / 2.0 - quarter) / span, 0.0, 1.0)
    return right, left


def foot_positions(time: jax.Array, p: GaitParams) -> tuple[jax.Array, jax.Array]:
    """Each ankle's position (3,) relative to its hip joint, in an upright torso's
    frame: (left, right). The movement oscillator (eq. 4) runs -A..A over a foot's own
    swing and back over the other's, holding through double support."""
    phase = jnp.mod(time, p.period)
    right_swing, left_swing = _segments(phase, p)
    half = 0.5 * p.step_length * p.scale
    # s: +1 at the stride's start, to -1 over the right's swing, back over the left's
    s = jnp.where(phase < p.period / 2.0, jnp.cos(jnp.pi * right_swing),
                  -jnp.cos(jnp.pi * left_swing))
    lift = lambda u: 0.5 * p.foot_lift * p.scale * (1.0 - jnp.cos(2 * jnp.pi * u))  # noqa: E731
    in_half = lambda first: (phase < p.period / 2.0) == first  # noqa: E731
    w = 2.0 * jnp.pi * phase / p.period
    sway_x = p.step_fb_ratio * half * jnp.sin(w - jnp.pi)
    sway_y = p.sway_y * p.scale * jnp.sin(w)            # body over the left foot first
    sway_z = p.sway_z * p.scale * (1.0 + jnp.cos(2.0 * w))  # body lowest in double support
    height = -(THIGH + CALF - p.z_offset)
    left = jnp.stack([p.x_offset + sway_x + half * s, 0.5 * p.y_offset - sway_y,
                      height + sway_z + jnp.where(in_half(False), lift(left_swing), 0.0)])
    right = jnp.stack([p.x_offset + sway_x - half * s, -0.5 * p.y_offset - sway_y,
                       height + sway_z + jnp.where(in_half(True), lift(right_swing), 0.0)])
    return left, right


def leg_ik(ankle: jax.Array) -> jax.Array:
    """Joint angles (6,) [hip yaw, hip roll, hip pitch, knee, ankle pitch, ankle roll]
    that put the ankle at `ankle` (3,) from the hip with the foot parallel to the
    torso's base; the leg's reach is clamped just short of straight."""
    x, y, z = ankle[0], ankle[1], ankle[2]
    roll = jnp.arctan2(y, -z)
    down = jnp.sqrt(y * y + z * z)
    reach = jnp.minimum(jnp.sqrt(x * x + down * down), 0.999 * (THIGH + CALF))
    # law of cosines on the thigh-calf triangle (general lengths)
    cos_knee = (reach ** 2 - THIGH ** 2 - CALF ** 2) / (2.0 * THIGH * CALF)
    knee = jnp.arccos(jnp.clip(cos_knee, -1.0, 1.0))
    lean = jnp.arctan2(-x, down)                        # the chord's swing, + = back
    inner = jnp.arctan2(CALF * jnp.sin(knee), THIGH + CALF * jnp.cos(knee))
    hip_pitch = lean - inner
    return jnp.stack([jnp.zeros_like(x), roll, hip_pitch, knee, -(hip_pitch + knee), -roll])


def leg_targets(time: jax.Array, p: GaitParams, pitch_offset: jax.Array,
                gyro: jax.Array, body_angle: jax.Array, offset_on_hips: bool = False
                ) -> jax.Array:
    """Servo targets (12,) for the left then the right leg at `time`.

    `pitch_offset` (rad, + leans the body forward) turns the ankles, or the hips when
    `offset_on_hips`; `gyro` is the torso's (roll rate, pitch rate) and `body_angle` its
    (roll, pitch) error, both + for tipping right / forward, for the balance feedback."""
    left, right = foot_positions(time, p)
    legs = jnp.stack([leg_ik(left), leg_ik(right)])      # (2, 6)
    kd = p.scale * gyro                                  # eq. 5's kd term, per joint gain
    kp = p.scale * p.kp * body_angle                     # eq. 5's kp term (default off)
    hip_pitch = legs[:, 2] - p.hip_pitch_offset - jnp.where(offset_on_hips, pitch_offset, 0.0)
    ankle_pitch = (legs[:, 4] - jnp.where(offset_on_hips, 0.0, pitch_offset)
                   + p.ankle_pitch_gain * kd[1] + kp[1])
    knee = legs[:, 3] - p.knee_gain * kd[1]
    hip_roll = legs[:, 1] + p.hip_roll_gain * kd[0]
    ankle_roll = legs[:, 5] + p.ankle_roll_gain * kd[0] + kp[0]
    out = jnp.stack([legs[:, 0], hip_roll, hip_pitch, knee, ankle_pitch, ankle_roll], axis=1)
    return out.reshape(12)


def stride_speed(p: GaitParams) -> float:
    """The gait's nominal forward speed (m/s): one step per half stride."""
    return float(p.step_length) / (0.5 * float(p.period))


__all__ = ["GaitParams", "foot_positions", "leg_ik", "leg_targets", "stride_speed",
           "GAIN_UNIT", "THIGH", "CALF"]
