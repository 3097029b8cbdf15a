"""The Reaction Null Space hip strategy of the `hoap2` balance controller (the paper's
refs [19], [20]: Nenchev and Nishio's ankle and hip strategies for a biped).

The robot is read, in each of the sagittal and lateral planes, as two bodies on the
ankles: the whole robot turning about the ankles (its inertia `H_a` about them) and the
upper body (pelvis, trunk, arms and head) turning about the hips relative to the legs
(its share `H_h` of the angular momentum about the ankles per unit of hip rate). The
reaction the floor puts on the feet (the moment about the ankles) follows the whole
robot's angular momentum L about the ankles. The hip motion in the reaction null space
is the hip rate that carries a disturbance's momentum in the upper body instead of the
legs: with the legs held still, L = H_h · (hip rate), so a hip rate of L / H_h leaves the
ankles (and the ZMP) with nothing to absorb. The hip strategy asks for that share w of
it (w from the ZMP's nearness to the sole's edge, as in the joint-space rule), so the
switch from the ankle strategy (w = 0: the robot turns as one body on the ankles) to the
hip strategy (w = 1: the upper body takes the momentum, the CoM is kept) is continuous.
Quantities here are pure functions of the physics state."""
from __future__ import annotations

import jax
import jax.numpy as jnp

from mjxbal.envs import base
from mjxbal.envs.hoap2.model import Hoap2Model


def _inertia_world(model: Hoap2Model, data) -> jax.Array:
    """Each body's rotational inertia about its CoM in the world frame (nbody, 3, 3)."""
    rot = data.ximat
    return jnp.einsum("bij,bj,bkj->bik", rot, model.body_inertia, rot)


def momentum_about(model: Hoap2Model, data, point: jax.Array) -> jax.Array:
    """The robot's angular momentum (3,) about `point`, world frame."""
    r = data.xipos - point
    v = base.body_com_velocity(data, model.body_rootid)
    spin = jnp.einsum("bij,bj->bi", _inertia_world(model, data), data.cvel[:, :3])
    own = model.body_mass[:, None] * jnp.cross(r, v) + spin
    return (model.robot_mask[:, None] * own).sum(0)


def _axis_inertia(model: Hoap2Model, data, about: jax.Array, pivot: jax.Array,
                  mask: jax.Array, axis: jax.Array) -> jax.Array:
    """Angular momentum about `about` along `axis` of the bodies in `mask` turning at a
    unit rate about `axis` through `pivot`."""
    r, s = data.xipos - about, data.xipos - pivot
    lever = (r * s).sum(1) - (r @ axis) * (s @ axis)
    spin = jnp.einsum("i,bij,j->b", axis, _inertia_world(model, data), axis)
    return (mask * (model.body_mass * lever + spin)).sum()


def reactionless_hip_rates(model: Hoap2Model, data) -> jax.Array:
    """The upper body's rates (2,: forward and leftward turn, rad/s) relative to the legs
    that would carry the whole angular momentum about the ankles: L / H_h per plane."""
    ankles = data.xpos[model.feet].mean(0)
    hips = data.xanchor[model.hip_pitch_joints].mean(0)
    momentum = momentum_about(model, data, ankles)
    out = []
    for axis, sign in ((jnp.array([0.0, 1.0, 0.0]), 1.0), (jnp.array([-1.0, 0.0, 0.0]), 1.0)):
        h_h = _axis_inertia(model, data, ankles, hips, model.upper_mask, axis)
        out.append(sign * jnp.dot(momentum, axis) / jnp.maximum(h_h, 1e-4))
    return jnp.stack(out)
