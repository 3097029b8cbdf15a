"""Adding a robot touches no command line: the test robot in `toyrobot/` (a damped block
on a rail, written as CONTRIBUTING.md says) is registered by one line and swept by the
ordinary `python -m mjxbal.sweep` code, which finds the analytical thresholds."""
import json

import pytest


@pytest.mark.timeout(300)
def test_a_registered_robot_sweeps_to_its_known_thresholds(tmp_path, monkeypatch, capsys):
    from mjxbal import robots
    from mjxbal.sweep import cli

    monkeypatch.setitem(robots.REGISTRY, "slider", "toyrobot")
    assert cli.main(["--robot", "slider", "--seeds", "2"]) == 2  # not one of its flags
    out = tmp_path / "slider"
    assert cli.main(["--robot", "slider", "--devices", "1", "--out", str(out)]) == 0
    payload = json.loads((out / "sweep.json").read_text())
    row, = payload["rows"]
    # displacement J / c (free) and J / (c + k) (braked) against d = 0.45 m:
    # c d = 4.5 N·s and (c + k) d = 9.9 N·s (c = 10, k = 12), each between two grid points
    assert row["free_impulse"] == 4.0 and row["braked_impulse"] == 9.0
    meta = payload["meta"]
    assert meta["overshoot_episodes"] == {"free": 8, "braked": 3}
    assert meta["nonfinite_episodes"] == {"free": 0, "braked": 0}
    assert (out / "polar.png").stat().st_size > 0
    assert "free" in capsys.readouterr().out
