"""Adding a robot touches no command line: the test robot in `toyrobot/` (a damped block
on a rail, written as CONTRIBUTING.md says) is registered by one call and swept by the
ordinary `python -m mjxbal.sweep` code, which finds the analytical thresholds; its study
declares two readings and gets its readings x claims table from the runner."""
import json

import pytest


@pytest.fixture()
def slider(monkeypatch):
    import toyrobot

    from mjxbal import registry

    monkeypatch.setitem(registry.ROBOTS, "slider", toyrobot.ENTRY)
    return toyrobot


@pytest.mark.timeout(300)
def test_a_registered_robot_sweeps_to_its_known_thresholds(tmp_path, slider, capsys):
    from mjxbal.sweep import cli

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


@pytest.mark.timeout(300)
def test_a_toy_study_gets_its_readings_by_claims_table(tmp_path, slider):
    from mjxbal import make
    from mjxbal.experiments import cli

    assert make("slider").dt == pytest.approx(0.02)
    out = tmp_path / "study"
    assert cli.main(["slider", "--devices", "1", "--out", str(out)]) == 0
    rows = json.loads((out / "readings.json").read_text())["rows"]
    got = {r["reading"]: (r["measured"], r["holds"]) for r in rows}
    # (c + k) d: 9.9 N·s as written (9 on the grid), (10 + 6) 0.45 = 7.2 with half the gain
    assert got == {"as written": (9.0, True), "half the gain": (7.0, False)}
    table = (out / "readings.md").read_text().splitlines()
    assert table[0].startswith("| reading | braked impulse (paper:")
    assert table[2] == "| as written | 9 (yes) |" and table[3] == "| half the gain | 7 (no) |"
    assert (out / "readings.csv").read_text().count("\n") == 3
