"""`mjxbal.compat`: the brax and gymnax adapters, checked through the field's own code
on the scored slider (a pushed block that must brake; the answer is known): under
brax's training wrappers every reset is a fresh episode with its own push and the
failure flag stays a flag; actions in [-1, 1] map onto the env's spec; gymnax tells
terminated from truncated; and PPO learns the slider better than a random policy,
PureJaxRL-shaped (`compat.ppo`) and brax's own `ppo.train`."""
import jax
import jax.numpy as jnp
import numpy as np
import pytest

pytest.importorskip("brax")
pytest.importorskip("gymnax")

from brax.envs.wrappers import training as brax_training  # noqa: E402
from toyrobot.env import ScoredSliderEnv, SliderConfig, SliderTask  # noqa: E402

from mjxbal.compat import episodes, ppo  # noqa: E402
from mjxbal.compat.brax import BraxEnv, policy_actions  # noqa: E402
from mjxbal.compat.gymnax import GymnaxEnv  # noqa: E402
from mjxbal.envs.contract import Box, Discrete  # noqa: E402
from mjxbal.envs.push import PushTask  # noqa: E402
from mjxbal.loops.rollout import constant, rollout  # noqa: E402


def draw_push(key):
    """Either way along the rail, 2-8 N·s: the free block fails above 4.5, the braked never."""
    k_side, k_size = jax.random.split(key)
    side = jnp.where(jax.random.bernoulli(k_side), 0.0, jnp.pi)
    return SliderTask.make(PushTask.make(side, jax.random.uniform(k_size, minval=2.0, maxval=8.0)))


@pytest.fixture(scope="module")
def slider():
    return ScoredSliderEnv(SliderConfig(max_steps=30))


def _wrapped_run(env, episode_length, steps, lanes=6):
    """brax's own `training.wrap` around the adapter, `steps` random actions; the
    impulse each lane runs, its done flags and its episode sums, step by step."""
    wrapped = brax_training.wrap(BraxEnv(env, draw_push), episode_length=episode_length)
    state = jax.jit(wrapped.reset)(jax.random.split(jax.random.PRNGKey(0), lanes))

    def one(s, key):
        s = wrapped.step(s, jax.random.uniform(key, (lanes, 2), minval=-1, maxval=1))
        return s, (s.pipeline_state.task.push.impulse, s.done, s.pipeline_state.state.step,
                   s.info["episode_metrics"]["failed"])

    _, out = jax.jit(lambda s: jax.lax.scan(one, s, jax.random.split(jax.random.PRNGKey(1), steps)))(state)
    return [np.asarray(x) for x in out]


@pytest.mark.parametrize("episode_length", [30, 18])   # the env's own end; brax's, shorter
def test_brax_wrappers_reset_to_fresh_episodes_and_keep_flags(slider, episode_length):
    """(Cut at 18 steps, 0.36 s, an episode ends before most falls: only the full one
    must show some.)"""
    impulse, done, step, failed_sum = _wrapped_run(slider, episode_length, 80)
    assert done.sum() >= 6 * 2
    for lane in range(impulse.shape[1]):
        ends = np.flatnonzero(done[:-1, lane])
        assert len(ends) >= 2
        # after every end a new push: never the lane's first one replayed
        assert len({round(float(impulse[e + 1, lane]), 5) for e in ends}) == len(ends)
        assert (step[ends, lane] == 0).all()   # the state handed on is an episode's start
    flags = set(np.unique(failed_sum))   # a flag, not a count of the steps it held
    assert flags <= {0.0, 1.0} and (1.0 in flags or episode_length < slider.max_steps)


def test_actions_in_minus_one_one_map_onto_the_spec():
    class Fake:
        action_spec = Box((2,), (0.0, -np.inf), (10.0, np.inf))

    np.testing.assert_allclose(episodes.env_action(Fake(), jnp.array([0.5, 3.0])), [7.5, 3.0])
    np.testing.assert_allclose(episodes.env_action(Fake(), jnp.array([-2.0, -3.0])), [0.0, -3.0])
    Fake.action_spec = Discrete(3)
    assert int(episodes.env_action(Fake(), jnp.array([0.1, 0.9, -0.3]))) == 1
    assert episodes.action_size(Fake()) == 3


def test_gymnax_tells_a_fall_from_the_time_limit(slider):
    env = GymnaxEnv(slider)
    params = env.default_params
    assert env.action_space(params).n == 2 and env.observation_space(params).shape == (2,)

    def run(task, action):
        p = params.replace(task=task)
        obs, state = env.reset(jax.random.PRNGKey(0), p)
        ends = []
        for i in range(slider.max_steps):
            obs, state, reward, terminated, truncated, info = env.step(
                jax.random.PRNGKey(i), state, action, p)
            ends.append((bool(terminated), bool(truncated), float(info["failed"])))
        return ends

    falls = run(SliderTask.make(PushTask.make(0.0, 8.0)), jnp.int32(0))
    fell_at = [i for i, (t, _, _) in enumerate(falls) if t]
    assert fell_at and falls[fell_at[0]][2] == 1.0 and not falls[fell_at[0]][1]
    held = run(SliderTask.make(PushTask.make(0.0, 3.0)), jnp.int32(1))
    assert [t for t, _, _ in held] == [False] * slider.max_steps
    assert held[-1][1] and not any(tr for _, tr, _ in held[:-1])


def _survival(env, policy, n=128):
    tasks = jax.vmap(draw_push)(jax.random.split(jax.random.PRNGKey(5), n))
    keys = jax.random.split(jax.random.PRNGKey(9), n)
    return float(np.mean(jax.jit(jax.vmap(lambda k, t: rollout(env, policy, k, t)))(keys, tasks).survived))


def _random_survival(env):
    return _survival(env, rollout_random(env))


def rollout_random(env):
    from mjxbal.loops.rollout import Policy

    return Policy(act=lambda memory, obs, key: (env.action_spec.sample(key), memory))


@pytest.mark.slow  # the wrappers' contract is checked by the default tests above
def test_purejaxrl_ppo_learns_the_slider_better_than_random():
    env = ScoredSliderEnv()
    gym = GymnaxEnv(env, draw_push)
    params = gym.default_params
    config = ppo.PPOConfig(updates=100)
    weights, metrics = jax.jit(lambda k: ppo.train(gym, params, config, k))(jax.random.PRNGKey(0))
    act = ppo.greedy(gym, params, ppo.network_for(gym, params, config.hidden), weights)
    from mjxbal.loops.rollout import memoryless

    learned, random = _survival(env, memoryless(act)), _random_survival(env)
    assert learned >= random + 0.1, (learned, random)
    assert _survival(env, constant(jnp.int32(1))) == 1.0   # braking saves every push here


@pytest.mark.slow
def test_brax_ppo_learns_the_slider_better_than_random():
    from brax.training.agents.ppo import train as brax_ppo

    env = ScoredSliderEnv()
    adapter = BraxEnv(env, draw_push)
    make_policy, params, _ = brax_ppo.train(
        adapter, num_timesteps=50_000, episode_length=adapter.episode_length, num_envs=16,
        batch_size=16, num_minibatches=4, unroll_length=16, num_updates_per_batch=4,
        learning_rate=3e-4, entropy_cost=1e-2, discounting=0.97, num_evals=2,
        num_eval_envs=16, seed=0)
    learned = _survival(env, policy_actions(env, make_policy, params))
    random = _random_survival(env)
    assert learned >= random + 0.1, (learned, random)
