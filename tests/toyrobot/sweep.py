"""The slider's `SweepSpec`: sliding free and braked, nothing to train."""
from mjxbal import make
from mjxbal.loops.rollout import constant, rollout
from mjxbal.runner import grid
from mjxbal.runner.sweep import Column
from toyrobot.env import SliderTask


class SliderSweep:
    robot = "slider"
    controllers = ("free", "braked")
    labels = {"free": "sliding free", "braked": "braked"}
    note = "(N·s; expected c·d and (c + k)·d, less one step's overshoot)"

    def __init__(self, settings):
        self.s = settings
        self.env = make("slider")
        self.mj_model = self.env.mj_model
        self.metric_names = self.env.metric_names
        self.chunk = self.block_cells = settings.chunk
        self.devices = settings.devices

    def train(self, runner, key):
        return (), {}

    def evaluate_cell(self, shared, task, key, index):
        env, slider = self.env, SliderTask.make(push=task)
        free, braked = (rollout(env, constant(a), key, slider, env.max_steps) for a in (0, 1))
        return {"free": free, "braked": braked}

    def cell_env_steps(self):
        return 2 * self.env.max_steps

    def steps(self, result):
        n = 2 * self.s.cells * self.env.max_steps
        return n, n * self.env.n_substeps

    def columns(self, result):
        out = []
        for c in self.controllers:
            values = grid.largest_survived(result.survived(c), result.impulses)
            out.append(Column(f"{c}_impulse", [float(v) for v in values], c, polar_label=c))
        return out

    def meta(self, result):
        return {}


def make_spec(settings):
    return SliderSweep(settings)
