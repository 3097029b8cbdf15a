"""`ars`: a 70 kg humanoid standing on flat feet, pushed on the trunk, that may swing
its arms to keep its balance (the arm rotation strategy; SPEC section 1).

The legs run the fixed standing controller of `balance`; the agent's action picks the
shoulder torques: one of 9 swings (`arms="discrete"`, the paper's), or, with
`arms="continuous"`, a pitch and a roll command in [-1, 1] each, times `arm_torque`,
the same for both arms (the swings are the corners and edge midpoints of that square:
the continuous mode has the same authority, finer). Observations are the paper's four
features, each as a forward (x) and a leftward (y) component:

    [com_x, com_y, com_vel_x, com_vel_y, lean_fwd, lean_left, lean_rate_fwd, lean_rate_left]

with the CoM relative to the support centre (midpoint of the ankles on the floor) and
the lean being the trunk's tilt from vertical.
"""
from __future__ import annotations

import dataclasses

import jax
import jax.numpy as jnp
import mujoco
import numpy as np

from mjxbal.envs import base
from mjxbal.envs.ars import balance
from mjxbal.envs.ars.layout import ARM_JOINTS, FEATURE_NAMES, arm_actions
from mjxbal.envs.contract import Box, Discrete, Env, Start, State, Transition
from mjxbal.envs.push import PushTask, apply_body_force, push_force

LEG_JOINTS = ("hip_roll", "hip_pitch", "knee", "ankle_pitch", "ankle_roll")
SOLE_GEOMS = tuple(f"{side}_{part}" for side in ("left", "right")
                   for part in ("heel_in", "heel_out", "toe_in", "toe_out"))
FORBIDDEN_FLOOR_GEOMS = ("left_hand", "right_hand", "left_knee", "right_knee", "torso", "head")
ARM_MODES = ("discrete", "continuous")


@dataclasses.dataclass(frozen=True)
class ArsConfig:
    """Task settings. Rewards and the failure rule are the paper's; the feature ranges
    are ours (the paper gives none): the CoM must stay over the feet (heel 0.07 m behind
    the ankle, toes 0.19 m ahead, outer edges 0.14 m to the side) and the trunk within
    35 degrees of vertical."""

    control_dt: float = 0.02          # the agent acts at 50 Hz
    episode_time: float = 2.0         # s; push at 0.2 s, then 1.7 s to recover (falls show within 1 s)
    max_steps: int | None = None      # control steps: overrides episode_time when given
    arm_torque: float = 40.0          # N·m per shoulder joint for a non-zero action
    arms: str = "discrete"            # or "continuous": (pitch, roll) in [-1, 1], times arm_torque
    arm_hold_kp: float = 100.0        # arms held at their sides by a PD ...
    arm_hold_kd: float = 10.0         # ... which the ARS torques add to
    feature_low: tuple[float, ...] = (-0.07, -0.14, -1.5, -1.5, -0.6, -0.6, -4.0, -4.0)
    feature_high: tuple[float, ...] = (0.19, 0.14, 1.5, 1.5, 0.6, 0.6, 4.0, 4.0)
    # Half-widths of the region a tabular learner should resolve (a hint for its
    # discretiser): CoM 6 cm, CoM speed 0.3 m/s, lean 0.15 rad, lean rate 0.6 rad/s.
    state_scale: tuple[float, ...] = (0.06, 0.06, 0.3, 0.3, 0.15, 0.15, 0.6, 0.6)
    reward_fail: float = -4.0
    reward_alive: float = 2.0
    reward_calm: float = 3.0
    calm_speed: float = 0.05          # m/s of the CoM and ...
    calm_rate: float = 0.1            # ... rad/s of the trunk under which the robot is "calm"
    init_noise: float = 0.0           # std of joint-angle noise at reset, rad
    gains: balance.BalanceGains = balance.BalanceGains()


class ArsEnv(Env[PushTask]):
    """The `ars` push-recovery env: `task` is a `PushTask` (vmap over it for a grid of
    pushes); the action is one of the 9 arm swings (`actions`), 0 = arms held, or with
    `arms="continuous"` the swing's (pitch, roll) itself, (0, 0) = arms held."""

    name = "ars"
    config_type = ArsConfig
    metric_names = ("floor_contact",)
    observation_size = len(FEATURE_NAMES)

    def __init__(self, config: ArsConfig = ArsConfig()):
        if config.arms not in ARM_MODES:
            raise ValueError(f"ars: arms must be one of {', '.join(ARM_MODES)}, not {config.arms!r}")
        self.config = config
        self.mj_model, self.model = base.load_model("ars_humanoid.xml")
        m = self.mj_model
        self.set_timing(config.control_dt, config.episode_time, config.max_steps)
        self.failure_reward = config.reward_fail
        self.actions = jnp.asarray(np.array(arm_actions(), np.float32))
        self.continuous = config.arms == "continuous"
        self.action_spec = Box((len(ARM_JOINTS),), -1.0, 1.0) if self.continuous else \
            Discrete(int(self.actions.shape[0]))
        acts = np.asarray(self.actions)
        mirrored = acts * np.array([1.0, -1.0], np.float32)
        self.mirror_action = jnp.asarray(
            [int(np.flatnonzero((acts == m).all(1))[0]) for m in mirrored], jnp.int32)
        self.feature_low = jnp.asarray(config.feature_low, jnp.float32)
        self.feature_high = jnp.asarray(config.feature_high, jnp.float32)

        body = lambda n: m.body(n).id  # noqa: E731
        self.trunk = body("trunk")
        self.feet = np.array([body("left_foot"), body("right_foot")])
        forbidden = [m.geom(g).id for g in FORBIDDEN_FLOOR_GEOMS]
        self.forbidden_geoms = jnp.array(forbidden)
        self._forbidden_type = jnp.asarray(m.geom_type[forbidden])
        self._forbidden_size = jnp.asarray(m.geom_size[forbidden], jnp.float32)
        self.body_mass = jnp.asarray(m.body_mass, jnp.float32)
        self.body_rootid = jnp.asarray(m.body_rootid)

        def joint_addr(names):
            ids = [m.joint(n).id for n in names]
            return (np.array([m.jnt_qposadr[i] for i in ids]),
                    np.array([m.jnt_dofadr[i] for i in ids]))

        sides = ("left", "right")
        self.leg_q, self.leg_v = {}, {}
        for j in LEG_JOINTS:
            self.leg_q[j], self.leg_v[j] = joint_addr([f"{s}_{j}" for s in sides])
        self.arm_q, self.arm_v = joint_addr([f"{s}_{j}" for s in sides for j in ARM_JOINTS])
        act = lambda n: m.actuator(n).id  # noqa: E731
        self.leg_act = {j: np.array([act(f"{s}_{j}") for s in sides]) for j in LEG_JOINTS}
        self.arm_act = np.array([act(f"{s}_{j}") for s in sides for j in ARM_JOINTS])
        self.ctrl_low = jnp.asarray(m.actuator_ctrlrange[:, 0], jnp.float32)
        self.ctrl_high = jnp.asarray(m.actuator_ctrlrange[:, 1], jnp.float32)
        self.qpos0 = jnp.asarray(m.qpos0, jnp.float32)
        self.leg_qpos_adr = np.concatenate([self.leg_q[j] for j in LEG_JOINTS])
        # The standing start, computed once by native MuJoCo: resets then need no
        # mjx.forward, which keeps it out of every compiled training program.
        standing = mujoco.MjData(m)
        mujoco.mj_forward(m, standing)
        self.standing = base.put_data(m, standing)

    def default_task(self) -> PushTask:
        """No push: the robot standing undisturbed."""
        return PushTask.make()

    # ---- symmetry ------------------------------------------------------------
    def mirror(self, obs: jax.Array, action: jax.Array) -> tuple[jax.Array, jax.Array]:
        """The same transition seen in a mirror (y -> -y): the robot is laterally
        symmetric, so a learner may train on both. Leftward features flip sign and the
        shoulder-roll direction of the action flips (`mirror_action`); pitch is unchanged."""
        sign = jnp.asarray([1.0, -1.0] * 4, jnp.float32)
        if self.continuous:
            return obs * sign, action * jnp.asarray([1.0, -1.0], jnp.float32)
        return obs * sign, self.mirror_action[action]

    # ---- sensing ---------------------------------------------------------------
    def _kinematics(self, data):
        com, com_vel = base.com_state(data, self.body_mass, self.body_rootid, self.trunk)
        ankles = data.xpos[self.feet]
        support = ankles.mean(0).at[2].set(0.0)
        tilt = base.tilt_angles(data.xmat[self.trunk])
        omega = data.cvel[self.trunk, :3]
        tilt_rate = jnp.stack([omega[1], -omega[0]])  # +y rotation tips forward, +x tips right
        return com, com_vel, ankles.mean(0), support, tilt, tilt_rate

    def features(self, data) -> jax.Array:
        """The eight balance features (see the module docstring)."""
        com, com_vel, _, support, tilt, tilt_rate = self._kinematics(data)
        return jnp.concatenate([(com - support)[:2], com_vel[:2], tilt, tilt_rate])

    # ---- control ---------------------------------------------------------------
    def _ctrl(self, data, action: jax.Array) -> jax.Array:
        com, com_vel, ankle_mid, _, tilt, tilt_rate = self._kinematics(data)
        q = {j: data.qpos[a] for j, a in self.leg_q.items()}
        qd = {j: data.qvel[a] for j, a in self.leg_v.items()}
        legs = balance.leg_torques(self.config.gains, q, qd, ankle_mid, com, com_vel,
                                       tilt, tilt_rate)
        ctrl = jnp.zeros(self.mj_model.nu, jnp.float32)
        for j, ids in self.leg_act.items():
            ctrl = ctrl.at[ids].set(legs[j])
        c = self.config
        arm_q = data.qpos[self.arm_q] - self.qpos0[self.arm_q]
        hold = -c.arm_hold_kp * arm_q - c.arm_hold_kd * data.qvel[self.arm_v]
        direction = jnp.clip(action, -1.0, 1.0) if self.continuous else self.actions[action]
        swing = c.arm_torque * jnp.tile(direction, 2)
        ctrl = ctrl.at[self.arm_act].set(hold + swing)
        return jnp.clip(ctrl, self.ctrl_low, self.ctrl_high)

    # ---- env API ---------------------------------------------------------------
    def reset_env(self, key: jax.Array, task: PushTask) -> Start:
        """Standing still, arms at the sides; with `config.init_noise`, leg joint angles
        perturbed by Gaussian noise drawn from `key`."""
        del task
        data = self.standing
        if self.config.init_noise > 0:
            noise = self.config.init_noise * jax.random.normal(key, (len(self.leg_qpos_adr),))
            data = base.mjx.forward(self.model, data.replace(
                qpos=data.qpos.at[self.leg_qpos_adr].add(noise)))
        return Start(data=data, obs=self.features(data))

    def step_env(self, state: State, action: jax.Array, task: PushTask) -> Transition:
        """One control period: hold the arm action, run the leg controller and the push
        at the physics rate, then score the new state (the paper's rewards)."""

        def before(d, k):
            d = d.replace(ctrl=self._ctrl(d, action))
            return apply_body_force(d, self.trunk, push_force(task, k, self.sim_dt))

        data = base.substeps(self.model, state.data, self.n_substeps, before,
                             state.step * self.n_substeps)
        obs = self.features(data)
        in_range = ((obs >= self.feature_low) & (obs <= self.feature_high)).all()
        gap = base.floor_gap(data, self.forbidden_geoms, self._forbidden_type,
                             self._forbidden_size)
        contact = (gap <= 0.0).any().astype(jnp.float32)
        failed_now = (~in_range) | (contact > 0)
        c = self.config
        calm = (jnp.abs(obs[2:4]).max() < c.calm_speed) & (jnp.abs(obs[6:8]).max() < c.calm_rate)
        reward = jnp.where(failed_now, c.reward_fail,
                           jnp.where(calm, c.reward_calm, c.reward_alive))
        return Transition(data=data, obs=obs, reward=reward, failure=failed_now,
                          metrics={"floor_contact": jnp.maximum(state.metrics["floor_contact"],
                                                                contact)})
