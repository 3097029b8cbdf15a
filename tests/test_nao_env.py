"""The `nao` model and env: SPEC facts, the rounded sole, sensors, physics vs native
MuJoCo, and the ad-hoc controller's direction."""
import re

import jax
import jax.numpy as jnp
import mujoco
import numpy as np
import pytest

from mjxbal.agents import adhoc
from mjxbal.envs import base
from mjxbal.envs.nao import sole as nao_sole
from mjxbal.envs.push import PushTask

pytestmark = pytest.mark.timeout(300)

NO_PUSH = PushTask.make()


@pytest.fixture(scope="module")
def nao_env():
    from mjxbal import envs
    return envs.make("nao")


@pytest.fixture(scope="module")
def hold_run(nao_env):
    """Arms held down, from a given initial pitch rate, for 120 control steps (10.3 s)."""
    env = nao_env

    def run(rate):
        s = env.reset(jax.random.PRNGKey(0), NO_PUSH)
        s = s.replace(data=s.data.replace(qvel=s.data.qvel.at[env.pitch_dof].set(rate)))

        def body(st, _):
            nxt = env.step_target(st, jnp.float32(1.5708), NO_PUSH)
            return nxt, (nxt.obs, nxt.failed)
        return jax.lax.scan(body, s, None, length=120)[1]
    return jax.jit(jax.vmap(run))


def test_mass_and_height_match_spec(nao_env):
    m = nao_env.mj_model
    d = mujoco.MjData(m)
    mujoco.mj_forward(m, d)
    assert abs(nao_env.total_mass - 5.3) / 5.3 < 0.05
    head = m.geom("head").id
    height = d.geom_xpos[head][2] + m.geom_size[head][0]
    assert abs(height - 0.57) / 0.57 < 0.05
    assert m.nv == 8 and m.nu == 2  # free body + two shoulder pitch joints
    lo, hi = m.jnt_range[m.joint("left_shoulder_pitch").id]
    assert (lo, hi) == pytest.approx((-2.0857, 2.0857))
    assert m.actuator_forcerange[0] == pytest.approx((-1.33, 1.33))


def test_sole_in_the_mjcf_is_the_generated_profile():
    """The asset's numbers are what `nao_sole` computes for the one-sided sole."""
    from mjxbal import envs
    m = envs.make("nao", sole=nao_sole.ONE_SIDED).mj_model
    d = mujoco.MjData(m)
    mujoco.mj_forward(m, d)
    with open(base.asset_path("nao.xml")) as f:
        text = f.read()
    verts = np.array(re.search(r'mesh name="left_sole" vertex="([^"]*)"', text).group(1)
                     .split(), float).reshape(-1, 3)
    radius, centre, expected = nao_sole.parts(float(d.subtree_com[1][0]))
    np.testing.assert_allclose(verts, expected, atol=1e-5)
    ball = m.geom("left_sole_round").id
    assert m.geom_size[ball][0] == pytest.approx(radius, abs=1e-5)
    np.testing.assert_allclose(m.geom_pos[ball] - [0, 0.05, -0.3329], centre, atol=1e-5)
    # 1.6 cm at the thickest point, and the sole is the only thing on the floor.
    _, t = nao_sole.profile()
    assert t.max() == pytest.approx(0.016)
    assert d.ncon > 0
    for i in range(d.ncon):
        names = {m.geom(int(g)).name for g in d.contact[i].geom}
        assert names & {"left_sole_round", "right_sole_round", "left_sole_flat",
                        "right_sole_flat"}


def test_sole_peak_position_sets_curvature():
    back, front = nao_sole.ONE_SIDED.radii()
    assert back < front  # the short back side is the sharply curved one
    assert back == pytest.approx((0.16 / 3) ** 2 / (2 * 0.016))
    assert nao_sole.Sole(0.5).radii()[0] == pytest.approx(nao_sole.Sole(0.5).radii()[1])
    assert nao_sole.CHOSEN.radii() == pytest.approx((back, 0.28))
    with pytest.raises(ValueError):
        nao_sole.Sole(1.2)
    with pytest.raises(ValueError, match="both side radii"):
        nao_sole.Sole(1 / 3, back_radius=0.1)


def test_ellipse_sole_meets_heel_and_toe_with_its_radius():
    """The tilted ellipse: lowest at the peak, thickness below the foot there, through
    heel and toe, with the asked radius of curvature; too small a radius is refused."""
    shape = nao_sole.Sole(1 / 3, ellipse_radius=0.26)
    centre, axes, angle = nao_sole.ellipse(shape)
    q = np.array([[np.cos(angle), np.sin(angle)], [-np.sin(angle), np.cos(angle)]])
    phi = np.linspace(-np.pi, np.pi, 200001)
    pts = centre + (q @ np.stack([axes[0] * np.cos(phi), axes[1] * np.sin(phi)])).T
    low = pts[np.argmin(pts[:, 1])]
    np.testing.assert_allclose(low, [0.0, 0.0], atol=1e-5)
    bottom = pts[np.abs(pts[:, 1] - nao_sole.SOLE_THICKNESS) < 2e-5][:, 0]
    assert bottom.min() == pytest.approx(-0.16 / 3, abs=5e-4)
    assert bottom.max() == pytest.approx(0.32 / 3, abs=5e-4)
    near = np.abs(pts[:, 0]) < 0.004
    fit = np.polyfit(pts[near & (pts[:, 1] < 1e-3)][:, 0], pts[near & (pts[:, 1] < 1e-3)][:, 1], 2)
    assert 1 / (2 * fit[0]) == pytest.approx(0.26, rel=0.02)
    with pytest.raises(ValueError, match="hyperbola"):
        nao_sole.ellipse(nao_sole.Sole(1 / 3, ellipse_radius=0.15))


def test_rounded_sole_rocks_and_falls_either_way(hold_run, nao_env):
    """Arms still, nudged backward or forward: the robot rocks and is down (on a pole)
    the way it was nudged, backward sooner (the paper's easier way), never standing on
    the sole like a flat foot."""
    obs, failed = hold_run(jnp.array([-0.1, 0.1]))
    fell_at = []
    for i, sign in enumerate((-1, 1)):
        assert failed[i].max() == 1.0
        k = int(np.argmax(np.asarray(failed[i]) > 0))
        fell_at.append((k + 1) * nao_env.config.control_dt)
        assert np.sign(obs[i, k, 0]) == sign
    assert 0.3 < fell_at[0] < fell_at[1] < 10.0
    # It rocks: the pitch moves smoothly (no jump larger than the control step allows).
    assert np.abs(np.diff(np.asarray(obs[0, :10, 0]))).max() < 0.1


def test_sensors_match_the_state(nao_env):
    """Torso pitch from the IMU's z axis, the gyro and the joint sensors agree with the
    state they measure, after a step of native MuJoCo."""
    m = nao_env.mj_model
    d = mujoco.MjData(m)
    mujoco.mj_resetData(m, d)
    d.qvel[nao_env.pitch_dof] = 0.3
    d.ctrl[:] = 1.2
    for _ in range(20):
        mujoco.mj_step(m, d)
    mujoco.mj_forward(m, d)
    obs = np.asarray(nao_env.observe(base.mjx.put_data(m, d)))
    zaxis = d.xmat[nao_env.torso].reshape(3, 3)[:, 2]
    assert obs[0] == pytest.approx(np.arctan2(zaxis[0], zaxis[2]), abs=1e-5)
    omega_local = d.xmat[nao_env.torso].reshape(3, 3).T @ d.qvel[3:6]
    assert obs[1] == pytest.approx(omega_local[1], abs=1e-4)
    assert obs[2] == pytest.approx(d.qpos[nao_env.arm_qadr].mean(), abs=1e-6)


def test_mjx_matches_native_mujoco(nao_env):
    """The env's MJX physics against `mujoco.mj_step` on the same commands, control
    period by control period from the same state (the rocking is unstable, so a free
    run amplifies any rounding difference; each period is compared from a common start),
    with the servos saturating and the soles rolling."""
    env = nao_env
    m = env.mj_model
    targets = jnp.asarray(1.5708 + 0.4 * np.sin(np.arange(12)), jnp.float32)
    s = env.reset(jax.random.PRNGKey(3), NO_PUSH)

    @jax.jit
    def roll(s):
        def body(st, tgt):
            nxt = env.step_target(st, tgt, NO_PUSH)
            return nxt, (nxt.data.qpos, nxt.data.qvel, nxt.data.ctrl)
        return jax.lax.scan(body, s, targets)[1]
    qpos, qvel, ctrl = (np.asarray(a) for a in roll(s))

    d = mujoco.MjData(m)
    start = np.asarray(s.data.qpos), np.asarray(s.data.qvel), np.full(m.nu, 1.5708)
    max_move = env.config.shoulder_speed * env.sim_dt
    for i, tgt in enumerate(np.asarray(targets)):
        d.qpos[:], d.qvel[:], d.ctrl[:] = start
        for _ in range(env.n_substeps):
            d.ctrl[:] += np.clip(tgt - d.ctrl, -max_move, max_move)
            env.arcs.set_native(m, d)  # the two-arc sole's switch, as the MJX step does
            mujoco.mj_step(m, d)
        np.testing.assert_allclose(qpos[i], d.qpos, atol=1e-3)
        np.testing.assert_allclose(qvel[i], d.qvel, atol=5e-2)
        start = qpos[i], qvel[i], ctrl[i]
    assert abs(qpos[-1][5]) > 0.01  # it did rock


def test_adhoc_reacts_in_the_right_direction():
    """Tilting forward sends the arms back (above pi/2), backward sends them forward;
    the target stays in [60, 120] degrees but for the gyro term, which is added only
    while the torso returns toward upright."""
    c = adhoc.AdhocConfig()
    fwd = adhoc.shoulder_target(c, jnp.float32(0.1), jnp.float32(0.5), jnp.float32(0.05))
    back = adhoc.shoulder_target(c, jnp.float32(-0.1), jnp.float32(-0.5), jnp.float32(-0.05))
    assert fwd > c.shoulder > back
    far = adhoc.shoulder_target(c, jnp.float32(2.0), jnp.float32(0.0), jnp.float32(2.0))
    assert float(far) == pytest.approx(c.high)
    # Returning toward upright from a forward lean (diff < 0, gyro < 0): gyro term added.
    returning = adhoc.shoulder_target(c, jnp.float32(0.1), jnp.float32(-0.5), jnp.float32(0.15))
    leaving = adhoc.shoulder_target(c, jnp.float32(0.1), jnp.float32(-0.5), jnp.float32(0.05))
    assert float(leaving - returning) == pytest.approx(0.2 * 0.5, abs=1e-6)


def test_dqn_actions_move_the_command_by_five_degrees(nao_env):
    s = nao_env.reset(jax.random.PRNGKey(0), NO_PUSH)
    back = jax.jit(nao_env.step)(s, jnp.int32(0), NO_PUSH)
    fwd = jax.jit(nao_env.step)(s, jnp.int32(1), NO_PUSH)
    assert float(back.info["target"] - 1.5708) == pytest.approx(np.deg2rad(5), abs=1e-5)
    assert float(fwd.info["target"] - 1.5708) == pytest.approx(-np.deg2rad(5), abs=1e-5)
    assert float(back.obs[2]) > float(fwd.obs[2])
    assert float(back.reward) == pytest.approx(-abs(float(back.obs[0])))
