"""The `nao` study's report on made-up runs (no training, no compile): every figure and
table is written, the summaries are the numbers they claim to be, and the payload has
the paper's sections and the comparisons past it."""
import json
from types import SimpleNamespace

import numpy as np
import pytest

from mjxbal.envs.nao import sole as nao_sole
from mjxbal.envs.nao.env import ARMS_DOWN
from mjxbal.loops.rollout import Trace
from mjxbal.robots.nao import report
from mjxbal.robots.nao.execution import Execution
from mjxbal.robots.nao.soles import PassiveFall
from mjxbal.robots.nao.study import ADHOC_RANGES, OTHER_SOLES, Group
from mjxbal.runner.readings import Reading

CHOSEN = "two arcs, front 0.28 m"

EPISODES, T, STARTS, K = 6, 20, 3, 2


def fake_trace(rng, lead):
    obs = rng.normal(0.0, 0.1, lead + (T, 3))
    obs[..., 2] += ARMS_DOWN
    end = rng.integers(4, T + 1, lead)
    alive = (np.arange(T) < end[..., None]).astype(np.float32)
    zero = np.zeros(lead, np.float32)
    return Trace(end_step=end, failed=(end < T).astype(np.float32), nonfinite=zero,
                 episode_return=zero, metrics={}, obs=obs, actions=rng.integers(0, 2, lead + (T,)),
                 alive=alive)


def fake_execution(rng, lead):
    pitch = rng.normal(0.0, 0.1, lead + (T,))
    return Execution(pitch=pitch, shoulder=pitch + ARMS_DOWN, pole=np.abs(pitch) > 0.2)


def fake_fall(name, shape):
    return PassiveFall(name, shape, *shape.radii(), 0.286, 2.0, 1, 1.5, -1)


def fake_group(rng, labels, snapshots=False):
    rows = len(labels)
    runs = SimpleNamespace(
        episode_lengths=rng.integers(10, 200, (rows, EPISODES)),
        episodes_done=np.full(rows, EPISODES), env_steps=np.full(rows, 700),
        updates=np.full(rows, 40),
        snapshot_steps=(500, 1000), snapshot_reached=np.ones((rows, K), bool))
    picked = sum(lab == "eps0=1.0" for lab in labels)
    return Group(env=SimpleNamespace(dt=0.086), labels=labels, runs=runs,
                 greedy=fake_trace(rng, (rows, STARTS)),
                 snapshots=fake_trace(rng, (picked, K, STARTS)) if snapshots else None,
                 seconds=1.0, executions=fake_execution(rng, (rows, STARTS)),
                 min_replay=np.full(rows, 300))


@pytest.fixture(scope="module")
def written(tmp_path_factory):
    rng = np.random.default_rng(0)
    labels = [n for n in ("eps0=1.0", "eps0=0.4", "double DQN") for _ in range(2)]
    soles = (CHOSEN,) + OTHER_SOLES
    main = fake_group(rng, labels, snapshots=True)
    bonus = fake_group(rng, ["upright bonus"] * 2)
    result = {"settings": {"seeds": 2}, "main": main,
              "readings": tuple(Reading(n) for n in ("eps0=1.0", "eps0=0.4", "double DQN",
                                                     "upright bonus")),
              "by_reading": {"eps0=1.0": main, "eps0=0.4": main, "double DQN": main,
                             "upright bonus": bonus},
              "chosen_sole": CHOSEN,
              "passive": [fake_fall(CHOSEN, nao_sole.CHOSEN)]
              + [fake_fall(n, nao_sole.SOLES[n]) for n in OTHER_SOLES],
              "adhoc": {"adhoc": fake_trace(rng, (4,)), "still": fake_trace(rng, (4,))},
              "adhoc_sweep": {n: fake_execution(rng, (len(ADHOC_RANGES) + 1, 4)) for n in soles}}
    out = tmp_path_factory.mktemp("report")
    return result, report.write(result, str(out), {"wall": 1.0}), out


def test_every_figure_and_table_is_written(written):
    _, payload, out = written
    for name in ("nao_adhoc_trace.png", "nao_dqn_training.png", "nao_eps0.png",
                 "nao_dqn_trace.png", "nao_dqn_snapshots.png", "nao_readings.png",
                 "nao_readings.csv", "nao_dqn_time_balanced.csv", "nao_dqn_readings.md",
                 "nao_adhoc_readings.md", "nao_adhoc_sweep.png", "nao_soles_passive.csv"):
        assert (out / name).stat().st_size > 0, name
    assert json.loads((out / "nao_study.json").read_text()) == json.loads(json.dumps(payload))
    assert set(payload["readings"]) == {"eps0=1.0", "eps0=0.4", "double DQN", "upright bonus"}
    table = (out / "nao_dqn_readings.md").read_text()
    assert "upright bonus" in table and "recover from a pole" in table
    assert payload["passive"][CHOSEN]["chosen"] and payload["passive"][CHOSEN]["meets_constraints"]
    assert set(payload["snapshots"]) == {"500", "1000"}
    assert "== dqn" in report.summary(payload)


def test_summaries_are_the_numbers_they_claim(written):
    result, payload, _ = written
    g = result["main"]
    lengths = np.asarray(g.runs.episode_lengths[:2], float) * 0.086
    row = payload["dqn"]["eps0=1.0"]
    assert row["runs"] == 2
    assert row["time_balanced_mean_s"] == pytest.approx(lengths.mean(), abs=1e-3)
    assert row["longest_episode_s"] == pytest.approx(lengths.max(), abs=1e-2)
    steps = np.cumsum(g.runs.episode_lengths[:2], axis=1)
    assert row["warm_up_episodes_mean"] == pytest.approx((steps < 300).sum(1).mean())
    end = np.asarray(g.greedy.end_step[:2])
    assert row["greedy_time_balanced_s"] == pytest.approx(end.mean() * 0.086, abs=1e-3)
    valid = np.asarray(g.greedy.alive[:2]) > 0
    forward = (np.asarray(g.greedy.actions[:2]) == 1)[valid].mean()
    assert row["forward_action_fraction"] == pytest.approx(forward, abs=1e-3)
    adhoc = payload["adhoc"]["adhoc"]
    assert adhoc["fell_fraction"] == pytest.approx(float(result["adhoc"]["adhoc"].failed.mean()))


def test_execution_scores_are_the_numbers_they_claim(written):
    result, payload, _ = written
    ex = result["main"].executions
    pole = np.asarray(ex.pole[:2])
    row = payload["dqn"]["eps0=1.0"]
    assert row["executions"] == 2 * STARTS
    assert row["execution_off_poles_fraction"] == pytest.approx((~pole.any(-1)).mean(), abs=1e-3)
    sweep = payload["adhoc_sweep"][CHOSEN]
    assert set(sweep) == {f"angle_range {r}" for r in ADHOC_RANGES} | {"arms still"}
