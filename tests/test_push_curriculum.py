"""The push staircase: it finds the impulse a learner fails at from the learner's own
episode outcomes alone, per direction sector, and draws around it."""
import jax
import jax.numpy as jnp
import numpy as np

from mjxbal.envs.push_curriculum import PushSampler

THRESHOLD = jnp.asarray([30.0, 12.0])   # a mock learner: survives below these, by sector


def _outcome(task):
    side = (jnp.abs(jnp.mod(task.direction + jnp.pi, 2 * jnp.pi) - jnp.pi) > jnp.pi / 2)
    return task.impulse > THRESHOLD[side.astype(jnp.int32)]   # fell


def _run(staircase, steps=400, envs=64):
    sampler = PushSampler.make(jnp.asarray(staircase), 50.0, sectors=2, width=2.0, step=0.5)
    learner = jnp.arange(envs) % len(staircase)

    def body(s, key):
        tasks = jax.vmap(s.draw)(jax.random.split(key, envs), learner)
        return s.observe(tasks, learner, jnp.ones(envs, bool), _outcome(tasks)), tasks.impulse

    return jax.jit(lambda k: jax.lax.scan(body, sampler, jax.random.split(k, steps)))(
        jax.random.PRNGKey(0))


def test_the_staircase_settles_on_each_sectors_threshold_and_uniform_stays_uniform():
    sampler, impulses = _run([True, False])
    level = np.asarray(sampler.level)
    np.testing.assert_allclose(level[0], np.asarray(THRESHOLD), atol=1.0)
    late = np.asarray(impulses)[200:]
    staircase, uniform = late[:, 0::2], late[:, 1::2]
    assert staircase.min() >= 12.0 - 2.0 - 1.0 and staircase.max() <= 30.0 + 2.0 + 1.0
    assert uniform.min() < 2.0 and uniform.max() > 48.0      # still the whole range
    assert abs(uniform.mean() - 25.0) < 1.0


def test_a_direction_and_its_mirror_share_a_sector():
    s = PushSampler.make(jnp.asarray([True]), 50.0, sectors=12)
    theta = jnp.linspace(0.0, 2 * jnp.pi, 97)[:-1] + 0.01   # off the sectors' edges
    np.testing.assert_array_equal(np.asarray(s.sector(theta)),
                                  np.asarray(s.sector(2 * jnp.pi - theta)))
    assert int(s.sector(jnp.float32(0.0))) == 0 and int(s.sector(jnp.float32(jnp.pi))) == 11
    assert int(s.sector(jnp.float32(-0.1))) == 0
