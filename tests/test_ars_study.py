"""The `ars` study's arithmetic on known answers: a per-push threshold from its cells'
outcomes, a reading's figures, and the criterion that picks the default learner."""
import numpy as np
import pytest

from mjxbal.robots.ars import report, study


def _per_push(last):
    """A per-push result whose last curve point is `last` (dirs, offsets, seeds)."""
    last = np.asarray(last, bool)
    survived = np.stack([np.zeros_like(last), last], axis=-1)
    return {"directions_deg": [0.0, 90.0], "baseline": [20.0, 10.0],
            "offsets": [0.0, 1.0, 2.0], "survived": survived,
            "episodes": np.full(survived.shape, 7.0), "every": 5, "seeds": 2}


def test_a_per_push_threshold_counts_the_cells_survived_before_the_first_lost():
    last = [[[1, 1], [1, 1], [0, 1]],     # 0 deg: seed 0 lost +2, seed 1 all (censored)
            [[0, 1], [1, 0], [1, 0]]]     # 90 deg: seed 0 lost the baseline's own cell
    out = report.per_push_figures(_per_push(last))
    assert out["per_seed"] == [[21.0, 22.0], [9.0, 10.0]]
    assert out["median"] == [21.5, 9.5]
    assert out["ratio"] == [pytest.approx(21.5 / 20), pytest.approx(0.95)]
    assert out["censored"] == 1 and out["baseline_cell_lost"] == 1
    assert out["mean_ratio_circle"] == round((21.5 / 20 + 2 * 0.95) / 3, 4)


def test_a_folded_mean_counts_each_side_direction_twice():
    assert report.circle_mean([0, 90, 180], [1.0, 2.0, 4.0]) == pytest.approx(9.0 / 4)


def test_a_readings_figures_and_its_mirror_check():
    dirs = np.array([0.0, 90.0, 180.0, 270.0, 30.0, 330.0])
    base = np.array([10.0, 10.0, 10.0, 10.0, 20.0, 20.0])
    seeds = np.array([[11, 11], [10, 12], [10, 10], [12, 10], [19, 20], [20, 20]], float)
    r = study.summary(base, seeds, dirs)
    assert r["median_ratio"][:4] == [1.1, 1.1, 1.0, 1.1]
    assert r["min_median_ratio"] == pytest.approx(0.975)
    assert r["cells_below"] == 1 and r["cells_above"] == 4
    assert r["learners_acting"] == 2
    assert r["mirror_mismatches"] == 2 + 1     # 90 vs 270 in both learners; 30 vs 330 in one
    assert r["cardinal_gain"] == pytest.approx(np.mean([1.1, 1.1, 1.0, 1.1]) - np.mean([0.975, 1.0]))


def test_the_criterion_prefers_never_below_then_the_worst_direction_then_the_mean():
    r = lambda below, worst, mean, steps=1: {"cells_below": below,  # noqa: E731
                                             "min_median_ratio": worst,
                                             "mean_ratio": mean, "env_steps": steps}
    assert study.choose({"a": r(1, 1.2, 1.2), "b": r(0, 1.0, 1.0)}) == "b"
    assert study.choose({"a": r(0, 1.0, 1.3), "b": r(0, 1.02, 1.03)}) == "b"
    assert study.choose({"a": r(0, 1.02, 1.03), "b": r(0, 1.02, 1.05)}) == "b"
    assert study.choose({"a": r(0, 1.02, 1.05, 2), "b": r(0, 1.02, 1.05, 1)}) == "b"


def test_the_arms_authority_counts_impulses_survived_in_a_row_by_any_swing():
    from mjxbal.robots.ars import authority
    ok = np.zeros((2, 4, 3), bool)      # (directions, offsets 0..3, swings)
    ok[0, 1, 2] = ok[0, 2, 0] = True    # +1 and +2 by different swings, +3 lost
    ok[1, 1:, 1] = True                 # every impulse above by one swing: all 3
    ok[1, 2, 0] = True
    assert authority.extra_survived(ok).tolist() == [2, 3]
    assert authority.extra_survived(np.zeros((1, 4, 3), bool)).tolist() == [0]


@pytest.mark.slow  # ~3 min of compiling the baseline, authority and per-push programs
def test_the_per_push_protocol_and_the_arms_authority_run_end_to_end(tmp_path):
    import json
    import subprocess
    import sys
    out = tmp_path / "ars"
    r = subprocess.run([sys.executable, "-m", "mjxbal.experiments", "ars", "--parts",
                        "per-push,authority", "--per-push-seeds", "1", "--per-push-episodes",
                        "2", "--per-push-every", "1", "--per-push-above", "1", "--devices", "1",
                        "--out", str(out)], capture_output=True, text=True, timeout=900)
    assert r.returncode == 0, r.stderr[-2000:]
    payload = json.loads((out / "study.json").read_text())
    pp, au = payload["per_push"], payload["authority"]
    assert pp["directions_deg"] == [0.0, 30.0, 60.0, 90.0, 120.0, 150.0, 180.0]
    assert payload["per_push_curves"]["episodes"] == [1, 2]
    assert pp["episodes_mean"] >= 2          # an episode is at most one episode length
    assert len(au["extra"]) == 4 and all(0 <= e <= 4 for row in au["extra"] for e in row)
    assert au["baseline"] == pp["baseline"]
    assert (out / "per_push_curves.png").exists()
