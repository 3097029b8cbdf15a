"""The arm page's clip: a few faithful Monte Carlo runs on the first velocity window,
trained as the study trains them (`python -m mjxbal.experiments arm`) until one has
learned, then that run's greedy strike drawn with `mjxbal.render.trajectory`.

    python experiments/arm/clip.py [out.gif]
"""
import sys

import jax
import numpy as np

from mjxbal.agents import Discretiser
from mjxbal.batching import stack_trees
from mjxbal.loops import mc
from mjxbal.loops.qlearning import greedy_policy
from mjxbal.loops.rollout import rollout
from mjxbal.render import trajectory
from mjxbal.robots.arm import study
from mjxbal.robots.arm.settings import ArmStudySettings

RUNS, WINDOW = 8, "[-4.25, -3.75]"


def main(out: str) -> None:
    s = ArmStudySettings()
    env = study.make_env(s)
    disc = Discretiser.make(env.config.obs_low, env.config.obs_high, env.config.bins)
    tasks = stack_trees([study.task_for(s, WINDOW)] * RUNS)
    configs = stack_trees([study.mc_config(s)] * RUNS)
    carry = jax.jit(mc.group_start(env, disc, s.episodes, RUNS, 1))(
        jax.random.split(jax.random.PRNGKey(s.seed), RUNS), tasks)
    segment = jax.jit(mc.group_segment(env, disc, s.segment, s.episodes, "in_window", RUNS,
                                       1, streak=s.streak))
    for done in range(0, s.train_steps, s.segment):
        carry = segment(carry, tasks, configs)
        learned = np.flatnonzero(np.asarray(carry.learned_at) >= 0)
        print(f"{done + s.segment} steps: {learned.size}/{RUNS} learned", flush=True)
        if learned.size:
            break
    row = int(learned[0]) if learned.size else int(np.argmax(np.asarray(carry.streak)))
    task = jax.tree.map(lambda x: x[row], tasks)
    strike = jax.jit(lambda q: rollout(env, greedy_policy(q, disc), jax.random.PRNGKey(0),
                                       task, env.steps_for(1.0), keep_frames=True))
    trace = strike(carry.q[row])
    what = "learned" if learned.size else "not learned (longest streak)"
    print(f"run {row} ({what}, at episode {int(carry.learned_at[row])}); "
          f"strike metrics {jax.tree.map(float, trace.metrics)}")
    trajectory(env, trace, out, fps=30.0, direction_deg=0.0,
               title=f"arm: a greedy strike of a run that learned window {WINDOW} m/s")


if __name__ == "__main__":
    main(sys.argv[1] if len(sys.argv) > 1 else "experiments/arm/strike.gif")
