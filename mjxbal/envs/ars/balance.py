"""The `ars` robot's lower-body standing balance controller: ankle strategy plus hip
strategy, tuned once and then fixed (SPEC section 1, "the baseline").

It runs at the physics rate inside the substep loop, like a servo loop, and reads only
what a real robot could sense: joint angles and rates, trunk orientation and the
centre of mass relative to the ankles.

Sign conventions (x forward, y left; all joint axes +x or +y):
- a positive ankle-pitch torque pushes the shank backward, so ankle torque = +K·lean;
- a positive hip-pitch angle is hip extension (trunk backward over the thigh);
- a positive ankle- or hip-roll angle tilts the parent leftward.
"""
from __future__ import annotations

import dataclasses

import jax
import jax.numpy as jnp


@dataclasses.dataclass(frozen=True)
class BalanceGains:
    """Gains of the standing controller, per joint (N·m/rad and N·m·s/rad)."""

    ankle_lean_kp: float = 700.0     # CoM lean about the ankles -> ankle pitch torque
    ankle_lean_kd: float = 180.0
    ankle_roll_kp: float = 400.0     # ankle roll joint held at its standing angle
    ankle_roll_kd: float = 20.0
    ankle_lateral_kp: float = 300.0  # lateral CoM lean -> ankle roll torque
    ankle_lateral_kd: float = 80.0
    knee_kp: float = 1500.0
    knee_kd: float = 60.0
    trunk_kp: float = 900.0          # hips keep the trunk at its target tilt
    trunk_kd: float = 90.0
    hip_roll_kp: float = 900.0
    hip_roll_kd: float = 60.0
    hip_strategy_gain: float = 0.6   # trunk pitch/roll target per rad/s of CoM lean rate
    hip_strategy_limit: float = 0.5  # rad


def lean_about(point: jax.Array, com: jax.Array, com_vel: jax.Array) -> tuple[jax.Array, jax.Array]:
    """Forward/leftward lean (2,) of the CoM about `point`, and its rate (2,)."""
    d = com - point
    lean = jnp.stack([jnp.arctan2(d[0], d[2]), jnp.arctan2(d[1], d[2])])
    rate_x = (d[2] * com_vel[0] - d[0] * com_vel[2]) / (d[0] ** 2 + d[2] ** 2)
    rate_y = (d[2] * com_vel[1] - d[1] * com_vel[2]) / (d[1] ** 2 + d[2] ** 2)
    return lean, jnp.stack([rate_x, rate_y])


def leg_torques(gains: BalanceGains, q: dict[str, jax.Array], qd: dict[str, jax.Array],
                ankle_mid: jax.Array, com: jax.Array, com_vel: jax.Array,
                trunk_tilt: jax.Array, trunk_tilt_rate: jax.Array) -> dict[str, jax.Array]:
    """Torques for the ten leg joints, keyed by side-less joint name, each shape (2,)
    for (left, right): `hip_roll`, `hip_pitch`, `knee`, `ankle_pitch`, `ankle_roll`.

    `q`, `qd` hold the same keys with (2,) joint angles and rates.
    """
    g = gains
    lean, lean_rate = lean_about(ankle_mid, com, com_vel)

    # Ankle strategy: the ankles push the CoM back over the feet.
    ankle_pitch = g.ankle_lean_kp * lean[0] + g.ankle_lean_kd * lean_rate[0]
    ankle_roll = (-g.ankle_roll_kp * q["ankle_roll"] - g.ankle_roll_kd * qd["ankle_roll"]
                  - g.ankle_lateral_kp * lean[1] - g.ankle_lateral_kd * lean_rate[1])

    # Hip strategy: a fast-moving CoM bends the trunk toward the fall, which turns the
    # ground reaction force against the CoM's motion.
    target = jnp.clip(g.hip_strategy_gain * lean_rate, -g.hip_strategy_limit,
                      g.hip_strategy_limit)
    hip_pitch = g.trunk_kp * (trunk_tilt[0] - target[0]) + g.trunk_kd * trunk_tilt_rate[0]
    # In roll each hip holds its own joint angle (plus the hip-strategy offset): a
    # trunk-tilt loop there would swing a leg that has just been unloaded by the push.
    hip_roll = -g.hip_roll_kp * (q["hip_roll"] - target[1]) - g.hip_roll_kd * qd["hip_roll"]

    knee = -g.knee_kp * q["knee"] - g.knee_kd * qd["knee"]
    ones = jnp.ones(2)
    return {
        "hip_roll": hip_roll,
        "hip_pitch": hip_pitch * ones,
        "knee": knee,
        "ankle_pitch": ankle_pitch * ones,
        "ankle_roll": ankle_roll,
    }
