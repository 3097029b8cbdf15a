"""The `nao` study's report on made-up runs (no training, no compile): every figure and
table is written, the summaries are the numbers they claim to be, and the payload has
the paper's sections and the comparisons past it."""
import json
from types import SimpleNamespace

import numpy as np
import pytest

from mjxbal.envs.nao.env import ARMS_DOWN
from mjxbal.loops.rollout import Trace
from mjxbal.robots.nao import report
from mjxbal.robots.nao.study import SOLES, Group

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


def fake_group(rng, labels, snapshots=False):
    rows = len(labels)
    runs = SimpleNamespace(
        episode_lengths=rng.integers(10, 200, (rows, EPISODES)),
        episodes_done=np.full(rows, EPISODES), env_steps=np.full(rows, 700),
        snapshot_steps=(500, 1000), snapshot_reached=np.ones((rows, K), bool))
    picked = sum(lab == "eps0=1.0" for lab in labels)
    return Group(env=SimpleNamespace(dt=0.086), labels=labels, runs=runs,
                 greedy=fake_trace(rng, (rows, STARTS)),
                 snapshots=fake_trace(rng, (picked, K, STARTS)) if snapshots else None,
                 seconds=1.0)


@pytest.fixture(scope="module")
def written(tmp_path_factory):
    rng = np.random.default_rng(0)
    labels = [n for n in ("eps0=1.0", "eps0=0.4", "double DQN") for _ in range(2)]
    result = {"settings": {"seeds": 2}, "main": fake_group(rng, labels, snapshots=True),
              "gyro": fake_group(rng, ["gyro shaping 0.1"] * 2),
              "soles": {n: fake_group(rng, [n] * 2) for n in list(SOLES)[1:]},
              "passive_backward_fraction": {n: 0.5 for n in SOLES},
              "adhoc": {"adhoc": fake_trace(rng, (4,)), "still": fake_trace(rng, (4,))}}
    out = tmp_path_factory.mktemp("report")
    return result, report.write(result, str(out), {"wall": 1.0}), out


def test_every_figure_and_table_is_written(written):
    _, payload, out = written
    for name in ("nao_adhoc_trace.png", "nao_dqn_training.png", "nao_eps0.png",
                 "nao_dqn_trace.png", "nao_dqn_snapshots.png", "nao_soles.png", "nao_soles.csv",
                 "nao_variants.png", "nao_variants.csv", "nao_dqn_time_balanced.csv"):
        assert (out / name).stat().st_size > 0, name
    assert json.loads((out / "nao_study.json").read_text()) == json.loads(json.dumps(payload))
    assert set(payload["variants"]) == {"paper recipe", "double DQN", "gyro shaping 0.1"}
    assert set(payload["soles"]) == set(SOLES)  # the default sole's runs come from "main"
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
    end = np.asarray(g.greedy.end_step[:2])
    assert row["greedy_time_balanced_s"] == pytest.approx(end.mean() * 0.086, abs=1e-3)
    valid = np.asarray(g.greedy.alive[:2]) > 0
    forward = (np.asarray(g.greedy.actions[:2]) == 1)[valid].mean()
    assert row["forward_action_fraction"] == pytest.approx(forward, abs=1e-3)
    adhoc = payload["adhoc"]["adhoc"]
    assert adhoc["fell_fraction"] == pytest.approx(float(result["adhoc"]["adhoc"].failed.mean()))
