"""The `ars` env's observation and action layout, without JAX, so that a command line
can size a Q-table for its settings check before importing anything heavy."""
from __future__ import annotations

import itertools

FEATURE_NAMES = ("com_x", "com_y", "com_vel_x", "com_vel_y",
                 "lean_fwd", "lean_left", "lean_rate_fwd", "lean_rate_left")
ARM_JOINTS = ("shoulder_pitch", "shoulder_roll")


def arm_actions() -> list[tuple[int, int]]:
    """The discrete actions: shoulder pitch and roll directions in {-1, 0, +1}, the
    same for both arms, so that the arms swing together in any vertical plane.
    Action 0 is (0, 0): arms held, the baseline."""
    combos = itertools.product((-1, 0, 1), repeat=len(ARM_JOINTS))
    return sorted(combos, key=lambda c: (c != (0, 0), c))


NUM_ACTIONS = len(arm_actions())
