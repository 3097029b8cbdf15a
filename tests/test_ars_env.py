"""The `ars` env: interface shapes, the push impulse, CoM kinematics, and agreement of
the MJX model with native MuJoCo on the same closed-loop trajectory."""
import jax
import jax.numpy as jnp
import mujoco
import numpy as np
import pytest

from mjxbal import envs
from mjxbal.envs import base
from mjxbal.envs.base import mjx
from mjxbal.envs.push import PushTask, push_force

N_STEPS = 50  # one compiled rollout length (1 s) serves every test here


def scan_rollout(env):
    """Jitted: N_STEPS control steps of `env` from a given start data under a push and a
    fixed action; returns the final State, and the observation, reward and qpos of each step."""

    def run(data, push, action):
        s = env.reset(jax.random.PRNGKey(0), push).replace(data=data)

        def body(s, _):
            s = env.step(s, action, push)
            return s, (s.obs, s.reward, s.data.qpos)

        return jax.lax.scan(body, s, None, length=N_STEPS)

    return jax.jit(run)


@pytest.fixture(scope="module")
def rollout(ars_env):
    return scan_rollout(ars_env)


@pytest.fixture(scope="module")
def start_data(ars_env):
    """Jitted: a fresh mjx.Data at the given qpos, kinematics computed."""
    env = ars_env
    forward = jax.jit(lambda qpos, qvel: mjx.forward(
        env.model, mjx.make_data(env.model).replace(qpos=qpos, qvel=qvel)))
    still = jnp.zeros(env.mj_model.nv)
    return lambda qpos=env.qpos0, qvel=still: forward(qpos, qvel)


@pytest.fixture(scope="module")
def standing(start_data):
    return start_data()


def test_reset_and_step_shapes(ars_env, rollout, standing):
    env = ars_env
    push = PushTask.make(0.0, 10.0)
    s = jax.eval_shape(env.reset, jax.random.PRNGKey(0), push)
    assert s.obs.shape == (env.observation_size,) and s.obs.dtype == jnp.float32
    assert s.reward.shape == () and s.done.shape == () and s.step.dtype == jnp.int32
    s2 = jax.eval_shape(env.step, s, jnp.int32(3), push)
    assert s2.obs.shape == s.obs.shape and s2.reward.dtype == jnp.float32
    final, (obs, reward, _) = rollout(standing, push, jnp.int32(0))
    assert int(final.step) == N_STEPS and float(final.done) == 0.0
    assert set(np.unique(np.asarray(reward)).tolist()) <= {2.0, 3.0}  # balanced throughout
    assert np.asarray(reward)[-1] == 3.0, "at rest again: the calm reward"
    assert env.num_actions == 9 and env.actions[0].tolist() == [0.0, 0.0]


@pytest.mark.parametrize("direction_deg", [0.0, 120.0])
def test_impulse_changes_momentum_by_commanded_amount(ars_env, rollout, start_data,
                                                      direction_deg):
    """Lifted 2 m into the air, only the push acts horizontally, so the robot's
    horizontal momentum must change by exactly the commanded impulse."""
    env = ars_env
    impulse = 25.0
    push = PushTask.make(np.deg2rad(direction_deg), impulse, time=0.1, duration=0.1)
    _, (obs, _, qpos) = rollout(start_data(env.qpos0.at[2].add(2.0)), push, jnp.int32(0))
    assert float(qpos[15, 2]) > 2.0, "robot must still be in the air"
    mass = float(env.mj_model.body_subtreemass[env.trunk])
    dp = mass * (np.asarray(obs[15, 2:4]) - np.asarray(obs[0, 2:4]))  # before / after the pulse
    want = impulse * np.array([np.cos(np.deg2rad(direction_deg)), np.sin(np.deg2rad(direction_deg))])
    np.testing.assert_allclose(dp, want, atol=0.02 * impulse)


def test_push_pulse_integrates_to_impulse():
    dt = 0.005
    push = PushTask.make(np.deg2rad(45.0), 12.0, time=0.2, duration=0.07)
    forces = jax.vmap(lambda k: push_force(push, k, dt))(jnp.arange(200))
    total = np.asarray(forces.sum(0)) * dt
    np.testing.assert_allclose(np.linalg.norm(total), 12.0, rtol=1e-5)
    np.testing.assert_allclose(total[:2] / 12.0, [np.sqrt(0.5)] * 2, rtol=1e-5)


def test_com_velocity_matches_native_subtree_velocity(ars_env):
    env = ars_env
    m = env.mj_model
    d = mujoco.MjData(m)
    rng = np.random.default_rng(0)
    d.qpos[:] = m.qpos0 + 0.05 * rng.standard_normal(m.nq) * (np.arange(m.nq) >= 7)
    d.qvel[:] = rng.standard_normal(m.nv)
    mujoco.mj_forward(m, d)
    mujoco.mj_subtreeVel(m, d)
    dx = mjx.put_data(m, d)
    com, vel = base.com_state(dx, env.body_mass, env.body_rootid, env.trunk)
    np.testing.assert_allclose(np.asarray(com), d.subtree_com[env.trunk], atol=1e-5)
    np.testing.assert_allclose(np.asarray(vel), d.subtree_linvel[env.trunk], atol=1e-4)


_CTRL = {}


def _ctrl_fn(env):
    """The env's control law, jitted once, to drive native MuJoCo."""
    if "fn" not in _CTRL:
        _CTRL["fn"] = jax.jit(env._ctrl)
    return _CTRL["fn"]


@pytest.mark.parametrize("action", [0, 4])
def test_mjx_matches_native_mujoco_for_one_second(ars_env, rollout, standing, action):
    """Same model, same push, same controller law (evaluated on each engine's own
    state at every physics step): MJX and mujoco.mj_step agree on the trajectory."""
    env = ars_env
    m = env.mj_model
    push = PushTask.make(np.deg2rad(30.0), 20.0)
    n_ctrl = N_STEPS
    assert abs(n_ctrl * env.config.control_dt - 1.0) < 1e-9
    _, (_, _, q_mjx) = rollout(standing, push, jnp.int32(action))

    d = mujoco.MjData(m)
    mujoco.mj_forward(m, d)
    q_native = []
    for k in range(n_ctrl * env.n_substeps):
        d.ctrl[:] = np.asarray(_ctrl_fn(env)(mjx.put_data(m, d), jnp.int32(action)))
        d.xfrc_applied[:] = 0.0
        d.xfrc_applied[env.trunk, :3] = np.asarray(push_force(push, jnp.int32(k), env.sim_dt))
        mujoco.mj_step(m, d)
        if (k + 1) % env.n_substeps == 0:
            q_native.append(d.qpos.copy())
    q_native = np.array(q_native)
    assert np.abs(q_native[-1, :2] - m.qpos0[:2]).max() > 0.005, "the push must move the robot"
    np.testing.assert_allclose(np.asarray(q_mjx), q_native, atol=1e-3)


def test_forbidden_floor_contact_fails_the_episode(ars_env, rollout, start_data):
    """Laid on the floor the robot touches it with its trunk: a failure, never survival."""
    env = ars_env
    quat = np.array([np.cos(np.pi / 4), 0.0, np.sin(np.pi / 4), 0.0])  # pitched 90 deg
    qpos = env.qpos0.at[3:7].set(quat).at[2].set(0.14)
    final, _ = rollout(start_data(qpos), PushTask.make(0.0, 0.0), jnp.int32(0))
    assert float(final.failed) == 1.0 and float(final.metrics["floor_contact"]) == 1.0


def test_nonfinite_state_is_a_failure(ars_env, rollout, standing):
    data = standing.replace(qvel=standing.qvel.at[10].set(jnp.nan))
    final, (obs, _, _) = rollout(data, PushTask.make(0.0, 0.0), jnp.int32(0))
    assert float(final.failed) == 1.0 and float(final.nonfinite) == 1.0
    assert np.isfinite(np.asarray(obs)).all(), "observations stay finite for the learner"


def test_continuous_arms_are_the_discrete_swings_where_they_meet(ars_env, rollout, standing):
    """`arms="continuous"` on a swing's own (pitch, roll) steps to the discrete action's
    state bit for bit; a mirrored action flips the roll only; other modes are refused.
    (The discrete side is the module's compiled rollout.)"""
    cont = envs.make("ars", arms="continuous")
    assert cont.action_spec.shape == (2,) and ars_env.num_actions == 9
    task = PushTask.make(np.pi / 2, 20.0)
    k = 5
    _, (a_obs, _, a_qpos) = rollout(standing, task, jnp.int32(k))
    _, (b_obs, _, b_qpos) = scan_rollout(cont)(standing, task, ars_env.actions[k])
    np.testing.assert_array_equal(a_qpos, b_qpos)
    np.testing.assert_array_equal(a_obs, b_obs)
    assert float(jnp.abs(a_qpos[-1] - a_qpos[0]).max()) > 0.01, "the swing moved the body"
    _, mirrored = cont.mirror(a_obs[0], jnp.asarray([0.5, 0.25]))
    np.testing.assert_array_equal(mirrored, [0.5, -0.25])
    with pytest.raises(ValueError, match="arms must be one of"):
        envs.make("ars", arms="both")
