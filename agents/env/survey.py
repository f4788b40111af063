"""The survey start: one scan that shows how the part lies, then the table turned to where a
nominally clamped part would have stood for that scan.

Why: with relative table turns and the table-aligned observation (``agents.env.observation``), a
policy is already equivariant to the part's yaw after its first scan: a part turned by psi at
table angle t looks exactly like the nominal part at t + psi, and every later turn acts the same
on both. Only the first scan breaks it: taken before anything is seen, it shows a turned part
from a side the policy never saw first, and from there the shipped policy replays its routine
badly (docs/results.md, the returns suite). A policy that starts from the survey, with the part's
yaw estimated from it and the scan retaken at the nominal relative orientation (the table at
-psi), begins every lying part from the state it knows, plus what the survey added.

The rule lives here so that training (``InspectEnv(start="survey")``, with the clamping's own yaw
and noise standing in for the estimator's error) and the planner (``agents.policies.canonical``,
with the learned estimate) take the same two views.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from agents.env.actions import View

__all__ = ["SurveyStart", "wrap_deg"]


def wrap_deg(angle_deg: float) -> float:
    """An angle in [-180, 180) [deg]."""
    return (float(angle_deg) + 180.0) % 360.0 - 180.0


@dataclass(frozen=True)
class SurveyStart:
    """The survey view and when its scan is retaken.

    Attributes:
        phi_deg, theta_deg, r_m: the survey's arm pose (``View``); the table stands at 0 deg. The
            canonical planner uses its base policy's own first view, so a nominal part's episode
            is the base policy's.
        threshold_deg: a lying part turned by less than this needs no retake: the survey was
            (nearly) the nominal first scan.
    """

    phi_deg: float
    theta_deg: float
    r_m: float
    threshold_deg: float = 20.0

    def __post_init__(self) -> None:
        values = (self.phi_deg, self.theta_deg, self.r_m, self.threshold_deg)
        if not all(math.isfinite(v) for v in values) or self.r_m <= 0.0:
            raise ValueError(f"survey start {values} must be finite with r_m > 0")
        if not 0.0 <= self.threshold_deg <= 180.0:
            raise ValueError(f"survey threshold_deg {self.threshold_deg} must be in 0..180")

    @property
    def view(self) -> View:
        """The survey's view with the table where it stands at the start (0 deg)."""
        return View(self.phi_deg, self.theta_deg, self.r_m, 0.0)

    def retake_turn_deg(self, orientation_deg: float, lying: bool) -> float | None:
        """The table turn [deg, 0..360) that retakes the survey, or None when none is needed.

        A part's orientation in the cell is the table angle plus its yaw in the clamp; the
        survey, taken at table angle t, saw it at ``orientation_deg`` = t + yaw, and a nominally
        clamped part at t = 0. Turning the table by minus that orientation shows the part as
        the survey showed a nominal one. A standing part is not retaken: no nominal episode
        starts from it, and about its axis a standing motor looks nearly alike from every side.

        Args:
            orientation_deg: the part's (estimated) orientation at the survey [deg].
            lying: whether the part lies on its side.
        """
        if not lying or abs(wrap_deg(orientation_deg)) <= self.threshold_deg:
            return None
        return float(-orientation_deg % 360.0)
