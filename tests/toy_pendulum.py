"""A toy inverted pendulum with the env interface, in pure JAX, for the learners' tests
(no MuJoCo: they compile in seconds)."""
import jax
import jax.numpy as jnp

from mjxbal.envs.contract import State


class Pendulum:
    """Inverted pendulum balanced by a torque of -u or +u: theta'' = (g/l) sin(theta)
    + u (2a - 1), semi-implicit Euler at dt 0.05, reward -|theta|, a fall past 0.5 rad,
    200 steps at most. `data` is (theta, omega), which is also the observation."""

    num_actions = 2
    observation_size = 2
    max_steps = 200
    dt = 0.05

    def _state(self, x, reward, step):
        failed = (jnp.abs(x[0]) > 0.5).astype(jnp.float32)
        done = jnp.maximum(failed, (step >= self.max_steps).astype(jnp.float32))
        return State(data=x, obs=x, reward=jnp.asarray(reward, jnp.float32), done=done,
                     failed=failed, nonfinite=jnp.zeros((), jnp.float32), step=step)

    def default_task(self):
        return TASK

    def reset(self, key, task=None):
        theta = jax.random.uniform(key, (), minval=-0.05, maxval=0.05)
        return self._state(jnp.stack([theta, 0.0]), 0.0, jnp.zeros((), jnp.int32))

    def step(self, state, action, task=None):
        task = TASK if task is None else task
        theta, omega = state.data
        accel = task["g_over_l"] * jnp.sin(theta) + task["u"] * (2.0 * action - 1.0)
        omega = omega + self.dt * accel
        theta = theta + self.dt * omega
        return self._state(jnp.stack([theta, omega]), -jnp.abs(theta), state.step + 1)


TASK = {"g_over_l": jnp.float32(9.8), "u": jnp.float32(10.0)}
ENV = Pendulum()
