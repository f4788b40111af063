"""Joint walls: joint values at which every configuration collides, so no path crosses them.

With +-360 deg limits the shoulder lift's values split into pieces separated by the angle that
points the upper arm straight down into the table: two configurations on different sides of
such a wall cannot be joined by any path, so the planner can say so at once instead of
searching until its budget runs out, and `reach` can prefer the 2 pi equivalents on the
current configuration's side.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

_TWO_PI = 2.0 * math.pi


class JointWalls:
    """The walls of each joint inside its limits, expanded to all 2 pi equivalents [rad]."""

    def __init__(
        self, walls_deg: Sequence[tuple[int, float]], lower: np.ndarray, upper: np.ndarray
    ) -> None:
        """Args:
        walls_deg: (joint index, angle [deg]) pairs from the cell config.
        lower: (6,) lower joint limits [rad].
        upper: (6,) upper joint limits [rad].
        """
        per_joint: dict[int, list[float]] = {}
        for joint, deg in walls_deg:
            base = math.radians(deg)
            for k in range(-3, 4):
                w = base + k * _TWO_PI
                if lower[joint] < w < upper[joint]:
                    per_joint.setdefault(joint, []).append(w)
        self.joints = tuple(sorted(per_joint))
        self._walls = tuple(np.array(sorted(per_joint[j])) for j in self.joints)
        self._lower, self._upper = lower, upper

    def crossed(self, q_a: np.ndarray, q_b: np.ndarray) -> tuple[int, float] | None:
        """The first (joint index, wall [deg]) lying between q_a and q_b, or None."""
        for joint, walls in zip(self.joints, self._walls, strict=True):
            lo, hi = sorted((q_a[joint], q_b[joint]))
            between = walls[(walls > lo) & (walls < hi)]
            if len(between):
                return joint, math.degrees(float(between[0]))
        return None

    def piece(self, q_ref: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The joint limits narrowed, joint by joint, to the piece between walls that holds
        q_ref: (6,) lower, (6,) upper [rad].

        A configuration is joinable to q_ref only inside these bounds; each piece is at most
        2 pi wide, so at most one 2 pi equivalent of a joint value lies in it, and the nearest
        equivalent within these bounds is the one on q_ref's side.
        """
        lo, hi = self._lower.copy(), self._upper.copy()
        for joint, walls in zip(self.joints, self._walls, strict=True):
            side = int(np.searchsorted(walls, q_ref[joint]))
            if side > 0:
                lo[joint] = max(lo[joint], walls[side - 1])
            if side < len(walls):
                hi[joint] = min(hi[joint], walls[side])
        return lo, hi
