"""The README's quickstart runs as written in a fresh process; the library page's
examples run as written, and the same seed gives the same Q-table bit for bit. (All slow:
each compiles the pages' own programs for code paths the default suite checks.)"""
import os
import pathlib
import re
import subprocess
import sys

import numpy as np
import pytest

ROOT = pathlib.Path(__file__).resolve().parents[1]
README = ROOT / "README.md"
LIBRARY = ROOT / "docs" / "library.md"


@pytest.mark.slow  # four ars programs in a fresh interpreter; each piece has its default test
@pytest.mark.timeout(500)
def test_quickstart_runs_as_written(tmp_path):
    """Make, jit, vmap, train with a progress hook, roll out and draw: the README's one
    python block, run by a fresh interpreter in an empty folder, with no MUJOCO_GL of
    the suite's (headless, mjxbal's own choice must draw)."""
    blocks = re.findall(r"```python\n(.*?)```", README.read_text(), flags=re.S)
    assert len(blocks) == 1, "the README has one python block: the quickstart"
    script = tmp_path / "quickstart.py"
    script.write_text(blocks[0])
    run = subprocess.run([sys.executable, str(script)], cwd=tmp_path, capture_output=True,
                         text=True, env=_without_gl_choice(), timeout=480)
    assert run.returncode == 0, run.stderr[-3000:]
    lines = run.stdout.splitlines()
    reports = [ln for ln in lines if ln.split(" ")[0].isdigit()]
    assert [int(ln.split(" ")[0]) for ln in reports] == list(range(6, 61, 6)), lines
    assert "'env_steps': 960.0" in reports[-1]
    assert any(ln.startswith("survived a 25 N·s push: ") for ln in lines), lines
    clip = tmp_path / "ars_push.mp4"
    assert clip.exists() and clip.stat().st_size > 10_000


def readme_example() -> str:
    blocks = re.findall(r"```python\n(.*?)```", LIBRARY.read_text(), flags=re.S)
    examples = [b for b in blocks if "train_q" in b]
    assert examples, "docs/library.md has a python example of the library"
    return examples[0]


@pytest.mark.slow  # test_qlearning's reproducibility, on the page's ars programs
@pytest.mark.timeout(400)
def test_readme_example_runs_and_is_reproducible(capsys):
    namespace: dict = {}
    exec(compile(readme_example(), str(LIBRARY), "exec"), namespace)
    out = capsys.readouterr().out
    assert "arms held:" in out and "with ARS:" in out
    jax = namespace["jax"]
    q_again, stats_again = namespace["train"](jax.random.PRNGKey(0))
    np.testing.assert_array_equal(np.asarray(q_again), np.asarray(namespace["q"]))
    assert float(stats_again.env_steps) == 8 * 50
    assert float(np.abs(np.asarray(q_again)).sum()) > 0, "the table learned something"
    held = np.asarray(namespace["evaluate"](q_again, False).survived)
    assert held[0] == 1.0, "a 10 N·s forward push is survived with the arms held"


def _block(marker: str) -> str:
    blocks = re.findall(r"```python\n(.*?)```", LIBRARY.read_text(), flags=re.S)
    found = [b for b in blocks if marker in b]
    assert found, f"docs/library.md has a python example with {marker!r}"
    return found[0]


@pytest.mark.slow  # test_contract's shapes and errors, on the page's nao programs
@pytest.mark.timeout(400)
def test_readme_env_example_runs_as_written(capsys):
    """Make an env, read its action spec and dt, jit and vmap reset/step, and get the
    one-line error for a wrong action."""
    namespace: dict = {}
    exec(compile(_block("mjxbal.make(\"nao\")"), str(LIBRARY), "exec"), namespace)
    out = capsys.readouterr().out.splitlines()
    assert out[0].startswith("Discrete(n=2") and "0.086" in out[0]
    assert out[1].startswith("(16, 3)")
    assert out[2].startswith("nao: a discrete action is one integer in 0..1")
    assert float(namespace["state"].done.max()) == 0.0


def _without_gl_choice() -> dict[str, str]:
    """This environment less the GL settings (the suite's conftest sets MUJOCO_GL)."""
    headless = "DISPLAY" not in os.environ and "WAYLAND_DISPLAY" not in os.environ
    return {k: v for k, v in os.environ.items() if not (headless and k == "MUJOCO_GL")}
