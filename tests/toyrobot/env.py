"""The slider env: a block on a damped rail, meeting `mjxbal.envs.contract.Env`.
Action 1 brakes (force -k v), action 0 lets it slide."""
import jax
import jax.numpy as jnp
import mujoco

from mjxbal.envs import base
from mjxbal.envs.contract import State
from mjxbal.envs.push import PushTask, apply_body_force, push_force

DAMPING = 10.0      # N·s/m, c
BRAKE = 12.0        # N·s/m, k
LIMIT = 0.45        # m, d
MJCF = f"""
<mujoco model="slider">
  <option timestep="0.002" integrator="Euler"/>
  <worldbody>
    <body name="block">
      <joint name="rail" type="slide" axis="1 0 0" damping="{DAMPING}"/>
      <geom type="box" size="0.05 0.05 0.05" mass="1" contype="0" conaffinity="0"/>
    </body>
  </worldbody>
  <actuator><motor joint="rail"/></actuator>
</mujoco>
"""


class SliderEnv:
    name = "slider"
    observation_size = 2
    num_actions = 2
    control_dt = 0.02
    max_steps = 50
    metric_names = ("overshoot",)

    def __init__(self):
        self.mj_model = mujoco.MjModel.from_xml_string(MJCF)
        self.model = base.put_model(self.mj_model)
        self.dt = float(self.mj_model.opt.timestep)
        self.n_substeps = round(self.control_dt / self.dt)
        data = mujoco.MjData(self.mj_model)
        mujoco.mj_forward(self.mj_model, data)
        self.standing = base.put_data(self.mj_model, data)
        self.block = self.mj_model.body("block").id

    def default_task(self) -> PushTask:
        return PushTask.make()

    def reset(self, key: jax.Array, task: PushTask) -> State:
        zero = jnp.zeros((), jnp.float32)
        return State(data=self.standing, obs=jnp.zeros(2, jnp.float32), reward=zero, done=zero,
                     failed=zero, nonfinite=zero, step=jnp.zeros((), jnp.int32),
                     metrics={"overshoot": zero})

    def step(self, state: State, action: jax.Array, task: PushTask) -> State:
        def before(d, k):
            d = d.replace(ctrl=jnp.where(action == 1, -BRAKE * d.qvel, 0.0))
            return apply_body_force(d, self.block, push_force(task, k, self.dt))

        data = base.substeps(self.model, state.data, self.n_substeps, before,
                             state.step * self.n_substeps)
        finite = base.is_finite(data)
        obs = jnp.where(finite, jnp.concatenate([data.qpos, data.qvel]), 0.0)
        over = (jnp.abs(obs[0]) > LIMIT).astype(jnp.float32)
        failed = jnp.maximum(state.failed, jnp.maximum(over, (~finite).astype(jnp.float32)))
        step = state.step + 1
        return State(data=data, obs=obs, reward=-jnp.abs(obs[0]), failed=failed,
                     done=jnp.maximum(failed, (step >= self.max_steps).astype(jnp.float32)),
                     nonfinite=jnp.maximum(state.nonfinite, (~finite).astype(jnp.float32)),
                     step=step, metrics={"overshoot": jnp.maximum(state.metrics["overshoot"], over)})
