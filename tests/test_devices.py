"""Spreading batches over devices changes no result: `sharded_vmap` and independent DQN
runs give the same counts and outcomes on one and on two (forced host) devices, and the
same values to float32 round-off (XLA compiles a device's share as its own program, and
its fusion choices may round differently: ~1e-7 in joint angles was seen). Batch sizes
that do not divide evenly are included. Runs in a subprocess, where the device count can
be set. Every robot's tiny run, learning included, is checked the same way end to end below
(for ars: the Q-learning loop, its shared table updated from a replicated copy of the
transitions, and greedy evaluation on two devices)."""
import json
import os
import subprocess
import sys
import textwrap

import pytest

SCRIPT = textwrap.dedent("""
    import functools, sys
    import jax, jax.numpy as jnp, numpy as np
    from mjxbal import devices
    from mjxbal.loops import dqn as dqn_loop
    from mjxbal.batching import sharded_vmap
    sys.path.insert(0, sys.argv[1])
    from test_dqn import ENV as PENDULUM, TASK, FAST

    assert len(jax.devices()) == 2, jax.devices()
    assert not devices.use_cpu_cores(), "XLA_FLAGS sets the count: left alone"
    assert devices.resolve(0) == 2 and devices.resolve(1) == 1
    try:
        devices.resolve(3)
        raise SystemExit("resolve(3) should fail")
    except ValueError:
        pass

    f = lambda x, y: {"s": jnp.sin(x).sum() + y, "v": x * y}
    x, y = jnp.arange(44.0).reshape(11, 4), jnp.linspace(0, 1, 11)
    want = jax.vmap(f)(x, y)
    for d in (1, 2):
        got = jax.jit(sharded_vmap(f, 3, d))(x, y)
        for k in want:
            np.testing.assert_array_equal(got[k], want[k])

    run = lambda key, eps0: dqn_loop.train_dqn(PENDULUM, FAST, key, TASK, num_steps=400,  # noqa: E731
                                               max_episodes=50, eps0=eps0)
    dqn = lambda d: jax.jit(sharded_vmap(run, 4, d))(jax.random.split(jax.random.key(0), 3),
                                                     jnp.ones(3))
    r1, r2 = dqn(1), dqn(2)
    np.testing.assert_array_equal(r1.episode_lengths, r2.episode_lengths)
    for a, b in zip(jax.tree.leaves(r1.online_params), jax.tree.leaves(r2.online_params)):
        np.testing.assert_allclose(a, b, rtol=1e-5, atol=1e-6)
    print("ok")
""")


@pytest.mark.slow
@pytest.mark.timeout(420)
def test_one_and_two_devices_give_the_same_numbers():
    env = dict(os.environ, XLA_FLAGS="--xla_force_host_platform_device_count=2")
    r = subprocess.run([sys.executable, "-c", SCRIPT, os.path.dirname(__file__)],
                       capture_output=True, text=True, timeout=400, env=env)
    assert r.returncode == 0, r.stderr[-3000:]
    assert r.stdout.strip().endswith("ok")


# Every robot's tiny run, learning included, at two chunk sizes and (but darwin) on one
# device against two (forced host) devices; nao's second run is two processes of one device
# each (`jax.distributed` over gloo on localhost), which shards its DQN runs over the two
# devices as one process with two would (ars, hoap2 and arm check that one; a third nao
# sweep would compile everything once more). The first run is also the robot's sweep end
# to end (`CHECKS`: its table and files), which no other test runs. XLA compiles without
# fused multiply-adds (`devices.exact_arithmetic`), so on one device every row is the same bits at any chunk
# size, and the tables, the training counts and the learned outcomes must be equal, not
# close. Darwin runs on one device both times: a program split over two devices rounds
# differently, and one of its hip learners in six parts from the other after ~150
# control steps (see `batching`). ars draws its training pushes from the staircase, whose
# levels follow every env's episodes wherever their physics ran.
RUNS = {
    "ars": (["mjxbal.sweep", "--robot", "ars", "--directions", "4", "--resolution", "8",
             "--max-impulse", "32", "--episodes", "3", "--envs", "8", "--seeds", "2",
             "--seed", "5", "--pushes", "staircase"], "--chunk", ("8", "3"), ("1", "2")),
    "nao": (["mjxbal.sweep", "--robot", "nao", "--directions", "2", "--resolution", "0.1",
             "--max-impulse", "0.2", "--seeds", "3", "--episodes", "3"], "--chunk", ("8", "2"),
            ("1", "processes")),
    "darwin": (["mjxbal.sweep", "--robot", "darwin", "--seeds", "3", "--trials", "2",
                "--directions", "2", "--resolution", "0.5", "--max-impulse", "1.0"],
               "--chunk", ("8", "2"), ("1", "1")),
    "hoap2": (["mjxbal.sweep", "--robot", "hoap2", "--directions", "2", "--resolution", "1.0",
               "--max-impulse", "2.0", "--horizon", "0.5"], "--chunk", ("8", "3"), ("1", "2")),
    "arm": (["mjxbal.experiments", "arm", "--parts", "hammer", "--seeds", "3", "--episodes",
             "40", "--train-steps", "6000"], None, (None, None), ("1", "2")),
}


def _sweep_rows(out, controllers):
    """The sweep's rows, checked to carry an impulse per controller."""
    rows = json.loads((out / "sweep.json").read_text())["rows"]
    assert len(rows) == 2 and {f"{c}_impulse" for c in controllers} <= set(rows[0])
    for f in ("sweep.csv", "polar.png", "survival.png"):
        assert (out / f).stat().st_size > 0
    return rows


def _darwin_sweep(out):
    _sweep_rows(out, ("gait", "rl"))
    assert (out / "learning.png").stat().st_size > 0


def _hoap2_sweep(out):
    _sweep_rows(out, ("ankle", "ankle_hip", "ankle_rns"))


def _nao_sweep(out):
    """Three controllers on the tiny grid, no physics gone non-finite, and the default
    sole's asymmetry: flat ahead of its peak and sharply curved behind it, a small push
    forward (0 deg) rolls the robot onto the side where it rests, arms still; the same
    push backward (180 deg) tips it over."""
    rows = _sweep_rows(out, ("arms_still", "adhoc", "dqn"))
    for row in rows:
        assert {row[f"{c}_impulse"] for c in ("arms_still", "adhoc", "dqn")} <= {0.0, 0.1, 0.2}
    meta = json.loads((out / "sweep.json").read_text())["meta"]
    assert meta["dqn_train_episodes_per_seed"] == [3, 3, 3] and meta["physics_steps"] > 0
    assert meta["nonfinite_episodes"] == {"arms_still": 0, "adhoc": 0, "dqn": 0}
    forward, backward = (row["arms_still_impulse"] for row in rows)
    assert forward > 0.0 and backward == 0.0


CHECKS = {"darwin": _darwin_sweep, "hoap2": _hoap2_sweep, "nao": _nao_sweep}   # on run 0
TIMINGS = ("wall", "compile", "per_s", "timings", "programs", "versions")
SETTINGS = {"devices", "processes", "chunk"}


def _kept(key):
    return not (key.endswith("_s") or key in SETTINGS or any(w in key for w in TIMINGS))


def _stable(tree):
    """The result without its timings and the settings that name devices or chunks."""
    if isinstance(tree, dict):
        return {k: _stable(v) for k, v in tree.items() if _kept(k)}
    if isinstance(tree, list):
        return [_stable(x) for x in tree]
    return tree


def _result(out):
    files = sorted(p for p in out.glob("*.json") if p.name != "readings.json")
    return {p.name: _stable(json.loads(p.read_text())) for p in files}


@pytest.mark.slow
@pytest.mark.timeout(1500)
@pytest.mark.parametrize("robot", list(RUNS))
def test_a_tiny_run_gives_one_result_across_chunk_sizes_and_devices(robot, tmp_path):
    args, chunk_flag, chunks, device_counts = RUNS[robot]
    env = dict(os.environ, XLA_FLAGS="--xla_force_host_platform_device_count=2")
    found = []
    for i, (devices, chunk) in enumerate(zip(device_counts, chunks, strict=True)):
        out = tmp_path / f"run{i}"
        extra = [chunk_flag, chunk] if chunk_flag else []
        if devices == "processes":
            _two_processes([*args, *extra], out)
        else:
            r = subprocess.run([sys.executable, "-m", *args, *extra, "--devices", devices,
                                "--out", str(out)], capture_output=True, text=True,
                               timeout=1400, env=env)
            assert r.returncode == 0, r.stderr[-3000:]
        found.append(_result(out))
    if robot in CHECKS:
        CHECKS[robot](tmp_path / "run0")
    assert found[0] == found[1]


def _two_processes(args, out):
    """`args` run as two processes of one device each; returns the folder written."""
    from test_cluster import free_port

    port = free_port()
    procs = [subprocess.Popen([sys.executable, "-m", *args, "--out", str(out), "--coordinator",
                               f"localhost:{port}", "--num-processes", "2", "--process-id",
                               str(i)], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
             for i in (1, 0)]
    try:
        results = [p.communicate(timeout=800) for p in procs]
    finally:
        for p in procs:
            p.kill()
    assert [p.returncode for p in procs] == [0, 0], [r[1][-2000:] for r in results]
    assert json.loads((out / "sweep.json").read_text())["meta"]["processes"] == 2
    return out


@pytest.mark.timeout(60)
def test_xla_flags_are_tried_only_beyond_mjxbals_own(monkeypatch):
    """mjxbal's own flags need no child process; a flag XLA knows passes; one it does
    not is named in the refusal (`devices.xla_flags_problem`)."""
    from mjxbal import devices
    monkeypatch.setenv("XLA_FLAGS", f"--xla_force_host_platform_device_count=2 {devices.EXACT_FLAG}")
    monkeypatch.setattr(devices.subprocess, "run", None)   # would fail if it ran
    assert devices.xla_flags_problem() is None
    monkeypatch.undo()
    monkeypatch.setenv("XLA_FLAGS", "--xla_cpu_multi_thread_eigen=false")
    assert devices.xla_flags_problem() is None
    monkeypatch.setenv("XLA_FLAGS", "--xla_cpu_multi_thread_eigen=false --xla_no_such_flag=1")
    assert "--xla_no_such_flag=1" in devices.xla_flags_problem()
