"""The `hoap2` reproduction's force controller: how the standing robot exerts a learned
normal force on the board with its arm and its lean (the paper's Fig. 7).

The quasi-static balance of the whole robot about the ZMP p on the floor, with the CoM
c and the sponge at height h pressing F into the board, is m·g·(c - p) = F·h along the
board's normal: the force is carried by the CoM leaning ahead of the ZMP. The controller
plans, for a reference force, the lean that carries it:

- the ankle regulator sets a static lean for the reference's static component (its mean
  over the episode, `static`), reached over `ramp_s` from the first contact and then
  held: the CoM F·h/(m·g) ahead of the soles' middle along the board's normal, so that
  the static force has the ZMP in the middle (most margin);
- the lean is bounded (`com_limit`: how far ahead of the toes the CoM may go; negative
  keeps it over the soles), and then the ZMP moves back toward the heel;
- during the motion the force's variations move the ZMP at the held lean (the lean's
  moment is m·g·(c - p)); a reference beyond what the body's lean of the moment can
  carry with the ZMP `zmp_margin` inside the heel or the toe is capped there (`carried`,
  reported, not chased): the force follows the lean, never leads it;
- the ankles feed forward the carried force's moment about them (`carry`), so that they
  leave the force to the weight (with `carry` 0 they carry the weight's whole moment:
  the lean produces no push, as built before);
- the arm presses the carried force along the board's normal, corrected by feedback of
  the force estimated from the feet (P + I, `kp`, `ki`), or (the reading built before)
  by the ZMP's offset from the soles' middle (`zmp_feedback`).

Every gain is a traced array of the episode's task, so readings run side by side in one
program."""
from __future__ import annotations

from typing import Any

import jax
import jax.numpy as jnp
from flax import struct

from mjxbal.envs.hoap2.balance import GRAVITY, ankle_mid
from mjxbal.envs.hoap2.model import FOOT_HALF, SOLE_AHEAD, Hoap2Model

INTEGRAL_LIMIT = 10.0   # N: the feet-feedback integral's anti-windup bound


@struct.dataclass
class ForceControl:
    """One episode's force controller (see the module)."""

    kp: jax.Array
    ki: jax.Array
    zmp_feedback: jax.Array
    carry: jax.Array
    com_limit: jax.Array
    zmp_margin: jax.Array
    ramp_s: jax.Array

    @classmethod
    def make(cls, kp: Any = 2.0, ki: Any = 4.0, zmp_feedback: Any = 0.0, carry: Any = 1.0,
             com_limit: Any = -0.01, zmp_margin: Any = 0.01, ramp_s: Any = 1.5
             ) -> "ForceControl":
        f = lambda x: jnp.asarray(x, jnp.float32)  # noqa: E731
        return cls(kp=f(kp), ki=f(ki), zmp_feedback=f(zmp_feedback), carry=f(carry),
                   com_limit=f(com_limit), zmp_margin=f(zmp_margin), ramp_s=f(ramp_s))


class LeanPlan(struct.PyTreeNode):
    """The planned lean for a reference force: the force carried (N, after the cap), the
    CoM's target (2,) and the ZMP's (2,) relative to the ankles' midpoint, and the moment
    (2,) the ankles leave to the weight."""

    carried: jax.Array
    com: jax.Array
    zmp: jax.Array
    moment: jax.Array


def plan_lean(model: Hoap2Model, data, control: ForceControl, force: jax.Array,
              static: jax.Array, t: jax.Array, into: jax.Array) -> LeanPlan:
    """The lean for the static force `static` (N, reached over `ramp_s`), carrying
    `force` (N, now) into the board along `into` (2,, horizontal unit)."""
    mid = ankle_mid(model, data)
    height = model.sponge(data)[2]
    weight = model.mass * GRAVITY
    heel = SOLE_AHEAD - FOOT_HALF[0] + control.zmp_margin     # along x, from the ankles
    toe = SOLE_AHEAD + FOOT_HALF[0]
    reach = jnp.maximum(into[0], 1e-3)     # the normal's forward share (the soles run in x)
    ramp = jnp.clip(t / jnp.maximum(control.ramp_s, 1e-3), 0.0, 1.0)
    ramp = ramp * ramp * (3.0 - 2.0 * ramp)
    ahead = ramp * jnp.maximum(static, 0.0) * height / weight * into
    com = jnp.array([SOLE_AHEAD, 0.0]) + ahead
    com = com.at[0].set(jnp.minimum(com[0], toe + control.com_limit))
    # the ZMP's range at the lean the body has now bounds the force it carries (the
    # force follows the lean, never leads it)
    now = (model.com(data)[0][:2] - mid[:2])[0]
    low = weight * (now - (toe - control.zmp_margin)) / (height * reach)
    high = weight * (now - heel) / (height * reach)
    carried = jnp.clip(force, jnp.maximum(low, 0.0), jnp.maximum(high, 0.0))
    zmp = com - carried * height / weight * into
    moment = control.carry * carried * (height - mid[2]) * into
    return LeanPlan(carried=carried, com=com, zmp=zmp, moment=moment)


def press(model: Hoap2Model, data, control: ForceControl, plan: LeanPlan,
          feet_error_integral: jax.Array, feet_estimate: jax.Array,
          into: jax.Array) -> jax.Array:
    """The normal force (N) the arm presses with: the carried force, the feet estimate's
    feedback (P + I) and the as-built ZMP recentring term; never a pull."""
    p, _ = model.zmp(data)
    offset = jnp.dot(p - ankle_mid(model, data)[:2] - plan.zmp, into)
    recentre = control.zmp_feedback * model.mass * GRAVITY * offset / model.sponge(data)[2]
    feedback = control.kp * (plan.carried - feet_estimate) + control.ki * feet_error_integral
    return jnp.maximum(plan.carried + feedback + recentre, 0.0)


def integrate(error_integral: jax.Array, control: ForceControl, carried: jax.Array,
              feet_estimate: jax.Array, dt: float) -> jax.Array:
    """The feet feedback's integral after one control period (bounded)."""
    step = jnp.where(control.ki > 0, (carried - feet_estimate) * dt, 0.0)
    return jnp.clip(error_integral + step, -INTEGRAL_LIMIT / jnp.maximum(control.ki, 1e-6),
                    INTEGRAL_LIMIT / jnp.maximum(control.ki, 1e-6))
