"""brax's PPO on `ars` push recovery, beside the tabular learner (`--controllers ppo`):
continuous arms (`arms="continuous"`: pitch and roll commands in [-1, 1], the same
authority as the 9 swings), the paper's rewards and failure test, pushes drawn as the
shared protocol trains (direction uniform on the circle, impulse uniform on
[0, --max-impulse]), trained by `brax.training.agents.ppo.train` unchanged through
`mjxbal.compat.brax`; its deterministic policy then runs on the sweep's grid.

Its settings are brax's locomotion defaults scaled to this episode (100 control steps,
γ = 0.97 for a 2 s horizon at 50 Hz) and chosen before any result was seen; the budget is
`--ppo-steps`. It trains on one device whatever `--devices` says, so that the table
does not depend on the device count (brax splits its keys per device)."""
from __future__ import annotations

from typing import Any

import jax
import jax.numpy as jnp

from mjxbal.envs.contract import Env
from mjxbal.envs.push_curriculum import PushSampler

SETTINGS = dict(num_envs=256, batch_size=256, num_minibatches=8, unroll_length=10,
                num_updates_per_batch=4, learning_rate=3e-4, entropy_cost=1e-3,
                discounting=0.97, normalize_observations=True, num_evals=6,
                num_eval_envs=256, max_devices_per_host=1)
LABEL = "brax PPO (continuous arms; compat.brax)"


def push_draw(max_impulse: float) -> Any:
    """The shared protocol's training pushes (`PushSampler`, uniform), for `task_fn`."""
    sampler = PushSampler.make(jnp.zeros(1, bool), max_impulse)
    return lambda key: sampler.draw(key, 0)


def _networks(env: Env) -> Any:
    """The networks `ppo.train` builds with its defaults and observation normalising."""
    from brax.training.acme import running_statistics
    from brax.training.agents.ppo import networks as ppo_networks

    from mjxbal.compat import episodes

    return ppo_networks.make_ppo_networks(
        env.observation_size, episodes.action_size(env),
        preprocess_observations_fn=running_statistics.normalize)


def params_like(env: Env) -> Any:
    """The structure of trained parameters (normaliser, policy, value), to restore into."""
    from brax.training.acme import running_statistics, specs

    nets, key = _networks(env), jax.random.PRNGKey(0)
    return (running_statistics.init_state(specs.Array((env.observation_size,), jnp.float32)),
            nets.policy_network.init(key), nets.value_network.init(key))


def train(env: Env, max_impulse: float, steps: int, seed: int,
          log: Any = print) -> tuple[Any, list[dict[str, float]]]:
    """PPO's parameters after `steps` env steps, and its evaluations along the way
    (env steps, episode reward, fraction of episodes that fell)."""
    from brax.training.agents.ppo import train as ppo_train

    from mjxbal.compat.brax import BraxEnv

    evals: list[dict[str, float]] = []

    def progress(step: int, metrics: dict) -> None:
        evals.append({"env_steps": int(step),
                      "episode_reward": round(float(metrics["eval/episode_reward"]), 2),
                      "fell": round(float(metrics["eval/episode_failed"]), 4)})
        log(f"PPO at {step:,} env steps: eval reward {evals[-1]['episode_reward']}, "
            f"fell {evals[-1]['fell']:.1%}")

    adapter = BraxEnv(env, push_draw(max_impulse))
    _, params, _ = ppo_train.train(adapter, num_timesteps=steps, episode_length=env.max_steps,
                                   seed=seed, progress_fn=progress, **SETTINGS)
    return params, evals


def policy(env: Env, params: Any) -> Any:
    """The trained policy, deterministic, as an mjxbal rollout `Policy`."""
    from brax.training.agents.ppo import networks as ppo_networks

    from mjxbal.compat.brax import policy_actions

    return policy_actions(env, ppo_networks.make_inference_fn(_networks(env)), params)
