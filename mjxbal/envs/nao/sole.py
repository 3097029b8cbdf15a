"""The rounded sole added under each `nao` foot (SPEC section 2; paper section 3.1).

The prosthetic sole is curved front to back, flat side to side, `SOLE_THICKNESS` at
its thickest point, and covers the foot's outline (heel to toe). The paper fixes only
that much and what it did: the robot "was able to lose balance forwards and backwards
while being in the upright position", tilting backwards more easily, the front "giving
some resistance when tilting forwards". So the sole is a stated family, `Sole`:

- `peak_from_heel`: where it is thickest, as a fraction of the foot from the heel. It
  always sits under the standing centre of mass (the paper's placement), which on this
  foot is 1/3 of the length from the heel ("around 2/3 of the feet, seen from front to
  back"); the other variants move the sole's outline instead.
- `back_radius`, `front_radius`: the radius of each side at the peak. Both None: each
  side the parabola from the peak to zero at the heel or toe (the last landings' sole,
  built as a sphere for its sharper side and a convex mesh for the other, `parts`).
  Both given: each side a circular arc of that radius from the peak (a "two-arc" sole),
  up to where it meets the foot's bottom; beyond, the foot's flat bottom, which the pole
  catches the robot before reaching. A mesh side is not smooth enough for a side that
  must tip: its facets and the soft contact's patch of vertices hold the robot up (a
  symmetric mesh sole stood 31 s where the same sphere falls in 2.2 s), so the two-arc
  sole is two spheres, the one under the foot chosen by its pitch (`arc_for`): the
  lowest point of the convex two-arc profile is on the front arc exactly when the
  foot is pitched forward.
- `ellipse_radius`: one smooth tilted ellipse through heel and toe (`ellipse`).

Rocking on a side whose radius is below the centre of mass's height over the floor is
unstable (upright is lost that way); above it, stable. `SOLES` names the variants the
study measures; which one meets the paper's constraints is decided by `choose_sole`'s
rule (written before measuring) from passive fall times, not by the controllers' results.
"""
from __future__ import annotations

import dataclasses

import numpy as np

FOOT_LENGTH = 0.16      # m, NAO foot, heel to toe
FOOT_WIDTH = 0.088      # m
SOLE_THICKNESS = 0.016  # m at the thickest point (paper: 1.6 cm)
PROFILE_POINTS = 25     # points along the profile (per lateral edge)


@dataclasses.dataclass(frozen=True)
class Sole:
    """One member of the sole family (see the module docstring)."""

    peak_from_heel: float = 1.0 / 3.0
    back_radius: float | None = None   # m; None = the parabola to the heel
    front_radius: float | None = None  # m; None = the parabola to the toe
    ellipse_radius: float | None = None  # m: one smooth ellipse instead (see `ellipse`)

    def __post_init__(self):
        if not 0.05 <= self.peak_from_heel <= 0.95:
            raise ValueError("peak_from_heel must be in [0.05, 0.95]")
        if (self.back_radius is None) != (self.front_radius is None):
            raise ValueError("a sole takes both side radii or neither")
        for r in (self.back_radius, self.front_radius, self.ellipse_radius):
            if r is not None and not 0.01 <= r <= 10.0:
                raise ValueError(f"a sole radius must be in [0.01, 10] m, got {r}")

    def sides(self, length: float = FOOT_LENGTH) -> tuple[float, float]:
        """(back, front) length of the sole from its peak, m."""
        back = self.peak_from_heel * length
        return back, length - back

    def radii(self, length: float = FOOT_LENGTH,
              thickness: float = SOLE_THICKNESS) -> tuple[float, float]:
        """Radius of curvature at the peak of the (back, front) side, m."""
        if self.ellipse_radius is not None:
            return self.ellipse_radius, self.ellipse_radius
        back, front = self.sides(length)
        rb = back ** 2 / (2 * thickness) if self.back_radius is None else self.back_radius
        rf = front ** 2 / (2 * thickness) if self.front_radius is None else self.front_radius
        return float(rb), float(rf)


ONE_SIDED = Sole()  # the last landings' sole: parabolas from the peak to heel and toe
SOLES: dict[str, Sole] = {
    "one-sided (parabolas to heel and toe)": ONE_SIDED,
    "symmetric sphere (peak mid-foot)": Sole(0.5, 0.2, 0.2),
    "tilted ellipse through heel and toe": Sole(1.0 / 3.0, ellipse_radius=0.26),
    "front third (SPEC's literal reading)": Sole(2.0 / 3.0),
}
# Front radii tried, back arc kept at the one-sided sole's 0.089 m: `choose_sole`'s family.
FRONT_RADII = (0.12, 0.16, 0.20, 0.24, 0.28, 0.32)


def ellipse(shape: Sole, length: float = FOOT_LENGTH, thickness: float = SOLE_THICKNESS
            ) -> tuple[np.ndarray, np.ndarray, float]:
    """The smooth sole: the one ellipse (in the foot's x-z plane) that is lowest at the
    peak, `thickness` below the foot, with radius of curvature `shape.ellipse_radius`
    there, and meets the foot's bottom exactly at the heel and the toe. With the peak
    off the middle the ellipse is tilted, so its curvature changes unequally either
    way: one smooth convex piece, one contact point, no flats.

    In the peak's frame (x forward, z up from the peak) the conic through the peak with
    a horizontal tangent is a x^2 + 2 b x z + c z^2 = z, a = 1 / (2 radius); passing
    through the heel and toe fixes b and c. Returns (centre (x, z) from the peak,
    semi-axes (2,), angle of the first semi-axis from +x about -y, rad)."""
    back, front = shape.sides(length)
    xb, xf, t = -back, front, thickness
    a = 1.0 / (2.0 * shape.ellipse_radius)
    b = -a * (xb + xf) / (2.0 * t)
    c = (t - a * xb ** 2 - 2.0 * b * xb * t) / t ** 2
    q = np.array([[a, b], [b, c]])
    if np.linalg.det(q) <= 0:
        raise ValueError(f"no ellipse has radius {shape.ellipse_radius} m at this peak "
                         "and meets heel and toe (it would be a hyperbola)")
    centre = np.linalg.solve(q, [0.0, 0.5])
    level = centre @ q @ centre
    eig, vec = np.linalg.eigh(q)
    axes = np.sqrt(level / eig)
    return centre, axes, float(np.arctan2(-vec[1, 0], vec[0, 0]))


def front_variant(front_radius: float) -> Sole:
    """The two-arc sole with the one-sided sole's back radius and `front_radius`."""
    return Sole(ONE_SIDED.peak_from_heel, ONE_SIDED.radii()[0], front_radius)


# What `robots.nao.soles.choose_sole`'s rule picks (tests/test_nao_soles.py recomputes it).
CHOSEN = front_variant(0.28)


def is_two_arc(shape: Sole) -> bool:
    """Whether `shape` is built as two switched spheres (see the module docstring)."""
    return shape.back_radius is not None and shape.front_radius is not None


def profile(shape: Sole = ONE_SIDED, length: float = FOOT_LENGTH,
            thickness: float = SOLE_THICKNESS, n: int = PROFILE_POINTS
            ) -> tuple[np.ndarray, np.ndarray]:
    """Sole thickness along the foot: (x from the peak, m; thickness, m), heel first.
    Points are spaced evenly in each side and one lies exactly at the peak."""
    back, front = shape.sides(length)
    rb, rf = shape.radii(length, thickness)
    n_back = max(2, round((n - 1) * shape.peak_from_heel))
    xb = np.linspace(-back, 0.0, n_back + 1)
    xf = np.linspace(0.0, front, n - n_back)[1:]
    x = np.concatenate([xb, xf])
    radius = np.where(x < 0, rb, rf)
    return x, np.maximum(thickness - x ** 2 / (2 * radius), 0.0)


def parts(peak_x: float, shape: Sole = ONE_SIDED, width: float = FOOT_WIDTH,
          thickness: float = SOLE_THICKNESS) -> tuple[float, np.ndarray, np.ndarray]:
    """The sole as two convex collision pieces that meet at the peak with a common
    horizontal tangent, so that their union is the whole profile without a notch:

    - a sphere with the curvature of the more sharply curved side: a single smooth
      contact point, so the unstable rocking on that side has no artificial flats;
    - a thin convex mesh (the other side's profile, from the peak to its end; two
      lateral edges), which lies below the sphere on that side and nowhere else.

    Returns (sphere radius, sphere centre (3,), mesh vertices (2n, 3)) in the foot-
    bottom frame (x forward, z up, flat foot bottom at z = 0, peak at x = `peak_x`).
    """
    back, front = shape.radii(thickness=thickness)
    radius = min(back, front)
    centre = np.array([peak_x, 0.0, radius - thickness])
    x, t = profile(shape, thickness=thickness)
    keep = x >= 0 if front >= back else x <= 0
    x, t = x[keep], t[keep]
    rows = [np.stack([x + peak_x, np.full_like(x, y), -t], axis=1)
            for y in (-width / 2, width / 2)]
    return float(radius), centre, np.concatenate(rows)
