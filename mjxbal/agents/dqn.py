"""Deep Q-learning (DQN) as pure JAX functions over a `DQNState` pytree.

It follows the paper's Algorithm 2, which is the common Keras DQN recipe: an online
and a target MLP, a replay memory sampled uniformly, a Huber loss on a Bellman target
blended with the current estimate (the recipe's "learning rate" 0.7), discount 0.618,
batches of 128, a gradient step every 4 steps or at an episode's end once the memory
holds 1000 transitions, a target copy at an episode's end once 100 steps have passed
since the last copy, and epsilon-greedy exploration decaying per episode. That recipe
is the default; the field's usual alternatives are settings of `DQNConfig`: exploration
as an optax schedule of env steps, a target copied every N env steps or Polyak-averaged,
and a learning-rate schedule.

Nothing here branches in Python on a traced value, so a whole training run can be one
`lax.scan`, jitted and vmapped over seeds and over the per-run hyperparameters of
`Hyper` (eps0, discount, Bellman blend, double DQN, replay warm-up), which live in the
state as arrays, not in the static `DQNConfig`: a study of many settings compiles once.
It knows no robot: any observation vector and any number of discrete actions will do.
"""
from __future__ import annotations

import dataclasses
from typing import Any, Callable

import flax.linen as nn
import jax
import jax.numpy as jnp
import numpy as np
import optax
from flax import struct

from mjxbal.agents import replay

Params = Any
Schedule = Callable[[jax.Array], jax.Array]  # e.g. an optax schedule
TARGET_UPDATES = ("episode", "steps", "polyak")


@dataclasses.dataclass(frozen=True)
class DQNConfig:
    """Static hyperparameters (hashable, so usable as a jit static argument).

    Defaults are Algorithm 2's / the Keras recipe's. `gamma`, `bellman_blend`,
    `min_replay` and `double_dqn` are only the defaults of a run's `Hyper` (see
    `hyper`), which is what training reads. With `bellman_blend` 1 the target is the
    standard DQN one; `double_dqn` evaluates the online net's argmax with the target net.
    With `terminal_on_timeout` False a time-cap end bootstraps and only a failure is
    terminal (the loop decides which flag it passes as `terminal`).

    Past the paper's recipe: `learning_rate` may be an optax schedule of gradient steps;
    `epsilon_schedule`, an optax schedule of env steps, replaces the per-episode decay
    (and `Hyper.eps0`); `target_update` is "episode" (the recipe: copy at an episode's
    end once `target_copy_min_steps` steps have passed), "steps" (copy every
    `target_period` env steps) or "polyak" (target <- tau online + (1 - tau) target
    after every env step, `polyak_tau`).
    """

    hidden: tuple[int, ...] = (24, 12)
    learning_rate: float | Schedule = 1e-3
    batch_size: int = 128
    gamma: float = 0.618
    bellman_blend: float = 0.7
    huber_delta: float = 1.0
    buffer_size: int = 50_000
    min_replay: int = 1000
    train_every: int = 4
    target_copy_min_steps: int = 100
    eps_min: float = 0.01
    eps_decay: float = 0.01
    double_dqn: bool = False
    terminal_on_timeout: bool = True
    epsilon_schedule: Schedule | None = None
    target_update: str = "episode"
    target_period: int = 1000
    polyak_tau: float = 0.005

    def __post_init__(self) -> None:
        if self.target_update not in TARGET_UPDATES:
            raise ValueError(f"target_update must be one of {TARGET_UPDATES}, "
                             f"got {self.target_update!r}")
        if not 0.0 < self.polyak_tau <= 1.0 or self.target_period < 1:
            raise ValueError("need 0 < polyak_tau <= 1 and target_period >= 1")


class QNetwork(nn.Module):
    """ReLU MLP with a linear output, one Q-value per action. He-uniform kernels, as
    in the Keras recipe; the output layer is named `out` so that the number of actions
    can be read back from the params."""

    hidden: tuple[int, ...]
    num_actions: int

    @nn.compact
    def __call__(self, x: jax.Array) -> jax.Array:
        init = nn.initializers.he_uniform()
        for i, width in enumerate(self.hidden):
            x = nn.relu(nn.Dense(width, kernel_init=init, name=f"hidden_{i}")(x))
        return nn.Dense(self.num_actions, kernel_init=init, name="out")(x)


@struct.dataclass
class Hyper:
    """Per-run hyperparameters as arrays, so that `vmap` gives each run its own."""

    eps0: jax.Array           # exploration rate of episode 0
    gamma: jax.Array          # discount
    bellman_blend: jax.Array  # 1 = standard DQN target
    double_dqn: jax.Array     # 1.0 = double-DQN target
    min_replay: jax.Array     # transitions stored before the first gradient step (int32)
    train_every: jax.Array    # env steps between gradient steps (int32)
    copy_every: jax.Array     # > 0: copy the target every this many env steps (int32);
    #                           0: the recipe's copy at an episode's end (`target_update`)


def hyper(config: DQNConfig, eps0: Any = 1.0, **overrides: Any) -> Hyper:
    """A `Hyper` with `config`'s defaults, `eps0`, and any field overridden."""
    f = lambda x: jnp.asarray(x, jnp.float32)
    values = {"eps0": f(eps0), "gamma": f(config.gamma),
              "bellman_blend": f(config.bellman_blend),
              "double_dqn": f(1.0 if config.double_dqn else 0.0),
              "min_replay": jnp.asarray(config.min_replay, jnp.int32),
              "train_every": jnp.asarray(config.train_every, jnp.int32),
              "copy_every": jnp.zeros((), jnp.int32)}
    for name, value in overrides.items():
        if name not in values:
            raise ValueError(f"unknown DQN hyperparameter {name!r}")
        values[name] = jnp.asarray(value, values[name].dtype)
    return Hyper(**values)


@struct.dataclass
class DQNState:
    """Everything a DQN learner carries: both nets, Adam's state, the replay memory,
    the step counters and the run's hyperparameters."""

    params: Params
    target_params: Params
    opt_state: optax.OptState
    buffer: replay.Replay
    steps_since_copy: jax.Array  # env steps since the last target copy (int32)
    episode: jax.Array  # episodes ended so far (int32)
    updates: jax.Array  # gradient steps taken so far (int32)
    hyper: Hyper

    @property
    def inserted(self) -> jax.Array:
        """Transitions ever stored (int32): the env steps learned from so far."""
        return self.buffer.inserted


def _num_actions(params: Params) -> int:
    return params["params"]["out"]["bias"].shape[-1]


def _network(config: DQNConfig, num_actions: int) -> QNetwork:
    return QNetwork(hidden=tuple(config.hidden), num_actions=num_actions)


def _optimizer(config: DQNConfig) -> optax.GradientTransformation:
    return optax.adam(config.learning_rate)


def _transition(obs: Any, action: Any, reward: Any, next_obs: Any,
                terminal: Any) -> dict[str, jax.Array]:
    """One replay row, all float32."""
    f = lambda x: jnp.asarray(x, jnp.float32)
    return {"obs": f(obs), "action": f(action), "reward": f(reward), "next_obs": f(next_obs),
            "terminal": f(terminal)}


def _empty_buffer(config: DQNConfig, obs_size: int, key: jax.Array) -> replay.Replay:
    """The replay memory (`agents.replay`, a ring of `buffer_size` rows)."""
    z = np.zeros(obs_size, np.float32)
    return replay.init(config.buffer_size, _transition(z, 0.0, 0.0, z, 0.0), key)


def init(config: DQNConfig, obs_size: int, num_actions: int, key: jax.Array,
         eps0: Any) -> DQNState:
    """A fresh learner: random online net, target = online, empty replay memory.
    `eps0` is a `Hyper`, or a number: the exploration rate of episode 0, with every
    other hyperparameter from `config`."""
    k_net, k_buffer = jax.random.split(key)
    params = _network(config, num_actions).init(k_net, jnp.zeros(obs_size, jnp.float32))
    zero = jnp.zeros((), jnp.int32)
    return DQNState(params=params, target_params=params,
                    opt_state=_optimizer(config).init(params),
                    buffer=_empty_buffer(config, obs_size, k_buffer),
                    steps_since_copy=zero, episode=zero, updates=zero,
                    hyper=eps0 if isinstance(eps0, Hyper) else hyper(config, eps0))


def epsilon(state: DQNState, config: DQNConfig) -> jax.Array:
    """The exploration rate now: `config.epsilon_schedule` of the env steps taken so
    far, or else Algorithm 2's per-episode eps_min + (eps0 - eps_min) exp(-decay
    episode) (episode 0 explores at eps0)."""
    if config.epsilon_schedule is not None:
        return jnp.asarray(config.epsilon_schedule(state.inserted), jnp.float32)
    decay = jnp.exp(-config.eps_decay * state.episode.astype(jnp.float32))
    return config.eps_min + (state.hyper.eps0 - config.eps_min) * decay


def q_values(config: DQNConfig, params: Params, obs: jax.Array) -> jax.Array:
    """Q(obs, .) for one observation (obs_dim,) or a batch (..., obs_dim)."""
    return _network(config, _num_actions(params)).apply(params, obs)


def greedy(config: DQNConfig, params: Params, obs: jax.Array) -> jax.Array:
    """argmax_a Q(obs, a) (int32); ties go to the lowest action index."""
    return jnp.argmax(q_values(config, params, obs), axis=-1).astype(jnp.int32)


def act(config: DQNConfig, state: DQNState, obs: jax.Array, key: jax.Array) -> jax.Array:
    """Epsilon-greedy action on the online net for one observation."""
    k_explore, k_action = jax.random.split(key)
    explore = jax.random.uniform(k_explore) < epsilon(state, config)
    random_action = jax.random.randint(k_action, (), 0, _num_actions(state.params))
    return jnp.where(explore, random_action, greedy(config, state.params, obs)).astype(
        jnp.int32)


def loss_fn(config: DQNConfig, params: Params, target_params: Params,
            batch: dict[str, jax.Array], hp: Hyper | None = None) -> jax.Array:
    """Mean Huber loss between Q(s, a) and the blended, gradient-free target
    (1 - blend) Q(s, a) + blend (r + gamma (1 - terminal) Q_target(s', a*)), where a*
    is the target net's argmax, or the online net's with `double_dqn` (from `hp`, a
    run's `Hyper`; `config`'s defaults without one)."""
    hp = hyper(config) if hp is None else hp
    action = batch["action"].astype(jnp.int32)[:, None]
    q_taken = jnp.take_along_axis(q_values(config, params, batch["obs"]), action, 1)[:, 0]
    q_next = q_values(config, target_params, batch["next_obs"])
    best = greedy(config, params, batch["next_obs"])[:, None]
    next_value = jnp.where(hp.double_dqn > 0, jnp.take_along_axis(q_next, best, 1)[:, 0],
                           q_next.max(-1))
    bellman = batch["reward"] + hp.gamma * (1.0 - batch["terminal"]) * next_value
    target = (1.0 - hp.bellman_blend) * q_taken + hp.bellman_blend * bellman
    target = jax.lax.stop_gradient(target)
    return optax.losses.huber_loss(q_taken, target, delta=config.huber_delta).mean()


def _train_step(config: DQNConfig, state: DQNState
                ) -> tuple[tuple[Params, optax.OptState, jax.Array], jax.Array]:
    """One Adam step on a uniformly sampled batch. Returns only what changes (params,
    Adam's state, the memory's key), so that the `lax.cond` around it (a select under
    vmap) does not carry the replay data."""
    memory, batch = replay.sample(state.buffer, config.batch_size)
    loss, grads = jax.value_and_grad(
        lambda p: loss_fn(config, p, state.target_params, batch, state.hyper))(state.params)
    updates, opt_state = _optimizer(config).update(grads, state.opt_state, state.params)
    return (optax.apply_updates(state.params, updates), opt_state, memory.key), loss


def _update_target(config: DQNConfig, state: DQNState, steps: jax.Array,
                   done: jax.Array) -> DQNState:
    """The target net after an env step (see `DQNConfig.target_update`), and the steps
    since its last copy."""
    if config.target_update == "polyak":
        tau = config.polyak_tau
        target = jax.tree.map(lambda o, t: tau * o + (1.0 - tau) * t, state.params,
                              state.target_params)
        return state.replace(target_params=target, steps_since_copy=steps)
    if config.target_update == "steps":
        copy = steps >= config.target_period
    else:
        every = state.hyper.copy_every
        copy = jnp.where(every > 0, steps >= every,
                         done & (steps >= config.target_copy_min_steps))
    target = jax.tree.map(lambda o, t: jnp.where(copy, o, t), state.params,
                          state.target_params)
    return state.replace(target_params=target,
                         steps_since_copy=jnp.where(copy, 0, steps).astype(jnp.int32))


def update(config: DQNConfig, state: DQNState, obs: jax.Array, action: jax.Array,
           reward: jax.Array, next_obs: jax.Array, terminal: jax.Array,
           done: jax.Array) -> tuple[DQNState, jax.Array]:
    """Store one transition and do what Algorithm 2 does after an env step.

    The online net takes a gradient step when `steps_since_copy % train_every == 0` (the
    transitions stored, with `copy_every`) or the episode is `done`, once the memory
    holds `min_replay` transitions. Then the
    target net is updated (`_update_target`; by default a copy when `done` once
    `target_copy_min_steps` steps have passed), and when `done` the episode counter
    advances. `terminal` (no bootstrap) and `done` (episode end) are separate so that a
    time-cap end may bootstrap. Returns the new state and the loss (NaN without a step).
    """
    memory = replay.add(state.buffer, _transition(obs, action, reward, next_obs, terminal))
    steps = state.steps_since_copy + 1
    done = jnp.asarray(done) > 0
    ready = replay.size(memory) >= state.hyper.min_replay
    # the recipe counts gradient steps on the steps since the last target copy; a copy
    # every few steps would reset that count too often, so it counts stored transitions
    phase = jnp.where(state.hyper.copy_every > 0, state.inserted + 1, steps)
    train_now = ready & ((phase % state.hyper.train_every == 0) | done)
    state = state.replace(buffer=memory, steps_since_copy=steps)
    skip = lambda: ((state.params, state.opt_state, memory.key),
                    jnp.full((), jnp.nan, jnp.float32))
    (params, opt_state, memory_key), loss = jax.lax.cond(
        train_now, lambda: _train_step(config, state), skip)
    state = state.replace(params=params, opt_state=opt_state,
                          buffer=memory.replace(key=memory_key),
                          updates=state.updates + train_now.astype(jnp.int32))

    state = _update_target(config, state, steps, done)
    return state.replace(episode=state.episode + done.astype(jnp.int32)), loss


def replay_size(state: DQNState) -> jax.Array:
    """Transitions held in the replay memory (at most `buffer_size`)."""
    return replay.size(state.buffer)
