"""One MJX physics step, with the constraint solver's iterations unrolled.

`mjx.step` runs the Newton/CG solver in a `lax.while_loop` that stops when the cost
stops improving. Under `vmap` that loop runs until every world has converged, and on
the CPU XLA's while loop carries the solver state through memory on every trip, which
made the solver half of the step's cost for the `ars` humanoid (iterations = 2).
Here the same iterations are unrolled, `m.opt.iterations` of them, and a world that
has converged keeps its state exactly as the while loop would (the same stopping test,
applied per world), so the result is `mjx.step`'s, to float round-off
(`tests/test_physics.py`). Everything else is MJX's own pipeline, called stage by stage.

Where the model has at most `SUBSTITUTION_MAX_DOFS` dofs, every Cholesky *solve* in the
step (not the factorisations) is forward and back substitution in `jnp` with the worlds
in the SIMD lanes instead of LAPACK's batched triangular solves (`mjxbal.linalg`): faster
for `ars` (20 dofs), even for `darwin` (26) and slower for `hoap2` (33) in the bench's
A/B (docs/speed.md), and a few seconds more to compile.

MJX's line search runs its bracketing steps as a fixed-length scan with a `cond`, written
so that it can be differentiated; under `vmap` that `cond` becomes a select, and every
world pays all `ls_iterations` steps whatever it needs. Here it is a `while_loop` that
stops when every world of the batch has stopped: each world takes the same steps, so the
result is the scan's, and the batch pays only for its slowest world. Nothing
differentiates through the physics step (reverse mode through a `while_loop` would fail).

`step` is a `jax.jit` with `inline=True`: traced once per model and data shapes in a
process, its equations reused by every program that steps the same model (a sweep's
training segment and its push block), and inlined, so each program is what it was.

Unrolling grows the compiled program with the iteration count, so models asking for
more than `MAX_UNROLL` iterations keep MJX's while loop, with one change: under `vmap`
its last few worlds finish in a batch of their own (`mjxbal.stragglers`) rather than
holding the whole batch to the slowest world's iterations; each world's result is the
loop's, bit for bit.

This leans on MJX internals (`mujoco.mjx._src`), hence the exact mujoco-mjx pin in
pyproject.toml; the test against `mjx.step` catches a change of meaning on a bump.
"""
from __future__ import annotations

import contextlib
import io
from typing import Iterator
from unittest import mock

import jax
import jax.numpy as jnp
import mujoco

with contextlib.redirect_stdout(io.StringIO()):  # mjx announces its absent GPU backend
    from mujoco import mjx
from mujoco.mjx._src import forward as _fwd
from mujoco.mjx._src import math as _math
from mujoco.mjx._src import sensor as _sensor
from mujoco.mjx._src import solver as _solver
from mujoco.mjx._src.types import DisableBit, IntegratorType, SolverType

from mjxbal import linalg, stragglers

MAX_UNROLL = 8
SUBSTITUTION_MAX_DOFS = 20


def _while_scan_bounded(cond_fun, body_fun, init_val, max_iter):
    """MJX's `_while_loop_scan` (at most `max_iter` bodies, stopping once `cond_fun`
    fails) as a `while_loop`, which vmap ends when the last world is done."""
    def going(carry):
        val, trips = carry
        return (trips < max_iter) & cond_fun(val)

    def trip(carry):
        val, trips = carry
        return body_fun(val), trips + 1

    return jax.lax.while_loop(going, trip, (init_val, 0))[0]


def _early_exit_linesearch() -> contextlib.AbstractContextManager:
    """MJX's line search loops through `_while_scan_bounded` while a step is traced."""
    return mock.patch.object(_solver, "_while_loop_scan", _while_scan_bounded)


def _converged(m: mjx.Model, d: mjx.Data, ctx: _solver.Context) -> jax.Array:
    """MJX's stopping test, less its iteration count (the unroll bounds that)."""
    improvement = _solver._rescale(m, d, ctx.prev_cost - ctx.cost)
    gradient = _solver._rescale(m, d, _math.norm(ctx.grad))
    return (improvement < m.opt.tolerance) | (gradient < m.opt.tolerance)


def _iteration(m: mjx.Model, d: mjx.Data, ctx: _solver.Context) -> _solver.Context:
    """One solver iteration: line search, constraint state, gradient, new direction."""
    ctx = _solver._linesearch(m, d, ctx)
    prev_grad, prev_mgrad = ctx.grad, ctx.Mgrad
    ctx = _solver._update_constraint(m, d, ctx)
    ctx = _solver._update_gradient(m, d, ctx)
    if m.opt.solver == SolverType.NEWTON:
        search = -ctx.Mgrad
    else:  # conjugate gradient, Polak-Ribiere
        beta = jnp.dot(ctx.grad, ctx.Mgrad - prev_mgrad)
        beta = jnp.maximum(0, beta / jnp.maximum(mujoco.mjMINVAL, jnp.dot(prev_grad, prev_mgrad)))
        search = -ctx.Mgrad + beta * ctx.search
    return ctx.replace(search=search, solver_niter=ctx.solver_niter + 1)


def solve(m: mjx.Model, d: mjx.Data) -> mjx.Data:
    """Constraint forces and `qacc`, as `mjx`'s solver finds them, unrolled."""
    if m.opt.iterations > MAX_UNROLL:
        return _solve_looped(m, d)
    d = _warm_start(m, d)
    ctx = _solver.Context.create(m, d)
    if m.opt.iterations == 1:  # mjx runs its single iteration unconditionally too
        ctx = _iteration(m, d, ctx)
    else:
        for _ in range(m.opt.iterations):
            done = _converged(m, d, ctx)
            nxt = _iteration(m, d, ctx)
            ctx = jax.tree.map(lambda old, new, done=done: jnp.where(done, old, new), ctx, nxt)
    return d.tree_replace({"qfrc_constraint": ctx.qfrc_constraint, "qacc": ctx.qacc,
                           "_impl.efc_force": ctx.efc_force})


def _warm_start(m: mjx.Model, d: mjx.Data) -> mjx.Data:
    """`d` with the solver's first `qacc`: the warm start or the smooth acceleration,
    whichever costs less (MJX's choice)."""
    qacc = d.qacc_smooth
    if not m.opt.disableflags & DisableBit.WARMSTART:
        warm = _solver.Context.create(m, d.replace(qacc=d.qacc_warmstart), grad=False)
        smooth = _solver.Context.create(m, d.replace(qacc=d.qacc_smooth), grad=False)
        qacc = jnp.where(warm.cost < smooth.cost, d.qacc_warmstart, d.qacc_smooth)
    return d.replace(qacc=qacc)


def _solve_looped(m: mjx.Model, d: mjx.Data) -> mjx.Data:
    """MJX's `solver.solve` (warm start, then iterations until its stopping test fails),
    its loop one whose stragglers finish apart under vmap (`mjxbal.stragglers`)."""
    d = _warm_start(m, d)

    def going(ctx, md):
        m, d = md
        return (ctx.solver_niter < m.opt.iterations) & ~_converged(m, d, ctx)

    def trip(ctx, md):
        m, d = md
        with tracing(m):     # a vmap rule is traced after the step's own `tracing` ends
            return _iteration(m, d, ctx)

    ctx = stragglers.while_loop(going, trip, _solver.Context.create(m, d), (m, d))
    return d.tree_replace({"qfrc_constraint": ctx.qfrc_constraint, "qacc": ctx.qacc,
                           "_impl.efc_force": ctx.efc_force})


def forward(m: mjx.Model, d: mjx.Data) -> mjx.Data:
    """`mjx.forward` with the unrolled solver."""
    d = _fwd.fwd_position(m, d)
    d = _sensor.sensor_pos(m, d)
    d = _fwd.fwd_velocity(m, d)
    d = _sensor.sensor_vel(m, d)
    d = _fwd.fwd_actuation(m, d)
    d = _fwd.fwd_acceleration(m, d)
    if d._impl.efc_J.size == 0:
        return d.replace(qacc=d.qacc_smooth)
    d = solve(m, d)
    return _sensor.sensor_acc(m, d)


def cholesky_solves(m: mjx.Model) -> contextlib.AbstractContextManager:
    """Where the step's Cholesky solves go while it is traced: substitution for models
    of at most `SUBSTITUTION_MAX_DOFS` dofs, else LAPACK (a no-op context)."""
    if m.nv <= SUBSTITUTION_MAX_DOFS:
        return linalg.substitution_solves()
    return contextlib.nullcontext()


@contextlib.contextmanager
def tracing(m: mjx.Model) -> Iterator[None]:
    """What MJX's stages are traced under here: the Cholesky solves of `cholesky_solves`
    and the line search that ends with the batch's slowest world."""
    with cholesky_solves(m), _early_exit_linesearch():
        yield


def _step(m: mjx.Model, d: mjx.Data) -> mjx.Data:
    """`mjx.step` (Euler or implicitfast) with the unrolled solver."""
    with tracing(m):
        return _integrate(m, forward(m, d))


step = jax.jit(_step, inline=True)


def _integrate(m: mjx.Model, d: mjx.Data) -> mjx.Data:
    if m.opt.integrator == IntegratorType.EULER:
        return _fwd.euler(m, d)
    if m.opt.integrator == IntegratorType.IMPLICITFAST:
        return _fwd.implicit(m, d)
    raise NotImplementedError(f"integrator {m.opt.integrator} is not supported by mjxbal.physics")
