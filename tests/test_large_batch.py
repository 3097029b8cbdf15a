"""A batch of 8192 env steps completes (no thread-pool stall, jax#36927) and does not
depend on the chunk size beyond float32 round-off (XLA's CPU kernels sum in a
shape-dependent order: differences of ~2e-8 rad were seen). Runs in a subprocess so
that a stall fails the test cleanly instead of hanging the suite."""
import subprocess
import sys
import textwrap

import pytest

SCRIPT = textwrap.dedent("""
    import jax, jax.numpy as jnp, numpy as np
    from mjxbal import envs
    from mjxbal.batching import chunked_vmap
    from mjxbal.envs import PushTask

    env = envs.make("ars")
    n = 8192
    pushes = jax.vmap(PushTask.make)(jnp.linspace(0, 6.28, n), jnp.linspace(0, 40, n),
                                       jnp.zeros(n))
    start = jax.jit(jax.vmap(env.reset))(jax.random.split(jax.random.PRNGKey(0), n), pushes)
    actions = jnp.arange(n, dtype=jnp.int32) % env.num_actions
    outs = []
    for chunk in (1024, 8192):
        step = jax.jit(chunked_vmap(env.step, chunk))
        outs.append(np.asarray(step(start, actions, pushes).data.qpos))
    assert np.isfinite(outs[0]).all()
    diff = np.abs(outs[0] - outs[1]).max()
    assert diff < 1e-5, f"result depends on the chunk size: {diff}"
    print("ok", outs[0].shape, diff)
""")


@pytest.mark.slow  # guards a jax bump (jax#36927): run by .ci/run's slow stage
@pytest.mark.timeout(500)
def test_8192_env_steps_complete_and_ignore_chunk_size():
    r = subprocess.run([sys.executable, "-c", SCRIPT], capture_output=True, text=True,
                       timeout=480)
    assert r.returncode == 0, r.stderr[-3000:]
    assert "ok (8192, 21)" in r.stdout
