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
POLES = ("front_pole", "back_pole")  # the stand's poles the head can fall against
POLE_TOUCH = 5e-4  # m: a head this close to a pole touches it (a stiff bounce barely dents)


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
    upright_bonus: float = 0.0        # the paper's tried variant: + this within +-upright_band
    upright_band: float = 0.05        # rad (paper: "angles within +-0.05 of 0")
    start_angle: float = 0.0          # rad: starts tilted U(-a, a) (the paper's "random angles")
    sole: sole.Sole = sole.CHOSEN     # the sole's shape (`sole.Sole`)
    actions: str = "arm_steps"        # or "shoulder_angle" (see the module docstring)
    poles_end: bool = True            # a head-pole contact ends the episode as a fall
    pole_dampratio: float = 0.2       # of the head-pole contact: < 1 bounces (see _load)


def _load(shape: sole.Sole, pole_dampratio: float) -> mujoco.MjModel:
    """The MJCF with soles of `shape`, thickest under the standing centre of mass
    (see `sole`), and the head-pole contact damped at `pole_dampratio` of critical:
    the paper's robot "bounced back from the pole"; MuJoCo's default (1.0) does not
    bounce, 0.2 sends the head back at about half its speed (restitution
    exp(-pi z / sqrt(1 - z^2)) = 0.53)."""
    text = resources.files("mjxbal.assets").joinpath("nao.xml").read_text()
    probe = mujoco.MjSpec.from_string(text).compile()
    d = mujoco.MjData(probe)
    mujoco.mj_forward(probe, d)
    peak_x = float(d.subtree_com[probe.body("torso").id][0])
    spec = mujoco.MjSpec.from_string(text)  # fresh: a compiled spec keeps its mesh hulls
    for g in ("head",) + POLES:
        spec.geom(g).solref = [0.02, pole_dampratio]
    if shape.ellipse_radius is not None:
        _smooth_soles(spec, shape, peak_x)
        return spec.compile()
    if sole.is_two_arc(shape):
        big = max(shape.radii())
        x, t = sole.profile(shape)  # drawn by the mesh (not collided), the spheres hidden
        verts = np.concatenate([np.stack([x + peak_x, np.full_like(x, y), -t], axis=1)
                                for y in (-sole.FOOT_WIDTH / 2, sole.FOOT_WIDTH / 2)])
        for mesh in spec.meshes:
            mesh.uservert = verts.ravel().tolist()
        for side in ("left", "right"):  # the larger arc: a consistent model, and the bound
            ball = spec.geom(f"{side}_sole_round")
            ball.size = [big, 0.0, 0.0]
            ball.pos = [peak_x, 0.0, big - sole.SOLE_THICKNESS]
            ball.rgba = [0, 0, 0, 0]
            flat = spec.geom(f"{side}_sole_flat")
            flat.contype, flat.conaffinity = 0, 0
        return spec.compile()
    radius, centre, verts = sole.parts(peak_x, shape)
    for mesh in spec.meshes:
        mesh.uservert = verts.ravel().tolist()
    for side in ("left", "right"):
        ball = spec.geom(f"{side}_sole_round")
        ball.size = [radius, 0.0, 0.0]
        ball.pos = centre.tolist()
    return spec.compile()


def _smooth_soles(spec: mujoco.MjSpec, shape: sole.Sole, peak_x: float) -> None:
    """Each sole as the one ellipsoid of `sole.ellipse` (laterally as broad as its
    longer semi-axis, so nearly flat side to side); the two-piece geoms are retired."""
    centre, axes, angle = sole.ellipse(shape)
    for side in ("left", "right"):
        ball = spec.geom(f"{side}_sole_round")
        ball.type = mujoco.mjtGeom.mjGEOM_ELLIPSOID
        ball.size = [axes[0], float(axes.max()), axes[1]]
        ball.pos = [peak_x + centre[0], 0.0, centre[1] - sole.SOLE_THICKNESS]
        ball.quat = [np.cos(angle / 2), 0.0, np.sin(angle / 2), 0.0]
        flat = spec.geom(f"{side}_sole_flat")
        flat.contype, flat.conaffinity, flat.rgba = 0, 0, [0, 0, 0, 0]


class TwoArcSole:
    """The two-arc sole's switch (see `sole`): the sphere of the back or front arc, each
    tangent to the floor under the peak when upright, chosen by the foot's pitch sign.
    Used by the MJX step (`model_for`) and by native MuJoCo (`set_native`) alike. The
    compiled model holds the larger arc, so that code stepping `env.model` directly (the
    bench, the physics cross-checks) steps a consistent sole."""

    def __init__(self, m: mujoco.MjModel, shape: sole.Sole, peak_x: float):
        self.geoms = np.array([m.geom(f"{s}_sole_round").id for s in ("left", "right")])
        radii = np.array(shape.radii())  # back, front
        # each foot bottom's origin in the body (`_load` put the larger arc's centre there)
        frame = m.geom_pos[self.geoms] - [peak_x, 0.0, radii.max() - sole.SOLE_THICKNESS]
        self.size = np.stack([np.stack([[r, 0.0, 0.0]] * 2) for r in radii])  # (2, 2, 3)
        self.pos = np.stack([frame + [peak_x, 0.0, r - sole.SOLE_THICKNESS] for r in radii])

    def model_for(self, model, data):
        """The MJX model with the arc under each foot for `data`'s torso pitch."""
        q = data.qpos
        front = (q[4] * q[6] + q[3] * q[5]) >= 0  # the torso z axis leans toward +x
        side = front.astype(jnp.int32)
        size = model.geom_size.at[self.geoms].set(jnp.asarray(self.size, model.geom_size.dtype)[side])
        pos = model.geom_pos.at[self.geoms].set(jnp.asarray(self.pos, model.geom_pos.dtype)[side])
        return model.replace(geom_size=size, geom_pos=pos)

    def set_native(self, m: mujoco.MjModel, d: mujoco.MjData) -> None:
        """The same switch on a native model, before `mj_step`."""
        q = d.qpos
        side = int((q[4] * q[6] + q[3] * q[5]) >= 0)
        m.geom_size[self.geoms] = self.size[side]
        m.geom_pos[self.geoms] = self.pos[side]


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
        m = _load(config.sole, config.pole_dampratio)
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
        self.peak_x = float(d.subtree_com[self.torso][0])
        self.arcs = TwoArcSole(m, config.sole, self.peak_x) if sole.is_two_arc(config.sole) else None
        if self.arcs is not None:
            self.arcs.set_native(m, d)
            mujoco.mj_forward(m, d)
        self.standing = base.put_data(m, d)
        self.total_mass = float(m.body_subtreemass[self.torso])
        self._pivot = np.array([self.peak_x, 0.0, 0.0])  # the sole's peak
        self._head = m.geom("head").id
        self._poles_xy = np.array([m.geom_pos[m.geom(g).id][:2] for g in POLES])
        self._touch = float(m.geom_size[self._head][0]
                            + max(m.geom_size[m.geom(g).id][0] for g in POLES))

    def pole_gap(self, data) -> jax.Array:
        """How far (m) the head is from the nearer front/back pole of the stand; < 0 while
        it touches one. The poles are vertical capsules taller than the robot, so the
        sphere-capsule distance is the horizontal one. Takes MJX or native data."""
        xp = np if isinstance(data, mujoco.MjData) else jnp  # native MuJoCo's data too
        head = data.geom_xpos[self._head][:2]
        return xp.min(xp.linalg.norm(head - self._poles_xy, axis=1)) - self._touch

    def pole_contact(self, data) -> jax.Array:
        """True while the head touches a pole of the stand (within `POLE_TOUCH`)."""
        return self.pole_gap(data) < POLE_TOUCH

    def touched_pole(self, state: State) -> jax.Array:
        """Whether the head touched a pole during the control period that led to
        `state` (checked after every physics step: a bounce is shorter than a period)."""
        return state.info["pole"]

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
        k_angle = jax.random.fold_in(key, 1)
        data = self.standing.replace(qvel=self.standing.qvel.at[self.pitch_dof].set(rate))
        obs = jnp.stack([jnp.zeros(()), rate, jnp.asarray(ARMS_DOWN)])
        if self.config.start_angle > 0:  # held at a random angle, then let go
            pitch = self.config.start_angle * jax.random.uniform(k_angle, (), minval=-1.0,
                                                                 maxval=1.0)
            data = self._tilted(data, pitch)
            obs = obs.at[0].set(pitch)
        return Start(data=data, obs=obs, info={"target": jnp.asarray(ARMS_DOWN, jnp.float32),
                                               "pole": jnp.zeros((), bool)})

    def _tilted(self, data, pitch: jax.Array):
        """The standing pose rolled by `pitch` on the sole's peak (about the contact
        line's height), so the start is a tilted stance rather than a lifted foot."""
        c, s = jnp.cos(pitch / 2), jnp.sin(pitch / 2)
        quat = jnp.array([c, 0.0, s, 0.0])  # about +y: + pitch = leaning forward
        q = data.qpos
        pos = q[:3] - self._pivot
        rot = jnp.array([[jnp.cos(pitch), 0, jnp.sin(pitch)], [0, 1, 0],
                         [-jnp.sin(pitch), 0, jnp.cos(pitch)]])
        return data.replace(qpos=q.at[:3].set(self._pivot + rot @ pos).at[3:7].set(quat))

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

        data, touched = base.substeps_watching(
            self.model, state.data, self.n_substeps, before, state.step * self.n_substeps,
            None if self.arcs is None else self.arcs.model_for, self.pole_contact)
        obs = self.observe(data)
        c = self.config
        fell = jnp.abs(obs[0]) > c.fall_angle
        if c.poles_end:
            fell = fell | touched
        upright = jnp.abs(obs[0]) < c.upright_band
        reward = (-jnp.abs(obs[0]) - c.reward_gyro * jnp.abs(obs[1])
                  + jnp.where(upright, c.upright_bonus, 0.0))
        return Transition(data=data, obs=obs, failure=fell, reward=reward,
                          info={"target": target.astype(jnp.float32), "pole": touched})
