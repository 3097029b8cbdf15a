"""Programs traced once and loaded on the next run (`jax.export`): the runner's (a
job's) and the library's batched env steps (`loops.batched.jit_vmap`).

The persistent XLA cache (`compile_cache`) skips XLA's compile on a second run, but not
the tracing and lowering before it, which for the sweeps' vmapped, scanned MJX
programs is most of their compile time. Here each program the runner compiles is
exported (its StableHLO, serialised) beside the XLA cache, under a key made of
everything the program is a function of: the job's settings and package versions, the
program's name, its arguments' shapes and structure, mjxbal's own source files, the
XLA flags, the device count and every native model put on a device so far in the
process (`note_model`: a program closes over its env's model arrays, which a script may
change at run time, e.g. a patched loader sweeping a friction, without changing a source
file or a setting). The next run with the same key deserialises it and lowers only the
call, and XLA's compile is then a cache hit too.

The program is exported on its arguments' leaves and the output's structure kept
beside it (pickled), so that mjxbal's pytrees need no serialisation of their own; it is
called on as many devices as it was traced for, on replicated arguments (a program
whose arguments arrive split over the devices is traced as without the store). A
damaged or unreadable entry is traced anew and replaced. Several processes
(`jax.distributed`) do not use it."""
from __future__ import annotations

import hashlib
import json
import os
import pickle
import time
from functools import lru_cache
from typing import Any, Callable

import jax
from jax.sharding import NamedSharding, PartitionSpec

from mjxbal.batching import device_mesh
from mjxbal.files import atomic_write, folder_digest

ENV_SWITCH = "MJXBAL_EXPORTED"   # "0": trace every program, as without the store
_MODELS: set[str] = set()        # digests of the native models put on a device here


def note_model(digest: str) -> None:
    """Count a native model (`digest`: of its whole binary, `envs.base.put_model`) among
    what this process's programs may close over, for the keys of the programs compiled
    from now on."""
    _MODELS.add(digest)


def models_digest() -> str:
    """One hash of every model noted so far (the order they were put in aside)."""
    return hashlib.sha256("".join(sorted(_MODELS)).encode()).hexdigest()[:32]


@lru_cache(maxsize=1)
def source_digest() -> str:
    """A hash of mjxbal's own code and models (every .py and .xml file under the
    package): a changed file must not load a program traced from the old one."""
    package = os.path.dirname(os.path.abspath(__file__))   # this module sits at its top
    return folder_digest(package, (".py", ".xml"))


def for_job(stamp: dict[str, Any], xla_cache: str | None = None, models: bool = True
            ) -> "ProgramStore | None":
    """The store for a job (`stamp`: its settings and versions), beside the persistent
    XLA cache (`xla_cache`, else the one jax is configured with), when that cache is on;
    None when it is off, when the job runs on several processes, or when
    $MJXBAL_EXPORTED is 0. `models`: key its programs by the models put so far too (off
    only where the stamp holds the one env's arrays already)."""
    xla_cache = xla_cache or jax.config.jax_compilation_cache_dir
    if not xla_cache or os.environ.get(ENV_SWITCH, "1") == "0" or jax.process_count() > 1:
        return None
    return ProgramStore(stamp, xla_cache.rstrip(os.sep) + "-exported", models)


def storable(args: tuple) -> bool:
    """Whether the store can take a program called on `args`: it is called on
    replicated arguments, so not when an argument is already split over devices (a
    previous program's rows), where the program is traced as without the store."""
    for x in jax.tree.leaves(args):
        sharding = getattr(x, "sharding", None)
        if isinstance(x, jax.Array) and x.committed and len(sharding.device_set) > 1 \
                and not sharding.is_fully_replicated:
            return False
    return True


class ProgramStore:
    """Exported programs of one job (`stamp`: its settings and versions, JSON values)."""

    def __init__(self, stamp: dict[str, Any], folder: str, models: bool = True):
        self.folder = folder
        self.stamp = json.dumps(stamp, sort_keys=True, default=str)
        self.models = models   # whether the models put so far are part of each key

    def key(self, what: str, leaves: list[Any], in_tree: Any) -> str:
        """The program's key: what it is a function of (see the module)."""
        shapes = [(tuple(x.shape), str(x.dtype), bool(getattr(x, "weak_type", False)))
                  for x in leaves]
        # the treedef's pickle, not its repr: mjx keeps numpy arrays in its treedefs'
        # static fields, whose repr is an address
        tree = hashlib.sha256(pickle.dumps(in_tree)).hexdigest()
        text = json.dumps([self.stamp, what, shapes, tree, source_digest(),
                           os.environ.get("XLA_FLAGS", ""), jax.device_count(),
                           bool(jax.config.jax_enable_x64),
                           models_digest() if self.models else None])
        return hashlib.sha256(text.encode()).hexdigest()[:32]

    def compile(self, fn: Callable[..., Any], args: tuple, what: str
                ) -> tuple[Callable[..., Any], dict[str, float | bool]]:
        """`fn` compiled for `args` (called the same way, returning the same pytree),
        and the seconds of each phase: loaded or exported, lowered, compiled."""
        leaves, in_tree = jax.tree.flatten(args)
        path = os.path.join(self.folder, self.key(what, leaves, in_tree) + ".jaxexport")
        t0 = time.perf_counter()
        found = _load(path)
        if found is None:
            exported, out_tree = _export(fn, leaves, in_tree)
            entry = _save(path, bytes(exported.serialize()), out_tree)
            # used as loaded, so that this run's outputs are the next run's: a treedef
            # comes back from its pickle pickling differently, which the key of a
            # program called on this one's output would see
            exported, out_tree = jax.export.deserialize(bytearray(entry["program"])), \
                pickle.loads(entry["out_tree"])
        else:
            exported, out_tree = found
        t1 = time.perf_counter()
        shard = NamedSharding(device_mesh(exported.nr_devices), PartitionSpec())
        lowered = jax.jit(exported.call, in_shardings=shard, out_shardings=shard).lower(*leaves)
        t2 = time.perf_counter()
        compiled = lowered.compile()
        t3 = time.perf_counter()

        def call(*call_args: Any) -> Any:
            return jax.tree.unflatten(out_tree, compiled(*jax.tree.leaves(call_args)))

        phase = "load_s" if found is not None else "trace_s"
        return call, {phase: round(t1 - t0, 2), "lower_s": round(t2 - t1, 2),
                      "compile_s": round(t3 - t2, 2), "exported_before": found is not None}


def _export(fn: Callable[..., Any], leaves: list[Any], in_tree: Any) -> tuple[Any, Any]:
    """`fn` exported as a function of the arguments' leaves, and its output's treedef."""
    box: dict[str, Any] = {}

    def flat(*flat_args: Any) -> tuple:
        out = fn(*jax.tree.unflatten(in_tree, flat_args))
        out_leaves, box["tree"] = jax.tree.flatten(out)
        return tuple(out_leaves)

    specs = [jax.ShapeDtypeStruct(x.shape, x.dtype, weak_type=getattr(x, "weak_type", False))
             for x in leaves]
    exported = jax.export.export(jax.jit(flat))(*specs)
    return exported, box["tree"]


def _save(path: str, program: bytes, out_tree: Any) -> dict[str, bytes]:
    """Write the entry; returns it (the program's and the treedef's bytes)."""
    os.makedirs(os.path.dirname(path), exist_ok=True)
    entry = {"program": program, "out_tree": pickle.dumps(out_tree)}
    atomic_write(path, pickle.dumps(entry))
    return entry


@lru_cache(maxsize=1)
def _lapack_ready() -> None:
    """Lower one tiny Cholesky, which loads jaxlib's LAPACK kernels: they are loaded
    lazily, by lowering, so an exported program whose XLA executable then comes from
    the persistent cache would call them unloaded and crash (jax#29610)."""
    import jax.numpy as jnp

    jax.jit(jnp.linalg.cholesky).lower(jnp.eye(1, dtype=jnp.float32))


def _load(path: str) -> tuple[Any, Any] | None:
    """The stored program and output treedef, or None (absent, damaged, or written by
    another jax that cannot read it)."""
    try:
        with open(path, "rb") as f:
            entry = pickle.load(f)
        _lapack_ready()
        return jax.export.deserialize(bytearray(entry["program"])), pickle.loads(entry["out_tree"])
    except Exception:   # noqa: BLE001 (absent or unreadable: traced anew and replaced)
        return None
