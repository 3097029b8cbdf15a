"""The paper's ad-hoc arm balancer (Algorithm 1 of papers/nao-rounded-feet-dqn.txt).

Each control period it maps the torso angle onto the shoulder range around the arms-
down angle (tilting forward sends the arms back), clips the result to the range, and,
while the torso is moving back toward upright, adds 0.2 x the gyro rate to damp the
swing. It sees only (angle, gyro) and its own previous angle, so it serves any robot
that reports a pitch angle and rate.
"""
from __future__ import annotations

import dataclasses

import jax
import jax.numpy as jnp
import numpy as np


@dataclasses.dataclass(frozen=True)
class AdhocConfig:
    """Table 1 of the paper. `angle_range` is ours: the paper says only "scale angle to
    the range of shoulder motion"; we map a torso angle of +-angle_range (the env's
    fall angle) onto the full +-30 degrees of arm travel."""

    shoulder: float = 1.57                     # rad, arms beside the torso
    multiplier: float = 0.2                    # gyro term
    low: float = float(np.deg2rad(60.0))       # checkBounds
    high: float = float(np.deg2rad(120.0))
    angle_range: float = 0.35                  # rad of torso pitch -> +-30 degrees
    period: float = 0.0516                     # s per action: 300 actions in 15.7 s


def shoulder_target(config: AdhocConfig, angle: jax.Array, gyro: jax.Array,
                    previous_angle: jax.Array) -> jax.Array:
    """The commanded shoulder pitch (rad) for torso `angle` (+ = leaning forward) and
    pitch rate `gyro`, given the angle read one control period earlier."""
    diff = angle - previous_angle
    scaled = angle * (config.high - config.shoulder) / config.angle_range
    target = jnp.clip(config.shoulder + scaled, config.low, config.high)
    toward_upright = ((angle > 0) & (diff < 0)) | ((angle < 0) & (diff > 0))
    return target + jnp.where(toward_upright, config.multiplier * gyro, 0.0)
