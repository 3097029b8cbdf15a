"""The one loop that runs a job's pieces: each piece is a compiled, vmapped program
(a training segment, a block of grid cells, a segment of a group of DQN runs); each
finished piece is checkpointed, and a resumed job restores the pieces it has and
runs the rest, to the result of the uninterrupted job. Progress (`mjxbal.console`) and
timing are kept here, outside jit."""
from __future__ import annotations

import contextlib
import time
from collections.abc import Callable, Iterator
from typing import Any

import jax
import jax.numpy as jnp
import numpy as np

from mjxbal.batching import pad_rows
from mjxbal.cluster import barrier, to_host
from mjxbal.console import Log, progress
from mjxbal.exported import ProgramStore, storable
from mjxbal.runner.checkpoint import Checkpoint


def split_blocks(n: int, size: int) -> list[tuple[int, int]]:
    """Split n rows into equal blocks of at most `size` (the last may be shorter)."""
    n_blocks = -(-n // size)
    size = -(-n // n_blocks)
    return [(i, min(i + size, n)) for i in range(0, n, size)]


def _trace_and_compile(fn: Callable[..., Any], args: tuple) -> tuple[Any, dict[str, float]]:
    """`jax.jit(fn)` traced, lowered and compiled for `args`, and each phase's seconds."""
    t0 = time.perf_counter()
    traced = jax.jit(fn).trace(*args)
    t1 = time.perf_counter()
    lowered = traced.lower()
    t2 = time.perf_counter()
    compiled = lowered.compile()
    t3 = time.perf_counter()
    return compiled, {"trace_s": round(t1 - t0, 2), "lower_s": round(t2 - t1, 2),
                      "compile_s": round(t3 - t2, 2)}


class Runner:
    """Runs pieces with a `Checkpoint` (or none: nothing saved, nothing resumed) and
    adds up the seconds spent compiling and running."""

    def __init__(self, checkpoint: Checkpoint | None, log: Log = print,
                 store: ProgramStore | None = None):
        self.ckpt = checkpoint
        self.log = log
        self.store = store   # programs exported by an earlier run of the job, if any
        self.compile_s = 0.0
        self.run_s = 0.0
        self.programs: dict[str, dict[str, Any]] = {}   # what -> seconds by phase, run included
        self._running: dict[str, float] = {}   # what -> its pieces' seconds, summed
        self.prefix = ""   # put before every piece's name (`scope`)

    @contextlib.contextmanager
    def scope(self, name: str) -> Iterator["Runner"]:
        """Within it, every piece's checkpoint item and program is named `name.<its
        name>`: the same job run once per reading (`runner.readings`) keeps each run's
        pieces apart, and resumes each where it stopped."""
        outer = self.prefix
        self.prefix = f"{outer}{name}."
        try:
            yield self
        finally:
            self.prefix = outer

    def compile(self, fn: Callable[..., Any], *args: Any, what: str = "program") -> Any:
        """`jax.jit(fn)` traced, lowered and compiled for `args`, each phase timed (in
        `programs[what]`; XLA's compile is the part the persistent cache can skip, and
        with a `store` the tracing and lowering are loaded from an earlier run's)."""
        what = self.prefix + what
        t0 = time.perf_counter()
        if self.store is not None and storable(args):
            compiled, phases = self.store.compile(fn, args, what)
        else:
            compiled, phases = _trace_and_compile(fn, args)
        barrier(what)   # every process compiled: none waits in a collective for another
        self.compile_s += time.perf_counter() - t0
        self.programs.setdefault(what, {}).update(phases)
        return compiled

    def _done(self, name: str) -> dict[str, Any]:
        found = self.ckpt.get(self.prefix + name) if self.ckpt else None
        return found or {"pieces": 0, "finished": False}

    def _save(self, name: str, item: str, tree: Any, pieces: int, finished: bool) -> None:
        if self.ckpt:
            self.ckpt.save(self.prefix + item, tree,
                           **{self.prefix + name: {"pieces": pieces, "finished": finished}})

    def _restore(self, item: str, like: Any) -> Any:
        return self.ckpt.restore(self.prefix + item, like)

    def _timed(self, what: str, fn: Callable[..., Any], *args: Any) -> tuple[Any, float]:
        """`fn(*args)` to completion, its seconds added to the job's running time and to
        program `what`'s (`programs[what]["run_s"]`, beside its compile phases)."""
        t0 = time.perf_counter()
        out = jax.block_until_ready(fn(*args))
        seconds = time.perf_counter() - t0
        self.run_s += seconds
        key = self.prefix + what
        self._running[key] = self._running.get(key, 0.0) + seconds   # unrounded: many calls
        phases = self.programs.setdefault(key, {})
        phases["run_s"] = round(self._running[key], 2)
        phases["calls"] = phases.get("calls", 0) + 1
        return out, seconds

    def once(self, name: str, what: str, fn: Callable[[], Any], like: Any) -> Any:
        """`fn()` (a whole computation with its own compiles, e.g. a trainer of another
        library), checkpointed as item `name` (`like`: its structure): a resumed job
        restores it instead of running `fn` again; a job stopped inside `fn` runs it again
        whole. Its seconds count as running."""
        if self._done(name)["finished"]:
            self.log(f"resumed: {what} was done")
            return self._restore(name, like)
        self.log(f"{what} ...")
        t0 = time.perf_counter()
        out = jax.block_until_ready(fn())
        self.run_s += time.perf_counter() - t0
        whole = to_host(out)
        self._save(name, name, whole, 1, True)
        return whole

    def sequence(self, name: str, what: str, segment: Callable[[Any, jax.Array], Any],
                 carry: Any, count: int, steps_each: int,
                 finished: Callable[[Any], bool] | None = None,
                 note: Callable[[Any], str] | None = None) -> Any:
        """`carry = segment(carry, i)` for i = 0 .. count - 1 (i is a traced int32, one
        program), stopping early once `finished(carry)`. The carry is checkpointed as
        item `name` after each segment; a resumed job restores it and goes on."""
        done = self._done(name)
        if done["pieces"]:
            carry = self._restore(name, carry)
            self.log(f"resumed after {what} {done['pieces']}/{count}")
        if done["finished"]:
            return carry
        self.log(f"compiling {what} ...")
        compiled = self.compile(segment, carry, jnp.int32(0), what=what)
        shown = progress(self.log, what, count, steps_each, done["pieces"])
        whole = carry
        try:
            for i in range(done["pieces"], count):
                carry, seconds = self._timed(what, compiled, carry, jnp.int32(i))
                whole = to_host(carry)   # itself, unless other processes hold parts of it
                stop = i + 1 == count or (finished is not None and finished(whole))
                self._save(name, name, whole, i + 1, stop)
                shown.tick(seconds, i, note(whole) if note else "")
                if stop:
                    break
        finally:
            shown.close()
        return whole   # whole on every process, for what the caller reads

    def blocks(self, name: str, what: str, fn: Callable[..., Any], shared: Any,
               rows: tuple[Any, ...], block_size: int, steps_each: int) -> Any:
        """`fn(shared, *rows)` over the rows (pytrees with one leading axis), in blocks of
        at most `block_size` rows padded to one shape (one program). Each block's output
        is checkpointed as item `name_b`. Returns the outputs as numpy, padding dropped."""
        n = jax.tree.leaves(rows)[0].shape[0]
        spans = split_blocks(n, block_size)
        size = spans[0][1] - spans[0][0]
        take = lambda lo, hi: pad_rows(jax.tree.map(lambda x: x[lo:hi], rows), size)  # noqa: E731
        first = self._done(name)["pieces"]
        outputs = []
        if first:  # the saved blocks' shapes, from tracing alone (only a resume needs them)
            like = jax.eval_shape(fn, shared, *take(*spans[0]))
            outputs = [self._restore(f"{name}_{b}", like) for b in range(first)]
            self.log(f"resumed after {what} {first}/{len(spans)}")
        if first < len(spans):
            self.log(f"compiling {what}s ({len(spans)} of {size} rows) ...")
            compiled = self.compile(fn, shared, *take(*spans[0]), what=what)
            shown = progress(self.log, what, len(spans), steps_each * size, first)
            try:
                for b in range(first, len(spans)):
                    out, seconds = self._timed(what, compiled, shared, *take(*spans[b]))
                    out = to_host(out)
                    self._save(name, f"{name}_{b}", out, b + 1, b + 1 == len(spans))
                    outputs.append(out)
                    shown.tick(seconds, b)
            finally:
                shown.close()
        parts = [jax.tree.map(lambda x, k=hi - lo: np.asarray(x)[:k], o)
                 for o, (lo, hi) in zip(outputs, spans, strict=True)]
        return jax.tree.map(lambda *xs: np.concatenate(xs), *parts)
