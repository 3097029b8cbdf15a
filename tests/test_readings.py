"""The readings axis on its own: grouping by what can share a program, one checkpoint
scope per group, the readings x claims table and its files."""
import dataclasses
import json

import pytest

from mjxbal.runner import readings
from mjxbal.runner.pieces import Runner
from mjxbal.runner.readings import Claim, Reading


@dataclasses.dataclass(frozen=True)
class Settings:
    rate: float = 0.1
    steps: int = 10


READINGS = (Reading("paper", {}), Reading("fast", {"rate": 0.5}),
            Reading("long", {"steps": 20}), Reading("long fast", {"steps": 20, "rate": 0.5}))


def test_readings_that_differ_in_traced_fields_share_a_group():
    groups = readings.groups(READINGS, frozenset({"rate"}))
    assert [[r.name for r in g] for g in groups] == [["paper", "fast"], ["long", "long fast"]]
    assert len(readings.groups(READINGS)) == 4


@pytest.mark.parametrize("bad", [(), (Reading("a"), Reading("a"))])
def test_readings_need_distinct_names(bad):
    with pytest.raises(ValueError, match="distinct names"):
        readings.groups(bad)


def test_a_reading_of_a_field_the_settings_lack_is_refused():
    with pytest.raises(ValueError, match="changes gain, which the settings do not have"):
        readings.settings_for(Settings(), Reading("x", {"gain": 2}))


def test_each_group_runs_once_under_its_own_scope_and_gets_its_results():
    calls = []

    def run_group(settings, group, runner):
        calls.append((settings.steps, [r.name for r in group], runner.prefix))
        return [settings.steps * readings.settings_for(settings, r).rate for r in group]

    out = readings.run(READINGS, Settings(), Runner(None, log=lambda *_: None), run_group,
                       frozenset({"rate"}))
    assert calls == [(10, ["paper", "fast"], "paper."), (20, ["long", "long fast"], "long.")]
    assert out == pytest.approx({"paper": 1.0, "fast": 5.0, "long": 2.0, "long fast": 10.0})


def test_the_table_and_its_files(tmp_path):
    claims = (Claim("gain", "at least 2", lambda r: r, lambda x: x >= 2.0),
              Claim("undecided", "-", lambda r: int(r), lambda x: None))
    results = {"paper": 1.0, "fast": 5.0, "long": 2.0, "long fast": 10.0}
    rows = readings.write(str(tmp_path), READINGS, claims, results)
    assert [(r["reading"], r["claim"], r["holds"]) for r in rows[:4]] == [
        ("paper", "gain", False), ("paper", "undecided", None),
        ("fast", "gain", True), ("fast", "undecided", None)]
    md = (tmp_path / "readings.md").read_text().splitlines()
    assert md[0] == "| reading | gain (paper: at least 2) | undecided (paper: -) |"
    assert md[3] == "| fast | 5 (yes) | 5 (-) |"
    saved = json.loads((tmp_path / "readings.json").read_text())
    assert saved["readings"][3] == {"name": "long fast", "overrides": {"steps": 20, "rate": 0.5},
                                    "note": ""}
    assert (tmp_path / "readings.csv").read_text().count("\n") == 1 + 8


def test_a_group_that_returns_the_wrong_count_is_an_error():
    with pytest.raises(ValueError, match="gave 1 results"):
        readings.run(READINGS[:2], Settings(), Runner(None, log=lambda *_: None),
                     lambda s, g, r: [0.0], frozenset({"rate"}))
