"""`hoap2`: SPEC facts from the model, the sole force sensors in MJX against native
MuJoCo, the board's frame, the demonstrations, balance (standing, pushes, and the
largest steady pull held by the ankle strategy alone and with the hip), the force
estimated from the feet, and the command lines."""
import json
import subprocess
import sys

import jax
import jax.numpy as jnp
import mujoco
import numpy as np
import pytest

from mjxbal.envs.base import asset_path
from mjxbal.envs.hoap2 import arm as hoap2_arm

pytestmark = pytest.mark.timeout(600)
PULL_RATE = 3.0   # N/s


def _cli(*args, timeout=120):
    return subprocess.run([sys.executable, "-m", *args], capture_output=True, text=True,
                          timeout=timeout)


def test_model_matches_spec():
    """25 actuated joints at +-9 N.m, about 7 kg and 0.5 m, four force sensors per sole,
    the sponge's two passive joints, the chest's mass."""
    from mjxbal.envs.hoap2.model import stance_qpos
    m = mujoco.MjModel.from_xml_path(asset_path("hoap2.xml"))
    assert m.nu == 25 and m.nv == 6 + 25 + 2
    assert np.allclose(m.actuator_ctrlrange, [[-9, 9]] * 25)
    pelvis = m.body("pelvis").id
    assert 6.5 < m.body_subtreemass[pelvis] < 7.5
    assert m.body_mass[m.body("chest").id] == pytest.approx(2.38)
    touch = [m.sensor(i).name for i in range(m.nsensor)
             if m.sensor_type[i] == mujoco.mjtSensor.mjSENS_TOUCH]
    assert sum(n.startswith("left_fsr") for n in touch) == 4
    assert sum(n.startswith("right_fsr") for n in touch) == 4
    d = mujoco.MjData(m)
    d.qpos[:] = stance_qpos(m)
    mujoco.mj_forward(m, d)
    top = d.geom_xpos[m.geom("head").id][2] + m.geom_size[m.geom("head").id][0]
    assert 0.45 < top < 0.55
    assert (d.sensordata[:8] > 1.0).all()   # every sole sensor carries some weight


def test_sole_sensors_and_physics_match_native_mujoco():
    """The eight FSR readings of MJX equal native MuJoCo's at the stance, and 40 physics
    steps under the same torques end in the same state."""
    from mjxbal import physics
    from mjxbal.envs import base
    from mjxbal.envs.hoap2.model import stance_qpos
    m, mx = base.load_model("hoap2.xml")
    d = mujoco.MjData(m)
    d.qpos[:] = stance_qpos(m)
    d.ctrl[:] = np.random.default_rng(0).uniform(-0.5, 0.5, m.nu)
    mujoco.mj_forward(m, d)
    dx = jax.jit(base.mjx.forward)(mx, base.put_data(m, d))
    np.testing.assert_allclose(np.asarray(dx.sensordata[:8]), d.sensordata[:8], atol=0.05)
    run = jax.jit(lambda x: jax.lax.fori_loop(0, 40, lambda i, y: physics.step(mx, y), x))
    end = run(dx)
    for _ in range(40):
        mujoco.mj_step(m, d)
    np.testing.assert_allclose(np.asarray(end.qpos), d.qpos, atol=2e-3)
    np.testing.assert_allclose(np.asarray(end.sensordata[:8]), d.sensordata[:8], atol=0.5)


def test_board_frame_round_trip_and_path_interpolation():
    board = jnp.array([0.2, -0.1, 0.3, 0.4])
    local = jnp.array([0.05, -0.02, 0.01])
    back = hoap2_arm.to_board(hoap2_arm.from_board(local, board), board)
    np.testing.assert_allclose(np.asarray(back), np.asarray(local), atol=1e-6)
    origin, axes = hoap2_arm.board_frame(board)
    np.testing.assert_allclose(np.asarray(axes.T @ axes), np.eye(3), atol=1e-6)
    assert float(jnp.linalg.det(axes)) == pytest.approx(1.0, abs=1e-6)
    path = jnp.array([[0.0, 0.0, 0.0], [1.0, 2.0, 0.0], [1.0, 2.0, 4.0]])
    point, vel = hoap2_arm.path_at(path, jnp.float32(2.0), jnp.float32(0.5))
    np.testing.assert_allclose(np.asarray(point), [0.5, 1.0, 0.0], atol=1e-6)
    np.testing.assert_allclose(np.asarray(vel), [1.0, 2.0, 0.0], atol=1e-6)
    _, after = hoap2_arm.path_at(path, jnp.float32(2.0), jnp.float32(3.0))
    assert float(jnp.abs(after).max()) == 0.0


def test_demonstrations_start_at_rest_and_press_in_the_papers_range():
    from mjxbal.robots.hoap2 import demos
    for name in demos.NAMES:
        path, force, duration = demos.path(name)
        assert path.shape == (demos.SAMPLES, 3) and 10 <= duration <= 30
        assert np.abs(path[0]).max() == 0.0 and force[0] == 0.0
        later = force[np.linspace(0, duration, demos.SAMPLES) > demos.FADE_S]
        assert later.min() >= 10.0 and later.max() <= 20.0


@pytest.fixture(scope="module")
def standing():
    """One program: no push; a small and a large push forward; a steady pull forward
    and backward on the hand, each with the ankle strategy alone and with the hip."""
    from mjxbal import envs
    from mjxbal.envs.hoap2.env import Hoap2Task
    from mjxbal.envs.push import PushTask
    from mjxbal.loops.rollout import constant, rollout
    env = envs.make("hoap2", episode_time=5.0)
    impulse = jnp.array([0.0, 0.5, 4.0, 0, 0, 0, 0])
    hip = jnp.array([1, 1, 1, 0, 1, 0, 1], jnp.int32)   # the action: 1 = ankle + hip
    pull = jnp.zeros((7, 3)).at[3:5, 0].set(PULL_RATE).at[5:7, 0].set(-PULL_RATE)
    tasks = jax.vmap(lambda i, p: Hoap2Task.make(push=PushTask.make(0.0, i, 0.2, 0.1),
                                                 pull=p))(impulse, pull)
    run = jax.jit(jax.vmap(lambda t, h: rollout(env, constant(h), jax.random.PRNGKey(0), t,
                                                env.max_steps, keep_steps=True)))
    return env, jax.device_get(run(tasks, hip))


def test_standing_still_and_small_push_survive_large_push_falls(standing):
    env, tr = standing
    assert tr.failed[0] == 0 and tr.failed[1] == 0 and tr.failed[2] == 1
    assert tr.nonfinite.max() == 0
    assert abs(tr.obs[0, -1, 7] - tr.obs[0, 0, 7]) < 0.003   # the CoM stays where it stood
    assert tr.metrics["peak_hip_weight"][0] == 0.0  # nothing to switch for


def test_hip_strategy_holds_a_larger_steady_pull(standing):
    """A forward pull on the hand growing at 3 N/s: ankle + hip holds more before the
    fall than the ankle strategy alone, and only that run switches to the hip."""
    env, tr = standing
    held = tr.end_step * env.dt * PULL_RATE
    assert tr.failed[3] == 1 and tr.failed[4] == 1
    assert held[4] > held[3] + 0.5
    assert tr.metrics["peak_hip_weight"][3] == 0.0 and tr.metrics["peak_hip_weight"][4] > 0.9


def test_force_estimated_from_the_feet_matches_a_steady_pull(standing):
    """A pull away from the (far) board on the hand acts like the board's push: while
    it is slow and small, the force estimated from the feet alone is the pull."""
    env, tr = standing
    k = int(1.0 / env.dt)            # 3 N after 1 s
    estimate = tr.obs[5, k, 4]
    assert estimate == pytest.approx(PULL_RATE * k * env.dt, rel=0.2)


@pytest.mark.parametrize("args", [
    ("mjxbal.experiments", "hoap2", "--components", "0"),
    ("mjxbal.experiments", "hoap2", "--parts", "dance"),
    ("mjxbal.experiments", "hoap2", "--samples", "5"),
    ("mjxbal.sweep", "--robot", "hoap2", "--horizon", "-1"),
    ("mjxbal.sweep", "--robot", "hoap2", "--max-impulse", "x"),
])
def test_bad_hoap2_input_gives_one_line_and_exit_2(args):
    r = _cli(*args)
    assert r.returncode == 2, r.stderr
    assert len(r.stderr.strip().splitlines()) == 1 and "Traceback" not in r.stderr


@pytest.mark.slow
@pytest.mark.timeout(1800)
def test_tiny_experiment_and_sweep_run_end_to_end(tmp_path):
    r = _cli("mjxbal.experiments", "hoap2", "--parts", "pulls", "--directions", "2",
             "--pull-rate", "4", "--out", str(tmp_path / "x"), timeout=900)
    assert r.returncode == 0, r.stderr[-2000:]
    payload = json.loads((tmp_path / "x" / "hoap2.json").read_text())
    assert len(payload["pulls"]["rows"]) == 2
    assert (tmp_path / "x" / "pulls.png").exists()
    r = _cli("mjxbal.sweep", "--robot", "hoap2", "--directions", "2", "--resolution", "1",
             "--max-impulse", "2", "--horizon", "0.5", "--out", str(tmp_path / "s"),
             timeout=900)
    assert r.returncode == 0, r.stderr[-2000:]
    rows = json.loads((tmp_path / "s" / "sweep.json").read_text())["rows"]
    assert len(rows) == 2 and {"ankle_impulse", "ankle_hip_impulse"} <= set(rows[0])
