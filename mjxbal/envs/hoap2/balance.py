"""The `hoap2` lower-body balance controller: an ankle strategy for small disturbances and
a hip strategy for large ones, blended smoothly by how close the ZMP is to the edge of
the support polygon. A pure function of the physics state and the gains, run at the
physics rate.

- Ankle strategy (compliant, the CoM moves): the ankle torques are a PD on the lean of
  the centre of mass about the ankles, soft enough that a sustained force displaces the
  CoM and the posture comes back when the force goes. Every other leg joint holds the
  stance. In double stance a foot's ankle roll is kept within what that foot can carry
  (its load times its half width, `roll_split`); the rest of the lateral moment goes to
  the hip rolls, which move load from one foot to the other.
- Hip strategy (the hips bend, the CoM is kept): as the ZMP nears the edge of the feet,
  the blend weight w rises from 0 to 1; the CoM lean gain rises by `keep_com`, the hip
  joints soften to `hip_soft` of their stiffness (the upper body yields to the pull) and
  the hips are driven to bend toward the lean (`hip_bend`), turning the trunk into the
  fall so that the reaction at the hips pushes the legs and CoM back.

Two hip strategies share that switch: the joint-space rule above (the hips bent toward
the lean), and the Reaction Null Space one (`rns`: the hips driven at the rate that
carries the robot's angular momentum about the ankles in the upper body, so that the
reaction on the feet is left alone). In both the reaction the feet must carry (the ZMP)
decides how much of the disturbance goes to the ankles (moving the CoM) and how much to
the hips (moving the trunk), and the switch between them is continuous in the ZMP.
"""
from __future__ import annotations

import dataclasses

import jax
import jax.numpy as jnp

from mjxbal.envs.hoap2.model import FOOT_HALF, HIP_HALF_WIDTH, SOLE_AHEAD, Hoap2Model
from mjxbal.envs.hoap2.rns import reactionless_hip_rates

GRAVITY = 9.81


@dataclasses.dataclass(frozen=True)
class BalanceGains:
    """Gains of the balance controller (per joint, N·m/rad and N·m·s/rad)."""

    joint_kp: float = 40.0        # stance PD of every held joint
    joint_kd: float = 0.6
    lean_stiffness: float = 2.0   # ankle lean PD, as a multiple of m·g·l (its toppling stiffness)
    lean_damping: float = 0.15    # s: damping / stiffness of the lean PD
    keep_com: float = 2.0         # the lean gain's factor at w = 1 (the CoM kept)
    hip_soft: float = 0.3         # hip stiffness factor at w = 1 (the hips yield)
    hip_bend: float = 1.5         # rad of hip bend per rad of lean (and s of its rate) at w = 1
    switch_from: float = 0.45     # ZMP at this fraction of the way to the sole's edge: w = 0 ...
    switch_to: float = 0.85       # ... and w = 1 here
    rns_damping: float = 0.5      # N·m·s/rad per hip joint toward the reactionless rate
    split_roll: bool = True       # each ankle's roll kept within what its foot can carry ...
    roll_margin: float = 0.01     # m: ... its centre of pressure this far inside its corners


def smoothstep(x: jax.Array) -> jax.Array:
    """0 below 0, 1 above 1, and 3x^2 - 2x^3 between (C1-continuous)."""
    x = jnp.clip(x, 0.0, 1.0)
    return x * x * (3.0 - 2.0 * x)


def ankle_mid(model: Hoap2Model, data) -> jax.Array:
    """The midpoint (3,) of the two ankle joints."""
    return data.xpos[model.feet].mean(0)


def lean(model: Hoap2Model, data) -> tuple[jax.Array, jax.Array, jax.Array]:
    """The CoM's forward and leftward lean about the ankles (2,) in rad, its rate (2,),
    and the CoM's height above them (m)."""
    com, vel = model.com(data)
    rel = com - ankle_mid(model, data)
    angle = jnp.arctan2(rel[:2], rel[2])
    return angle, vel[:2] / rel[2], rel[2]


def lean_error(model: Hoap2Model, data) -> tuple[jax.Array, jax.Array, jax.Array]:
    """`lean` measured from the stance's own lean: what the ankle strategy drives to
    zero (so that the robot starts in balance and the strategy acts only on a
    disturbance)."""
    angle, rate, height = lean(model, data)
    return angle - model.stance_lean, rate, height


def edge_fraction(model: Hoap2Model, data) -> jax.Array:
    """How far the ZMP is toward the edge of the support polygon, 0 at the ankles'
    midpoint and 1 at the toes, heels or outer edges (the larger of the two axes)."""
    p, _ = model.zmp(data)
    d = p - ankle_mid(model, data)[:2]
    toe, heel = SOLE_AHEAD + FOOT_HALF[0], FOOT_HALF[0] - SOLE_AHEAD
    side = HIP_HALF_WIDTH + FOOT_HALF[1]
    fx = jnp.where(d[0] > 0, d[0] / toe, -d[0] / heel)
    return jnp.maximum(fx, jnp.abs(d[1]) / side)


def hip_weight(model: Hoap2Model, data, gains: BalanceGains, hip: jax.Array) -> jax.Array:
    """The blend weight w of the hip strategy (0 when `hip` is off)."""
    u = edge_fraction(model, data)
    return hip * smoothstep((u - gains.switch_from) / (gains.switch_to - gains.switch_from))


def roll_split(model: Hoap2Model, data, gains: BalanceGains, roll: jax.Array
               ) -> tuple[jax.Array, jax.Array]:
    """The ankles' roll torques (2,: left, right) for a lateral moment asking `roll` of
    each, and what the hip rolls add (2,). A flat foot's ankle can turn it by no more than
    its load times its corners' half width before it rolls onto its edge (each foot's
    centre of pressure is kept `roll_margin` inside); in double stance the rest of the
    lateral moment goes to the legs' parallelogram sway (the hip rolls turning against
    the ankles: the same moment on the body), which moves load from one foot to the
    other instead of rolling either. With `split_roll` off the ankles take it all, as
    built before: the feet then roll onto their edges long before the ZMP nears the edge
    of the two soles' polygon."""
    if not gains.split_roll:
        return jnp.full(2, roll), jnp.zeros(2)
    reach = jnp.maximum(model.corner_half_width - gains.roll_margin, 0.0)
    limit = model.foot_loads(data) * reach
    ankle = jnp.clip(roll, -limit, limit)
    return ankle, -(roll - ankle)


def lower_body(model: Hoap2Model, data, gains: BalanceGains, hip: jax.Array,
               lean_offset: jax.Array | None = None,
               carried_moment: jax.Array | None = None,
               rns: jax.Array | float = 0.0) -> tuple[jax.Array, jax.Array]:
    """Torques (nu,) for every actuator (the right arm's entries are the stance PD, for
    the caller to replace) and the hip weight w. `lean_offset` (2,: forward, leftward,
    rad) moves the lean the ankles hold: the reproduction leans into the board so;
    `carried_moment` (2,, N·m about the ankles, forward and leftward) is the share of the
    weight's moment the ankles leave to an external force (the board's reaction). `rns`
    1 swaps the joint-space hip rule for the Reaction Null Space one (`rns`)."""
    q, qd = data.qpos[model.act_q], data.qvel[model.act_v]
    w = hip_weight(model, data, gains, hip)
    angle, rate, height = lean_error(model, data)
    if lean_offset is not None:
        angle = angle - lean_offset
    stiff = gains.lean_stiffness * model.mass * GRAVITY * height / 2.0   # per ankle
    stiff = stiff * (1.0 + w * (gains.keep_com - 1.0))
    # a +pitch ankle torque tips the body back; the CoM's weight is carried by a static
    # term (so the PD holds the lean at its reference), the PD makes the ankles compliant
    com, _ = model.com(data)
    weight = model.mass * GRAVITY * (com - ankle_mid(model, data))[:2] / 2.0
    if carried_moment is not None:
        weight = weight - carried_moment / 2.0
    push_back = weight + stiff * (angle + gains.lean_damping * rate)
    target = model.q_stance
    bend = (1.0 - rns) * w * gains.hip_bend * (angle + gains.lean_damping * rate)
    trunk_rate = rns * w * reactionless_hip_rates(model, data)   # forward, leftward
    kp = jnp.full(q.shape, gains.joint_kp)
    ix = model.index
    soft = gains.joint_kp * (1.0 - (1.0 - rns) * w * (1.0 - gains.hip_soft))
    for side in ("left", "right"):
        # a negative hip pitch turns the trunk forward over the thigh, a positive hip
        # roll turns it left
        target = target.at[ix[f"{side}_hip_pitch"]].add(-bend[0])
        target = target.at[ix[f"{side}_hip_roll"]].add(bend[1])
        kp = kp.at[ix[f"{side}_hip_pitch"]].set(soft).at[ix[f"{side}_hip_roll"]].set(soft)
    tau = kp * (target - q) - gains.joint_kd * qd
    for side in ("left", "right"):
        pitch, roll = ix[f"{side}_hip_pitch"], ix[f"{side}_hip_roll"]
        tau = tau.at[pitch].add(gains.rns_damping * rns * (-trunk_rate[0] - qd[pitch]))
        tau = tau.at[roll].add(gains.rns_damping * rns * (trunk_rate[1] - qd[roll]))
    ankle_roll, hip_roll = roll_split(model, data, gains, -push_back[1])
    for i, side in enumerate(("left", "right")):
        tau = tau.at[ix[f"{side}_ankle_pitch"]].set(push_back[0])
        tau = tau.at[ix[f"{side}_ankle_roll"]].set(ankle_roll[i])
        tau = tau.at[ix[f"{side}_hip_roll"]].add(hip_roll[i])
    return tau, w
