"""Checkpoints of a running job: each finished piece of work (a training segment, an
evaluated block, a segment of a DQN group) is saved with orbax under `<out>/.checkpoint/`,
and a small `progress.json` (written atomically) says which pieces are done, with which
settings, which versions and which mjxbal code (the digest of the package's files), so
that a resumed job continues without redoing finished work, and never mixes pieces that
two versions of the code computed. A checkpoint that cannot be used (other settings,
versions or code, a damaged file) raises `CheckpointError` with a one-line reason, never
a half-restored state."""
from __future__ import annotations

import json
import math
import os
import re
import shutil
import uuid
from typing import Any

import jax
import jax.numpy as jnp
import numpy as np

from mjxbal.command import Refused
from mjxbal.exported import source_digest
from mjxbal.files import atomic_write, folder_digest

CODE_KEY = "mjxbal source"   # the package files' digest, among a checkpoint's versions


class CheckpointError(Refused):
    """The checkpoint on disk cannot be resumed from (one-line reason)."""


def digest(folder: str) -> str:
    """A hash of every file under `folder` (names and contents), to tell a damaged item
    before orbax reads it: orbax's own failures arrive as logged tracebacks."""
    return folder_digest(folder)


def _load_progress(path: str) -> dict[str, Any]:
    try:
        with open(path) as f:
            saved = json.load(f)
    except (OSError, ValueError) as e:
        raise CheckpointError(f"cannot read {path} ({type(e).__name__}); "
                              "rerun without --resume to start over") from None
    if not isinstance(saved, dict) or not isinstance(saved.get("done"), dict):
        raise CheckpointError(f"{path} is not an mjxbal checkpoint; rerun without --resume")
    return saved


def _what_differs(what: str, saved: Any, now: dict[str, Any]) -> str:
    """`what` for the refusal: "settings", "versions", or the code when only the
    package's files changed (a checkpoint from before the digest was kept counts)."""
    if what == "versions" and isinstance(saved, dict):
        rest = {k: v for k, v in saved.items() if k != CODE_KEY}
        if rest == {k: v for k, v in now.items() if k != CODE_KEY}:
            return "mjxbal code (a file of the package changed since it was saved)"
    return what


def _on_host(x: Any) -> Any:
    """A leaf as orbax should get it: a numpy array. Given a device array split over
    devices, orbax gathers each replica's slice with a jitted slice, compiled once per
    shape (2-3 s of a sweep's first save). PRNG keys stay jax arrays (numpy has no key
    dtype; orbax saves them with their implementation)."""
    if isinstance(x, jax.Array) and jax.dtypes.issubdtype(x.dtype, jax.dtypes.prng_key):
        return x
    return np.asarray(x)


class Checkpoint:
    """The pieces of one job saved so far. `settings` and `versions` (JSON values; the
    package's source digest is added to the versions) must match for a resume; without
    `resume` any old checkpoint is cleared."""

    def __init__(self, folder: str, settings: dict[str, Any], versions: dict[str, str],
                 resume: bool):
        import orbax.checkpoint as ocp

        # In a multi-process job only process 0 writes; every process reads its own copy
        # (orbax otherwise waits for all processes at each save and restore).
        me, self.writer = jax.process_index(), jax.process_index() == 0
        solo = ocp.options.MultiprocessingOptions(primary_host=me, active_processes={me})
        self.folder = os.path.abspath(folder)
        # as JSON gives it back (tuples become lists), so that a resume compares like with like
        versions = versions | {CODE_KEY: source_digest()}
        self.stamp = json.loads(json.dumps({"settings": settings, "versions": versions}))
        self._ckpt = ocp.StandardCheckpointer(multiprocessing_options=solo) \
            if jax.process_count() > 1 else ocp.StandardCheckpointer()
        self.done: dict[str, Any] = {}
        self.digests: dict[str, str] = {}
        self.dirs: dict[str, str] = {}   # item -> the folder holding its latest save
        progress = os.path.join(self.folder, "progress.json")
        if resume and os.path.exists(progress):
            saved = _load_progress(progress)
            for what in ("settings", "versions"):
                if saved.get(what) != self.stamp[what]:
                    raise CheckpointError(
                        f"the checkpoint in {self.folder} was made with other "
                        f"{_what_differs(what, saved.get(what), self.stamp[what])}; "
                        "rerun without --resume to start over")
            self.done = saved["done"]
            self.digests = saved.get("digests", {})
            self.dirs = saved.get("dirs", {})
        elif self.writer:
            shutil.rmtree(self.folder, ignore_errors=True)
        os.makedirs(self.folder, exist_ok=True)

    def get(self, name: str, default: Any = None) -> Any:
        return self.done.get(name, default)

    def _path(self, name: str) -> str:
        return os.path.join(self.folder, re.sub(r"[^A-Za-z0-9_.-]+", "_", name))

    def save(self, name: str, tree: Any, **done: Any) -> None:
        """Save `tree` as item `name`, then record `done` (JSON values) as finished.

        Each save goes to a new folder, and progress.json (written atomically) switches
        to it only once it is complete; the previous save is deleted after that. A kill
        at any moment leaves progress.json naming a complete save, so a resume goes on
        from the last recorded piece. In a multi-process job only process 0 writes
        (`tree` must then be whole on it: `cluster.to_host`); the others only count."""
        if not self.writer:
            self.done.update(done)
            return
        # orbax refuses zero-size arrays (mjx.Data has some); they carry no data anyway
        flat = {f"leaf_{i:04d}": _on_host(x) for i, x in enumerate(jax.tree.leaves(tree))
                if x.size}
        previous = self.dirs.get(name)
        fresh = f"{os.path.basename(self._path(name))}@{uuid.uuid4().hex[:12]}"
        self._ckpt.save(os.path.join(self.folder, fresh), flat)
        self._ckpt.wait_until_finished()
        self.digests[name] = digest(os.path.join(self.folder, fresh))
        self.dirs[name] = fresh
        self.done.update(done)
        payload = self.stamp | {"done": self.done, "digests": self.digests, "dirs": self.dirs}
        atomic_write(os.path.join(self.folder, "progress.json"),
                     json.dumps(payload, indent=1).encode())
        if previous:
            shutil.rmtree(os.path.join(self.folder, previous), ignore_errors=True)

    def restore(self, name: str, like: Any) -> Any:
        """Item `name`, restored into the structure, shapes and dtypes of `like`."""
        path = os.path.join(self.folder, self.dirs.get(name, os.path.basename(self._path(name))))
        if not os.path.isdir(path) or digest(path) != self.digests.get(name):
            raise CheckpointError(f"{name!r} in {self.folder} is missing or damaged; "
                                  "rerun without --resume")
        leaves, treedef = jax.tree.flatten(like)
        abstract = {f"leaf_{i:04d}": jax.ShapeDtypeStruct(x.shape, x.dtype)
                    for i, x in enumerate(leaves) if math.prod(x.shape)}
        try:
            flat = self._ckpt.restore(path, abstract)
            restored = [flat.get(f"leaf_{i:04d}", jnp.zeros(x.shape, x.dtype))
                        for i, x in enumerate(leaves)]
            bad = [k for k, v in abstract.items()
                   if tuple(flat[k].shape) != v.shape or flat[k].dtype != v.dtype]
        except Exception as e:  # orbax and tensorstore raise many kinds on a damaged item
            raise CheckpointError(f"cannot restore {name!r} from {self.folder} "
                                  f"({type(e).__name__}); rerun without --resume") from None
        if bad:
            raise CheckpointError(f"{name!r} in {self.folder} does not fit this job; "
                                  "rerun without --resume")
        return jax.tree.unflatten(treedef, restored)

    def remove(self) -> None:
        if self.writer:
            shutil.rmtree(self.folder, ignore_errors=True)
