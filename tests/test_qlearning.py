"""Tabular Q-learning against known answers: value iteration on a small MDP."""
import jax
import jax.numpy as jnp
import numpy as np
import pytest

from mjxbal.agents import Discretiser, QLearningConfig, qlearning

# A 5-state chain: action 1 moves right, action 0 moves left (walls at the ends).
# Reaching state 4 pays +1 and ends the episode (terminal); every other step pays -0.1.
N_S, N_A, GOAL = 5, 2, 4


def chain_step(s, a):
    s2 = jnp.clip(s + jnp.where(a == 1, 1, -1), 0, N_S - 1)
    r = jnp.where(s2 == GOAL, 1.0, -0.1)
    return s2, r, (s2 == GOAL).astype(jnp.float32)


def value_iteration(gamma, iters=500):
    q = np.zeros((N_S, N_A))
    for _ in range(iters):
        new = np.zeros_like(q)
        for s in range(N_S):
            for a in range(N_A):
                s2, r, term = (np.asarray(x) for x in chain_step(jnp.int32(s), jnp.int32(a)))
                new[s, a] = r + gamma * (1 - term) * q[s2].max()
        q = new
    q[GOAL] = 0.0  # never acted from
    return q


@pytest.mark.parametrize("batch,sequential", [(1, False), (16, False), (16, True)])
def test_q_learning_reaches_value_iteration_q_star(batch, sequential):
    """Off-policy (uniformly random behaviour, epsilon = 1) from uniformly random start
    states: Q-learning must converge to Q* of value iteration, whichever rule a batch's
    transitions in one cell follow."""
    cfg = QLearningConfig(alpha=0.1, gamma=0.9, epsilon=1.0)

    @jax.jit
    def learn(key):
        def body(q, key):
            k_s, k_a = jax.random.split(key)
            s = jax.random.randint(k_s, (batch,), 0, GOAL)  # non-terminal starts
            keys = jax.random.split(k_a, batch)
            a = jax.vmap(qlearning.act, in_axes=(None, 0, 0, None))(q, s, keys, cfg.epsilon)
            s2, r, term = jax.vmap(chain_step)(s, a)
            return qlearning.update(q, s, a, r, s2, term, cfg, sequential=sequential), None

        q, _ = jax.lax.scan(body, qlearning.init(N_S, N_A), jax.random.split(key, 20000 // batch))
        return q

    q = np.asarray(learn(jax.random.PRNGKey(0)))
    np.testing.assert_allclose(q[:GOAL], value_iteration(0.9)[:GOAL], atol=0.02)
    assert (q[:GOAL].argmax(1) == 1).all(), "greedy policy: always move right"


def test_single_update_is_the_paper_formula():
    q = jnp.arange(12.0).reshape(4, 3) / 10
    cfg = QLearningConfig(alpha=0.1, gamma=0.9)
    q2 = qlearning.update(q, jnp.int32(1), jnp.int32(2), jnp.float32(2.0), jnp.int32(3),
                          jnp.float32(0.0), cfg)
    want = np.asarray(q).copy()
    want[1, 2] += 0.1 * (2.0 + 0.9 * want[3].max() - want[1, 2])
    np.testing.assert_allclose(np.asarray(q2), want, rtol=1e-6)


def test_batched_update_averages_transitions_that_share_a_cell():
    q = jnp.zeros((2, 2))
    cfg = QLearningConfig(alpha=0.5, gamma=0.0)
    s, a = jnp.array([0, 0, 1]), jnp.array([1, 1, 0])
    r = jnp.array([1.0, 3.0, -4.0])
    q2 = np.asarray(qlearning.update(q, s, a, r, s, jnp.ones(3), cfg))
    np.testing.assert_allclose(q2, [[0.0, 1.0], [-2.0, 0.0]])  # alpha * mean(1, 3); alpha * -4


@pytest.mark.parametrize("n", [1, 2, 37, 300])
def test_cell_counts_equal_the_pairwise_count(n):
    rng = np.random.default_rng(n)
    cell = jnp.asarray(rng.integers(0, 12, n), jnp.int32)
    weight = jnp.asarray(rng.integers(0, 2, n), jnp.float32)
    want = ((np.asarray(cell)[:, None] == np.asarray(cell)[None, :]) * np.asarray(weight)[None, :]).sum(1)
    np.testing.assert_array_equal(np.asarray(qlearning.cell_counts(cell, weight)), want)


def test_greedy_ties_go_to_action_zero_and_epsilon_explores():
    q = jnp.zeros((3, 4))
    assert int(qlearning.greedy(q, jnp.int32(2))) == 0
    keys = jax.random.split(jax.random.PRNGKey(1), 2000)
    a = jax.vmap(qlearning.act, in_axes=(None, None, 0, None))(q.at[0, 3].set(1.0), jnp.int32(0), keys, 0.4)
    frac_greedy = float((a == 3).mean())
    assert abs(frac_greedy - (0.6 + 0.4 / 4)) < 0.04


def test_discretiser_cells_and_index():
    d = Discretiser.make([-1.0, 0.0], [1.0, 10.0], bins=3)
    assert d.num_states == 9
    obs = jnp.array([[-5.0, 0.0], [0.0, 5.0], [0.99, 9.99], [2.0, 11.0]])
    np.testing.assert_array_equal(np.asarray(d.cell(obs)), [[0, 0], [1, 1], [2, 2], [2, 2]])
    np.testing.assert_array_equal(np.asarray(d(obs)), [0, 4, 8, 8])
    with pytest.raises(ValueError):
        Discretiser.make([0.0], [0.0], bins=3)


def test_sequential_step_is_n_updates_in_a_row_toward_one_target():
    """n transitions of one cell with the same (terminal) target: the sequential rule
    moves the cell exactly as n single alpha-updates one after another; the averaging
    rule as one."""
    cfg = QLearningConfig(alpha=0.1, gamma=0.9)
    n, target = 7, 2.0
    s, a = jnp.zeros(n, jnp.int32), jnp.ones(n, jnp.int32)
    r, term = jnp.full(n, target), jnp.ones(n)
    q0 = qlearning.init(3, 2, -4.0)
    one_by_one = q0
    for i in range(n):
        one_by_one = qlearning.update(one_by_one, s[i], a[i], r[i], s[i], term[i], cfg)
    delta = qlearning.td_error(q0, s, a, r, s, term, cfg.gamma)
    seq = qlearning.averaged_add(q0, s, a, delta, jnp.ones(n), cfg.alpha, sequential=True)
    avg = qlearning.averaged_add(q0, s, a, delta, jnp.ones(n), cfg.alpha)
    np.testing.assert_allclose(np.asarray(seq), np.asarray(one_by_one), rtol=1e-6)
    assert float(avg[0, 1]) == pytest.approx(-4.0 + 0.1 * (target + 4.0))
    untouched = np.asarray(q0).copy()
    untouched[0, 1] = float(seq[0, 1])
    np.testing.assert_array_equal(np.asarray(seq), untouched)


def test_train_q_progress_hook_reports_the_same_run():
    """`train_q` with a progress hook runs in jitted segments, reports after each, and
    returns the table of the whole run jitted as one program (a toy pendulum)."""
    from toy_pendulum import ENV, TASK

    from mjxbal.loops import qlearning as loop

    disc = Discretiser.make(jnp.array([-0.5, -2.0]), jnp.array([0.5, 2.0]), bins=3)
    cfg = QLearningConfig(epsilon=0.2)
    args = (ENV, disc, cfg, jax.random.PRNGKey(4), lambda k: TASK)
    whole = jax.jit(lambda: loop.train_q(*args, num_envs=4, num_steps=120))()
    seen = []
    q, stats = loop.train_q(*args, num_envs=4, num_steps=120, progress_every=50,
                            progress_fn=lambda step, m: seen.append((step, m)))
    assert [step for step, _ in seen] == [50, 100, 120]
    assert [m["env_steps"] for _, m in seen] == [200.0, 400.0, 480.0]
    assert seen[-1][1]["episodes"] == float(stats.episodes) > 0
    np.testing.assert_array_equal(np.asarray(q), np.asarray(whole[0]))
    assert float(np.abs(np.asarray(q)).sum()) > 0
    with pytest.raises(ValueError, match="progress_every"):
        loop.train_q(*args, num_envs=4, num_steps=10, progress_every=0, progress_fn=print)
