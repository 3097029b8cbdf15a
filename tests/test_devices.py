"""Spreading batches over devices changes no result: `sharded_vmap`, the Q-learning
loop with its shared table, greedy evaluation and independent DQN runs give the same
counts and outcomes on one and on two (forced host) devices, and the same values to
float32 round-off (XLA compiles a device's share as its own program, and its fusion
choices may round differently: ~1e-7 in joint angles was seen). Batch sizes that do not
divide evenly are included. Runs in a subprocess, where the device count can be set."""
import os
import subprocess
import sys
import textwrap

import pytest

SCRIPT = textwrap.dedent("""
    import functools, sys
    import jax, jax.numpy as jnp, numpy as np
    from mjxbal import devices, envs, loops, dqn_loop
    from mjxbal.batching import sharded_vmap
    from mjxbal.sweep.ars import discretiser, random_push
    from mjxbal.envs import PushParams
    sys.path.insert(0, sys.argv[1])
    from test_dqn import ENV as PENDULUM, ENV_PARAMS, FAST

    assert len(jax.devices()) == 2, jax.devices()
    assert not devices.use_cpu_cores(), "XLA_FLAGS sets the count: left alone"
    assert devices.resolve(0) == 2 and devices.resolve(1) == 1
    try:
        devices.resolve(3)
        raise SystemExit("resolve(3) should fail")
    except ValueError:
        pass

    f = lambda x, y: {"s": jnp.sin(x).sum() + y, "v": x * y}
    x, y = jnp.arange(44.0).reshape(11, 4), jnp.linspace(0, 1, 11)
    want = jax.vmap(f)(x, y)
    for d in (1, 2):
        got = jax.jit(sharded_vmap(f, 3, d))(x, y)
        for k in want:
            np.testing.assert_array_equal(got[k], want[k])

    env = envs.make("ars", episode_time=0.6)
    disc = discretiser(env, 3)
    train = lambda d: jax.jit(functools.partial(
        loops.train_q, env, disc, loops.QLearningConfig(), params_fn=random_push(40.0),
        num_envs=6, num_steps=8, chunk_size=2, q_init=-4.0, devices=d))(jax.random.PRNGKey(1))
    (q1, s1), (q2, s2) = train(1), train(2)
    assert float(jnp.abs(q1 - (-4.0)).max()) > 0, "the table learned something"
    np.testing.assert_allclose(q1, q2, rtol=1e-5)
    for name in ("episodes", "failures", "env_steps"):
        assert float(getattr(s1, name)) == float(getattr(s2, name)), name
    np.testing.assert_allclose(s1.return_sum, s2.return_sum, rtol=1e-5)

    push = jax.vmap(PushParams.make)(jnp.linspace(0, 6, 5), jnp.linspace(0, 150, 5))
    ev = lambda d: jax.jit(functools.partial(loops.evaluate, env, disc, q1, jnp.bool_(True),
                                             chunk_size=2, devices=d))(push, jax.random.PRNGKey(2))
    e1, e2 = ev(1), ev(2)
    assert 0 < float(e1.survived.sum()) < 5, "some pushes survived, not all"
    for name in ("survived", "floor_contact", "nonfinite", "steps"):
        np.testing.assert_array_equal(getattr(e1, name), getattr(e2, name))
    np.testing.assert_allclose(e1.episode_return, e2.episode_return, rtol=1e-5)

    run = functools.partial(dqn_loop.train_dqn, PENDULUM, FAST, params=ENV_PARAMS,
                            num_steps=400, max_episodes=50)
    dqn = lambda d: jax.jit(sharded_vmap(run, 4, d))(jax.random.split(jax.random.key(0), 3),
                                                     jnp.ones(3))
    r1, r2 = dqn(1), dqn(2)
    np.testing.assert_array_equal(r1.episode_lengths, r2.episode_lengths)
    for a, b in zip(jax.tree.leaves(r1.online_params), jax.tree.leaves(r2.online_params)):
        np.testing.assert_allclose(a, b, rtol=1e-5, atol=1e-6)
    print("ok")
""")


@pytest.mark.timeout(420)
def test_one_and_two_devices_give_the_same_numbers():
    env = dict(os.environ, XLA_FLAGS="--xla_force_host_platform_device_count=2")
    r = subprocess.run([sys.executable, "-c", SCRIPT, os.path.dirname(__file__)],
                       capture_output=True, text=True, timeout=400, env=env)
    assert r.returncode == 0, r.stderr[-3000:]
    assert r.stdout.strip().endswith("ok")
