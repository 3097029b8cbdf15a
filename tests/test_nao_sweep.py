"""The `nao` sweep end to end on a tiny grid, and the experiments CLI's bad input."""
import json
import subprocess

import pytest


@pytest.mark.slow  # its own sweep programs: minutes of compiling (ars's sweep is the default run's)
@pytest.mark.timeout(480)
def test_tiny_nao_sweep_writes_three_controllers(tmp_path, python):
    out = tmp_path / "nao"
    r = subprocess.run([python, "-m", "mjxbal.sweep", "--robot", "nao", "--directions", "2",
                        "--resolution", "0.1", "--max-impulse", "0.2", "--seeds", "2",
                        "--episodes", "3", "--out", str(out)],
                       capture_output=True, text=True, timeout=450, check=False)
    assert r.returncode == 0, r.stderr[-3000:]
    payload = json.loads((out / "sweep.json").read_text())
    assert payload["robot"] == "nao" and len(payload["rows"]) == 2
    for row in payload["rows"]:
        for name in ("arms_still_impulse", "adhoc_impulse", "dqn_impulse"):
            assert row[name] in (0.0, 0.1, 0.2)
    meta = payload["meta"]
    assert meta["dqn_train_episodes_per_seed"] == [3, 3]
    assert len(meta["dqn_impulse_per_seed"]) == 2 and meta["physics_steps"] > 0
    assert meta["nonfinite_episodes"] == {"arms_still": 0, "adhoc": 0, "dqn": 0}
    assert (out / "polar.png").stat().st_size > 0 and (out / "sweep.csv").exists()
    # The default sole is flat ahead of its peak and sharply curved behind it: a small
    # push forward (0 deg) rolls the robot onto the side where it rests, arms still; the
    # same push backward (180 deg) tips it over.
    forward, backward = (row["arms_still_impulse"] for row in payload["rows"])
    assert forward > 0.0 and backward == 0.0


@pytest.mark.timeout(60)
@pytest.mark.parametrize("args", [["nosuchbot"], ["nao", "--seeds", "0"],
                                  ["nao", "--parts", "paper,nonsense"],
                                  ["nao", "--episodes", "x"]])
def test_experiments_bad_input_is_one_line_and_exit_2(args, python):
    r = subprocess.run([python, "-m", "mjxbal.experiments", *args], capture_output=True,
                       text=True, timeout=60, check=False)
    assert r.returncode == 2 and "Traceback" not in r.stderr
    assert len(r.stderr.strip().splitlines()) == 1, r.stderr


@pytest.mark.slow  # a DQN group's programs and three ad-hoc sweeps: minutes on a cold cache
@pytest.mark.timeout(1500)
def test_tiny_nao_experiments_end_to_end(tmp_path, python):
    """`python -m mjxbal.experiments nao`, tiny, the paper's readings (the variants' and
    the other soles' readings run the same group code with other settings, each sole on an
    env of its own: tests/test_nao_soles.py): the real study, its readings tables and
    report."""
    out = tmp_path / "exp"
    r = subprocess.run([python, "-m", "mjxbal.experiments", "nao", "--seeds", "2", "--episodes",
                        "3", "--max-steps", "500", "--parts", "paper", "--out", str(out)],
                       capture_output=True, text=True, timeout=1480, check=False)
    assert r.returncode == 0, r.stderr[-3000:]
    payload = json.loads((out / "nao_study.json").read_text())
    assert {"passive", "adhoc", "adhoc_sweep", "dqn", "snapshots", "readings"} <= set(payload)
    assert payload["dqn"]["eps0=1.0"]["episodes_done_min"] == 3
    assert len(payload["readings"]) == 4  # the eps0 readings
    assert (out / "nao_dqn_readings.md").exists() and (out / "nao_adhoc_readings.md").exists()
    assert not (out / ".checkpoint").exists()
