"""`bench --first-step`: how long a fresh interpreter takes to its first vmapped step,
the way a research script starts (`mjxbal.make`, a batched reset, a batched step), with
`jax.jit(jax.vmap(...))` and with `mjxbal.loops.jit_vmap`, each in its own empty
compile cache: one cold run, then warm runs that find the cache (and the exported
programs) the runs before them left."""
from __future__ import annotations

import json
import os
import subprocess
import sys
import tempfile
import time

WAYS = ("jax.jit(jax.vmap)", "jit_vmap")

# the child: the script's first lines, each phase timed; one JSON line at the end
CHILD = """
import json, sys, time
t0 = time.perf_counter()
import jax, jax.numpy as jnp, numpy as np
import mjxbal
from mjxbal.envs.contract import Discrete
from mjxbal.loops import jit_vmap
t1 = time.perf_counter()
env = mjxbal.make(sys.argv[1])
t2 = time.perf_counter()
n = int(sys.argv[3])
batch = jit_vmap if sys.argv[2] == "jit_vmap" else (lambda f: jax.jit(jax.vmap(f)))
state = jax.block_until_ready(batch(env.reset)(jax.random.split(jax.random.PRNGKey(0), n)))
t3 = time.perf_counter()
spec = env.action_spec
action = (np.zeros(n, np.int32) if isinstance(spec, Discrete)
          else np.zeros((n,) + tuple(spec.shape), np.float32))
jax.block_until_ready(batch(env.step)(state, action))
t4 = time.perf_counter()
print(json.dumps({"import_s": t1 - t0, "make_s": t2 - t1, "reset_s": t3 - t2,
                  "step_s": t4 - t3, "first_step_s": t4 - t0}))
"""


def run_once(robot: str, way: str, worlds: int, cache: str) -> dict:
    """One fresh interpreter's phases (s) and its wall time, started to exit."""
    env = os.environ | {"JAX_COMPILATION_CACHE_DIR": cache, "MJXBAL_COMPILE_CACHE": "1",
                        "MJXBAL_EXPORTED": "1"}
    t0 = time.perf_counter()
    done = subprocess.run([sys.executable, "-c", CHILD, robot, way, str(worlds)], env=env,
                          capture_output=True, text=True, check=False)
    wall = time.perf_counter() - t0
    if done.returncode != 0:
        last = (done.stderr.strip().splitlines() or ["no output"])[-1]
        raise RuntimeError(f"the first-step script failed ({way}): {last}")
    return json.loads(done.stdout.strip().splitlines()[-1]) | {"wall_s": wall}


def first_steps(robot: str, worlds: int, warm_runs: int) -> list[dict]:
    """For each way, a cold run and `warm_runs` warm ones: rows of the phases."""
    rows = []
    with tempfile.TemporaryDirectory(prefix="mjxbal-first-step-") as folder:
        for way in WAYS:
            cache = os.path.join(folder, way.replace(".", "_").replace("(", "_").strip(")"))
            for run in range(1 + warm_runs):
                found = run_once(robot, way, worlds, cache)
                rows.append({"way": way, "run": run + 1, "warm": run > 0} | found)
    return rows


def table(robot: str, worlds: int, rows: list[dict]) -> str:
    """The rows as the bench prints them."""
    lines = [f"{robot}, {worlds} worlds: a fresh interpreter's time to its first vmapped step",
             f"{'program':<18} {'run':>3} {'import':>7} {'make':>6} {'reset':>6} {'step':>6} "
             f"{'first step':>10} {'wall':>6}   (s)"]
    for r in rows:
        lines.append(f"{r['way']:<18} {r['run']:>3} {r['import_s']:>7.2f} {r['make_s']:>6.2f} "
                     f"{r['reset_s']:>6.2f} {r['step_s']:>6.2f} {r['first_step_s']:>10.2f} "
                     f"{r['wall_s']:>6.2f}")
    return "\n".join(lines)
