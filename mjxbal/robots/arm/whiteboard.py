"""The `arm` whiteboard study (paper section V-B): demonstrations, a learned LSTM
dynamics model x_{t+1} = f(x_t, u_t), and control through it by gradient steps on u,
compared with a posture-holding command.

Demonstrations stand in for the paper's bilateral teleoperation: a scripted operator
who watches the yaw and commands the shoulder and elbow pitch to the pose that puts
the eraser `press` m into the board at its working height, plus a constant torque
offset, with noise on the targets; `press`, height and offset vary from demonstration
to demonstration. All demonstrations are one vmapped rollout."""
from __future__ import annotations

from typing import Any

import jax
import jax.numpy as jnp
import numpy as np

from mjxbal import envs
from mjxbal.agents import dynamics, gradient_control
from mjxbal.batching import sharded_vmap
from mjxbal.envs.arm.whiteboard import BOARD_X, pitch_ik
from mjxbal.envs.contract import Env
from mjxbal.loops.rollout import Policy, constant, rollout
from mjxbal.runner.pieces import Runner

REPLAN = 10          # command periods per re-plan: 30 ms at 3 ms (the paper's)
FORCE = 9            # index of the normal force in x
SETTLE_S = 0.5       # s left out of the means: the approach to the board
SEARCH = gradient_control.GradientControl(step=0.02, iterations=20,
                                          u_min=jnp.array([-1.5, 0.0, -2.0, -2.0]),
                                          u_max=jnp.array([1.5, 2.8, 2.0, 2.0]))


def demonstrator(press: jax.Array, height: jax.Array, offset: jax.Array) -> Policy:
    """The scripted operator of one demonstration (see the module docstring)."""
    def act(memory, obs, key):
        shoulder, elbow = pitch_ik((BOARD_X + press) / jnp.cos(obs[0]), height)
        noise = 0.02 * jax.random.normal(key, (2,))
        return jnp.concatenate([jnp.stack([shoulder, elbow]) + noise, offset]), memory
    return Policy(act=act)


def posture_holding(height: float) -> Policy:
    """Hold the pose that touches the board at zero yaw, no torque."""
    shoulder, elbow = pitch_ik(BOARD_X, height)
    return constant(jnp.array([shoulder, elbow, 0.0, 0.0], jnp.float32))


def demonstrations(env: Env, count: int, key: jax.Array, devices: int) -> tuple[Any, Any]:
    """x (count, T + 1, 10) and u (count, T, 4) of `count` varied demonstrations."""
    k_params, k_runs = jax.random.split(key)
    kp, kh, ko = jax.random.split(k_params, 3)
    press = jax.random.uniform(kp, (count,), minval=-0.005, maxval=0.025)
    height = env.config.height + jax.random.uniform(kh, (count,), minval=-0.03, maxval=0.03)
    offset = jax.random.uniform(ko, (count, 2), minval=-0.5, maxval=0.5)
    task = env.default_task()

    def one(p, h, o, k):
        t = rollout(env, demonstrator(p, h, o), k, task, env.max_steps + 1, keep_steps=True)
        return t.obs, t.actions[:-1]

    return jax.jit(sharded_vmap(one, count, devices))(press, height, offset,
                                                      jax.random.split(k_runs, count))


def model_errors(model: Any, x: Any, u: Any, horizon: int = 100) -> dict[str, Any]:
    """RMS one-step and `horizon`-step open-loop errors per state, held-out data."""
    one = jax.vmap(lambda xs, us: dynamics.one_step(model, xs, us))(x, u)
    ahead = jax.vmap(lambda xs, us: dynamics.forecast(model, xs[0], us[:horizon]))(x, u)
    rms = lambda e: np.sqrt((np.asarray(e) ** 2).reshape(-1, e.shape[-1]).mean(0))  # noqa: E731
    spread = np.asarray(x).reshape(-1, x.shape[-1]).std(0)
    return {"one_step_rms": rms(one - x[:, 1:]), "multi_step_rms": rms(ahead - x[:, 1:horizon + 1]),
            "state_std": spread, "horizon_steps": horizon}


def learned_controller(model: Any, x_ref: jax.Array, weight: jax.Array, u0: jax.Array) -> Policy:
    """Re-plan u every REPLAN periods by gradient steps through the model from the
    measured state; the model's memory follows the applied inputs every period."""
    def act(memory, obs, key):
        carry, u, step = memory
        plan = gradient_control.optimise(
            SEARCH, lambda v: dynamics.predict(model, carry, obs, v)[1], u, x_ref, weight)
        u = jnp.where(step % REPLAN == 0, plan, u)
        carry, _ = dynamics.predict(model, carry, obs, u)
        return u, (carry, u, step + 1)

    return Policy(act=act, init=lambda obs: (dynamics.initial_carry(model), u0, jnp.int32(0)))


def references(x: np.ndarray, settle: int) -> dict[str, tuple[np.ndarray, np.ndarray]]:
    """(x_ref, weight) of each reading of the paper's reference, from the demonstrations'
    states `x` (demos, T, 10) after `settle` steps: the project's earlier force-only
    target; the paper's full vector (a constant state 'chosen by referring to the sensor
    value' of the demonstrations: their mean) under its unweighted J; the same with
    each entry over its spread; and the full vector asking for the harder press."""
    flat = x[:, settle:].reshape(-1, x.shape[-1])
    mean, spread = flat.mean(0), flat.std(0) + 1e-6
    hard = float(np.percentile(flat[:, FORCE], 90))
    force_only = np.zeros_like(mean)
    force_only[FORCE] = hard
    one_hot = np.zeros_like(mean)
    one_hot[FORCE] = 1.0
    pressed = mean.copy()
    pressed[FORCE] = hard
    return {"force only, 90th percentile": (force_only, one_hot),
            "full vector, demos' mean (paper's J)": (mean, np.ones_like(mean)),
            "full vector, demos' mean, over spread": (mean, 1.0 / spread ** 2),
            "full vector, force at 90th percentile": (pressed, np.ones_like(mean))}


def run(s: Any, runner: Runner) -> dict[str, Any]:
    """Demonstrations, the fitted model and its errors, and the two controllers' force."""
    env = envs.make("arm_whiteboard")
    k_demo, k_fit = jax.random.split(jax.random.fold_in(jax.random.PRNGKey(s.seed), 2))
    runner.log(f"whiteboard: {s.demos} demonstrations of {env.max_steps} steps")
    x, u = demonstrations(env, s.demos, k_demo, s.devices)
    held = max(1, s.demos // 4)
    config = dynamics.DynamicsConfig(steps=s.fit_steps, batch=16, window=100)
    runner.log(f"whiteboard: fitting the LSTM ({config.units} units, {config.steps} Adam steps)")
    model, losses = jax.jit(lambda a, b: dynamics.fit(config, a, b, k_fit))(x[held:], u[held:])
    refs = references(np.asarray(x[held:]), int(SETTLE_S / env.dt))
    u0 = jnp.asarray(np.asarray(u[held:]).reshape(-1, 4).mean(0))
    task = env.default_task()

    def strike(policy: Policy) -> Any:
        return rollout(env, policy, jax.random.PRNGKey(0), task, env.max_steps, keep_steps=True)

    ref_x, ref_w = (jnp.asarray(np.stack([r[i] for r in refs.values()])) for i in (0, 1))
    learned = jax.jit(jax.vmap(lambda xr, w: strike(learned_controller(model, xr, w, u0))))(
        ref_x, ref_w)
    posture = jax.jit(lambda: strike(posture_holding(env.config.height)))()
    traces = {name: jax.tree.map(lambda a, i=i: a[i], learned) for i, name in enumerate(refs)}
    traces["posture"] = posture
    return {"losses": np.asarray(losses), "errors": model_errors(model, x[:held], u[:held]),
            "references": {n: {"x_ref": r[0], "weight": r[1]} for n, r in refs.items()},
            "control_dt": env.dt, "settle_s": SETTLE_S, "demo_force": np.asarray(x[:, :, FORCE]),
            "force": {n: np.asarray(t.obs[:, FORCE]) for n, t in traces.items()},
            "nonfinite": {n: float(t.nonfinite) for n, t in traces.items()}}
