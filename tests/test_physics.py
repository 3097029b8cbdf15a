"""`mjxbal.physics.step` (solver iterations unrolled) is `mjx.step`, state by state.

Along a pushed, contact-rich trajectory of each robot, one step of each from the same
state must give the same next state to float32 round-off, with the solver's early stop
(tolerance) both reachable and not.
"""
import jax
import jax.numpy as jnp
import numpy as np
import pytest
from mujoco import mjx

from mjxbal import envs, physics

N = 60  # physics steps along the reference trajectory


def _trajectory(mx, d0, push_body: int, push):
    """`mjx.step` states along N steps under a 5-step horizontal shove (batched worlds)."""
    def body(d, k):
        f = jnp.where(k < 5, push, 0.0)
        d = d.replace(xfrc_applied=d.xfrc_applied.at[push_body, :3].set(f))
        return mjx.step(mx, d), d
    return jax.lax.scan(body, d0, jnp.arange(N))[1]


@pytest.mark.parametrize("robot,tolerance", [("ars", None), ("ars", 0.0), ("nao", None)])
def test_unrolled_solver_step_equals_mjx_step(robot, tolerance):
    env = envs.make(robot)
    m = env.mj_model
    if tolerance is not None:
        m.opt.tolerance = tolerance  # 0: no world stops early, every iteration runs
    mx = mjx.put_model(m)
    d0 = mjx.make_data(mx).replace(qpos=jnp.asarray(m.qpos0))
    pushes = jnp.array([[400.0, 0, 0], [0, -300.0, 0], [-250.0, 250.0, 0]]) * (m.body_mass.sum() / 70.0)
    body_id = 1

    @jax.jit
    def compare(pushes):
        states = jax.vmap(lambda p: _trajectory(mx, d0, body_id, p))(pushes)
        flat = jax.tree.map(lambda x: x.reshape((x.shape[0] * x.shape[1],) + x.shape[2:]), states)
        ref = jax.vmap(mjx.step, (None, 0))(mx, flat)
        got = jax.vmap(physics.step, (None, 0))(mx, flat)
        return ref, got

    ref, got = compare(pushes)
    for name in ("qpos", "qvel", "qacc", "qfrc_constraint"):
        a, b = np.asarray(getattr(ref, name)), np.asarray(getattr(got, name))
        assert np.all(np.isfinite(a)), name
        scale = max(1.0, float(np.abs(a).max()))
        assert np.abs(a - b).max() <= 1e-5 * scale, f"{robot} {name}: {np.abs(a - b).max()} (scale {scale})"
    # the trajectory touched the floor and the constraint forces were not trivial
    assert float(np.abs(np.asarray(ref.qfrc_constraint)).max()) > 1.0
