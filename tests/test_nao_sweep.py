"""The `nao` study end to end, tiny, and the experiments CLI's bad input. (The nao sweep's
end-to-end run is tests/test_devices.py's.)"""
import json
import subprocess

import pytest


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
