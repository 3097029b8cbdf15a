"""The runner's store of exported programs (`mjxbal.exported`): a program loaded from it
gives the freshly traced program's bits, on its pytrees and over several devices; its
key tells settings and shapes apart; a damaged entry is traced anew; the switch and the
absent XLA cache turn it off; and a job run twice through it writes the same table."""
import os

import jax
import jax.numpy as jnp
import jax.scipy.linalg
import numpy as np
import pytest
from flax import struct

from mjxbal import batching, exported
from mjxbal.exported import ProgramStore


@struct.dataclass
class Carry:
    x: jax.Array
    count: jax.Array
    label: str = struct.field(pytree_node=False, default="carry")


def _program(carry: Carry, k: jax.Array) -> dict:
    """Rows over the devices, a LAPACK solve in each row (the kernels a loaded program
    must find loaded), a pytree in and out."""
    def row(x):
        a = jnp.outer(x, x) + 3.0 * jnp.eye(x.shape[0])
        return jax.scipy.linalg.cho_solve(jax.scipy.linalg.cho_factor(a), x) * k
    y = batching.sharded_vmap(row, 2)(carry.x)
    return {"carry": carry.replace(x=y, count=carry.count + 1), "total": y.sum()}


def _args(rows: int = 4):
    x = jnp.asarray(np.random.default_rng(0).normal(size=(rows, 3)), jnp.float32)
    return Carry(x=x, count=jnp.int32(0)), jnp.float32(2.0)


def test_loaded_program_gives_the_traced_programs_bits(tmp_path):
    store = ProgramStore({"job": "toy"}, str(tmp_path))
    args = _args()
    expected = jax.jit(_program)(*args)
    first, phases = store.compile(_program, args, "toy")
    assert not phases["exported_before"] and "trace_s" in phases
    second, phases = store.compile(_program, args, "toy")
    assert phases["exported_before"] and "load_s" in phases
    for out in (first(*args), second(*args)):
        assert jax.tree.structure(out) == jax.tree.structure(expected)
        for a, b in zip(jax.tree.leaves(out), jax.tree.leaves(expected), strict=True):
            np.testing.assert_array_equal(a, b)
        assert out["carry"].label == "carry"


def test_arguments_split_over_devices_are_not_for_the_store():
    args = _args()
    assert exported.storable(args)
    if len(jax.devices()) < 2:
        pytest.skip("one device: nothing is split")
    from jax.sharding import NamedSharding, PartitionSpec
    mesh = batching.device_mesh(2)
    split = jax.device_put(args[0].x, NamedSharding(mesh, PartitionSpec("rows")))
    whole = jax.device_put(args[0].x, NamedSharding(mesh, PartitionSpec()))
    assert not exported.storable((args[0].replace(x=split), args[1]))
    assert exported.storable((args[0].replace(x=whole), args[1]))


def test_key_tells_settings_and_shapes_apart(tmp_path):
    args = _args()
    leaves, tree = jax.tree.flatten(args)
    one = ProgramStore({"episodes": 4}, str(tmp_path))
    keys = {one.key("toy", leaves, tree), one.key("other", leaves, tree),
            ProgramStore({"episodes": 5}, str(tmp_path)).key("toy", leaves, tree),
            one.key("toy", *jax.tree.flatten(_args(rows=6)))}
    assert len(keys) == 4
    assert one.key("toy", leaves, tree) == ProgramStore({"episodes": 4}, "elsewhere").key(
        "toy", *jax.tree.flatten(_args()))


def test_damaged_entry_is_traced_anew(tmp_path):
    store = ProgramStore({"job": "toy"}, str(tmp_path))
    args = _args()
    store.compile(_program, args, "toy")
    (entry,) = os.listdir(tmp_path)
    with open(tmp_path / entry, "wb") as f:
        f.write(b"not a program")
    call, phases = store.compile(_program, args, "toy")
    assert not phases["exported_before"]
    np.testing.assert_array_equal(call(*args)["total"], jax.jit(_program)(*args)["total"])
    _, phases = store.compile(_program, args, "toy")
    assert phases["exported_before"]


def test_store_only_with_the_xla_cache_and_not_switched_off(monkeypatch):
    assert exported.for_job({}, "/tmp/some-cache").folder == "/tmp/some-cache-exported"
    monkeypatch.setenv(exported.ENV_SWITCH, "0")
    assert exported.for_job({}, "/tmp/some-cache") is None
    monkeypatch.delenv(exported.ENV_SWITCH)
    if not jax.config.jax_compilation_cache_dir:
        assert exported.for_job({}) is None


def test_programs_are_keyed_by_the_packages_own_files_only(monkeypatch):
    """The source digest walks the mjxbal package (its code and its models), not the
    checkout around it: editing a test or an experiment script, or a venv inside the
    checkout, must not retire the stored programs, and an installed mjxbal must not hash
    all of site-packages."""
    import mjxbal
    walked = []
    monkeypatch.setattr(exported, "folder_digest", lambda folder, suffixes: walked.append(
        (folder, suffixes)) or "digest")
    exported.source_digest.cache_clear()
    try:
        exported.source_digest()
    finally:
        exported.source_digest.cache_clear()
    (folder, suffixes), = walked
    assert os.path.samefile(folder, os.path.dirname(mjxbal.__file__))
    assert os.path.isfile(os.path.join(folder, "assets", "arm.xml")) and ".xml" in suffixes


def test_a_model_changed_at_run_time_keys_the_jobs_programs_apart(tmp_path):
    """A job's programs close over its envs' model arrays: a native model put changed (a
    friction, as a script's patched loader would) changes the key of every program
    compiled after it, so a program exported for the unchanged model is not loaded;
    the same model put again changes nothing. The library's batched steps, whose stamp
    holds their env's arrays, are keyed without it."""
    import mujoco

    from mjxbal.envs import base

    m = mujoco.MjModel.from_xml_string('<mujoco><worldbody><geom size="0.1"/></worldbody></mujoco>')
    job = ProgramStore({"job": "toy"}, str(tmp_path))
    library = ProgramStore({"job": "toy"}, str(tmp_path), models=False)
    leaves, tree = jax.tree.flatten(_args())
    keys = lambda: (job.key("toy", leaves, tree), library.key("toy", leaves, tree))  # noqa: E731
    base.put_model(m)
    before = keys()
    base.put_model(m)
    assert keys() == before
    m.geom_friction[0, 0] = 0.3
    base.put_model(m)
    after = keys()
    assert after[0] != before[0] and after[1] == before[1]


@pytest.mark.slow
def test_a_sweep_run_twice_loads_its_programs_for_the_same_table(tmp_path, python):
    """The same small `ars` sweep twice: tracing and exporting, then loading; one table,
    and the second run loaded both programs. (A loaded program's bits are the traced
    program's: the tests above; the switch that turns the store off: above too.)"""
    import json
    import subprocess

    flags = ["--robot", "ars", "--directions", "4", "--max-impulse", "12", "--resolution", "4",
             "--envs", "16", "--seeds", "1", "--episodes", "1", "--quiet"]
    env = dict(os.environ, JAX_COMPILATION_CACHE_DIR=str(tmp_path / "xla"))
    env[exported.ENV_SWITCH] = "1"
    tables, phases = [], []
    for name in ("first", "second"):
        out = tmp_path / name
        subprocess.run([python, "-m", "mjxbal.sweep", *flags, "--out", str(out)], check=True,
                       env=env, capture_output=True)
        tables.append((out / "sweep.csv").read_text())
        phases.append(json.loads((out / "sweep.json").read_text())["meta"]["compile_s_by_program"])
    assert tables[0] == tables[1]
    assert all(not p["exported_before"] for p in phases[0].values())
    assert all(p["exported_before"] for p in phases[1].values())
