"""`loops.batched.jit_vmap`: the batched reset and step exported on a first call and
loaded by the next, giving `jax.jit(jax.vmap(...))`'s bits; a program called on a loaded
program's output finds its own entry (the key sees the same treedef either way); the
key tells envs apart; anything but an env's reset or step is refused."""
import jax
import jax.numpy as jnp
import numpy as np
import pytest

from mjxbal import exported
from mjxbal.loops import batched


@pytest.fixture(scope="module")
def slider():
    from toyrobot.env import SliderEnv

    return SliderEnv()


def _first_steps(env, cache_dir):
    keys = jax.random.split(jax.random.PRNGKey(3), 4)
    state = batched.jit_vmap(env.reset, cache_dir)(keys)
    return batched.jit_vmap(env.step, cache_dir)(state, jnp.array([0, 1, 1, 0], jnp.int32))


def _entries(cache_dir):
    folder = cache_dir + "-exported"
    return sorted(p.name for p in __import__("pathlib").Path(folder).glob("*.jaxexport"))


def test_stored_programs_give_the_plain_programs_bits_and_load(slider, tmp_path, monkeypatch):
    cache_dir = str(tmp_path / "xla")
    keys = jax.random.split(jax.random.PRNGKey(3), 4)
    plain = jax.jit(jax.vmap(slider.step))(jax.jit(jax.vmap(slider.reset))(keys),
                                            jnp.array([0, 1, 1, 0], jnp.int32))
    first = _first_steps(slider, cache_dir)
    written = _entries(cache_dir)
    assert len(written) == 2
    monkeypatch.setattr(exported, "_export", lambda *a: pytest.fail("traced, not loaded"))
    second = _first_steps(slider, cache_dir)
    assert _entries(cache_dir) == written
    for out in (first, second):
        assert jax.tree.structure(out) == jax.tree.structure(plain)
        for a, b in zip(jax.tree.leaves(out), jax.tree.leaves(plain), strict=True):
            np.testing.assert_array_equal(a, b)


def test_off_without_a_cache_or_with_the_switch(slider, tmp_path, monkeypatch):
    monkeypatch.setenv(exported.ENV_SWITCH, "0")
    cache_dir = str(tmp_path / "xla")
    _first_steps(slider, cache_dir)
    assert not (tmp_path / "xla-exported").exists()


def test_the_key_sees_the_env():
    from toyrobot.env import SliderConfig, SliderEnv

    one, same, other = SliderEnv(), SliderEnv(), SliderEnv(SliderConfig(max_steps=60))
    assert batched.env_fingerprint(one) == batched.env_fingerprint(same)
    assert batched.env_fingerprint(one) != batched.env_fingerprint(other)
    moved = SliderEnv()
    moved.model = moved.model.replace(dof_damping=moved.model.dof_damping * 2)
    assert batched.env_fingerprint(one) != batched.env_fingerprint(moved)


def test_only_an_envs_reset_or_step(slider):
    with pytest.raises(TypeError, match="bound reset or step"):
        batched.jit_vmap(lambda key: slider.reset(key))
    with pytest.raises(TypeError, match="bound reset or step"):
        batched.jit_vmap(slider.default_task)


@pytest.mark.slow
def test_the_first_step_bench_runs_both_ways():
    """`bench --first-step` on the smallest robot: a cold and a warm run each way, every
    phase timed (the figures themselves are the bench's, not a test's)."""
    from mjxbal.bench import first_step

    rows = first_step.first_steps("arm", 4, 1)
    assert [(r["way"], r["warm"]) for r in rows] == [
        (w, warm) for w in first_step.WAYS for warm in (False, True)]
    for r in rows:
        phases = [r[k] for k in ("import_s", "make_s", "reset_s", "step_s")]
        assert all(p > 0 for p in phases) and r["first_step_s"] >= sum(phases) - 1e-6
        assert r["wall_s"] >= r["first_step_s"]
    assert "first vmapped step" in first_step.table("arm", 4, rows)
