"""`darwin`: SPEC facts from the model, the gait's leg IK and oscillators, MJX against
native MuJoCo on the gait's closed loop, welded feet, walking, the accelerometer on an
inclined board, learning toward upright, and the command lines."""
import json
import subprocess
import sys

import jax
import jax.numpy as jnp
import mujoco
import numpy as np
import pytest

from mjxbal.envs.base import asset_path
from mjxbal.envs.darwin import gait
from mjxbal.envs.darwin.gait import GaitParams

pytestmark = pytest.mark.timeout(600)


def test_mass_height_and_servos_match_spec():
    m = mujoco.MjModel.from_xml_path(asset_path("darwin.xml"))
    torso = m.body("torso").id
    assert m.body_subtreemass[torso] == pytest.approx(2.9, rel=0.05)
    assert m.body("torso").mass[0] == pytest.approx(0.975)
    d = mujoco.MjData(m)
    mujoco.mj_forward(m, d)  # qpos0: standing straight, soles on the floor
    top = d.geom_xpos[m.geom("head").id][2] + m.geom_size[m.geom("head").id][0]
    assert top == pytest.approx(0.45, rel=0.05)
    assert m.nu == 20 and m.nv == 26
    np.testing.assert_allclose(m.actuator_forcerange, np.tile([-2.5, 2.5], (20, 1)))
    sole = m.geom("left_sole")
    np.testing.assert_allclose(2 * m.geom_size[sole.id], [0.104, 0.066, 0.008])
    soles = d.geom_xpos[[m.geom(f"left_{c}").id for c in ("toe_in", "heel_out")]]
    assert soles[:, 2] - 0.005 == pytest.approx([0.0, 0.0], abs=1e-9)


def test_leg_ik_puts_the_ankle_on_target_with_the_foot_flat():
    """Known answer: MuJoCo's forward kinematics of the IK's angles."""
    m = mujoco.MjModel.from_xml_path(asset_path("darwin.xml"))
    d = mujoco.MjData(m)
    names = ("hip_yaw", "hip_roll", "hip_pitch", "knee", "ankle_pitch", "ankle_roll")
    for target in ([0.01, 0.0, -0.17], [-0.02, 0.015, -0.16], [0.03, -0.01, -0.15]):
        q = np.asarray(gait.leg_ik(jnp.asarray(target, jnp.float32)))
        for name, angle in zip(names, q, strict=True):
            d.qpos[m.jnt_qposadr[m.joint(f"left_{name}").id]] = angle
        mujoco.mj_kinematics(m, d)
        ankle = d.xpos[m.body("left_foot").id] - d.xpos[m.body("left_pelvis").id]
        np.testing.assert_allclose(ankle, target, atol=1e-5)
        np.testing.assert_allclose(d.xmat[m.body("left_foot").id].reshape(3, 3), np.eye(3),
                                   atol=1e-5)


def test_movement_oscillator_holds_in_double_support_and_lifts_in_swing():
    p = GaitParams(step_length=0.02)
    t = jnp.linspace(0.0, p.period, 241)[:-1]
    left, right = jax.vmap(lambda x: gait.foot_positions(x, p))(t)
    quarter = p.dsp_ratio * p.period / 4
    dsp = np.asarray((t < quarter) | (jnp.abs(t - p.period / 2) < quarter))
    height = -(gait.THIGH + gait.CALF - p.z_offset)
    lift_r = np.asarray(right[:, 2]) - height - p.sway_z * (1 + np.cos(4 * np.pi * t / p.period))
    lift_l = np.asarray(left[:, 2]) - height - p.sway_z * (1 + np.cos(4 * np.pi * t / p.period))
    assert np.abs(lift_r[dsp]).max() < 1e-6 and np.abs(lift_l[dsp]).max() < 1e-6
    assert lift_r.max() == pytest.approx(p.foot_lift, rel=1e-3)   # right swings first
    assert np.abs(lift_r[np.asarray(t) > p.period / 2]).max() < 1e-6
    # each foot moves step_length relative to the hip over a stride, and back
    swing = np.asarray(right[:, 0]) - np.asarray(left[:, 0])
    assert swing.max() - swing.min() == pytest.approx(2 * p.step_length, rel=1e-3)


@pytest.fixture(scope="module")
def walked():
    """10 s of the gait alone on flat ground, and standing still on a 10 degree board:
    per step the accelerometer pitch, the torso's true pitch and the walked distance."""
    from mjxbal import envs
    from mjxbal.envs.darwin.env import DarwinTask
    from mjxbal.envs.darwin.terrain import Terrain
    env = envs.make("darwin", episode_time=10.0)
    tasks = jax.vmap(lambda s, sc, tilt: DarwinTask.make(
        gait=GaitParams(step_length=s, scale=sc), terrain=Terrain.board(tilt)))(
        jnp.array([0.02, 0.0]), jnp.array([1.0, 0.0]), jnp.deg2rad(jnp.array([0.0, 10.0])))

    def run(task):
        def body(s, _):
            s = env.step(s, jnp.int32(0), task)
            return s, (s.obs[0], env.robot.body_angles(s.data)[1], s.metrics["distance"],
                       s.failed, s.nonfinite)
        _, out = jax.lax.scan(body, env.reset(jax.random.PRNGKey(0), task), None,
                              length=env.max_steps)
        return out

    names = ("acc_pitch", "pitch", "distance", "failed", "nonfinite")
    return env, dict(zip(names, (np.asarray(x) for x in jax.jit(jax.vmap(run))(tasks)),
                         strict=True))


def test_gait_walks_forward_for_ten_seconds_without_falling(walked):
    env, out = walked
    assert out["failed"][0, -1] == 0 and out["nonfinite"][0, -1] == 0
    speed = (out["distance"][0, -1] - out["distance"][0, 0]) / (10.0 - env.dt)
    nominal = gait.stride_speed(GaitParams(step_length=0.02))
    assert 0.5 * nominal < speed < 1.2 * nominal      # measured: 0.9 x nominal


def test_accelerometer_pitch_equals_torso_pitch_on_a_board_at_rest(walked):
    """To the sensor's resolution: whole 10-bit ADC counts over +-4 g, one count about
    0.45 degrees of pitch near upright."""
    from mjxbal.envs.darwin.model import ACC_LSB

    _, out = walked
    assert out["failed"][1, -1] == 0
    acc, true = np.rad2deg(out["acc_pitch"][1, -5:]), np.rad2deg(out["pitch"][1, -5:])
    np.testing.assert_allclose(acc, true, atol=np.rad2deg(ACC_LSB / 9.81))
    assert true.mean() == pytest.approx(-10.0, abs=1.5)   # leaning back with the board


def test_mjx_matches_native_mujoco_on_the_gait_closed_loop():
    """0.3 s of walking from the stance, the gait's feedback reading each simulator's own
    gyro: the same joint trajectory to within 5 mrad."""
    from mjxbal import envs
    from mjxbal.envs.darwin.env import DarwinTask
    from mjxbal.envs.darwin.terrain import mocap_poses
    env = envs.make("darwin")
    task = DarwinTask.make(gait=GaitParams(step_length=0.02))
    start = env.reset(jax.random.PRNGKey(0), task)
    offset = jnp.zeros(())
    period = jax.jit(lambda d, first: env._physics(d, task, offset, first)[0])
    mjx_data = period(start.data, jnp.int32(0))
    second = period(mjx_data, jnp.int32(env.n_substeps))
    m = env.mj_model
    d = mujoco.MjData(m)
    d.qpos[:], d.qvel[:], d.ctrl[:] = (np.asarray(x) for x in (start.data.qpos,
                                                              start.data.qvel, start.data.ctrl))
    pos, quat = (np.asarray(x) for x in mocap_poses(task.terrain, jnp.zeros(())))
    d.mocap_pos[:], d.mocap_quat[:] = pos, quat
    mujoco.mj_forward(m, d)
    targets = jax.jit(lambda t, g: env._targets(
        env.robot._rest.replace(sensordata=g), t, task, offset))
    max_move = env.config.servo_speed * env.sim_dt
    for k in range(60):
        target = np.asarray(targets(jnp.float32(k * env.sim_dt), jnp.asarray(d.sensordata,
                                                                          jnp.float32)))
        d.ctrl[:] += np.clip(target - d.ctrl, -max_move, max_move)
        mujoco.mj_step(m, d)
        if k == 29:
            np.testing.assert_allclose(d.qpos[7:], np.asarray(mjx_data.qpos[7:]), atol=5e-3)
    np.testing.assert_allclose(d.qpos[7:], np.asarray(second.qpos[7:]), atol=5e-3)
    np.testing.assert_allclose(d.qpos[:3], np.asarray(second.qpos[:3]), atol=2e-3)


@pytest.mark.slow  # a program of its own: a minute cold
def test_welded_feet_stay_put_while_the_hips_turn_the_body():
    from mjxbal.envs.darwin.env import DarwinTask
    from mjxbal.robots.darwin import learning
    env = learning.learning_env("hip", 50)
    task = DarwinTask.make(gait=GaitParams(scale=0.0))
    actions = jnp.asarray([1] * 8 + [2] * 16, jnp.int32)
    feet = [env.mj_model.body(f"{s}_foot").id for s in ("left", "right")]

    def body(s, a):
        s = env.step(s, a, task)
        return s, (s.data.xpos[jnp.asarray(feet)], s.obs[0], s.info["offset"])

    _, (xpos, pitch, offset) = jax.jit(lambda s: jax.lax.scan(body, s, actions))(
        env.reset(jax.random.PRNGKey(0), task))
    xpos = np.asarray(xpos)
    assert np.abs(xpos - xpos[:1]).max() < 1e-3
    assert np.rad2deg(np.asarray(offset))[7] == pytest.approx(8.0)
    # the body follows the offset one-to-one, sagging a little under its own weight
    np.testing.assert_allclose(np.asarray(pitch), np.asarray(offset), atol=np.deg2rad(1.0))


def test_discretiser_reads_only_its_features():
    from mjxbal.robots.darwin import learning
    disc = learning.discretiser()
    obs = jnp.zeros(17).at[1].set(5.0).at[2:].set(-3.0)
    assert int(disc(obs)) == learning.UPRIGHT
    assert int(disc(obs.at[0].set(np.deg2rad(3.2)))) == learning.UPRIGHT + 3
    assert int(disc(obs.at[0].set(-1.0))) == 0


def _cli(*args, timeout=120):
    return subprocess.run([sys.executable, "-m", *args], capture_output=True, text=True,
                          timeout=timeout)


@pytest.mark.parametrize("args", [
    ("mjxbal.experiments", "darwin", "--max-slope", "40"),
    ("mjxbal.experiments", "darwin", "--seeds", "4", "--board-seeds", "8"),
    ("mjxbal.experiments", "darwin", "--transfer-trials", "-1"),
    ("mjxbal.experiments", "darwin", "--parts", "walls"),
    ("mjxbal.sweep", "--robot", "darwin", "--seeds", "0"),
    ("mjxbal.sweep", "--robot", "darwin", "--trials", "x"),
])
def test_bad_darwin_input_gives_one_line_and_exit_2(args):
    r = _cli(*args)
    assert r.returncode == 2, r.stderr
    assert len(r.stderr.strip().splitlines()) == 1 and "Traceback" not in r.stderr


@pytest.mark.slow
def test_learning_falls_and_points_upright():
    """100 trials of 8 learners: the steps to upright fall toward the fewest, and the
    greedy action turns the body toward upright in nearly every state well inside the
    offset's reach that a learner visited often (measured: 95 % over 64 learners; the
    misses sit near the +-20 degree limit, where one action does nothing)."""
    from mjxbal.robots.darwin import learning
    from mjxbal.runner.pieces import Runner
    out = learning.learn(Runner(None, log=lambda *a: None), jax.random.PRNGKey(0), 8, 100, 0,
                         200, 100, 8, 1)
    lengths = out.hip_lengths
    assert lengths[:, -10:].mean() < 0.35 * lengths[:, :10].mean()
    assert lengths[:, -10:].mean() < 3 * learning.optimal_steps()
    often = (out.visits >= 10) & learning.inner_states()[None, :]
    assert learning.pointing_share(out.tables, often) > 0.9


@pytest.mark.slow
@pytest.mark.timeout(1800)
def test_tiny_experiments_run_end_to_end(tmp_path):
    """`python -m mjxbal.experiments darwin`, tiny: learning, the board and the ramps. (The
    darwin sweep's end-to-end run is tests/test_devices.py's, which runs it twice.)"""
    r = _cli("mjxbal.experiments", "darwin", "--seeds", "2", "--trials", "2",
             "--transfer-trials", "1", "--board-seeds", "1", "--ramp-seeds", "1",
             "--max-slope", "1", "--out", str(tmp_path / "x"), timeout=900)
    assert r.returncode == 0, r.stderr[-2000:]
    payload = json.loads((tmp_path / "x" / "darwin.json").read_text())
    assert {"learning", "board", "ramps"} <= set(payload)
    for f in ("learning.png", "board.png", "ramps.png", "ramps.csv", "learning.csv"):
        assert (tmp_path / "x" / f).exists()
