"""DQN: a known-answer learning test on a toy pendulum (pure JAX, the env interface),
and checks of the epsilon schedule, the Bellman target, target copies, the replay
warm-up, the episode cap and vmap consistency. Module fixtures compile each program
once."""
import functools

import jax
import jax.numpy as jnp
import numpy as np
import pytest
from toy_pendulum import ENV, TASK

from mjxbal.agents import dqn
from mjxbal.agents.dqn import DQNConfig
from mjxbal.loops.dqn import greedy_rollout, train_dqn

# Learns in ~1500 steps on every seed tried; gamma 0.95 does not (see test_learns).
FAST = DQNConfig(min_replay=100, gamma=0.618, bellman_blend=1.0, buffer_size=5000)
LEARN_STEPS = 3000
NUM_STARTS = 16


def _row(tree, i):
    return jax.tree.map(lambda x: x[i], tree)


@pytest.fixture(scope="module")
def greedy_lengths():
    """Mean greedy episode length over NUM_STARTS starts for each of a batch of nets."""
    rollout = functools.partial(greedy_rollout, ENV, FAST, task=TASK,
                                num_steps=ENV.max_steps, keep_steps=False)
    per_start = jax.vmap(rollout, in_axes=(None, 0))
    fn = jax.jit(jax.vmap(per_start, in_axes=(0, None)))
    starts = jax.random.split(jax.random.key(99), NUM_STARTS)
    return lambda params: np.asarray(fn(params, starts).end_step).mean(axis=1)


@pytest.fixture(scope="module")
def learned():
    """Four seeds trained at once, for LEARN_STEPS steps (the episode cap not reached)."""
    train = lambda key, eps0: train_dqn(ENV, FAST, key, TASK, LEARN_STEPS,  # noqa: E731
                                        max_episodes=1000, eps0=eps0)
    return jax.jit(jax.vmap(train))(jax.random.split(jax.random.key(0), 4), jnp.ones(4))


@pytest.mark.timeout(120)
def test_learns_to_balance(learned, greedy_lengths):
    # Measured: greedy 200/200 on all 4 seeds here (and on 8 more seeds at 2500 steps);
    # a constant torque falls in 6 steps, a random policy in ~12. With gamma 0.95 one
    # seed in four learns to fall at once: reward -|theta| makes an early fall (worth
    # 0 after it) look better than a long, imperfect balance.
    assert (np.asarray(learned.episodes_done) < 1000).all()
    assert (np.asarray(learned.env_steps) == LEARN_STEPS).all()
    assert np.isfinite(np.asarray(learned.last_loss)).all()
    lengths = greedy_lengths(learned.online_params)
    assert (lengths >= 150).sum() >= 3, lengths

    # The same evaluation of a net that always picks action 0 or 1 (zero weights, a
    # biased output) falls quickly.
    def constant(action):
        params = jax.tree.map(jnp.zeros_like, _row(learned.online_params, 0))
        bias = jnp.zeros(2).at[action].set(1.0)
        params["params"]["out"]["bias"] = bias
        return params

    const = jax.tree.map(lambda *x: jnp.stack(x), *[constant(a) for a in (0, 1, 0, 1)])
    assert (greedy_lengths(const) <= 30).all()


@pytest.fixture(scope="module")
def capped():
    """Two runs with one key and two eps0, stopped by a 30-episode cap, plus the second
    run alone; snapshot 10**6 is never reached."""
    train = lambda key, eps0: train_dqn(ENV, FAST, key, TASK, 1500, 30, eps0,  # noqa: E731
                                        snapshot_steps=(50, 200, 10**6))
    key = jax.random.key(3)
    eps0 = jnp.array([1.0, 0.2])
    batch = jax.jit(jax.vmap(train))(jnp.stack([key, key]), eps0)
    alone = jax.jit(train)(key, eps0[1])
    return batch, alone


@pytest.mark.timeout(120)
def test_episode_cap_and_snapshots(capped):
    batch, _ = capped
    np.testing.assert_array_equal(batch.episodes_done, [30, 30])
    steps = np.asarray(batch.env_steps)
    # Each run froze exactly when its 30th episode ended, at its own step count.
    np.testing.assert_array_equal(np.asarray(batch.episode_lengths).sum(1), steps)
    assert (steps < 1500).all() and (steps > 250).all(), steps
    assert (np.asarray(batch.episode_lengths) > 0).all()
    assert set(np.unique(batch.episode_failed)) <= {0.0, 1.0}
    assert (np.asarray(batch.updates) > 0).all()

    np.testing.assert_array_equal(batch.snapshot_reached, [[True, True, False]] * 2)
    snap = lambda k: jax.tree.map(lambda x: x[:, k], batch.snapshots)  # noqa: E731
    leaves = lambda t: np.concatenate([np.ravel(x) for x in jax.tree.leaves(t)])  # noqa: E731
    # Unreached: the final params. Step 50 precedes min_replay; training follows.
    np.testing.assert_array_equal(leaves(snap(2)), leaves(batch.online_params))
    assert not np.allclose(leaves(snap(0)), leaves(snap(1)))
    assert not np.allclose(leaves(snap(1)), leaves(batch.online_params))


@pytest.mark.timeout(120)
def test_vmapped_row_equals_run_alone(capped):
    batch, alone = capped
    row = _row(batch, 1)
    np.testing.assert_array_equal(row.episode_lengths, alone.episode_lengths)
    assert int(row.env_steps) == int(alone.env_steps)
    for a, b in zip(jax.tree.leaves(row.online_params), jax.tree.leaves(alone.online_params),
                    strict=True):
        np.testing.assert_allclose(a, b, rtol=1e-5, atol=1e-6)
    # ...and eps0 matters: the other row, same key, differs.
    assert not np.array_equal(batch.episode_lengths[0], batch.episode_lengths[1])


@pytest.mark.timeout(30)
def test_variants_trace():
    """Double DQN and bootstrapping at the time cap trace (shapes only, no compile)."""
    config = DQNConfig(double_dqn=True, terminal_on_timeout=False, min_replay=10)
    train = lambda key, eps0: train_dqn(ENV, config, key, TASK, 20, 5, eps0,  # noqa: E731
                                        snapshot_steps=())
    run = jax.eval_shape(jax.vmap(train), jax.random.split(jax.random.key(0), 3),
                         jnp.ones(3))
    assert run.episode_lengths.shape == (3, 5) and run.snapshot_reached.shape == (3, 0)


@pytest.mark.timeout(30)
def test_epsilon_schedule_and_act():
    config = DQNConfig()
    episodes = jnp.array([0, 1, 50, 300, 10**5])
    obs = jnp.array([0.1, -0.2])

    @jax.jit
    def run(key):
        state = dqn.init(config, 2, 2, key, 0.8)
        eps = jax.vmap(lambda e: dqn.epsilon(state.replace(episode=e), config))(episodes)
        act = jax.vmap(lambda k, s: dqn.act(config, s, obs, k), in_axes=(0, None))
        keys = jax.random.split(key, 400)
        explore = act(keys, state.replace(hyper=state.hyper.replace(eps0=jnp.float32(1.0))))  # eps 1: uniform
        late = state.replace(hyper=state.hyper.replace(eps0=jnp.float32(0.0)),
                             episode=jnp.int32(10**5))  # eps_min
        return eps, explore, act(keys, late), dqn.greedy(config, state.params, obs)

    eps, explore, exploit, greedy = run(jax.random.key(0))
    expected = 0.01 + (0.8 - 0.01) * np.exp(-0.01 * np.asarray(episodes))
    np.testing.assert_allclose(eps, expected, rtol=1e-5)
    assert float(eps[0]) == pytest.approx(0.8) and float(eps[-1]) == pytest.approx(0.01)
    assert 0.4 < float(explore.mean()) < 0.6
    assert 0.97 < float((exploit == greedy).mean())  # eps_min 0.01: ~0.5% random


@pytest.mark.timeout(30)
def test_bellman_target():
    obs = jax.random.normal(jax.random.key(0), (8, 3))
    batch = dict(obs=obs, action=jnp.arange(8.0) % 2, reward=jnp.linspace(-1, 1, 8),
                 next_obs=obs[::-1], terminal=(jnp.arange(8) % 3 == 0).astype(float))
    plain, double = DQNConfig(), DQNConfig(double_dqn=True)

    @jax.jit
    def losses(k_online, k_target):
        online = dqn.init(plain, 3, 2, k_online, 1.0).params
        target = dqn.init(plain, 3, 2, k_target, 1.0).params
        q = dqn.q_values(plain, online, obs)[jnp.arange(8), batch["action"].astype(int)]
        e = q - batch["reward"]
        return dict(
            blend0=dqn.loss_fn(DQNConfig(bellman_blend=0.0), online, target, batch),
            gamma0=dqn.loss_fn(DQNConfig(bellman_blend=1.0, gamma=0.0), online, target,
                               batch),
            huber=jnp.where(jnp.abs(e) < 1, 0.5 * e**2, jnp.abs(e) - 0.5).mean(),
            plain=dqn.loss_fn(plain, online, target, batch),
            double=dqn.loss_fn(double, online, target, batch),
            plain_same=dqn.loss_fn(plain, online, online, batch),
            double_same=dqn.loss_fn(double, online, online, batch))

    got = {k: float(v) for k, v in losses(jax.random.key(1), jax.random.key(2)).items()}
    # blend 0: the target is Q itself; gamma 0 with blend 1: the target is the reward.
    assert got["blend0"] == 0.0
    assert got["gamma0"] == pytest.approx(got["huber"], rel=1e-5)
    # Double DQN only changes which action is evaluated, so with target = online the
    # two targets agree, and otherwise they differ.
    assert got["plain_same"] == pytest.approx(got["double_same"])
    assert got["plain"] != pytest.approx(got["double"])


SMALL = DQNConfig(batch_size=8, min_replay=8, train_every=1, target_copy_min_steps=5,
                  buffer_size=64)


@pytest.fixture(scope="module")
def small_update():
    """A jitted `init` and a feeder of random transitions to a jitted `update`, for
    SMALL."""
    init = jax.jit(functools.partial(dqn.init, SMALL, 2, 2))
    update = jax.jit(functools.partial(dqn.update, SMALL))
    rng = np.random.default_rng(0)

    def feed(state, done=0.0):
        obs, next_obs = rng.normal(size=(2, 2)).astype(np.float32)
        return update(state, jnp.asarray(obs), jnp.int32(rng.integers(2)),
                      jnp.float32(rng.normal()), jnp.asarray(next_obs), jnp.float32(done),
                      jnp.float32(done))

    return init, feed


def _same(a, b):
    return all(np.array_equal(x, y) for x, y in zip(jax.tree.leaves(a), jax.tree.leaves(b),
                                                    strict=True))


@pytest.mark.timeout(60)
def test_no_training_before_min_replay(small_update):
    init, small_update = small_update
    state0 = init(jax.random.key(0), 1.0)
    state = state0
    for i in range(SMALL.min_replay - 1):  # an episode end on the way changes nothing
        state, loss = small_update(state, done=float(i == 3))
        assert np.isnan(float(loss))
    assert int(dqn.replay_size(state)) == SMALL.min_replay - 1
    assert int(state.updates) == 0 and int(state.episode) == 1
    assert _same(state.params, state0.params) and _same(state.opt_state, state0.opt_state)
    state, loss = small_update(state)
    assert np.isfinite(float(loss)) and int(state.updates) == 1
    assert not _same(state.params, state0.params)


@pytest.mark.timeout(60)
def test_target_copy(small_update):
    init, small_update = small_update
    state = init(jax.random.key(1), 1.0)
    for _ in range(SMALL.min_replay):
        state, _ = small_update(state)
    assert not _same(state.target_params, state.params)
    state, _ = small_update(state, done=1.0)  # 9 steps since the start: copy
    assert int(state.steps_since_copy) == 0 and int(state.episode) == 1
    assert _same(state.target_params, state.params)
    target = state.target_params

    # Between copies the target stays fixed while the online net trains; an episode end
    # before target_copy_min_steps does not copy.
    for done in (0.0, 0.0, 1.0, 0.0):
        before = state.params
        state, _ = small_update(state, done)
        assert _same(state.target_params, target)
        assert not _same(state.params, before)
    assert int(state.steps_since_copy) == 4 and int(state.episode) == 2
    state, _ = small_update(state, done=1.0)  # 5th step since the copy, episode ends
    assert int(state.steps_since_copy) == 0 and int(state.episode) == 3
    assert _same(state.target_params, state.params)
    assert not _same(state.target_params, target)
    copied = state.target_params
    state, _ = small_update(state)
    assert _same(state.target_params, copied) and not _same(state.params, copied)


@pytest.mark.timeout(120)
def test_segments_and_hyper_rows_give_the_same_run(capped):
    """A run split into segments of another length, with its hyperparameters given as a
    `Hyper` row of a vmapped batch (another row with another discount), is the same run."""
    from mjxbal.loops.dqn import train_result, train_segment, train_start

    _, alone = capped
    snaps = (50, 200, 10**6)
    hp = jax.vmap(lambda e, g: dqn.hyper(FAST, e, gamma=g))(jnp.array([0.2, 0.2]),
                                                            jnp.array([FAST.gamma, 0.9]))
    start = jax.vmap(lambda k, h: train_start(ENV, FAST, k, TASK, 30, h, snaps))
    seg = jax.jit(jax.vmap(functools.partial(train_segment, ENV, FAST, task=TASK,
                                             num_steps=500, max_episodes=30,
                                             snapshot_steps=snaps)))
    key = jax.random.key(3)
    carry = start(jnp.stack([key, key]), hp)
    for _ in range(3):
        carry = seg(carry)
    runs = jax.vmap(functools.partial(train_result, snapshot_steps=snaps))(carry)
    row = _row(runs, 0)
    np.testing.assert_array_equal(row.episode_lengths, alone.episode_lengths)
    for a, b in zip(jax.tree.leaves(row.online_params), jax.tree.leaves(alone.online_params),
                    strict=True):
        np.testing.assert_allclose(a, b, rtol=1e-5, atol=1e-6)
    assert not np.array_equal(runs.episode_lengths[0], runs.episode_lengths[1])


@pytest.mark.timeout(120)
def test_progress_hook_reports_the_same_run(capped):
    """With a progress hook the run goes in jitted segments, reported after each, and is
    the run without one (the capped fixture's second row, run alone)."""
    _, alone = capped
    seen = []
    run = train_dqn(ENV, FAST, jax.random.key(3), TASK, 1500, 30, jnp.float32(0.2),
                    snapshot_steps=(50, 200, 10**6), progress_every=500,
                    progress_fn=lambda step, metrics: seen.append((step, metrics)))
    assert [step for step, _ in seen] == [500, 1000, 1500]
    steps = [m["env_steps"] for _, m in seen]
    assert steps == sorted(steps) and seen[-1][1]["episodes"] == 30.0
    assert 0.0 < seen[-1][1]["failure_rate"] <= 1.0
    np.testing.assert_array_equal(run.episode_lengths, alone.episode_lengths)
    for a, b in zip(jax.tree.leaves(run.online_params), jax.tree.leaves(alone.online_params),
                    strict=True):
        np.testing.assert_allclose(a, b, rtol=1e-5, atol=1e-6)
    with pytest.raises(ValueError, match="outside jax.jit"):
        jax.jit(lambda k: train_dqn(ENV, FAST, k, TASK, 10, 2, progress_fn=print))(
            jax.random.key(0))


def _feeder(config, seed=0):
    """A jitted `init` and a feeder of random transitions to a jitted `update`."""
    init = jax.jit(functools.partial(dqn.init, config, 2, 2))
    update = jax.jit(functools.partial(dqn.update, config))
    rng = np.random.default_rng(seed)

    def feed(state, done=0.0):
        obs, next_obs = rng.normal(size=(2, 2)).astype(np.float32)
        return update(state, jnp.asarray(obs), jnp.int32(rng.integers(2)),
                      jnp.float32(rng.normal()), jnp.asarray(next_obs), jnp.float32(done),
                      jnp.float32(done))[0]

    return init, feed


@pytest.mark.timeout(60)
def test_target_copied_every_n_steps_whatever_the_episodes():
    import dataclasses

    config = dataclasses.replace(SMALL, target_update="steps", target_period=3)
    init, feed = _feeder(config)
    state = init(jax.random.key(4), 1.0)
    for _ in range(SMALL.min_replay):  # 8 steps: copies after steps 3 and 6
        state = feed(state)
    assert int(state.steps_since_copy) == 2
    copied = state.target_params
    state = feed(state, done=1.0)  # an episode end does not copy in this mode
    assert int(state.steps_since_copy) == 0 and _same(state.target_params, state.params)
    assert not _same(state.target_params, copied)
    online = state.params
    state = feed(feed(state, done=1.0))
    assert int(state.steps_since_copy) == 2 and _same(state.target_params, online)


@pytest.mark.timeout(60)
def test_polyak_target_is_the_weighted_average():
    import dataclasses

    config = dataclasses.replace(SMALL, target_update="polyak", polyak_tau=0.25)
    init, feed = _feeder(config)
    state = init(jax.random.key(5), 1.0)
    for _ in range(SMALL.min_replay):
        state = feed(state)
    before = state.target_params
    state = feed(state)
    want = jax.tree.map(lambda o, t: 0.25 * o + 0.75 * t, state.params, before)
    for a, b in zip(jax.tree.leaves(state.target_params), jax.tree.leaves(want), strict=True):
        np.testing.assert_allclose(a, b, rtol=1e-6, atol=1e-7)
    with pytest.raises(ValueError, match="target_update"):
        DQNConfig(target_update="sometimes")


@pytest.mark.timeout(60)
def test_epsilon_and_learning_rate_schedules():
    import dataclasses

    import optax

    config = DQNConfig(epsilon_schedule=optax.linear_schedule(1.0, 0.1, 100))
    state = dqn.init(config, 2, 2, jax.random.key(0), 0.3)  # eps0 is not read then
    for steps, want in ((0, 1.0), (50, 0.55), (100, 0.1), (10**4, 0.1)):
        moved = state.replace(buffer=state.buffer.replace(inserted=jnp.int32(steps)),
                              episode=jnp.int32(7))
        got = dqn.epsilon(moved, config)
        assert float(got) == pytest.approx(want, abs=1e-6)
    # A learning-rate schedule is applied per gradient step: a zero rate never moves the
    # net, a constant one moves it as the same float rate does.
    frozen = dataclasses.replace(SMALL, learning_rate=optax.constant_schedule(0.0))
    as_schedule = dataclasses.replace(SMALL, learning_rate=optax.constant_schedule(1e-3))
    finals = []
    for config in (frozen, as_schedule, SMALL):
        init, feed = _feeder(config, seed=1)
        state = start = init(jax.random.key(6), 1.0)
        for _ in range(SMALL.min_replay + 3):
            state = feed(state)
        assert int(state.updates) == 4
        finals.append((start.params, state.params))
    assert _same(*finals[0])
    assert not _same(*finals[1])
    for a, b in zip(jax.tree.leaves(finals[1][1]), jax.tree.leaves(finals[2][1]), strict=True):
        np.testing.assert_allclose(a, b, rtol=1e-6, atol=1e-7)
