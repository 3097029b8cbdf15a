"""A compiled program's time, XLA op by XLA op: where a step's microseconds go below the
stage level (which Hessian product, which loop, which factorisation).

The program is run under `jax.profiler.trace`, which records every op (thunk) XLA:CPU
executes; each op's recorded time is summed over the runs and named by the JAX
operation it came from, read from the compiled HLO's metadata. A loop's time includes
its body's ops, which are listed too, so the rows may sum to more than the program.
"""
from __future__ import annotations

import collections
import glob
import gzip
import json
import re
import tempfile
from typing import Any, Callable

import jax

_INSTRUCTION = re.compile(r"^\s*(?:ROOT )?%([\w.\-]+) = (.*)$", re.MULTILINE)
_OP_NAME = re.compile(r"metadata=\{op_name=\"([^\"]*)\"")


def sources(hlo_text: str) -> dict[str, str]:
    """Each instruction of compiled HLO text -> the JAX operation it came from ("" where
    the HLO does not say)."""
    named = {}
    for name, rest in _INSTRUCTION.findall(hlo_text):
        found = _OP_NAME.search(rest)
        named[name] = re.sub(r"^jit\([^/]*\)/", "", found.group(1)) if found else ""
    return named


def op_seconds(run: Callable[[], Any], repeats: int) -> dict[str, float]:
    """Seconds each traced event took per call of `run` (XLA's ops and the runtime's
    own events), averaged over `repeats` traced calls after one untraced."""
    jax.block_until_ready(run())
    with tempfile.TemporaryDirectory() as folder:
        with jax.profiler.trace(folder, create_perfetto_trace=True):
            for _ in range(repeats):
                jax.block_until_ready(run())
        found = glob.glob(f"{folder}/**/*.trace.json.gz", recursive=True)
        if not found:
            raise RuntimeError("jax.profiler wrote no trace: the op profile needs it")
        with gzip.open(found[0]) as f:
            events = json.load(f)
    events = events["traceEvents"] if isinstance(events, dict) else events
    total: collections.Counter = collections.Counter()
    for e in events:
        if e.get("ph") == "X":
            total[e["name"]] += e.get("dur", 0) * 1e-6 / repeats
    return dict(total)


def heaviest(compiled: Any, args: tuple, per: int, repeats: int = 5,
             top: int = 15) -> list[dict[str, Any]]:
    """The `top` ops of `compiled(*args)` (a `jax.jit(...).lower(...).compile()`) by
    time, each as {op, us (per `per`, e.g. worlds), source}, from `op_seconds`: only
    the program's own instructions, not the runtime's events."""
    named = sources(compiled.as_text())
    spent = op_seconds(lambda: compiled(*args), repeats)
    ours = sorted((op for op in spent if op in named), key=lambda op: -spent[op])[:top]
    return [{"op": op, "us": spent[op] / per * 1e6, "source": named[op]} for op in ours]


def table(title: str, rows: list[dict[str, Any]]) -> str:
    """The heaviest ops as printed: µs, the XLA op, the JAX operation behind it."""
    lines = [title, f"{'µs':>8}  {'XLA op':<34}JAX operation"]
    lines += [f"{r['us']:>8.2f}  {r['op']:<34}{r['source']}" for r in rows]
    return "\n".join(lines)
