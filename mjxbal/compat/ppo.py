"""PPO in PureJaxRL's shape for any gymnax `Environment` (`compat.gymnax.GymnaxEnv`
included): the whole run, rollouts, GAE and minibatch updates, is one `lax.scan` that
`jax.jit` compiles once, with the envs vmapped inside it. An actor-critic MLP with a
categorical head for `Discrete` spaces and a state-independent Gaussian for `Box`
spaces (actions clipped to the box). Written here (not a dependency): PureJaxRL is a
set of scripts, not a package."""
from __future__ import annotations

import dataclasses
from typing import Any, NamedTuple

import flax.linen as nn
import jax
import jax.numpy as jnp
import numpy as np
import optax
from gymnax.environments import spaces


@dataclasses.dataclass(frozen=True)
class PPOConfig:
    """PureJaxRL's defaults, scaled down for a CPU."""

    num_envs: int = 16
    num_steps: int = 32            # env steps per env between two updates
    updates: int = 50
    update_epochs: int = 4
    num_minibatches: int = 4
    gamma: float = 0.99
    gae_lambda: float = 0.95
    clip_eps: float = 0.2
    ent_coef: float = 0.01
    vf_coef: float = 0.5
    max_grad_norm: float = 0.5
    learning_rate: float = 3e-4
    hidden: int = 64


class ActorCritic(nn.Module):
    """Policy head (logits, or a Gaussian's mean and log std) and value, two tanh layers each."""

    action_dim: int
    discrete: bool
    hidden: int = 64

    @nn.compact
    def __call__(self, obs: jax.Array) -> tuple[jax.Array, jax.Array, jax.Array]:
        def trunk(x):
            for _ in range(2):
                x = nn.tanh(nn.Dense(self.hidden, kernel_init=nn.initializers.orthogonal(np.sqrt(2)))(x))
            return x
        head = nn.Dense(self.action_dim, kernel_init=nn.initializers.orthogonal(0.01))(trunk(obs))
        log_std = self.param("log_std", nn.initializers.zeros, (self.action_dim,))
        value = nn.Dense(1, kernel_init=nn.initializers.orthogonal(1.0))(trunk(obs))[..., 0]
        return head, log_std, value


class Batch(NamedTuple):
    obs: jax.Array
    action: jax.Array
    log_prob: jax.Array
    value: jax.Array
    reward: jax.Array
    done: jax.Array


def _log_prob_entropy(net: ActorCritic, head, log_std, action):
    if net.discrete:
        logp = jax.nn.log_softmax(head)
        chosen = jnp.take_along_axis(logp, action[..., None].astype(jnp.int32), -1)[..., 0]
        return chosen, -(jnp.exp(logp) * logp).sum(-1)
    z = (action - head) / jnp.exp(log_std)
    logp = (-0.5 * z ** 2 - log_std - 0.5 * jnp.log(2 * jnp.pi)).sum(-1)
    return logp, jnp.broadcast_to((log_std + 0.5 * jnp.log(2 * jnp.pi * jnp.e)).sum(), logp.shape)


def _sample(net: ActorCritic, head, log_std, key):
    if net.discrete:
        return jax.random.categorical(key, head)
    return head + jnp.exp(log_std) * jax.random.normal(key, head.shape)


def network_for(env: Any, params: Any, hidden: int = 64) -> ActorCritic:
    """The actor-critic sized for `env`'s action space."""
    space = env.action_space(params)
    discrete = isinstance(space, spaces.Discrete)
    dim = space.n if discrete else int(np.prod(space.shape))
    return ActorCritic(action_dim=dim, discrete=discrete, hidden=hidden)


def to_env_action(env: Any, params: Any, action: jax.Array) -> jax.Array:
    """A sampled action as the env takes it: clipped into a Box."""
    space = env.action_space(params)
    if isinstance(space, spaces.Box):
        return jnp.clip(action, space.low, space.high)
    return action


def greedy(env: Any, params: Any, net: ActorCritic, weights: Any):
    """obs -> the trained policy's most likely action, as the env takes it."""
    def act(obs: jax.Array) -> jax.Array:
        head, _, _ = net.apply(weights, obs)
        return to_env_action(env, params, jnp.argmax(head, -1) if net.discrete else head)
    return act


class Carry(NamedTuple):
    weights: Any
    opt_state: Any
    obs: jax.Array
    states: Any
    returns: jax.Array   # each env's return so far in its episode
    key: jax.Array


def _rollout(env, env_params, net, c: PPOConfig, carry: Carry):
    """`num_steps` steps of every env under the current policy; the batch, the carry
    after it, and the returns of the episodes that ended in it (sum and count)."""
    def one(inner, key):
        obs, states, returns = inner
        k_act, k_env = jax.random.split(key)
        head, log_std, value = net.apply(carry.weights, obs)
        action = _sample(net, head, log_std, k_act)
        log_prob, _ = _log_prob_entropy(net, head, log_std, action)
        env_keys = jax.random.split(k_env, c.num_envs)
        obs2, states2, reward, terminated, truncated, _ = jax.vmap(
            env.step, in_axes=(0, 0, 0, None))(env_keys, states, to_env_action(env, env_params, action),
                                               env_params)
        done = (terminated | truncated).astype(jnp.float32)
        ended = returns + reward
        out = (Batch(obs, action, log_prob, value, reward, done), ended * done, done)
        return (obs2, states2, ended * (1 - done)), out

    key, k_steps = jax.random.split(carry.key)
    (obs, states, returns), (batch, finished, count) = jax.lax.scan(
        one, (carry.obs, carry.states, carry.returns), jax.random.split(k_steps, c.num_steps))
    after = carry._replace(obs=obs, states=states, returns=returns, key=key)
    return batch, after, finished.sum(), count.sum()


def _advantages(batch: Batch, last_value: jax.Array, c: PPOConfig):
    """Generalised advantage estimates and value targets, backwards through the batch."""
    def back(inner, step):
        gae, next_value = inner
        reward, done, value = step
        delta = reward + c.gamma * next_value * (1 - done) - value
        gae = delta + c.gamma * c.gae_lambda * (1 - done) * gae
        return (gae, value), gae

    _, adv = jax.lax.scan(back, (jnp.zeros_like(last_value), last_value),
                          (batch.reward, batch.done, batch.value), reverse=True)
    return adv, adv + batch.value


def _loss(net, c: PPOConfig, weights, batch: Batch, adv, targets):
    head, log_std, value = net.apply(weights, batch.obs)
    log_prob, entropy = _log_prob_entropy(net, head, log_std, batch.action)
    ratio = jnp.exp(log_prob - batch.log_prob)
    adv = (adv - adv.mean()) / (adv.std() + 1e-8)
    clipped = jnp.clip(ratio, 1 - c.clip_eps, 1 + c.clip_eps)
    actor = -jnp.minimum(ratio * adv, clipped * adv).mean()
    critic = 0.5 * ((value - targets) ** 2).mean()
    return actor + c.vf_coef * critic - c.ent_coef * entropy.mean()


def _update(net, tx, c: PPOConfig, weights, opt_state, data, key):
    """`update_epochs` passes over the batch in `num_minibatches` shuffled minibatches."""
    size = c.num_envs * c.num_steps
    flat = jax.tree.map(lambda x: x.reshape((size,) + x.shape[2:]), data)

    def epoch(inner, k):
        def minibatch(state, rows):
            w, o = state
            part = jax.tree.map(lambda x: x[rows], flat)
            grads = jax.grad(lambda p: _loss(net, c, p, *part))(w)
            updates, o = tx.update(grads, o, w)
            return (optax.apply_updates(w, updates), o), None

        order = jax.random.permutation(k, size).reshape(c.num_minibatches, -1)
        return jax.lax.scan(minibatch, inner, order)[0], None

    (weights, opt_state), _ = jax.lax.scan(epoch, (weights, opt_state),
                                           jax.random.split(key, c.update_epochs))
    return weights, opt_state


def train(env: Any, env_params: Any, config: PPOConfig, key: jax.Array
          ) -> tuple[Any, dict[str, jax.Array]]:
    """PPO on `env` (a gymnax `Environment`) for `config.updates` updates, jittable as
    one program: the trained weights (of `network_for(env, env_params, config.hidden)`),
    and per update the mean return of the episodes that ended in its rollout (NaN where
    none did) and their count."""
    c = config
    if (c.num_envs * c.num_steps) % c.num_minibatches:
        raise ValueError("num_envs * num_steps must divide into num_minibatches")
    net = network_for(env, env_params, c.hidden)
    k_init, k_reset, k_loop = jax.random.split(key, 3)
    obs, states = jax.vmap(env.reset, in_axes=(0, None))(
        jax.random.split(k_reset, c.num_envs), env_params)
    weights = net.init(k_init, obs[0])
    tx = optax.chain(optax.clip_by_global_norm(c.max_grad_norm),
                     optax.adam(c.learning_rate, eps=1e-5))
    carry = Carry(weights, tx.init(weights), obs, states, jnp.zeros(c.num_envs), k_loop)

    def update(carry: Carry, _):
        batch, carry, total, count = _rollout(env, env_params, net, c, carry)
        adv, targets = _advantages(batch, net.apply(carry.weights, carry.obs)[2], c)
        key, k_upd = jax.random.split(carry.key)
        weights, opt_state = _update(net, tx, c, carry.weights, carry.opt_state,
                                     (batch, adv, targets), k_upd)
        mean = jnp.where(count > 0, total / jnp.maximum(count, 1.0), jnp.nan)
        return carry._replace(weights=weights, opt_state=opt_state, key=key), (mean, count)

    carry, (returns, episodes) = jax.lax.scan(update, carry, None, length=c.updates)
    return carry.weights, {"episode_return": returns, "episodes": episodes}
