"""`mjxbal.physics.step` (solver iterations unrolled, or looped with stragglers apart) is
`mjx.step`, state by state.

Along pushed, contact-rich trajectories of each robot (stepped by native MuJoCo, so
that only the two single steps compile), one step of each from the same state must give
the same next state to float32 round-off.
"""
import jax
import mujoco
import numpy as np
import pytest
from mujoco import mjx

from mjxbal import envs, physics

N = 40  # physics steps along each reference trajectory


def _states(m: mujoco.MjModel, pushes: np.ndarray) -> mjx.Data:
    """Batched mjx.Data of the native states along N steps after a 5-step shove of
    each of `pushes` (N/kg-scaled forces on body 1)."""
    out = []
    for push in pushes:
        d = mujoco.MjData(m)
        mujoco.mj_forward(m, d)
        for k in range(N):
            d.xfrc_applied[1, :3] = push if k < 5 else 0.0
            mujoco.mj_step(m, d)
            out.append(mjx.put_data(m, d))
    return jax.tree.map(lambda *xs: np.stack(xs), *out)


# nao takes the same code path on another contact geometry: in the full suite (-m "")
@pytest.mark.parametrize("robot", ["ars", pytest.param("nao", marks=pytest.mark.slow)])
def test_unrolled_solver_step_equals_mjx_step(robot):
    m = envs.make(robot).mj_model
    mx = mjx.put_model(m)
    scale = m.body_mass.sum() / 70.0
    batch = _states(m, np.array([[400.0, 0, 0], [0, -300.0, 0], [-250.0, 250.0, 0]]) * scale)

    @jax.jit
    def both(d):
        return jax.vmap(mjx.step, (None, 0))(mx, d), jax.vmap(physics.step, (None, 0))(mx, d)

    ref, got = both(batch)
    for name in ("qpos", "qvel", "qacc", "qfrc_constraint"):
        a, b = np.asarray(getattr(ref, name)), np.asarray(getattr(got, name))
        assert np.all(np.isfinite(a)), name
        scale = max(1.0, float(np.abs(a).max()))
        assert np.abs(a - b).max() <= 1e-5 * scale, f"{robot} {name}: {np.abs(a - b).max()} (scale {scale})"
    # the states touched the floor and the constraint forces were not trivial
    assert float(np.abs(np.asarray(ref.qfrc_constraint)).max()) > 1.0


def test_early_exit_line_search_loop_is_mjx_scan_world_by_world():
    """The line search's `while_loop` stands in for MJX's bounded scan: under vmap each
    world stops where the scan stops (its own test failing, or the trip bound)."""
    from mujoco.mjx._src import solver

    def halve_until_small(loop, x):  # trips needed: 0, 2, 4, and 6 capped at 5
        return loop(lambda v: v[0] > 1.0, lambda v: (v[0] / 2.0, v[1] + 1), (x, 0), 5)

    starts = np.array([0.5, 3.0, 12.0, 50.0], np.float32)
    expected = jax.vmap(lambda x: halve_until_small(solver._while_loop_scan, x))(starts)
    got = jax.jit(jax.vmap(lambda x: halve_until_small(physics._while_scan_bounded, x)))(starts)
    assert list(np.asarray(expected[1])) == [0, 2, 4, 5]
    for ours, theirs in zip(got, expected, strict=True):
        np.testing.assert_array_equal(np.asarray(ours), np.asarray(theirs))


# two capsules dropped on a floor: more than MAX_UNROLL
# iterations asked for, so the step keeps a solver loop
TUMBLERS = """
<mujoco>
  <option timestep="0.005" iterations="10" ls_iterations="8"/>
  <worldbody>
    <geom type="plane" size="5 5 .1"/>
    <body pos="0 0 .3"><freejoint/><geom type="capsule" size=".05 .1" fromto="-.1 0 0 .1 0 0"/></body>
    <body pos=".3 0 .3"><freejoint/><geom type="capsule" size=".04 .12"/></body>
  </worldbody>
</mujoco>"""


# slow: it compiles two whole MJX pipelines for one toy model; the default
# suite keeps the stragglers' loop bit for bit on small loops (tests/test_stragglers.py)
@pytest.mark.slow
def test_looped_solver_finishing_stragglers_apart_is_mjx_loop_bit_for_bit():
    """A model asking for more than `MAX_UNROLL` iterations keeps a solver loop, whose
    last worlds finish apart (`mjxbal.stragglers`): on tumbling, landing bodies each
    world's next state is MJX's own loop's, bit for bit."""
    from unittest import mock

    from mujoco.mjx._src import solver

    m = mujoco.MjModel.from_xml_string(TUMBLERS)
    assert m.opt.iterations > physics.MAX_UNROLL
    mx, rng, out = mjx.put_model(m), np.random.default_rng(0), []
    for _ in range(8):                       # 8 drops x 4 states: 32 worlds
        d = mujoco.MjData(m)
        d.qvel[:] = rng.normal(0.0, 2.0, m.nv)
        for k in range(80):
            mujoco.mj_step(m, d)
            if k % 20 == 19:
                out.append(mjx.put_data(m, d))
    batch = jax.tree.map(lambda *xs: np.stack(xs), *out)

    def mjx_loop(d):
        with mock.patch.object(physics, "_solve_looped", solver.solve):
            return physics._step(mx, d)

    ours = jax.jit(jax.vmap(lambda d: physics.step(mx, d)))(batch)
    theirs = jax.jit(jax.vmap(mjx_loop))(batch)
    for a, b in zip(jax.tree.leaves(ours), jax.tree.leaves(theirs), strict=True):
        np.testing.assert_array_equal(np.asarray(a), np.asarray(b))
    assert float(np.abs(np.asarray(ours.qfrc_constraint)).max()) > 1.0   # in contact
