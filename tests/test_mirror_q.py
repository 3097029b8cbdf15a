"""The mirror-symmetric Q-table: exact symmetry of the greedy policy for any table (ties
included), symmetric learning, SPIBB's fallback to the baseline, and a known answer."""
import jax
import jax.numpy as jnp
import numpy as np
import pytest

from mjxbal.agents import Discretiser, QLearningConfig, mirror_q

# two features, the second mirrored; actions: 0 hold, 1 left, 2 right, 3 push (own mirror)
DISC = Discretiser.make([-1.0, -1.0], [1.0, 1.0], 5)
MIRROR = mirror_q.Mirror.make(DISC, (False, True), (0, 2, 1, 3))
SIGN = jnp.array([1.0, -1.0])


def _mirror_action(a):
    return MIRROR.actions[a]


def test_greedy_in_the_mirror_state_is_the_mirrored_greedy_for_any_table():
    key = jax.random.PRNGKey(0)
    q = jax.random.normal(key, (DISC.num_states, 4))
    q = q.at[:, 1].set(q[:, 2])             # many exact ties between left and right
    visits = jnp.full_like(q, 10.0)
    obs = jax.random.uniform(jax.random.PRNGKey(1), (2000, 2), minval=-1.2, maxval=1.2)
    obs = obs.at[:300, 1].set(0.0)          # states that are their own mirror
    g = jax.vmap(lambda o: mirror_q.greedy(q, visits, DISC, MIRROR, o))
    np.testing.assert_array_equal(np.asarray(g(obs * SIGN)), np.asarray(_mirror_action(g(obs))))
    own = np.asarray(g(obs[:300]))
    assert set(own.tolist()) <= {0, 3}      # a symmetric state gets a symmetric answer


def test_learning_from_lopsided_data_gives_a_symmetric_table():
    """Transitions only on the left side: the right side's greedy answers mirror them."""
    key = jax.random.PRNGKey(2)
    k1, k2, k3, k4 = jax.random.split(key, 4)
    n = 512
    obs = jax.random.uniform(k1, (n, 2), minval=-1, maxval=1).at[:, 1].set(
        jax.random.uniform(k2, (n,), minval=0.0, maxval=1.0))
    a = jax.random.randint(k3, (n,), 0, 4)
    reward = jnp.where(a == 1, 1.0, 0.0) + 0.1 * jax.random.normal(k4, (n,))
    q = jnp.zeros((DISC.num_states, 4))
    visits = jnp.zeros_like(q)
    for _ in range(20):
        q, visits = mirror_q.update(q, visits, DISC, MIRROR, obs, a, reward, obs,
                                    jnp.ones(n), QLearningConfig(alpha=0.5))
    g = jax.vmap(lambda o: mirror_q.greedy(q, visits, DISC, MIRROR, o))
    left = np.asarray(g(obs))
    right = np.asarray(g(obs * SIGN))
    assert (left[np.asarray(obs[:, 1]) > 0.2] == 1).all()          # learned: go left ...
    np.testing.assert_array_equal(right, np.asarray(_mirror_action(jnp.asarray(left))))


def test_spibb_keeps_the_baseline_where_evidence_is_thin():
    q = jnp.zeros((DISC.num_states, 4)).at[:, 3].set(5.0)   # action 3 looks best ...
    visits = jnp.full_like(q, 50.0).at[:, 3].set(2.0)        # ... but was tried twice
    obs = jnp.array([0.5, 0.5])
    assert int(mirror_q.greedy(q, visits, DISC, MIRROR, obs, 0.0)) == 3
    assert int(mirror_q.greedy(q, visits, DISC, MIRROR, obs, 10.0)) == 0
    thin_baseline = visits.at[:, 0].set(1.0).at[:, 3].set(50.0)
    assert int(mirror_q.greedy(q, thin_baseline, DISC, MIRROR, obs, 10.0)) == 0
    assert int(mirror_q.greedy(q, thin_baseline, DISC, MIRROR, obs, 0.0)) == 3


def test_a_one_step_problem_learns_its_known_values():
    """Terminal one-step transitions with fixed rewards: Q converges to the rewards."""
    obs = jnp.array([[0.5, 0.5], [0.5, 0.5], [0.5, 0.0]])
    a, r = jnp.array([1, 2, 3]), jnp.array([2.0, -1.0, 0.5])
    q = jnp.zeros((DISC.num_states, 4))
    visits = jnp.zeros_like(q)
    for _ in range(200):
        q, visits = mirror_q.update(q, visits, DISC, MIRROR, obs, a, r, obs, jnp.ones(3),
                                    QLearningConfig(alpha=0.2))
    row, flipped, _ = mirror_q.canonical(DISC, MIRROR, obs[0])
    cols = np.asarray(_mirror_action(a[:2]) if bool(flipped) else a[:2])
    np.testing.assert_allclose(np.asarray(q[row, cols]), [2.0, -1.0], atol=1e-4)
    row_self, _, own = mirror_q.canonical(DISC, MIRROR, obs[2])
    assert bool(own) and float(q[row_self, 3]) == pytest.approx(0.5, abs=1e-4)


def test_bad_symmetry_is_refused():
    with pytest.raises(ValueError):
        mirror_q.Mirror.make(DISC, (False, True), (0, 2, 2, 3))
    with pytest.raises(ValueError):
        mirror_q.Mirror.make(Discretiser.make([-1, 0], [1, 1], 3), (False, True), (0, 1))
