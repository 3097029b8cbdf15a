"""`nao`: a NAO-class humanoid rocking on rounded soles, kept up only by swinging both
arms at the shoulder pitch joints (SPEC section 2; papers/nao-rounded-feet-dqn.txt).

The observation is the paper's: [torso pitch (rad, + = leaning forward), gyro pitch
rate (rad/s), shoulder pitch (rad)], read from the model's IMU and joint sensors.
Two ways to command the arms, at the control period `control_dt`, chosen by
`NaoConfig.actions`:

- "arm_steps" (default): `step(state, action, task)` takes the DQN's discrete actions,
  0 = arms 5 degrees back, 1 = arms 5 degrees forward (paper section 3.2.2), from the
  last commanded angle;
- "shoulder_angle": `step` takes a commanded shoulder angle in rad (the ad-hoc
  controller, or arms held still at pi/2); `step_target` does this in either mode.

NAO's servos track the commanded angle; the command moves toward it at most at the
motor's 8.3 rad/s, and the servo torque is limited to 1.33 N·m (in the MJCF).
"""
from __future__ import annotations

import dataclasses
from importlib import resources

import jax
import jax.numpy as jnp
import mujoco
import numpy as np

from mjxbal.envs import base
from mjxbal.envs.contract import Box, Discrete, Env, Start, State, Transition
from mjxbal.envs.nao import sole
from mjxbal.envs.push import PushTask, apply_body_force, push_force

ARM_JOINTS = ("left_shoulder_pitch", "right_shoulder_pitch")
ARMS_DOWN = 1.5708  # rad: NAO shoulder pitch with the arms beside the torso
ACTION_MODES = ("arm_steps", "shoulder_angle")


@dataclasses.dataclass(frozen=True)
class NaoConfig:
    """Task settings. The control period, action step, reward and 750-step cap are the
    paper's (DQN); `fall_angle` is ours (the paper only says "an angle which cannot be
    recovered"): past 0.35 rad the arms' 2.7 N·m cannot stop the fall."""

    control_dt: float = 0.086         # s; DQN: 200 actions in 17.3 s (ad-hoc: AdhocConfig.period)
    max_steps: int = 750              # control steps per episode
    fall_angle: float = 0.35          # rad of torso pitch: the episode is lost
    arm_step: float = float(np.deg2rad(5.0))  # rad per DQN action
    shoulder_speed: float = 8.3       # rad/s, NAO ShoulderPitch
    init_rate: float = 0.05           # rad/s: the start's pitch-rate nudge is U(-a, a)
    reward_gyro: float = 0.0          # optional shaping: reward -= reward_gyro * |rate|
    peak_from_heel: float = sole.DEFAULT_PEAK_FROM_HEEL  # where the sole is thickest
    actions: str = "arm_steps"        # or "shoulder_angle" (see the module docstring)


def _load(peak_from_heel: float) -> mujoco.MjModel:
    """The MJCF with soles whose thickest point is `peak_from_heel` of the foot length
    from the heel, placed under the standing centre of mass (see `sole`)."""
    text = resources.files("mjxbal.assets").joinpath("nao.xml").read_text()
    probe = mujoco.MjSpec.from_string(text).compile()
    d = mujoco.MjData(probe)
    mujoco.mj_forward(probe, d)
    peak_x = float(d.subtree_com[probe.body("torso").id][0])
    radius, centre, verts = sole.parts(peak_x, peak_from_heel)
    spec = mujoco.MjSpec.from_string(text)  # fresh: a compiled spec keeps its mesh hulls
    for mesh in spec.meshes:
        mesh.uservert = verts.ravel().tolist()
    for side in ("left", "right"):
        ball = spec.geom(f"{side}_sole_round")
        ball.size = [radius, 0.0, 0.0]
        ball.pos = centre.tolist()
    return spec.compile()


class NaoEnv(Env[PushTask]):
    """The `nao` balance env: pure `reset(key, task)`, `step(state, action, task)` and
    `step_target(state, target, task)`; `task` is a `PushTask` (zero impulse for the
    paper's unperturbed task; vmap over it for a push sweep). The action is
    `Discrete(2)` in "arm_steps" mode and the commanded shoulder angle (a float, rad,
    within the joint's range) in "shoulder_angle" mode."""

    name = "nao"
    config_type = NaoConfig
    observation_size = 3
    metric_names: tuple[str, ...] = ()

    def __init__(self, config: NaoConfig = NaoConfig()):
        if config.actions not in ACTION_MODES:
            raise ValueError(f"actions must be one of {ACTION_MODES}, got {config.actions!r}")
        self.config = config
        m = _load(config.peak_from_heel)
        self.mj_model = m
        self.model = base.put_model(m)
        self.set_timing(config.control_dt, max_steps=config.max_steps)
        self.failure_reward = -config.fall_angle   # what the step that falls past it earns
        self.torso = m.body("torso").id
        self.arm_qadr = np.array([m.jnt_qposadr[m.joint(j).id] for j in ARM_JOINTS])
        self.pitch_dof = 4  # free joint dofs: vx vy vz wx wy wz -> wy is index 4

        def sensor(name):
            s = m.sensor(name)
            return int(m.sensor_adr[s.id]), int(m.sensor_dim[s.id])
        self._zaxis = sensor("torso_zaxis")[0]
        self._gyro = sensor("torso_gyro")[0]
        self._shoulders = [sensor("left_shoulder")[0], sensor("right_shoulder")[0]]
        self.joint_low = float(m.jnt_range[m.joint(ARM_JOINTS[0]).id][0])
        self.joint_high = float(m.jnt_range[m.joint(ARM_JOINTS[0]).id][1])
        self.action_spec = (Discrete(2) if config.actions == "arm_steps"
                            else Box((), self.joint_low, self.joint_high))
        d = mujoco.MjData(m)
        d.ctrl[:] = ARMS_DOWN
        mujoco.mj_forward(m, d)
        self.standing = base.put_data(m, d)
        self.total_mass = float(m.body_subtreemass[self.torso])

    def default_task(self) -> PushTask:
        """No push: the paper's task."""
        return PushTask.make()

    # ---- sensing ---------------------------------------------------------------
    def observe(self, data) -> jax.Array:
        """[torso pitch, pitch rate, shoulder pitch] from the model's sensors."""
        z = data.sensordata[self._zaxis:self._zaxis + 3]
        pitch = jnp.arctan2(z[0], z[2])
        rate = data.sensordata[self._gyro + 1]
        shoulder = 0.5 * (data.sensordata[self._shoulders[0]] + data.sensordata[self._shoulders[1]])
        return jnp.stack([pitch, rate, shoulder])

    # ---- env API ---------------------------------------------------------------
    def reset_env(self, key: jax.Array, task: PushTask) -> Start:
        """The paper's start: standing on the sole's thickest point, arms down, with a
        pitch-rate nudge U(-init_rate, init_rate) drawn from `key` (the real robot's
        small disturbances, which make it fall "randomly forwards or backwards")."""
        del task
        rate = self.config.init_rate * jax.random.uniform(key, (), minval=-1.0, maxval=1.0)
        data = self.standing
        data = data.replace(qvel=data.qvel.at[self.pitch_dof].set(rate))
        obs = jnp.stack([jnp.zeros(()), rate, jnp.asarray(ARMS_DOWN)])
        return Start(data=data, obs=obs, info={"target": jnp.asarray(ARMS_DOWN, jnp.float32)})

    def step_env(self, state: State, action: jax.Array, task: PushTask) -> Transition:
        """One control period. "arm_steps": action 0 moves the commanded shoulder angle
        5 degrees back (+), 1 moves it 5 degrees forward (-), within the joint's range;
        "shoulder_angle": `action` is the commanded angle."""
        if self.config.actions == "shoulder_angle":
            return self._toward(state, action, task)
        delta = jnp.where(action == 0, self.config.arm_step, -self.config.arm_step)
        target = jnp.clip(state.info["target"] + delta, self.joint_low, self.joint_high)
        return self._toward(state, target, task)

    def step_target(self, state: State, target: jax.Array, task: PushTask | None = None) -> State:
        """One control period with the shoulders commanded to `target` rad, in either
        action mode (the ad-hoc controller's and the arms-still baseline's way in)."""
        shoulder = Box((), self.joint_low, self.joint_high).check(self.name, target)
        task = self.default_task() if task is None else task
        return self._finish(state, self._toward(state, shoulder, task))

    def _toward(self, state: State, target: jax.Array, task: PushTask) -> Transition:
        target = jnp.clip(target, self.joint_low, self.joint_high)
        max_move = self.config.shoulder_speed * self.sim_dt

        def before(d, k):
            ctrl = d.ctrl + jnp.clip(target - d.ctrl, -max_move, max_move)
            d = d.replace(ctrl=ctrl)
            return apply_body_force(d, self.torso, push_force(task, k, self.sim_dt))

        data = base.substeps(self.model, state.data, self.n_substeps, before,
                             state.step * self.n_substeps)
        obs = self.observe(data)
        c = self.config
        return Transition(data=data, obs=obs, failure=jnp.abs(obs[0]) > c.fall_angle,
                          reward=-jnp.abs(obs[0]) - c.reward_gyro * jnp.abs(obs[1]),
                          info={"target": target.astype(jnp.float32)})
