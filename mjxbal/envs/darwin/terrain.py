"""The `darwin` terrain as per-episode parameters: a flat ground that ends at
`ground_edge`, and a board (hinged at `board_hinge` on the ground's level) whose
inclination may change during the episode. Both are mocap boxes, placed every physics
step, so one compiled program serves every slope, ramp and moving board.

- a ramp walk: the ground ends at x = e and the board rises (or falls) from there;
- a tilting board: the ground is out of the way and the board turns under the feet;
- flat ground: the ground reaches past where the robot can walk, the board beyond it.
"""
from __future__ import annotations

from typing import Any

import jax
import jax.numpy as jnp
from flax import struct

GROUND_HALF = (5.0, 2.0, 0.05)   # m, the MJCF's "ground" box
BOARD_HALF = (1.5, 1.0, 0.02)    # m, the MJCF's "board" box
FAR = 1e3                         # m: "no terrain here"


@struct.dataclass
class Terrain:
    """Where the ground ends and how the board lies. The board's inclination at time t
    is `tilt + rate t + amp sin(2 pi t / period)` (rad, + rises toward +x); its centre sits
    `centre` m along it from the hinge (1.5: a ramp starting at the hinge; 0: a board
    centred on it)."""

    ground_edge: jax.Array
    board_hinge: jax.Array
    centre: jax.Array
    tilt: jax.Array
    amp: jax.Array
    period: jax.Array
    rate: jax.Array

    @classmethod
    def make(cls, ground_edge: Any = 5.0, board_hinge: Any = 5.0, centre: Any = 1.5,
             tilt: Any = 0.0, amp: Any = 0.0, period: Any = 1.0, rate: Any = 0.0
             ) -> "Terrain":
        f = lambda x: jnp.asarray(x, jnp.float32)  # noqa: E731
        return cls(f(ground_edge), f(board_hinge), f(centre), f(tilt), f(amp), f(period),
                   f(rate))

    @classmethod
    def flat(cls) -> "Terrain":
        return cls.make()

    @classmethod
    def ramp(cls, slope: Any, edge: Any = 0.1) -> "Terrain":
        """Flat ground to x = `edge`, then an incline of `slope` rad (+ up, - down)."""
        return cls.make(ground_edge=edge, board_hinge=edge, centre=BOARD_HALF[0], tilt=slope)

    @classmethod
    def board(cls, tilt: Any = 0.0, amp: Any = 0.0, period: Any = 1.0, rate: Any = 0.0
              ) -> "Terrain":
        """A board under the feet (hinged below the robot's start) turning about y."""
        return cls.make(ground_edge=-FAR, board_hinge=0.0, centre=0.0, tilt=tilt, amp=amp,
                        period=period, rate=rate)


def board_angle(terrain: Terrain, time: jax.Array) -> jax.Array:
    """The board's inclination (rad) at `time` s."""
    return (terrain.tilt + terrain.rate * time
            + terrain.amp * jnp.sin(2.0 * jnp.pi * time / terrain.period))


def _board_frame(terrain: Terrain, time: jax.Array) -> tuple[jax.Array, jax.Array, jax.Array]:
    """The board's hinge point, its up-slope direction and its surface normal."""
    angle = board_angle(terrain, time)
    hinge = jnp.stack([terrain.board_hinge, 0.0, 0.0])
    along = jnp.stack([jnp.cos(angle), 0.0, jnp.sin(angle)])
    normal = jnp.stack([-jnp.sin(angle), 0.0, jnp.cos(angle)])
    return hinge, along, normal


def mocap_poses(terrain: Terrain, time: jax.Array) -> tuple[jax.Array, jax.Array]:
    """Positions (2, 3) and quaternions (2, 4) of the ground and board mocap bodies."""
    hinge, along, normal = _board_frame(terrain, time)
    board_pos = hinge + terrain.centre * along - BOARD_HALF[2] * normal
    half = -0.5 * board_angle(terrain, time)          # rising toward +x turns about -y
    board_quat = jnp.stack([jnp.cos(half), 0.0, jnp.sin(half), 0.0])
    edge = jnp.maximum(terrain.ground_edge, -FAR / 2)
    ground_pos = jnp.stack([edge - GROUND_HALF[0], 0.0,
                            jnp.where(terrain.ground_edge < -FAR / 2, -FAR, -GROUND_HALF[2])])
    ground_quat = jnp.array([1.0, 0.0, 0.0, 0.0])
    return jnp.stack([ground_pos, board_pos]), jnp.stack([ground_quat, board_quat])


def gap(terrain: Terrain, time: jax.Array, points: jax.Array) -> jax.Array:
    """Height (n,) of each point (n, 3) above the terrain surface under it (the nearer
    of the ground's top and the board's); < 0 is inside the terrain."""
    hinge, along, normal = _board_frame(terrain, time)
    rel = points - hinge
    on_board = jnp.abs(rel @ along - terrain.centre) <= BOARD_HALF[0]
    board = jnp.where(on_board, rel @ normal, FAR)
    ground = jnp.where(points[:, 0] <= terrain.ground_edge, points[:, 2], FAR)
    return jnp.minimum(ground, board)


def set_terrain(data: Any, terrain: Terrain, time: jax.Array) -> Any:
    """`data` with both mocap bodies placed for `time`."""
    pos, quat = mocap_poses(terrain, time)
    return data.replace(mocap_pos=pos, mocap_quat=quat)
