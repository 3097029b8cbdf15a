"""Checkpoints of a running sweep: each finished piece of work (a training segment, an
evaluated block of pushes) is saved with orbax under `<out>/.checkpoint/`, and a small
`progress.json` (written atomically) says which pieces are done and with which settings,
so that `--resume` continues an interrupted sweep without redoing finished work."""
from __future__ import annotations

import json
import math
import os
import shutil
from typing import Any

import jax
import jax.numpy as jnp

from mjxbal.sweep.output import atomic_write


class SettingsMismatch(Exception):
    """The checkpoint on disk was made by a sweep with other settings."""


class SweepCheckpoint:
    def __init__(self, folder: str, settings: dict[str, Any], resume: bool):
        import orbax.checkpoint as ocp

        self.folder = os.path.abspath(folder)
        self.settings = settings
        self._ckpt = ocp.StandardCheckpointer()
        progress_path = os.path.join(self.folder, "progress.json")
        self.progress: dict[str, Any] = {}
        if resume and os.path.exists(progress_path):
            with open(progress_path) as f:
                saved = json.load(f)
            if saved.get("settings") != settings:
                raise SettingsMismatch(
                    f"the checkpoint in {self.folder} was made with other settings; "
                    "rerun without --resume to start over")
            self.progress = saved.get("done", {})
        else:
            shutil.rmtree(self.folder, ignore_errors=True)
        os.makedirs(self.folder, exist_ok=True)

    def get(self, name: str, default: Any = None) -> Any:
        return self.progress.get(name, default)

    def save(self, name: str, tree: Any, **done: Any) -> None:
        """Save `tree` as item `name` and record `done` (JSON values) as finished."""
        leaves = jax.tree.leaves(tree)
        # orbax refuses zero-size arrays (mjx.Data has some); they carry no data anyway
        flat = {f"leaf_{i:04d}": x for i, x in enumerate(leaves) if x.size}
        self._ckpt.save(os.path.join(self.folder, name), flat, force=True)
        self._ckpt.wait_until_finished()
        self.progress.update(done)
        payload = {"settings": self.settings, "done": self.progress}
        atomic_write(os.path.join(self.folder, "progress.json"),
                     json.dumps(payload, indent=1).encode())

    def restore(self, name: str, like: Any) -> Any:
        """Item `name`, restored into the structure, shapes and dtypes of `like`."""
        leaves, treedef = jax.tree.flatten(like)
        abstract = {f"leaf_{i:04d}": jax.ShapeDtypeStruct(x.shape, x.dtype)
                    for i, x in enumerate(leaves) if math.prod(x.shape)}
        flat = self._ckpt.restore(os.path.join(self.folder, name), abstract)
        return jax.tree.unflatten(treedef, [
            flat.get(f"leaf_{i:04d}", jnp.zeros(x.shape, x.dtype)) for i, x in enumerate(leaves)])

    def remove(self) -> None:
        shutil.rmtree(self.folder, ignore_errors=True)
