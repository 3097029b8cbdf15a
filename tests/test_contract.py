"""Every env of the registry meets the contract: an `Env` with an action spec, `dt` the
control period and `sim_dt` the physics step, a reset with the declared shapes and the
default task when none is given, a wrong action refused at trace time in one clear
message; and, in the slow stage (tracing each env's vmapped step takes 10-30 s), jit
and vmap of reset/step with the declared shapes, and its physics step equal to native
MuJoCo's on the states the env's own controllers visit, in one program."""
import functools

import jax
import jax.numpy as jnp
import mujoco
import numpy as np
import pytest

from mjxbal import make, registry
from mjxbal.envs.contract import Box, Discrete, Env

ENVS = registry.env_names()


@functools.cache
def _env(name):
    return make(name)


def _action(env, batch=None):
    spec = env.action_spec
    shape = (() if batch is None else (batch,)) + spec.shape
    if isinstance(spec, Discrete):
        return jnp.zeros(shape, jnp.int32)
    low = jnp.broadcast_to(jnp.asarray(spec.low, jnp.float32), spec.shape)
    high = jnp.broadcast_to(jnp.asarray(spec.high, jnp.float32), spec.shape)
    return jnp.broadcast_to(jnp.where(jnp.isfinite(low + high), (low + high) / 2, 0.0), shape)


@pytest.mark.parametrize("name", ENVS)
def test_env_declares_the_contract(name):
    env = _env(name)
    assert isinstance(env, Env) and env.name == name
    assert isinstance(env.action_spec, (Discrete, Box))
    assert env.sim_dt == pytest.approx(float(env.mj_model.opt.timestep))
    assert env.dt == pytest.approx(env.n_substeps * env.sim_dt)
    assert env.episode_time == pytest.approx(env.max_steps * env.dt)
    assert env.steps_for(env.episode_time) == env.max_steps
    assert env.num_actions == (env.action_spec.n if isinstance(env.action_spec, Discrete) else 0)
    one = jax.eval_shape(jax.jit(env.reset), jax.random.PRNGKey(0))   # the default task
    assert one.obs.shape == (env.observation_size,) and one.obs.dtype == jnp.float32
    assert set(one.metrics) == set(env.metric_names)


@pytest.mark.parametrize("name", ENVS)
def test_a_wrong_action_is_refused_when_traced(name):
    env = _env(name)
    state = jax.eval_shape(env.reset, jax.random.PRNGKey(0))
    spec = env.action_spec
    wrong = (jnp.zeros((2,), jnp.float32) if isinstance(spec, Discrete)
             else jnp.zeros(spec.shape + (2,), jnp.float32))
    with pytest.raises(TypeError, match=f"^{name}: a (discrete|continuous) action is"):
        jax.eval_shape(env.step, state, wrong)
    if isinstance(spec, Discrete):
        with pytest.raises(TypeError, match="integer dtype"):
            jax.eval_shape(env.step, state, jnp.float32(1.0))


@pytest.mark.slow
@pytest.mark.timeout(900)
@pytest.mark.parametrize("name", ENVS)
def test_jit_and_vmap_give_the_declared_shapes_and_native_mujocos_physics(name):
    """Three worlds, vmapped and jitted, take a few control steps of the env's own
    controllers: the state has the declared shapes; then from each visited state one
    more physics step with the same controls and applied forces, MJX against
    `mujoco.mj_step`. (Two programs: the visit, and the one physics step from each of
    its states.)"""
    from mjxbal import physics

    env = _env(name)
    m = env.mj_model
    tasks = jax.tree.map(lambda x: jnp.broadcast_to(x, (3,) + jnp.shape(x)), env.default_task())

    def visit(key, task):
        def body(s, _):
            nxt = env.step(s, _action(env), task)
            return nxt, nxt.data
        return jax.lax.scan(body, env.reset(key, task), None, length=3)

    after, visited = jax.jit(jax.vmap(visit))(jax.random.split(jax.random.PRNGKey(1), 3), tasks)
    assert after.obs.shape == (3, env.observation_size) and after.obs.dtype == jnp.float32
    assert after.done.shape == after.reward.shape == after.failed.shape == (3,)
    assert after.step.dtype == jnp.int32 and set(after.metrics) == set(env.metric_names)
    visited = jax.tree.map(lambda x: x[0], visited)   # the first world's three states
    stepped = jax.jit(jax.vmap(lambda d: physics.step(env.model, d)))(visited)
    d = mujoco.MjData(m)
    for i in range(3):
        row = jax.tree.map(lambda x, i=i: np.asarray(x[i]), visited)
        d.qpos[:], d.qvel[:], d.act[:] = row.qpos, row.qvel, row.act
        d.ctrl[:], d.xfrc_applied[:] = row.ctrl, row.xfrc_applied
        d.mocap_pos[:], d.mocap_quat[:] = row.mocap_pos, row.mocap_quat
        d.qacc_warmstart[:] = row.qacc_warmstart
        mujoco.mj_step(m, d)
        np.testing.assert_allclose(np.asarray(stepped.qpos[i]), d.qpos, atol=2e-4)
        np.testing.assert_allclose(np.asarray(stepped.qvel[i]), d.qvel, atol=2e-2, rtol=2e-2)


def test_a_discrete_value_out_of_range_is_clipped_the_same_way_for_every_env():
    spec = Discrete(3)
    got = [int(spec.check("x", jnp.int32(v))) for v in (-1, 0, 2, 7)]
    assert got == [0, 0, 2, 2]
    assert Box((2,)).check("x", np.zeros(2, np.float64)).dtype == jnp.float32
