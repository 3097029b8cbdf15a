"""The bench's native side replaying MJX's worlds (`bench.replay`): each control period
starts from the recorded state, with the recorded controls and forces held, so native
steps the physics MJX stepped."""
import mujoco
import numpy as np
import pytest

from mjxbal import envs, robots
from mjxbal.bench import profile, replay


@pytest.fixture(scope="module")
def arm_env():
    return envs.make("arm")


def native_frames(model: mujoco.MjModel, worlds: int, periods: int, n_substeps: int) -> dict:
    """States before each period of native worlds under random controls and a random
    force on the last body, in the recording's layout (what MJX's recording holds)."""
    rng = np.random.default_rng(0)
    lo, hi = model.actuator_ctrlrange.T
    frames = {name: [] for name in replay.STATE + replay.HELD}
    datas = [mujoco.MjData(model) for _ in range(worlds)]
    for d in datas:
        d.qpos[:] = model.qpos0 + rng.normal(0.0, 0.05, model.nq)
    for _ in range(periods + 1):
        for d in datas:
            d.ctrl[:] = rng.uniform(lo, hi)
            d.xfrc_applied[-1, :3] = rng.normal(0.0, 1.0, 3)
        for name in replay.STATE + replay.HELD:   # (HELD: over the period now starting)
            frames[name].append([getattr(d, name).copy() for d in datas])
        for d in datas:
            mujoco.mj_step(model, d, n_substeps)
    stacked = {k: np.asarray(v, np.float64) for k, v in frames.items()}
    for name in replay.HELD:   # the recording holds a period's controls in the next frame
        stacked[name] = np.concatenate([stacked[name][:1], stacked[name][:-1]])
    return stacked


def test_a_replayed_period_is_the_recorded_one(arm_env):
    """From recorded state t, native reaches recorded state t + 1 (both native: equal to
    float64 round-off), so state, controls and forces all reach the worlds."""
    m, n = arm_env.mj_model, arm_env.n_substeps
    frames = native_frames(m, 3, 3, n)
    for t in range(3):
        np.testing.assert_allclose(replay.reached(m, frames, n, t), frames["qpos"][t + 1],
                                   rtol=0, atol=1e-12)
    moved = np.abs(frames["qpos"][1] - frames["qpos"][0]).max()
    assert moved > 1e-3, "the worlds moved: a replay that set nothing would fail"


def test_replay_rates_and_the_recording_length(arm_env):
    m, n = arm_env.mj_model, arm_env.n_substeps
    frames = native_frames(m, 2, 2, n)
    rate, seconds = replay.steps_per_second(m, frames, 5, 2, n, nthread=1)
    assert rate > 0 and seconds > 0
    with pytest.raises(ValueError, match="3 control steps asked of a 2-step recording"):
        replay.steps_per_second(m, frames, 5, 3, n, nthread=1)


def test_the_native_profile_steps_each_recorded_period(arm_env):
    """`bench --profile`'s native side sets each recorded world's every period before
    it steps it (the state at the period's start, the controls held over it)."""
    m, n = arm_env.mj_model, arm_env.n_substeps
    frames = native_frames(m, 2, 3, n)
    data = mujoco.MjData(m)
    seen = [(data.qpos.copy(), data.ctrl.copy()) for _ in profile._periods(m, data, frames, 3)]
    assert len(seen) == 2 * 3
    for k, (qpos, ctrl) in enumerate(seen):
        w, t = divmod(k, 3)
        np.testing.assert_array_equal(qpos, frames["qpos"][t, w])
        np.testing.assert_array_equal(ctrl, frames["ctrl"][t + 1, w])
    found = profile.native_stages(m, 3, n, frames)
    assert set(found) == set(profile.STAGES) | {"step", "step_timed"}
    assert all(v > 0 for v in found.values()), found


def test_the_mjx_profile_batch_is_the_recorded_worlds(arm_env):
    """`bench --profile`'s MJX side: world i at period i mod T of recorded world i mod W."""
    frames = native_frames(arm_env.mj_model, 2, 3, arm_env.n_substeps)
    d = profile.recorded_batch(arm_env, frames, 5)
    for i in range(5):
        t, w = i % 3, i % 2
        np.testing.assert_allclose(np.asarray(d.qpos[i]), frames["qpos"][t, w], rtol=1e-6)
        np.testing.assert_allclose(np.asarray(d.qvel[i]), frames["qvel"][t, w], rtol=1e-6)
        np.testing.assert_allclose(np.asarray(d.ctrl[i]), frames["ctrl"][t + 1, w], rtol=1e-6)
        np.testing.assert_allclose(np.asarray(d.xfrc_applied[i]), frames["xfrc_applied"][t + 1, w],
                                   rtol=1e-6)


BENCH_ROBOTS = [r for r in robots.names() if robots.get(r).has_bench]


@pytest.mark.parametrize("robot", BENCH_ROBOTS)
def test_every_robot_bench_has_what_native_replays(robot):
    """The bench records each robot's `replayed` before its first size: a bench robot
    without one would fail `python -m mjxbal.bench --robot R`."""
    assert callable(getattr(robots.part(robot, "bench"), "replayed", None)), robot


@pytest.mark.slow  # traces each robot's env step: ~30 s in all
@pytest.mark.parametrize("robot", BENCH_ROBOTS)
def test_every_robot_bench_records_what_native_replays(robot):
    """Each bench robot's `replayed` traces (nothing compiled) to one frame per control
    step with every field the replay sets."""
    import jax

    part = robots.part(robot, "bench")
    _, env = part.training_loop(2, 2, 2, 1)
    frames = jax.eval_shape(lambda k: part.replayed(env, k, 2, replay.frame),
                            jax.random.PRNGKey(0))
    assert set(frames) == set(replay.STATE + replay.HELD)
    assert frames["qpos"].shape == (2, env.mj_model.nq)
    assert frames["ctrl"].shape == (2, env.mj_model.nu)


@pytest.fixture(scope="module")
def arm_recording():
    """Four control steps of eight of the arm bench's MJX worlds (compiled once)."""
    return replay.record("arm", 4, worlds=8)


@pytest.mark.slow  # compiles the arm's recording: ~25 s
@pytest.mark.timeout(300)
def test_native_replaying_mjx_reaches_mjx_s_next_state(arm_env, arm_recording):
    """Physics cross-check: each period native steps from MJX's recorded arm state, with
    MJX's controls, ends where MJX's float32 step ended (to float32 round-off over a
    period: far closer than the period moved the arm)."""
    frames = arm_recording
    assert frames["qpos"].shape == (5, 8, arm_env.mj_model.nq)
    m, n = arm_env.mj_model, arm_env.n_substeps
    for t in range(4):
        reached = replay.reached(m, frames, n, t)
        np.testing.assert_allclose(reached, frames["qpos"][t + 1], rtol=0, atol=1e-4)
        missed = np.median(np.abs(reached - frames["qpos"][t + 1]).max(1))
        moved = np.median(np.abs(frames["qpos"][t] - frames["qpos"][t + 1]).max(1))
        assert missed < 0.01 * moved, (t, missed, moved)


@pytest.mark.slow  # compiles each stage: ~30 s
@pytest.mark.timeout(300)
def test_the_profile_times_every_stage_on_the_recorded_worlds(arm_env, arm_recording):
    found = profile.profile("arm", arm_env, 8, 4, arm_recording)
    assert found["worlds"] == "recorded" and "recorded worlds" in found["table"]
    stages = set(profile.STAGES) | {"step"}
    assert stages <= set(found["mjx_us"]) and stages <= set(found["native_us"])
    assert all(found["mjx_us"][k] > 0 and found["native_us"][k] > 0 for k in stages), found


@pytest.mark.slow  # compiles the arm's loop and its recording: ~1 min
@pytest.mark.timeout(400)
def test_the_bench_times_both_native_sides_in_one_run(tmp_path):
    """`--native both`: each row has the replay's and the hold's rate, each ratio the
    MJX rate over that side's."""
    import json
    import subprocess
    import sys

    out = tmp_path / "bench.json"
    r = subprocess.run([sys.executable, "-m", "mjxbal.bench", "--robot", "arm", "--sizes", "16",
                        "--native", "both", "--repeats", "1", "--json", str(out)],
                       capture_output=True, text=True, timeout=380)
    assert r.returncode == 0, r.stderr[-2000:]
    (row,) = json.loads(out.read_text())["rows"]
    assert row["native_work"] == "replay"
    for side in ("native", "native_hold"):
        rate = row[f"{side}_physics_steps_per_s"]
        assert rate > 0
        assert row[f"ratio_mjx_over_{side}"] == pytest.approx(
            row["mjx_physics_steps_per_s"] / rate, rel=1e-3)
