"""The `arm`: SPEC facts from the model, MJX against native MuJoCo (friction loss,
armature, the belt tendon), the Monte Carlo learner's update, step sizes and
exploration, and learning a known answer on a toy corridor; the command lines."""
import json
import subprocess

import jax
import jax.numpy as jnp
import mujoco
import numpy as np
import pytest

from mjxbal.agents import Discretiser, montecarlo
from mjxbal.agents.montecarlo import MCConfig
from mjxbal.envs.contract import State

pytestmark = pytest.mark.timeout(300)


@pytest.fixture(scope="module")
def arm_env():
    from mjxbal import envs
    return envs.make("arm")


def test_masses_reach_and_start_match_spec(arm_env):
    m = arm_env.mj_model
    masses = {b: float(m.body(b).mass[0]) for b in ("shoulder", "upper_arm", "forearm", "hammer")}
    assert masses == pytest.approx({"shoulder": 1.278, "upper_arm": 0.094, "forearm": 0.35,
                                    "hammer": 0.5})
    d = mujoco.MjData(m)
    d.qpos[:] = [0.0, np.pi / 2, 0.0]  # straight up
    mujoco.mj_forward(m, d)
    assert d.site("end_effector").xpos[2] == pytest.approx(0.568, abs=1e-6)  # the SPEC's reach
    np.testing.assert_allclose(m.dof_armature, [4.143e-3, 10.501e-3, 8.502e-3])
    np.testing.assert_allclose(m.dof_frictionloss, 0.383)
    start = np.asarray(arm_env.standing.site_xpos[m.site("end_effector").id])
    np.testing.assert_allclose(start[[0, 2]], [0.1, 0.5], atol=1e-6)


def test_mjx_matches_native_mujoco_on_a_torque_sequence(arm_env):
    """Both motors switched in a fixed pattern for 0.3 s: the same joint trajectory, to
    within 5 mrad. Friction loss is what separates the two (measured here: 2 mrad over
    0.3 s with it, 6e-7 rad with it set to zero, the solver's iteration count making no
    difference): MJX's float32 friction rows in the stick-slip regime."""
    env, m = arm_env, arm_env.mj_model
    actions = jnp.asarray([(k // 20) % 4 for k in range(100)], jnp.int32)
    task = env.default_task()

    def run(state, a):
        nxt = env.step(state, a, task)
        return nxt, nxt.data.qpos

    _, qpos = jax.jit(lambda s: jax.lax.scan(run, s, actions))(env.reset(jax.random.PRNGKey(0), task))
    d = mujoco.MjData(m)
    d.qpos[:] = np.asarray(env.standing.qpos)
    mujoco.mj_forward(m, d)
    worst = 0.0
    for k, a in enumerate(np.asarray(actions)):
        d.ctrl[:] = [env.config.torque * (a % 2), env.config.torque * (a // 2), 0.0]
        for _ in range(env.n_substeps):
            mujoco.mj_step(m, d)
        worst = max(worst, float(np.abs(np.asarray(qpos[k]) - d.qpos).max()))
    print("largest joint-angle difference (rad):", worst)
    assert worst < 5e-3


def test_monte_carlo_update_is_the_hand_computed_one():
    config = MCConfig()
    # an episode of 3 visits ending with reward R after its action at step 4
    steps, final = jnp.array([0, 2, 4]), jnp.int32(4)
    returns = montecarlo.visit_returns(config, steps, final, jnp.float32(100.0))
    np.testing.assert_allclose(returns, [100 * 0.99 ** 4, 100 * 0.99 ** 2, 100.0], rtol=1e-6)
    q = jnp.full((3, 2), 1.0)
    # (0, 1) visited twice: one step towards the mean of its returns
    q2 = montecarlo.update(q, jnp.array([0, 2, 0, 1]), jnp.array([1, 0, 1, 0]),
                           jnp.array([11.0, 5.0, 21.0, 99.0]), jnp.array([1, 1, 1, 0]), 0.5)
    want = np.ones((3, 2))
    want[0, 1] = 1 + 0.5 * (16.0 - 1)
    want[2, 0] = 1 + 0.5 * (5.0 - 1)
    np.testing.assert_allclose(q2, want)


def test_step_size_and_exploration_schedule():
    config = MCConfig()
    assert float(montecarlo.step_size(config, 5.0, 4.0)) == pytest.approx(0.8)
    assert float(montecarlo.step_size(config, 4.0, 5.0)) == pytest.approx(0.05)
    assert float(montecarlo.step_size(config, 4.0, 4.0)) == pytest.approx(0.05)
    n = jnp.array([0, 4, 36])
    np.testing.assert_allclose(montecarlo.epsilon(config, n), 0.5 / (0.25 * np.array([0, 4, 36]) + 1))


class Corridor:
    """Cells 0..4, start at 0, action 1 steps right, 0 left (walls at the ends); reaching
    cell 4 ends the episode with reward +10 (a success); 20 steps without: -10."""

    observation_size, num_actions, max_steps = 1, 2, 20
    metric_names = ("success",)

    def reset(self, key, task):
        return self._state(jnp.float32(0.0), jnp.int32(0))

    def _state(self, x, step, reward=0.0, done=False, success=False):
        f = lambda v: jnp.asarray(v, jnp.float32)  # noqa: E731
        return State(data=x, obs=x[None], reward=f(reward), done=f(done), failed=f(done & ~success),
                     nonfinite=f(0.0), step=step, metrics={"success": f(success)})

    def step(self, state, action, task):
        x = jnp.clip(state.data + jnp.where(action == 1, 1.0, -1.0), 0.0, 4.0)
        step = state.step + 1
        goal = x >= 4.0
        timeout = step >= self.max_steps
        reward = jnp.where(goal, 10.0, jnp.where(timeout, -10.0, 0.0))
        return self._state(x, step, reward, goal | timeout, goal)


def test_monte_carlo_learns_the_corridor():
    """The known answer: step right everywhere. Eight seeds, one program."""
    from mjxbal.loops import mc

    env, disc = Corridor(), Discretiser.make([-0.5], [4.5], 5)
    start = jax.vmap(lambda k: mc.train_start(env, disc, k, (), max_episodes=300))
    seg = jax.jit(jax.vmap(lambda c: mc.train_segment(env, disc, MCConfig(), c, (), 3000, 300,
                                                      "success", streak=20)))
    carry = seg(start(jax.random.split(jax.random.key(0), 8)))
    assert (np.asarray(carry.learned_at) > 0).all(), carry.learned_at
    greedy = np.argmax(np.asarray(carry.q)[:, :4], axis=-1)  # cells 0..3
    assert (greedy == 1).all(), greedy
    assert (np.asarray(carry.dropped) == 0).all()


def _corridor_runs(n, seed=0):
    from mjxbal.loops import mc

    env, disc = Corridor(), Discretiser.make([-0.5], [4.5], 5)
    start = jax.vmap(lambda k: mc.train_start(env, disc, k, (), max_episodes=60))
    return env, disc, start(jax.random.split(jax.random.key(seed), n))


def test_a_run_is_the_same_whatever_batch_it_is_trained_in():
    """Six corridor runs as one batch (at most one table update per step there, so runs
    wait their turn) and each alone: the same tables, episodes and learned-at."""
    from mjxbal.loops import mc

    env, disc, carry = _corridor_runs(6)
    configs = jax.tree.map(lambda x: jnp.full(6, x), MCConfig())
    batch = jax.jit(lambda c: mc.train_batch(env, disc, configs, c, jnp.zeros(6), 400, 60,
                                             "success", streak=10))(carry)
    one = jax.jit(lambda c: mc.train_segment(env, disc, MCConfig(), c, 0.0, 400, 60, "success",
                                             streak=10))
    for i in range(6):
        alone = one(jax.tree.map(lambda x, i=i: x[i], carry))
        np.testing.assert_array_equal(np.asarray(batch.q[i]), np.asarray(alone.q))
        assert int(batch.learned_at[i]) == int(alone.learned_at)
        np.testing.assert_array_equal(np.asarray(batch.episodes.length[i]),
                                      np.asarray(alone.episodes.length))


def test_deciding_on_change_holds_the_action_until_the_cell_changes():
    from mjxbal.loops import mc

    env, disc, carry = _corridor_runs(1)
    c = jax.tree.map(lambda x: x[0], carry)
    q = c.q.at[0, 0].set(5.0)  # greedy in cell 0: step left
    moved = c.replace(q=q, held_action=jnp.int32(1), last_cell=jnp.int32(0),
                      env_state=c.env_state.replace(step=jnp.int32(3)))
    greedy = MCConfig(epsilon_scale=0.0)
    k = jax.random.key(1)
    _, held, decided, _ = mc._decide(disc, greedy.replace(decide_on_change=1.0), moved, k, k)
    _, fresh, decided_each, _ = mc._decide(disc, greedy, moved, k, k)
    assert (int(held), bool(decided)) == (1, False)
    assert (int(fresh), bool(decided_each)) == (0, True)


def test_epsilon_once_per_episode_is_one_coin_per_episode():
    """At an episode's start the coin falls below epsilon(0) = 0.5 about half the time;
    later in the episode the coin it drew decides: every action random, or every greedy."""
    from mjxbal.loops import mc

    env, disc, carry = _corridor_runs(1)
    c = jax.tree.map(lambda x: x[0], carry).replace(q=carry.q[0].at[:, 0].set(5.0))
    config = MCConfig(epsilon_per_episode=1.0)
    keys = jax.random.split(jax.random.key(2), 4000)
    coins = jax.vmap(lambda k: mc._decide(disc, config, c, k, k)[3])(keys)
    assert abs(float(coins.mean()) - 0.5) < 0.04
    later = c.replace(env_state=c.env_state.replace(step=jnp.int32(4)))
    for coin, want_random in ((False, False), (True, True)):
        acts = jax.vmap(lambda k, coin=coin: mc._decide(
            disc, config, later.replace(explore_episode=jnp.asarray(coin)), k, k)[1])(keys)
        share = float((acts != 0).mean())
        assert (share > 0.3) if want_random else share == 0.0


def test_energy_term_is_eq2_summed_per_state_change(arm_env):
    """Fixed motor pattern: the paper's term is -(V1 T1 + V2 T2) summed at the steps where
    the 12-bin state changed; the integrated reading is the same power times dt at every
    step. Recomputed here from the states the env passed through."""
    env = arm_env
    actions = jnp.asarray([(k // 15) % 4 for k in range(60)], jnp.int32)
    per_change = env.default_task()
    integrated = per_change.replace(energy_per_change=jnp.float32(0.0))

    def run(task):
        def body(s, a):
            n = env.step(s, a, task)
            return n, (n.obs, n.data.qvel, n.metrics["energy"], n.metrics["work"])
        return jax.lax.scan(body, env.reset(jax.random.PRNGKey(0), task), actions)[1]

    obs, qvel, energy, work = jax.jit(run)(per_change)
    _, _, energy_integrated, _ = jax.jit(run)(integrated)
    torques = np.asarray(jax.vmap(env.motor_torques)(actions))
    power = (np.asarray(jax.vmap(env.motor_rates)(qvel)) * torques).sum(1)
    cells = np.asarray(jax.vmap(env.state_cell)(obs))
    before = np.concatenate([np.asarray(env.state_cell(env.reset(jax.random.PRNGKey(0),
                                                                 per_change).obs))[None],
                             cells[:-1]])
    changed = (cells != before).any(1)
    assert 3 < changed.sum() < len(actions)  # the test means something: some, not all
    np.testing.assert_allclose(energy, -np.cumsum(np.where(changed, power, 0.0)), rtol=1e-4,
                               atol=1e-3)
    np.testing.assert_allclose(energy_integrated, -np.cumsum(power) * env.dt, rtol=1e-4,
                               atol=1e-5)
    np.testing.assert_allclose(work, energy_integrated, rtol=1e-6)


def test_censored_quantiles_count_never_learned_runs():
    from mjxbal.robots.arm.report import censored_quantile

    at = np.array([120, 40, -1, 80, -1, 300])
    assert censored_quantile(at, 0.25) == 80.0     # 2nd of 6 sorted: 40, 80, 120, 300, inf, inf
    assert censored_quantile(at, 0.5) == 120.0
    assert censored_quantile(at, 0.75) is None     # fewer than 3/4 learned
    assert censored_quantile(np.array([-1, -1]), 0.5) is None


def test_arm_has_no_sweep_and_bad_experiment_input(python):
    r = subprocess.run([python, "-m", "mjxbal.sweep", "--robot", "arm"], capture_output=True,
                       text=True, timeout=60)
    assert r.returncode == 2 and "python -m mjxbal.experiments arm" in r.stderr
    for args in (["--parts", "hammer,nails"], ["--seeds", "0"], ["--torque", "-1"],
                 ["--devices", "99"], ["--demos", "1"]):
        r = subprocess.run([python, "-m", "mjxbal.experiments", "arm", *args], capture_output=True,
                           text=True, timeout=60)
        assert r.returncode == 2 and len(r.stderr.strip().splitlines()) == 1, r.stderr


@pytest.mark.slow  # ~200 s: three hammering programs (the readings' control periods) and
# the whiteboard; the pieces are tested above
@pytest.mark.timeout(600)
def test_tiny_arm_experiments_end_to_end(tmp_path, python):
    """Every part, tiny: hammering runs under every reading, demonstrations, the model's
    fit, the controllers under each reference."""
    out = tmp_path / "arm"
    r = subprocess.run([python, "-m", "mjxbal.experiments", "arm", "--parts",
                        "hammer,readings,whiteboard", "--seeds", "2", "--reading-seeds", "1",
                        "--episodes", "20", "--train-steps", "4000", "--demos", "4",
                        "--fit-steps", "20", "--out", str(out)], capture_output=True, text=True,
                       timeout=570)
    assert r.returncode == 0, r.stderr[-3000:]
    payload = json.loads((out / "arm_study.json").read_text())
    by_reading = payload["hammer"]["readings"]
    from mjxbal.robots.arm.study import READINGS
    assert set(by_reading) == {x.name for x in READINGS}
    for name, by_window in by_reading.items():
        for row in by_window.values():
            assert row["runs"] == (2 if name == "faithful" else 1)
            assert row["paper_episodes"] in (110, 600)
    table = (out / "arm_hammer_readings.md").read_text()
    assert all(x.name in table for x in READINGS)
    for name in ("arm_hammer_learning.png", "arm_hammer_energy.png", "arm_hammer_strike.png",
                 "arm_hammer_survival.png", "arm_hammer_runs.csv", "arm_whiteboard.png"):
        assert (out / name).stat().st_size > 0
    board = payload["whiteboard"]
    assert set(board["nonfinite"].values()) == {0.0} and "posture" in board["nonfinite"]
    assert set(board["learned_over_posture"]) == set(board["reference_force_n"])
    assert set(board["model_error_over_state_std"]) >= {"normal_force", "yaw"}
    # the demonstrator presses the eraser on the board: a positive normal force
    assert board["demonstrations_mean_normal_force_n"] > 1.0


def test_whiteboard_normal_force_reads_the_press():
    """Native MuJoCo on the whiteboard model: held 2 cm off the board the sensor reads
    little along the board's normal (0.43 N measured here: the arm settling under friction
    loss, not a contact); pushed 1 cm into it, 6.7 N; 2 cm, 8.4 N."""
    from mjxbal.envs.arm.whiteboard import BOARD_X, pitch_ik
    from mjxbal.envs.base import asset_path

    m = mujoco.MjModel.from_xml_path(asset_path("arm_whiteboard.xml"))
    d = mujoco.MjData(m)
    site, force = m.site("ft_sensor").id, m.sensor_adr[m.sensor("ft_force").id]

    def held(radial):
        mujoco.mj_resetData(m, d)
        target = pitch_ik(radial, 0.3)
        d.qpos[1:3] = pitch_ik(BOARD_X - 0.02, 0.3)
        reads = []
        for _ in range(1500):
            tau = 30.0 * (np.array(target) - d.qpos[1:3]) - 1.0 * d.qvel[1:3]
            d.ctrl[:] = [tau[0] - tau[1], tau[1], 0.0]
            mujoco.mj_step(m, d)
            reads.append((d.site_xmat[site].reshape(3, 3) @ d.sensordata[force:force + 3])[0])
        return float(np.mean(reads[-500:]))

    off, light, firm = held(BOARD_X - 0.02), held(BOARD_X + 0.01), held(BOARD_X + 0.02)
    assert abs(off) < 0.1 * light and 2.0 < light < firm, (off, light, firm)
