"""The replay memory (`agents.replay`): a ring that keeps the newest rows, samples only
what it holds, uniformly, and behaves the same jitted, vmapped and scanned."""
import jax
import jax.numpy as jnp
import numpy as np
import pytest

from mjxbal.agents import replay

ROW = {"obs": jnp.zeros(3, jnp.float32), "action": jnp.zeros((), jnp.int32)}


def _row(i):
    return {"obs": jnp.full(3, i, jnp.float32), "action": jnp.asarray(i, jnp.int32)}


def _filled(capacity, n):
    memory = replay.init(capacity, ROW, jax.random.key(0))
    for i in range(n):
        memory = replay.add(memory, _row(i))
    return memory


def test_ring_keeps_the_newest_rows():
    memory = _filled(4, 6)
    assert int(replay.size(memory)) == 4 and int(memory.inserted) == 6
    assert sorted(np.asarray(memory.rows["action"]).tolist()) == [2, 3, 4, 5]
    assert memory.rows["action"].dtype == jnp.int32


def test_samples_only_rows_held_and_uniformly():
    memory = _filled(10, 3)          # slots 3..9 are still zeros and must never be drawn
    memory, batch = replay.sample(memory, 30_000)
    counts = np.bincount(np.asarray(batch["action"]), minlength=10)
    assert counts[3:].sum() == 0
    assert np.allclose(counts[:3] / 30_000, 1 / 3, atol=0.02)
    assert (np.asarray(batch["obs"])[:, 0] == np.asarray(batch["action"])).all()


def test_key_advances_and_draws_differ():
    memory = _filled(8, 8)
    after, first = replay.sample(memory, 16)
    _, second = replay.sample(after, 16)
    assert not np.array_equal(first["action"], second["action"])
    _, again = replay.sample(memory, 16)          # a pure function: same memory, same draw
    assert np.array_equal(first["action"], again["action"])


def test_jit_vmap_and_scan_agree_with_eager():
    def fill(key):
        memory = replay.init(5, ROW, key)
        memory, _ = jax.lax.scan(lambda m, i: (replay.add(m, _row(i)), None), memory,
                                 jnp.arange(7))
        return replay.sample(memory, 6)[1]["action"]

    keys = jax.random.split(jax.random.key(1), 3)
    batched = jax.jit(jax.vmap(fill))(keys)
    for k, got in zip(keys, batched, strict=True):
        assert np.array_equal(fill(k), got)
        assert set(np.asarray(got).tolist()) <= {2, 3, 4, 5, 6}


def test_zero_capacity_is_refused():
    with pytest.raises(ValueError, match="positive capacity"):
        replay.init(0, ROW, jax.random.key(0))
