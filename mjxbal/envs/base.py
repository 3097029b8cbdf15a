"""Pieces every mjxbal robot shares: the env State, model loading, substepping,
the impulse pulse, centre-of-mass kinematics and floor-touch queries.

Everything here is a pure function of arrays (no hidden state), so an env built from
it can be jitted, vmapped over its params and scanned over time.
"""
from __future__ import annotations

import contextlib
import io
from importlib import resources
from typing import Any, Callable

import jax
import jax.numpy as jnp
import mujoco
import numpy as np
from flax import struct

# mujoco.mjx tries to import the optional Warp (GPU) backend and prints a line when it
# is absent; on a CPU box that is expected, so keep it out of users' terminals.
with contextlib.redirect_stdout(io.StringIO()):
    from mujoco import mjx

from mjxbal import physics  # noqa: E402  (after the quiet mjx import)


@struct.dataclass
class State:
    """One env's state: the MJX data plus what an agent sees and the episode's status.

    `done` is 1.0 once the episode has ended (failure or time limit); `failed` is 1.0 when
    it ended in a fall, a forbidden floor contact or a non-finite physics state.
    """

    data: mjx.Data
    obs: jax.Array
    reward: jax.Array
    done: jax.Array
    failed: jax.Array
    step: jax.Array  # control steps taken in this episode (int32)
    info: dict[str, Any] = struct.field(default_factory=dict)


@struct.dataclass
class PushParams:
    """A horizontal push on the trunk: `impulse` N·s toward `direction` rad (0 = +x,
    forward; pi/2 = +y, left), delivered as a constant force from `time` for `duration` s."""

    direction: jax.Array
    impulse: jax.Array
    time: jax.Array
    duration: jax.Array

    @classmethod
    def make(cls, direction: Any = 0.0, impulse: Any = 0.0, time: Any = 0.2,
             duration: Any = 0.1) -> "PushParams":
        f = lambda x: jnp.asarray(x, jnp.float32)  # noqa: E731
        return cls(f(direction), f(impulse), f(time), f(duration))


def asset_path(name: str) -> str:
    """Absolute path of an MJCF file shipped in `mjxbal/assets/`."""
    return str(resources.files("mjxbal.assets").joinpath(name))


def uncommitted(tree: Any) -> Any:
    """`tree` with its JAX arrays rebuilt as uncommitted ones. `mjx.put_model` and
    `put_data` commit their arrays to the default device; anything computed from them
    eagerly is committed there too, and a jitted program spread over several devices
    then refuses it as an argument. Uncommitted arrays go wherever they are used."""
    return jax.tree.map(lambda x: jnp.asarray(np.asarray(x)) if isinstance(x, jax.Array) else x,
                        tree)


def put_model(mj_model: mujoco.MjModel) -> mjx.Model:
    """`mjx.put_model`, uncommitted."""
    return uncommitted(mjx.put_model(mj_model))


def put_data(mj_model: mujoco.MjModel, mj_data: mujoco.MjData) -> mjx.Data:
    """`mjx.put_data`, uncommitted."""
    return uncommitted(mjx.put_data(mj_model, mj_data))


def load_model(name: str) -> tuple[mujoco.MjModel, mjx.Model]:
    """The native model and its MJX copy for an asset file name."""
    mj_model = mujoco.MjModel.from_xml_path(asset_path(name))
    return mj_model, put_model(mj_model)


def push_force(push: PushParams, physics_step: jax.Array, dt: float) -> jax.Array:
    """World-frame force (3,) of the push pulse at an integer physics step.

    The pulse covers a whole number of physics steps, and its force is scaled so that
    force × (steps × dt) equals the commanded impulse exactly, whatever `duration` is.
    """
    start = jnp.round(push.time / dt).astype(jnp.int32)
    n_steps = jnp.maximum(jnp.round(push.duration / dt).astype(jnp.int32), 1)
    on = (physics_step >= start) & (physics_step < start + n_steps)
    magnitude = push.impulse / (n_steps.astype(jnp.float32) * dt)
    direction = jnp.stack([jnp.cos(push.direction), jnp.sin(push.direction), 0.0])
    return jnp.where(on, magnitude, 0.0) * direction


def apply_body_force(data: mjx.Data, body_id: int, force: jax.Array) -> mjx.Data:
    """Set `xfrc_applied` so that `force` acts at the body's centre of mass."""
    xfrc = jnp.zeros_like(data.xfrc_applied).at[body_id, :3].set(force)
    return data.replace(xfrc_applied=xfrc)


def substeps(model: mjx.Model, data: mjx.Data, n: int,
             before_step: Callable[[mjx.Data, jax.Array], mjx.Data],
             first_physics_step: jax.Array) -> mjx.Data:
    """Advance `n` physics steps with `lax.scan`; `before_step(data, k)` sets controls
    and applied forces before physics step number `k` (counted from episode start), so
    that low-level feedback runs at the physics rate while agents act less often."""

    def body(d, k):
        d = before_step(d, first_physics_step + k)
        return physics.step(model, d), None

    data, _ = jax.lax.scan(body, data, jnp.arange(n, dtype=jnp.int32))
    return data


def body_com_velocity(data: mjx.Data, body_rootid: jax.Array) -> jax.Array:
    """Linear velocity (nbody, 3) of each body's centre of mass, in the world frame.

    `cvel` is a spatial velocity expressed at the subtree CoM of each body's kinematic
    tree root; shifting it to the body's own CoM gives the point velocity.
    """
    ang, lin = data.cvel[:, :3], data.cvel[:, 3:]
    offset = data.xipos - data.subtree_com[body_rootid]
    return lin + jnp.cross(ang, offset)


def com_state(data: mjx.Data, body_mass: jax.Array, body_rootid: jax.Array,
              root_body: int) -> tuple[jax.Array, jax.Array]:
    """Whole-robot centre of mass position and velocity (3,), (3,)."""
    com = data.subtree_com[root_body]
    vel = body_com_velocity(data, body_rootid)
    mass = body_mass[1:]
    com_vel = (mass[:, None] * vel[1:]).sum(0) / mass.sum()
    return com, com_vel


def tilt_angles(xmat: jax.Array) -> jax.Array:
    """Forward and leftward tilt (2,) of a body's z axis from vertical, in rad."""
    z = xmat[:, 2]
    return jnp.stack([jnp.arctan2(z[0], z[2]), jnp.arctan2(z[1], z[2])])


def floor_gap(data: mjx.Data, geom_ids: jax.Array, geom_type: jax.Array,
              geom_size: jax.Array) -> jax.Array:
    """Height (n,) of the lowest point of each sphere or capsule above the floor plane
    z = 0; <= 0 means it touches the floor. The same test as a floor contact's distance,
    done kinematically, so that a geom whose touch only ends the episode needs no
    collision (and no constraint rows in the solver)."""
    radius = geom_size[:, 0]
    half = jnp.where(geom_type == int(mujoco.mjtGeom.mjGEOM_CAPSULE), geom_size[:, 1], 0.0)
    axis_z = data.geom_xmat[geom_ids][:, 2, 2]
    return data.geom_xpos[geom_ids][:, 2] - jnp.abs(axis_z) * half - radius


def is_finite(data: mjx.Data) -> jax.Array:
    """True when the physics state holds no NaN or Inf."""
    return jnp.isfinite(data.qpos).all() & jnp.isfinite(data.qvel).all()
