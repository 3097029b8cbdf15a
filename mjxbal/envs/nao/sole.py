"""The rounded sole added under each `nao` foot (SPEC section 2; paper section 3.1).

The prosthetic sole is curved front to back, flat side to side, `thickness` at its
thickest point and zero at the heel and toe. Each side of the thickest point is a
parabola with a horizontal tangent there, so the sole is convex and its curvature
radius at the peak is (side length)^2 / (2 thickness): a short side rocks like a
small wheel (easy to tip), a long side like a large one (hard to tip).

Where the thickest point sits. The SPEC says "about 2/3 of the foot length from the
heel"; the paper (section 5.1) says the thickest part was put under the centre of mass,
"around 2/3 of the feet, seen from front to back", i.e. 2/3 from the toe, which on a NAO
foot (ankle about 1/3 of the length from the heel) is under the ankle and the centre of
mass, and it is the placement that makes the robot "tip more easily backwards" (the
short side is then at the back). The default follows the paper: peak 1/3 of the length
from the heel. `peak_from_heel` changes it (1/2: symmetric; 2/3: the SPEC's literal
reading). In every variant the peak sits under the standing centre of mass, so the
variants differ only in the sole's shape, as the paper's explanation requires.
"""
from __future__ import annotations

import numpy as np

FOOT_LENGTH = 0.16      # m, NAO foot, heel to toe
FOOT_WIDTH = 0.088      # m
SOLE_THICKNESS = 0.016  # m at the thickest point (paper: 1.6 cm)
DEFAULT_PEAK_FROM_HEEL = 1.0 / 3.0
PROFILE_POINTS = 25     # points along the profile (per lateral edge)


def profile(peak_from_heel: float = DEFAULT_PEAK_FROM_HEEL, length: float = FOOT_LENGTH,
            thickness: float = SOLE_THICKNESS, n: int = PROFILE_POINTS
            ) -> tuple[np.ndarray, np.ndarray]:
    """Sole thickness along the foot: (x from the peak, m; thickness, m), heel first.
    Points are spaced evenly in each side and one lies exactly at the peak."""
    if not 0.05 <= peak_from_heel <= 0.95:
        raise ValueError("peak_from_heel must be in [0.05, 0.95]")
    back = peak_from_heel * length
    front = length - back
    n_back = max(2, round((n - 1) * peak_from_heel))
    xb = np.linspace(-back, 0.0, n_back + 1)
    xf = np.linspace(0.0, front, n - n_back)[1:]
    x = np.concatenate([xb, xf])
    side = np.where(x < 0, back, front)
    t = thickness * (1.0 - (x / side) ** 2)
    return x, np.maximum(t, 0.0)


def curvature_radii(peak_from_heel: float = DEFAULT_PEAK_FROM_HEEL,
                    length: float = FOOT_LENGTH, thickness: float = SOLE_THICKNESS
                    ) -> tuple[float, float]:
    """Radius of curvature at the peak of the (back, front) side, m."""
    back = peak_from_heel * length
    front = length - back
    return back ** 2 / (2 * thickness), front ** 2 / (2 * thickness)


def parts(peak_x: float, peak_from_heel: float = DEFAULT_PEAK_FROM_HEEL,
          width: float = FOOT_WIDTH, thickness: float = SOLE_THICKNESS
          ) -> tuple[float, np.ndarray, np.ndarray]:
    """The sole as two convex collision pieces that meet at the peak with a common
    horizontal tangent, so that their union is the whole profile without a notch:

    - a sphere with the curvature of the more sharply curved side: a single smooth
      contact point, so the unstable rocking on that side has no artificial flats;
    - a thin convex mesh (the other side's profile, from the peak to its end; two
      lateral edges), which lies below the sphere on that side and nowhere else.

    Returns (sphere radius, sphere centre (3,), mesh vertices (2n, 3)) in the foot-
    bottom frame (x forward, z up, flat foot bottom at z = 0, peak at x = `peak_x`).
    """
    back, front = curvature_radii(peak_from_heel, thickness=thickness)
    radius = min(back, front)
    centre = np.array([peak_x, 0.0, radius - thickness])
    x, t = profile(peak_from_heel, thickness=thickness)
    keep = x >= 0 if front >= back else x <= 0
    x, t = x[keep], t[keep]
    rows = [np.stack([x + peak_x, np.full_like(x, y), -t], axis=1)
            for y in (-width / 2, width / 2)]
    return float(radius), centre, np.concatenate(rows)
