"""The sweep's command line: bad input gets one line and exit code 2; a tiny sweep
runs end to end and writes its three files."""
import csv
import json
import os
import shutil
import subprocess
import sys

import numpy as np
import pytest

from mjxbal.envs import capture
from mjxbal.runner import grid


def run_sweep(*args, timeout=60, env=None):
    return subprocess.run([sys.executable, "-m", "mjxbal.sweep", *args],
                          capture_output=True, text=True, timeout=timeout,
                          env=None if env is None else {**os.environ, **env})


@pytest.mark.parametrize("args", [
    ["--robot", "nosuchbot"],
    ["--resolution", "0"],
    ["--resolution", "-1"],
    ["--directions", "0"],
    ["--episodes", "0"],
    ["--max-impulse", "0.5", "--resolution", "1"],
    ["--out", "/proc/mjxbal-cannot-write-here"],
    ["--directions", "many"],
    ["--max-impulse", "1e9"],                       # a grid that cannot fit in memory
    ["--robot", "nao", "--max-impulse", "1e12"],
    ["--devices", "99"],                            # more devices than the host gives
    ["--robot", "nao", "--envs", "8"],              # another robot's flag
    ["--bins", "9", "--policy", "per-push"],        # Q-tables that cannot fit
    ["--controllers", "ars,ppo"],                   # no baseline to take the ratio to
    ["--controllers", "baseline,ars,ppo", "--policy", "per-push"],
    ["--controllers", "baseline,ars,sac"],
])
def test_bad_input_is_one_line_and_exit_2(args, tmp_path):
    if "--out" not in args:
        args = args + ["--out", str(tmp_path)]
    r = run_sweep(*args)
    assert r.returncode == 2, r.stderr
    lines = [ln for ln in r.stderr.splitlines() if ln.strip()]
    assert len(lines) == 1 and "Traceback" not in r.stderr, r.stderr
    assert "error:" in lines[0]


def test_unwritable_out_below_a_file(tmp_path):
    blocker = tmp_path / "file"
    blocker.write_text("x")
    r = run_sweep("--out", str(blocker / "sub"))
    assert r.returncode == 2 and "cannot write" in r.stderr and "Traceback" not in r.stderr


def test_largest_survived_stops_at_the_first_failure():
    survived = np.array([[1, 1, 0, 1], [0, 1, 1, 1], [1, 1, 1, 1]])
    imps = np.array([1.0, 2.0, 3.0, 4.0])
    np.testing.assert_array_equal(grid.largest_survived(survived, imps), [2.0, 0.0, 4.0])
    np.testing.assert_array_equal(grid.survived_above_first_failure(survived), [1, 3, 0])
    np.testing.assert_allclose(grid.impulses(0.5, 2.0), [0.5, 1.0, 1.5, 2.0])
    np.testing.assert_allclose(grid.directions(4), [0.0, 90.0, 180.0, 270.0])


TINY = ["--robot", "ars", "--directions", "4", "--resolution", "8", "--max-impulse", "32",
        "--episodes", "3", "--envs", "8", "--seeds", "2", "--seed", "3", "--chunk", "8"]
ONE_DEVICE = ["--devices", "1"]  # the CLI's default is every core; these runs share programs


def test_capture_point_geometry():
    square = capture.convex_hull(np.array([[1, 1], [-1, 1], [-1, -1], [1, -1], [0, 0.5]]))
    assert len(square) == 4
    assert capture.distance_to_edge(square, np.zeros(2), 0.0) == pytest.approx(1.0)
    assert capture.distance_to_edge(square, np.zeros(2), np.pi / 4) == pytest.approx(np.sqrt(2))
    assert capture.distance_to_edge(square, np.array([0.5, 0.0]), np.pi) == pytest.approx(1.5)


@pytest.fixture(scope="module")
def tiny_full(tmp_path_factory):
    """One uninterrupted tiny sweep on one device, shared by the tests below."""
    out = tmp_path_factory.mktemp("full") / "ars"
    r = run_sweep(*TINY, *ONE_DEVICE, "--out", str(out), timeout=400)
    assert r.returncode == 0, r.stderr[-2000:]
    assert "on 1 device" in r.stderr
    return out, r


def rows(out):
    return json.loads((out / "sweep.json").read_text())["rows"]


@pytest.mark.timeout(420)
def test_tiny_sweep_end_to_end(tiny_full):
    out, r = tiny_full
    for name in ("sweep.csv", "sweep.json", "polar.png", "survival.png", "learning.png"):
        assert (out / name).stat().st_size > 0
    with open(out / "learning.csv") as f:   # a fall fraction per training segment
        curve = list(csv.DictReader(f))
    assert len(curve) == 3
    assert all(0.0 <= float(r["fraction (all learners)"]) <= 1.0 for r in curve), curve
    payload = json.loads((out / "sweep.json").read_text())
    assert payload["robot"] == "ars" and len(payload["rows"]) == 4
    row = payload["rows"][0]
    assert row["direction_deg"] == 0.0
    assert {"baseline_impulse", "ars_impulse"} <= set(row)
    # a 70 kg adult on flat feet: some push is survived, and never more than the
    # capture-point bound of an inverted pendulum on the same feet allows
    for row_ in payload["rows"]:
        assert 8.0 <= row_["baseline_impulse"] <= row_["capture_point_bound"]
    meta = payload["meta"]
    assert meta["seed"] == 3 and meta["env_steps"] > 0 and meta["train_episodes"] > 0
    assert meta["physics_steps_per_s"] > 0
    assert meta["nonfinite_episodes"] == {"baseline": 0, "ars": 0}
    # the learners' tables cannot tell left from right: 90 and 270 degrees alike, per seed
    left, right = payload["rows"][1], payload["rows"][3]
    assert len(left["ars_impulse_per_seed"]) == 2 == meta["learners"]
    assert left["ars_impulse_per_seed"] == right["ars_impulse_per_seed"]
    assert meta["mirror_mismatches"] == 0
    header = (out / "sweep.csv").read_text().splitlines()[0].split(",")
    assert header[:3] == ["direction_deg", "baseline_impulse", "ars_impulse"]
    assert "ars" in r.stdout and "ratio" in r.stdout
    assert not [f for f in os.listdir(out) if f.startswith(".tmp-")], "no temp files left"


@pytest.mark.slow  # the cell's own program: another compile
@pytest.mark.timeout(300)
def test_a_clip_replays_the_sweeps_own_cell(tiny_full):
    """`python -m mjxbal.render --from`: the sweep's controllers on one of its cells,
    replayed by its compiled code, give the outcome the sweep recorded; 10 frames."""
    out, _ = tiny_full
    clip = out / "clip.gif"
    r = subprocess.run([sys.executable, "-m", "mjxbal.render", "--from", str(out / "sweep.json"),
                        "--direction", "90", "--impulse", "32", "--frames", "10",
                        "--size", "160x128", "--out", str(clip)],
                       capture_output=True, text=True, timeout=280,
                       env={**os.environ, "MUJOCO_GL": "egl"})
    assert r.returncode == 0, r.stderr[-2000:]
    assert "note:" not in r.stderr, "the replay found what the sweep found"
    survived = rows(out)[1]["baseline_impulse"] >= 32
    assert ("lower body only (arms held): survived" in r.stdout) == survived, r.stdout
    from mjxbal.render import video
    shots = video.read(str(clip))
    assert len(shots) == 10
    assert np.abs(shots[0].astype(int) - shots[-1].astype(int)).mean() > 0.5


def kill_when(out, marker, *args):
    """Start a sweep and kill it (SIGKILL) once `marker` appears on its stderr."""
    proc = subprocess.Popen([sys.executable, "-m", "mjxbal.sweep", *args, "--out", str(out)],
                            stderr=subprocess.PIPE, stdout=subprocess.DEVNULL, text=True)
    try:
        for line in proc.stderr:
            if marker in line:
                proc.kill()
                break
    finally:
        proc.kill()
        proc.wait(timeout=60)


@pytest.mark.slow  # three more sweeps (the runner's resume is test_runner's, in the default run)
@pytest.mark.timeout(600)
def test_killed_sweep_resumes_to_the_same_table(tmp_path, tiny_full):
    """Kill a sweep after its second training segment, resume it, and get the table of
    an uninterrupted run with the same seed, bit for bit, without redoing training."""
    full, cut = tiny_full[0], tmp_path / "cut"
    kill_when(cut, "train segment 2/3", *TINY, *ONE_DEVICE)
    progress = json.loads((cut / ".checkpoint" / "progress.json").read_text())
    assert progress["done"]["train"] == {"pieces": 2, "finished": False}
    assert not (cut / "sweep.json").exists()

    r = run_sweep(*TINY[:-2], "--chunk", "4", *ONE_DEVICE, "--out", str(cut), "--resume",
                  timeout=120)
    assert r.returncode == 2 and "other settings" in r.stderr, r.stderr[-2000:]

    r = run_sweep(*TINY, *ONE_DEVICE, "--out", str(cut), "--resume", timeout=400)
    assert r.returncode == 0, r.stderr[-2000:]
    # a warm compile cache: XLA's own messages went to native.log, not the console
    assert all(ln.startswith("[") for ln in r.stderr.splitlines() if ln.strip()), r.stderr[:2000]
    assert "resumed after train segment 2/3" in r.stderr
    assert "train segment 1/3" not in r.stderr and "train segment 3/3" in r.stderr
    assert rows(cut) == rows(full)
    assert (full / "sweep.csv").read_text() == (cut / "sweep.csv").read_text()


@pytest.mark.slow
@pytest.mark.timeout(600)
def test_killed_in_evaluation_resumes_and_damage_is_refused(tmp_path, tiny_full):
    """Killed after its first block of pushes, a sweep resumes there (training restored,
    not rerun) to the same table; a damaged or foreign checkpoint is refused in one line."""
    full, cut = tiny_full[0], tmp_path / "cut"
    kill_when(cut, "push block 1/", *TINY, *ONE_DEVICE)
    progress = json.loads((cut / ".checkpoint" / "progress.json").read_text())
    done = progress["done"]
    assert done["train"]["finished"] and done["eval"]["pieces"] == 1

    damaged = tmp_path / "damaged"
    shutil.copytree(cut, damaged)
    train_dir = damaged / ".checkpoint" / progress["dirs"]["train"]
    biggest = max((p for p in train_dir.rglob("*") if p.is_file()),
                  key=lambda p: p.stat().st_size)
    biggest.write_bytes(biggest.read_bytes()[:10])
    foreign = tmp_path / "foreign"
    shutil.copytree(cut, foreign)
    (foreign / ".checkpoint" / "progress.json").write_text("{not json")
    for bad in (damaged, foreign):   # --quiet: the error line is all it prints
        r = run_sweep(*TINY, *ONE_DEVICE, "--out", str(bad), "--resume", "--quiet", timeout=300)
        lines = [ln for ln in r.stderr.splitlines() if ln.strip()]
        assert r.returncode == 2 and len(lines) == 1 and "rerun without --resume" in lines[0], \
            r.stderr[-2000:]

    r = run_sweep(*TINY, *ONE_DEVICE, "--out", str(cut), "--resume", timeout=400)
    assert r.returncode == 0, r.stderr[-2000:]
    assert "resumed after train segment 3/3" in r.stderr and "resumed after push block 1/" in r.stderr
    assert "compiling train segment" not in r.stderr
    assert rows(cut) == rows(full)


@pytest.mark.timeout(120)
def test_more_devices_than_the_host_gives_are_refused(tmp_path):
    """(That one and two devices give one table is `test_devices`'s slow check.)"""
    two = {"XLA_FLAGS": "--xla_force_host_platform_device_count=2"}
    r = run_sweep(*TINY, "--devices", "3", "--out", str(tmp_path / "x"), env=two)
    assert r.returncode == 2 and "this host can give 2" in r.stderr


@pytest.mark.timeout(120)
def test_xla_flags_xla_refuses_are_one_line_and_exit_2(tmp_path):
    """XLA ends the process on a flag it does not know, its message on the descriptor
    the command lines send to a log: the flags are tried first, and the refusal named."""
    r = run_sweep(*TINY, "--out", str(tmp_path / "x"),
                  env={"XLA_FLAGS": "--xla_no_such_flag=1"})
    assert r.returncode == 2 and "Traceback" not in r.stderr, r.stderr[-2000:]
    lines = [ln for ln in r.stderr.splitlines() if ln.strip()]
    assert len(lines) == 1 and "XLA_FLAGS" in lines[0] and "xla_no_such_flag" in lines[0]


@pytest.mark.parametrize("args", [["--sizes", "0"], ["--sizes", "x"], ["--robot", "nosuchbot"],
                                  ["--platform", "tpu"], ["--native", "replayed"],
                                  ["--first-step", "--sizes", "8,16"],
                                  ["--first-step", "--profile"],
                                  ["--profile", "--native", "both"]])
def test_bench_bad_input_is_one_line_and_exit_2(args):
    r = subprocess.run([sys.executable, "-m", "mjxbal.bench", *args], capture_output=True,
                       text=True, timeout=60)
    assert r.returncode == 2 and "Traceback" not in r.stderr
    assert len([ln for ln in r.stderr.splitlines() if ln.strip()]) == 1


def test_the_bench_chunk_defaults_to_the_robots_sweep_chunk():
    """The bench times a robot's loop at the chunk its sweep steps at, unless told."""
    from mjxbal import robots
    from mjxbal.bench import cli
    from mjxbal.settings import GridSettings

    for robot in ("ars", "hoap2", "arm"):
        args, _ = cli.checked(["--robot", robot])
        sweep = robots.get(robot).sweep_settings
        assert args.chunk == (sweep or GridSettings)().chunk, robot
    assert cli.checked(["--robot", "ars"])[0].chunk != cli.checked(["--robot", "arm"])[0].chunk
    assert cli.checked(["--robot", "ars", "--chunk", "32"])[0].chunk == 32


def test_bench_gpu_without_a_gpu_jaxlib_is_one_line_and_exit_2():
    import jax
    if jax.default_backend() != "cpu":
        pytest.skip("a GPU is here: --platform gpu would run")
    r = subprocess.run([sys.executable, "-m", "mjxbal.bench", "--platform", "gpu", "--sizes", "8"],
                       capture_output=True, text=True, timeout=60,
                       env={k: v for k, v in os.environ.items() if k != "JAX_PLATFORMS"})
    assert r.returncode == 2 and "Traceback" not in r.stderr, r.stderr[-2000:]
    assert "--platform gpu" in r.stderr
    assert len([ln for ln in r.stderr.splitlines() if ln.strip()]) == 1


@pytest.mark.slow  # its own programs: ~90 s of compiling on a cold cache
@pytest.mark.timeout(300)
def test_per_push_protocol_runs(tmp_path):
    """The paper's protocol: one Q-table learned per push cell, evaluated on it."""
    out = tmp_path / "pp"
    r = run_sweep("--policy", "per-push", "--directions", "2", "--resolution", "8",
                  "--max-impulse", "40", "--episodes", "1", "--out", str(out), timeout=280)
    assert r.returncode == 0, r.stderr[-2000:]
    payload = json.loads((out / "sweep.json").read_text())
    assert payload["meta"]["policy"] == "per-push" and payload["meta"]["bins"] == 3
    assert payload["meta"]["train_episodes"] >= 10  # at least one episode per cell
    assert all(r_["baseline_impulse"] <= r_["capture_point_bound"] for r_ in payload["rows"])


def test_command_lines_check_arguments_before_importing_jax():
    """Bad input is answered at once: the CLIs and `mjxbal.envs` import JAX and MuJoCo
    only after their arguments passed (a JAX + MuJoCo import is ~3 s here)."""
    code = ("import sys, mjxbal.sweep.cli, mjxbal.experiments.cli, mjxbal.bench.cli, mjxbal.envs;"
            "from mjxbal import robots; [robots.get(n) for n in robots.names()];"
            "print(sorted(m for m in ('jax', 'mujoco') if m in sys.modules))")
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60)
    assert r.returncode == 0 and r.stdout.strip() == "[]", r.stdout + r.stderr


def test_figures_from_a_result():
    """The figures every sweep writes, from a made-up result: the polar plot with a
    dashed bound, a survival map per controller (a learner axis averaged), and the
    learning curve and its table where the training reports one."""
    import tempfile

    from mjxbal.loops.rollout import Trace
    from mjxbal.runner import figures
    from mjxbal.runner.sweep import Column, LearningCurve, SweepResult

    dirs, imps = np.array([0.0, 90.0, 180.0, 270.0]), np.array([1.0, 2.0, 3.0])
    failed = lambda shape: np.random.default_rng(0).integers(0, 2, shape).astype(float)  # noqa: E731
    trace = lambda shape: Trace(end_step=np.zeros(shape), failed=failed(shape),  # noqa: E731
                                nonfinite=np.zeros(shape), episode_return=np.zeros(shape),
                                metrics={})
    curve = LearningCurve.over_learners(np.array([[3.0, 2.0, np.nan], [5.0, 4.0, 1.0]]),
                                        "episode", "steps")
    assert curve.series["median of 2 learners"] == [4.0, 3.0, 1.0]
    result = SweepResult(dirs, imps, {"a": trace((4, 3)), "b": trace((4, 3, 5)),
                                      "train_episodes": np.ones((4, 3))},   # not a controller
                         {"learning_curve": curve}, 0.0, 0.0)
    assert figures.survival_fraction(result, "b").shape == (4, 3)
    columns = [Column("a_impulse", [1.0, 2.0, 3.0, 2.0], polar_label="a"),
               Column("bound", [3.0, 3.0, 3.0, 3.0], polar_label="bound", dashed=True)]
    with tempfile.TemporaryDirectory() as out:
        written = figures.write_all(out, "test", result, columns, {"a": "controller a"})
        assert written == ["polar.png", "survival.png", "learning.png", "learning.csv"]
        with open(os.path.join(out, "learning.csv")) as f:
            assert len(list(csv.DictReader(f))) == 3


@pytest.mark.slow
@pytest.mark.timeout(900)
def test_ppo_is_a_third_controller(tmp_path):
    """`--controllers baseline,ars,ppo`: brax's PPO trained through `compat.brax` on the
    continuous arms (the smallest budget its settings allow: one training step per
    epoch), run on the grid beside the other two: its columns in the CSV, its curve's
    label on the polar plot, its budget, evaluations and wall time in the JSON. On every
    core (the CLI's default): brax leaves its parameters on one device, the push blocks
    run on all."""
    out = tmp_path / "ars"
    r = run_sweep(*TINY, "--controllers", "baseline,ars,ppo", "--ppo-steps",
                  "100000", "--out", str(out), timeout=880)
    assert r.returncode == 0, r.stderr[-2000:]
    with open(out / "sweep.csv") as f:
        table = list(csv.DictReader(f))
    assert {"ppo_impulse", "ratio_ppo", "baseline_impulse", "ars_impulse"} <= set(table[0])
    impulses = {float(row["ppo_impulse"]) for row in table}
    assert impulses <= {8.0 * k for k in range(0, 5)}   # on the grid: 0, 8, ..., 32 N·s
    payload = json.loads((out / "sweep.json").read_text())
    ppo = payload["meta"]["ppo"]
    assert ppo["env_steps_asked"] == 100000 and ppo["wall_s"] > 0
    steps = [e["env_steps"] for e in ppo["evaluations"]]
    assert steps[0] == 0 and steps[-1] >= 100000 and steps == sorted(steps)
    assert all(0.0 <= e["fell"] <= 1.0 for e in ppo["evaluations"])
    assert (out / "polar.png").stat().st_size > 0 and (out / "survival.png").stat().st_size > 0
