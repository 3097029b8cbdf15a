"""Pieces every mjxbal robot's env shares: model loading, substepping, centre-of-mass
kinematics and floor-touch queries (the State and the contract are in `contract`, the
push in `push`).

Everything here is a pure function of arrays (no hidden state), so an env built from
it can be jitted, vmapped over its tasks and scanned over time.
"""
from __future__ import annotations

import contextlib
import hashlib
import io
from importlib import resources
from typing import Any, Callable

import jax
import jax.numpy as jnp
import mujoco
import numpy as np

# mujoco.mjx tries to import the optional Warp (GPU) backend and prints a line when it
# is absent; on a CPU box that is expected, so keep it out of users' terminals.
with contextlib.redirect_stdout(io.StringIO()):
    from mujoco import mjx

from mjxbal import exported, physics  # noqa: E402  (after the quiet mjx import)
from mjxbal.batching import tied  # noqa: E402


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
    """`mjx.put_model`, uncommitted (put on this process's own device first: MJX's
    default is `jax.devices()[0]`, another process's in a multi-process job), and noted
    for the keys of the programs exported from now on (`exported.note_model`)."""
    exported.note_model(model_digest(mj_model))
    return uncommitted(mjx.put_model(mj_model, device=jax.local_devices()[0]))


def model_digest(mj_model: mujoco.MjModel) -> str:
    """A hash of the whole native model (its MJB binary: every array and option)."""
    binary = np.empty(mujoco.mj_sizeModel(mj_model), np.uint8)
    mujoco.mj_saveModel(mj_model, None, binary)
    return hashlib.sha256(binary.tobytes()).hexdigest()[:32]


def put_data(mj_model: mujoco.MjModel, mj_data: mujoco.MjData) -> mjx.Data:
    """`mjx.put_data`, uncommitted (see `put_model`)."""
    return uncommitted(mjx.put_data(mj_model, mj_data, device=jax.local_devices()[0]))


def load_model(name: str) -> tuple[mujoco.MjModel, mjx.Model]:
    """The native model and its MJX copy for an asset file name."""
    mj_model = mujoco.MjModel.from_xml_path(asset_path(name))
    return mj_model, put_model(mj_model)


def substeps(model: mjx.Model, data: mjx.Data, n: int,
             before_step: Callable[[mjx.Data, jax.Array], mjx.Data],
             first_physics_step: jax.Array,
             model_for: Callable[[mjx.Model, mjx.Data], mjx.Model] | None = None) -> mjx.Data:
    """Advance `n` physics steps with `lax.scan`; `before_step(data, k)` sets controls
    and applied forces before physics step number `k` (counted from episode start), so
    that low-level feedback runs at the physics rate while agents act less often.
    `model_for(model, data)`, if given, is the model each step uses (a geometry that
    depends on the state, e.g. which arc of a two-arc sole is under the foot)."""
    return substeps_watching(model, data, n, before_step, first_physics_step, model_for)[0]


def substeps_watching(model: mjx.Model, data: mjx.Data, n: int,
                      before_step: Callable[[mjx.Data, jax.Array], mjx.Data],
                      first_physics_step: jax.Array,
                      model_for: Callable[[mjx.Model, mjx.Data], mjx.Model] | None = None,
                      watch: Callable[[mjx.Data], jax.Array] | None = None
                      ) -> tuple[mjx.Data, jax.Array]:
    """`substeps`, and whether `watch(data)` held after any of the physics steps (an
    event shorter than a control period, e.g. a bounce, that the period's end would
    miss)."""

    def body(carry, k):
        d, seen = carry
        d = before_step(d, first_physics_step + k)
        m = model if model_for is None else model_for(model, d)
        d = physics.step(m, d)
        return (d, seen | (False if watch is None else watch(d))), None

    # Tied: batched from the start under vmap, so the scan is batched in one pass.
    carry = tied((data, jnp.zeros((), bool)), (data, first_physics_step))
    (data, seen), _ = jax.lax.scan(body, carry, jnp.arange(n, dtype=jnp.int32))
    return data, seen


def substeps_mean(model: mjx.Model, data: mjx.Data, n: int,
                  before_step: Callable[[mjx.Data, jax.Array], mjx.Data],
                  first_physics_step: jax.Array, measure: Callable[[mjx.Data], jax.Array]
                  ) -> tuple[mjx.Data, jax.Array]:
    """`substeps`, and the mean of `measure(data)` after each of the physics steps (a
    sensor read as its average over the control period, e.g. a contact force that
    chatters from one physics step to the next)."""

    def body(carry, k):
        d, total = carry
        d = physics.step(model, before_step(d, first_physics_step + k))
        return (d, total + measure(d)), None

    carry = tied((data, jnp.zeros_like(measure(data))), (data, first_physics_step))
    (data, total), _ = jax.lax.scan(body, carry, jnp.arange(n, dtype=jnp.int32))
    return data, total / n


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
