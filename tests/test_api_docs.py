"""The API reference builds from the docstrings (pdoc): every module imports, and the
library's entry points have their pages."""
import os
import subprocess
import sys

import pytest

ENTRY_POINTS = {"mjxbal.html": "make", "mjxbal/loops/rollout.html": "rollout",
                "mjxbal/loops/qlearning.html": "train_q", "mjxbal/loops/dqn.html": "train_dqn",
                "mjxbal/render/rollout_clip.html": "trajectory",
                "mjxbal/envs/contract.html": "Env"}   # page: the name it documents


@pytest.mark.timeout(300)
def test_api_reference_builds(tmp_path):
    out = tmp_path / "api"
    run = subprocess.run([sys.executable, "-m", "pdoc", "-o", str(out), "mjxbal"],
                         capture_output=True, text=True, env=os.environ | {"MUJOCO_GL": "egl"})
    assert run.returncode == 0, run.stderr[-2000:]
    problems = [ln for ln in run.stderr.splitlines() if "Error importing" in ln
                or "does not resolve" in ln]
    assert not problems, problems
    for page, name in ENTRY_POINTS.items():
        assert f'id="{name}"' in (out / page).read_text(), page
