"""The slider's study, under two readings of its "paper" (the brake's gain as written,
and half of it, as a text with an ambiguous unit might be read): the largest impulse the
braked slider survives, every reading and impulse in one vmapped program (the gain is a
traced field: it lives in the task)."""
import jax
import jax.numpy as jnp
import numpy as np

from mjxbal import make
from mjxbal.envs.push import PushTask
from mjxbal.loops.rollout import constant, rollout
from mjxbal.runner import grid, readings
from mjxbal.runner.readings import Claim, Reading
from toyrobot.env import DAMPING, LIMIT, SliderTask

READINGS = (Reading("as written", {}, "k = 12 N·s/m"),
            Reading("half the gain", {"brake": 6.0}, "k read in the other unit: 6 N·s/m"))
CLAIMS = (Claim("braked impulse", "(c + k) d = 9.9 N·s, so at least 9 N·s on a 1 N·s grid",
                lambda r: r["braked_impulse"], lambda x: x >= 9.0),)
TRACED = frozenset({"brake"})


def _group(settings, group, runner):
    env = make("slider")
    impulses = grid.impulses(1.0, settings.max_impulse)
    del runner
    gains = [readings.settings_for(settings, r).brake for r in group]

    def survived(gain, impulse):
        task = SliderTask.make(push=PushTask.make(0.0, impulse), brake=gain)
        return rollout(env, constant(1), jax.random.PRNGKey(settings.seed), task,
                       env.max_steps).survived

    fn = jax.jit(jax.vmap(jax.vmap(survived, (None, 0)), (0, None)))
    out = np.asarray(fn(jnp.asarray(gains, jnp.float32), jnp.asarray(impulses, jnp.float32)))
    return [{"braked_impulse": float(grid.largest_survived(row[None], impulses)[0]),
             "expected": (DAMPING + g) * LIMIT} for g, row in zip(gains, out, strict=True)]


def run(settings, runner):
    return readings.run(READINGS, settings, runner, _group, TRACED)
