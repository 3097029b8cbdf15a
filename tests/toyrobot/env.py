"""The slider env: a block on a damped rail, subclassing `mjxbal.envs.contract.Env`. The
action chooses the brake (`Discrete(2)`): 1 brakes with a force -k v, 0 lets it slide;
the task is the push and the brake's gain k."""
import dataclasses

import jax
import jax.numpy as jnp
import mujoco
from flax import struct

from mjxbal.envs import base
from mjxbal.envs.contract import Discrete, Env, Start, State, Transition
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


@struct.dataclass
class SliderTask:
    """A push along the rail and the brake's gain (N·s/m)."""

    push: PushTask
    brake: jax.Array

    @classmethod
    def make(cls, push: PushTask | None = None, brake: float = BRAKE) -> "SliderTask":
        return cls(PushTask.make() if push is None else push, jnp.asarray(brake, jnp.float32))


@dataclasses.dataclass(frozen=True)
class SliderConfig:
    control_dt: float = 0.02
    max_steps: int = 50


class SliderEnv(Env[SliderTask]):
    name = "slider"
    config_type = SliderConfig
    observation_size = 2
    action_spec = Discrete(2)
    metric_names = ("overshoot",)

    def __init__(self, config: SliderConfig = SliderConfig()):
        self.config = config
        self.mj_model = mujoco.MjModel.from_xml_string(MJCF)
        self.model = base.put_model(self.mj_model)
        self.set_timing(config.control_dt, max_steps=config.max_steps)
        data = mujoco.MjData(self.mj_model)
        mujoco.mj_forward(self.mj_model, data)
        self.standing = base.put_data(self.mj_model, data)
        self.block = self.mj_model.body("block").id

    def default_task(self) -> SliderTask:
        return SliderTask.make()

    def reset_env(self, key: jax.Array, task: SliderTask) -> Start:
        return Start(data=self.standing, obs=jnp.zeros(2))

    def step_env(self, state: State, action: jax.Array, task: SliderTask) -> Transition:
        def before(d, k):
            d = d.replace(ctrl=jnp.where(action == 1, -task.brake * d.qvel, 0.0))
            return apply_body_force(d, self.block, push_force(task.push, k, self.sim_dt))

        data = base.substeps(self.model, state.data, self.n_substeps, before,
                             state.step * self.n_substeps)
        obs = jnp.concatenate([data.qpos, data.qvel])
        over = jnp.abs(obs[0]) > LIMIT
        return Transition(data=data, obs=obs, reward=-jnp.abs(obs[0]), failure=over,
                          metrics={"overshoot": jnp.maximum(state.metrics["overshoot"], over)})


class ScoredSliderEnv(SliderEnv):
    """The slider scored as the ARS paper scores: +1 alive, -10 on failing (the plain
    slider's -|x| per step pays a learner to fail early and stop counting)."""

    def step_env(self, state: State, action: jax.Array, task: SliderTask) -> Transition:
        t = super().step_env(state, action, task)
        return t._replace(reward=jnp.where(t.failure, -10.0, 1.0))
