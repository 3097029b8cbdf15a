"""The one rollout: the task and length default to the env's, and a recording that runs
on past the episode's end keeps the episode's outcome (a toy pendulum, no MuJoCo)."""
import jax
import jax.numpy as jnp
import numpy as np
from toy_pendulum import ENV

from mjxbal.loops import rollout

PUSH_LEFT = rollout.constant(jnp.int32(0))   # torque -u throughout: the pendulum falls


def _theta(state):
    return state.data[0]


def test_defaults_are_the_envs_task_and_episode():
    trace = jax.jit(lambda k: rollout.rollout(ENV, PUSH_LEFT, k, keep_steps=True))(
        jax.random.PRNGKey(0))
    assert trace.obs.shape == (ENV.max_steps, 2)
    assert float(trace.failed) == 1.0 and 0 < int(trace.end_step) < ENV.max_steps


def test_recording_past_the_end_keeps_the_outcome():
    key = jax.random.PRNGKey(1)

    def run(past_end, extra_s=0.0):
        with rollout.recording(_theta, past_end=past_end, extra_s=extra_s):
            return jax.jit(lambda k: rollout.rollout(ENV, PUSH_LEFT, k, None, 40))(key)

    frozen, running, longer = run(False), run(True), run(True, 0.5)
    assert longer.frames.shape == (50,) and frozen.frames.shape == (40,)
    np.testing.assert_array_equal(longer.frames[:40], running.frames)
    for field in ("end_step", "failed", "episode_return"):
        np.testing.assert_array_equal(getattr(frozen, field), getattr(longer, field))
    for field in ("end_step", "failed", "nonfinite", "episode_return"):
        np.testing.assert_array_equal(getattr(frozen, field), getattr(running, field))
    end = int(frozen.end_step)
    assert end < 39
    np.testing.assert_array_equal(frozen.frames[: end + 1], running.frames[: end + 1])
    assert np.ptp(np.asarray(frozen.frames[end + 1:])) == 0.0, "frozen after the end"
    assert np.all(np.diff(np.asarray(running.frames[end:])) < 0), "falls on past the end"
