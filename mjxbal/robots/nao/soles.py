"""Which sole meets the paper's description, decided from the passive robot alone.

The paper says of its prosthetic only that the robot "was able to lose balance forwards
and backwards while being in the upright position", that tilting backwards was easier,
and that the front gave "some resistance when tilting forwards". `choose_sole` turns
that into a rule, fixed before any controller was run on the candidates:

1. the peak stays where the paper put it (under the centre of mass, 1/3 of the foot
   from the heel) and the back side keeps the parabola to the heel;
2. with the arms still, a start nudged forward (+`init_rate`) first falls *forward*,
   within the paper's ad-hoc execution (300 actions), and one nudged backward first
   falls *backward*, sooner than the forward one falls (backward is easier);
3. of the front radii that pass, the largest: the least change from the last landing's
   sole (whose front, 0.356 m, does not let upright be lost forward) and the most
   "resistance when tilting forwards".

Native MuJoCo on the env's own model: a few rollouts, nothing to compile.
"""
from __future__ import annotations

import dataclasses

import mujoco
import numpy as np

from mjxbal import envs
from mjxbal.agents.adhoc import AdhocConfig
from mjxbal.envs.nao import sole as nao_sole
from mjxbal.envs.nao.env import ARMS_DOWN

EXECUTION_S = 300 * AdhocConfig().period  # the paper's ad-hoc execution


@dataclasses.dataclass(frozen=True)
class PassiveFall:
    """One sole, arms still: radii and how a forward and a backward nudge end."""

    name: str
    shape: nao_sole.Sole
    back_radius: float
    front_radius: float
    com_height: float        # m, the standing centre of mass over the floor
    forward_s: float         # s to the first fall (pole or fall angle); inf = none
    forward_sign: int        # +1 fell forward, -1 backward, 0 stayed up
    backward_s: float
    backward_sign: int

    @property
    def meets(self) -> bool:
        """Rule 2 of the module docstring."""
        return (self.forward_sign == 1 and self.forward_s <= EXECUTION_S
                and self.backward_sign == -1 and self.backward_s < self.forward_s)


def _first_fall(env, m: mujoco.MjModel, rate: float, seconds: float) -> tuple[float, int]:
    """(seconds, direction) of the first pole contact or fall angle, arms still."""
    d = mujoco.MjData(m)
    d.ctrl[:] = ARMS_DOWN
    d.qvel[env.pitch_dof] = rate
    for i in range(int(round(seconds / m.opt.timestep))):
        if env.arcs is not None:
            env.arcs.set_native(m, d)
        mujoco.mj_step(m, d)
        z = d.xmat[env.torso].reshape(3, 3)[:, 2]
        pitch = float(np.arctan2(z[0], z[2]))
        if env.pole_contact(d) or abs(pitch) > env.config.fall_angle:
            return (i + 1) * m.opt.timestep, int(np.sign(pitch))
    return float("inf"), 0


def passive_fall(name: str, shape: nao_sole.Sole, seconds: float = 2 * EXECUTION_S
                 ) -> PassiveFall:
    """Radii and the two nudged falls of `shape` (see `PassiveFall`)."""
    env = envs.make("nao", sole=shape)
    m = env.mj_model
    d = mujoco.MjData(m)
    mujoco.mj_forward(m, d)
    com_height = float(d.subtree_com[env.torso][2])
    rate = env.config.init_rate
    fwd = _first_fall(env, m, rate, seconds)
    back = _first_fall(env, m, -rate, seconds)
    rb, rf = shape.radii()
    return PassiveFall(name, shape, rb, rf, com_height, fwd[0], fwd[1], back[0], back[1])


def candidates() -> dict[str, nao_sole.Sole]:
    """Rule 1's family (front radius swept) and the named variants."""
    family = {f"two arcs, front {r:.2f} m": nao_sole.front_variant(r)
              for r in nao_sole.FRONT_RADII}
    return family | nao_sole.SOLES


def choose_sole(falls: list[PassiveFall]) -> PassiveFall:
    """Rule 3: the largest front radius of rule 1's family that meets rule 2."""
    family = [f for f in falls if nao_sole.is_two_arc(f.shape) and f.meets
              and f.shape.peak_from_heel == nao_sole.ONE_SIDED.peak_from_heel]
    if not family:
        raise ValueError("no sole of the family meets the paper's constraints")
    return max(family, key=lambda f: f.front_radius)
