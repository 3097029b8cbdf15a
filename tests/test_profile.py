"""The bench's stage profile: its stages, run one after the other, are the physics step
(so the per-stage times cover the whole step and nothing twice), and native MuJoCo's own
timers are read for every stage."""
import jax
import jax.numpy as jnp
import numpy as np
import pytest

from mjxbal import physics, robots
from mjxbal.bench import ops, profile


@pytest.fixture(scope="module")
def standing(ars_env):
    return ars_env, profile.standing_batch(ars_env, 2, settle_steps=2)


@pytest.mark.slow  # op by op (no compile to share): about a minute
@pytest.mark.timeout(300)
def test_the_stages_in_turn_are_the_step(standing):
    env, batch = standing
    d = jax.tree.map(lambda x: x[0], batch)
    staged = d
    with jax.disable_jit():
        for stage, _ in profile.STAGES.values():
            staged = stage(env.model, staged)
        whole = physics.step(env.model, d)
    np.testing.assert_allclose(np.asarray(staged.qpos), np.asarray(whole.qpos), atol=1e-6)
    np.testing.assert_allclose(np.asarray(staged.qvel), np.asarray(whole.qvel), atol=1e-5)
    assert float(np.abs(np.asarray(whole.qvel) - np.asarray(d.qvel)).max()) > 0, "it moved"


def test_native_timers_cover_every_stage(ars_env):
    found = profile.native_stages(ars_env.mj_model, 5, ars_env.n_substeps)
    assert set(found) == set(profile.STAGES) | {"step", "step_timed"}
    assert all(v > 0 for v in found.values()), found
    # the stages nest in the step, timed in the same run (a second, untimed run on a
    # loaded machine is no yardstick); the timers' own overhead is counted in both
    assert sum(found[k] for k in profile.STAGES) <= 1.05 * found["step_timed"]


@pytest.mark.parametrize("robot", [r for r in robots.names() if robots.get(r).has_bench])
def test_every_robot_bench_loop_builds(robot):
    """Each robot's bench loop imports and builds its env and loop (nothing compiled):
    a renamed study constant once broke `bench --robot arm` with no test failing."""
    train, env = robots.part(robot, "bench").training_loop(2, 1, 2, 1)
    assert callable(train) and env.name.startswith(robot)


def test_op_profile_times_and_names_a_programs_ops():
    """The op profile reads XLA's ops out of a profiler trace and names each by the
    JAX operation behind it: a matrix product's dot is found, named `dot_general`."""
    a = jnp.ones((192, 192), jnp.float32)
    compiled = jax.jit(lambda a: jnp.tanh(a @ a + 1.0) @ a).lower(a).compile()
    rows = ops.heaviest(compiled, (a,), per=1, repeats=2, top=10)
    in_program = set(ops.sources(compiled.as_text()))
    assert rows and all(r["us"] > 0 and r["op"] in in_program for r in rows), rows
    assert any(r["source"].endswith("dot_general") for r in rows), rows
    assert "dot_general" in ops.table("t", rows)
