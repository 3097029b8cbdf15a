"""The generic runner: a job of sequential segments and of row blocks, interrupted after
any piece, resumes to the uninterrupted result; a group of DQN runs (the nao sweep's
and study's training piece) likewise; a checkpoint from other settings or versions is
refused. The jobs are toys (pure JAX, compiled in well under a second) except the DQN
group, which trains the test pendulum of test_dqn."""
import functools

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from mjxbal.runner.checkpoint import Checkpoint, CheckpointError
from mjxbal.runner.pieces import Runner, split_blocks

pytestmark = pytest.mark.timeout(300)


class Killed(Exception):
    """Stands for a kill right after a piece was saved."""


def killing_log(after: str):
    """A log that raises once a line containing `after` has been printed."""
    def log(msg):
        if after and after in msg:
            raise Killed(msg)
    return log


def toy_job(runner):
    """Five segments of a recurrence (stopped once its value passes 10, after 4), then 11 rows in
    blocks of 4 that read the recurrence's result."""
    carry = {"x": jnp.float32(1.0), "n": jnp.int32(0)}
    seg = lambda c, i: {"x": c["x"] * 1.5 + i, "n": c["n"] + 1}  # noqa: E731
    carry = runner.sequence("seq", "segment", seg, carry, 5, 1,
                            finished=lambda c: float(c["x"]) > 10.0)
    rows = (jnp.arange(11.0), jnp.arange(11, dtype=jnp.int32) % 3)
    out = runner.blocks("blk", "block", lambda s, a, b: {"y": jnp.sin(a) * s + b}, carry["x"],
                        rows, 4, 1)
    return carry, out


def run_toy(folder, resume, kill_after=""):
    ckpt = Checkpoint(str(folder), {"job": "toy", "parts": ("a", "b")}, {"mjxbal": "test"},
                      resume)
    return toy_job(Runner(ckpt, killing_log(kill_after)))


def test_split_blocks_are_equal_and_cover_the_rows():
    assert split_blocks(11, 4) == [(0, 4), (4, 8), (8, 11)]
    assert split_blocks(3, 8) == [(0, 3)]
    assert split_blocks(12, 4) == [(0, 4), (4, 8), (8, 12)]


@pytest.mark.parametrize("kill_after", ["segment 1/5", "segment 3/5", "block 1/3", "block 2/3"])
def test_interrupted_toy_job_resumes_to_the_same_result(tmp_path, kill_after):
    want_carry, want = run_toy(tmp_path / "full", resume=False)
    assert int(want_carry["n"]) == 4, "the sequence stopped early once finished"
    with pytest.raises(Killed):
        run_toy(tmp_path / "cut", resume=False, kill_after=kill_after)
    carry, got = run_toy(tmp_path / "cut", resume=True)
    assert int(carry["n"]) == int(want_carry["n"]) and float(carry["x"]) == float(want_carry["x"])
    np.testing.assert_array_equal(got["y"], want["y"])
    assert got["y"].shape == (11,)


def test_each_program_keeps_its_compile_phases_and_its_running_seconds():
    """`Runner.programs` (the sweeps' `compile_s_by_program`): per program its trace,
    lower and compile seconds, and the seconds and calls of the pieces it ran, which
    add up to the job's running time."""
    runner = Runner(None)
    toy_job(runner)
    seg, blk = runner.programs["segment"], runner.programs["block"]
    assert seg["calls"] == 4 and blk["calls"] == 3     # stopped after 4 segments; 11 rows in 3
    for phases in (seg, blk):
        assert {"trace_s", "lower_s", "compile_s", "run_s"} <= set(phases)
    assert seg["run_s"] + blk["run_s"] == pytest.approx(runner.run_s, abs=0.02)


def test_other_settings_or_versions_are_refused(tmp_path):
    with pytest.raises(Killed):
        run_toy(tmp_path, resume=False, kill_after="segment 1/5")
    toy = {"job": "toy", "parts": ("a", "b")}
    for settings, versions in (({"job": "other"}, {"mjxbal": "test"}),
                               (toy, {"mjxbal": "another"})):
        with pytest.raises(CheckpointError, match="other"):
            Checkpoint(str(tmp_path), settings, versions, resume=True)
    ckpt = Checkpoint(str(tmp_path), toy, {"mjxbal": "test"}, resume=True)
    with pytest.raises(CheckpointError, match="rerun without --resume"):
        ckpt.restore("seq", {"x": jnp.zeros(3), "n": jnp.int32(0)})


def test_a_checkpoint_of_other_mjxbal_code_is_refused(tmp_path, monkeypatch):
    """Pieces computed by two versions of the code are never mixed: a checkpoint saved
    before a package file changed, or by an mjxbal that kept no source digest, is
    refused in one line naming the code."""
    import json

    from mjxbal.runner import checkpoint as ckpt_mod
    toy, versions = {"job": "toy"}, {"mjxbal": "test"}
    Checkpoint(str(tmp_path), toy, versions, resume=False).save("seq", {"x": jnp.ones(3)}, n=1)
    assert Checkpoint(str(tmp_path), toy, versions, resume=True).get("n") == 1
    monkeypatch.setattr(ckpt_mod, "source_digest", lambda: "edited")
    with pytest.raises(CheckpointError, match="other mjxbal code"):
        Checkpoint(str(tmp_path), toy, versions, resume=True)
    monkeypatch.undo()
    progress = tmp_path / "progress.json"
    saved = json.loads(progress.read_text())
    del saved["versions"][ckpt_mod.CODE_KEY]          # as an older mjxbal wrote it
    progress.write_text(json.dumps(saved))
    with pytest.raises(CheckpointError, match="other mjxbal code"):
        Checkpoint(str(tmp_path), toy, versions, resume=True)


def test_killed_dqn_group_resumes_to_the_same_runs(tmp_path):
    from test_dqn import ENV, FAST

    from mjxbal.agents import dqn
    from mjxbal.runner.dqn_groups import train_dqn_group

    hypers = jax.vmap(lambda e: dqn.hyper(FAST, e))(jnp.array([1.0, 0.5]))
    train = functools.partial(train_dqn_group, env=ENV, config=FAST, hypers=hypers,
                              key=jax.random.key(2), episodes=8, max_steps=600, segment=100,
                              devices=1, name="group")

    def run(folder, resume, kill_after=""):
        ckpt = Checkpoint(str(folder), {"job": "dqn"}, {}, resume)
        return train(Runner(ckpt, killing_log(kill_after)))

    want = run(tmp_path / "full", False)
    assert (np.asarray(want.episodes_done) == 8).all()
    with pytest.raises(Killed):
        run(tmp_path / "cut", False, kill_after="group segment 1/6")
    got = run(tmp_path / "cut", True)
    np.testing.assert_array_equal(got.episode_lengths, want.episode_lengths)
    for a, b in zip(jax.tree.leaves(got.online_params), jax.tree.leaves(want.online_params),
                    strict=True):
        np.testing.assert_array_equal(a, b)


def test_a_kill_during_a_save_leaves_the_previous_save_to_resume_from(tmp_path, monkeypatch):
    """A save goes to a new folder and progress.json switches to it last: killed between
    the two, a resume restores the previous save (the old in-place overwrite could not)."""
    from mjxbal.runner import checkpoint as ckpt_mod
    stamp = ({"job": "save"}, {"mjxbal": "test"})
    ckpt = Checkpoint(str(tmp_path), *stamp, resume=False)
    ckpt.save("carry", {"x": jnp.arange(4.0)}, carry={"pieces": 1})

    def killed(*args, **kwargs):
        raise Killed("during the save")

    monkeypatch.setattr(ckpt_mod, "atomic_write", killed)
    with pytest.raises(Killed):
        ckpt.save("carry", {"x": jnp.arange(4.0) + 10}, carry={"pieces": 2})
    monkeypatch.undo()
    back = Checkpoint(str(tmp_path), *stamp, resume=True)
    assert back.get("carry") == {"pieces": 1}
    restored = back.restore("carry", {"x": jnp.zeros(4)})
    np.testing.assert_array_equal(np.asarray(restored["x"]), np.arange(4.0))
    back.save("carry", {"x": jnp.arange(4.0) + 20}, carry={"pieces": 2})
    left = [p.name for p in tmp_path.iterdir() if p.name.startswith("carry")]
    assert len(left) == 2   # the newest save, and the unrecorded one the kill left behind
    np.testing.assert_array_equal(np.asarray(back.restore("carry", {"x": jnp.zeros(4)})["x"]),
                                  np.arange(4.0) + 20)


def scoped_job(runner):
    """The toy job twice, once per scope: the pieces of one must not be taken for the
    other's."""
    with runner.scope("first"):
        a = toy_job(runner)
    with runner.scope("second"):
        b = toy_job(runner)
    return a, b


def test_scoped_pieces_resume_each_in_their_own_scope(tmp_path):
    stamp = ({"job": "scoped"}, {"mjxbal": "test"})
    (want, _), _ = scoped_job(Runner(Checkpoint(str(tmp_path / "full"), *stamp, False),
                                     lambda *_: None))
    seen = []

    def kill_in_second_scope(msg):
        seen.append(msg)
        if sum("segment 2/5" in m for m in seen) == 2:
            raise Killed(msg)

    with pytest.raises(Killed):
        scoped_job(Runner(Checkpoint(str(tmp_path / "cut"), *stamp, False),
                          kill_in_second_scope))
    lines = []
    (a, _), (b, _) = scoped_job(Runner(Checkpoint(str(tmp_path / "cut"), *stamp, True),
                                       lines.append))
    assert float(a["x"]) == float(b["x"]) == float(want["x"])
    resumed = [ln for ln in lines if ln.startswith("resumed after segment")]
    assert resumed == ["resumed after segment 4/5", "resumed after segment 2/5"], lines
