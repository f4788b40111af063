"""The errors of a next-view decision: a leaf module, so the decision, the registry of planners
and every face (HTTP, ROS 2, the demo) name them without importing each other."""

from __future__ import annotations

__all__ = [
    "NextViewError",
    "NoReachableViewError",
    "PolicyMismatchError",
    "PolicyUnavailableError",
    "UnknownPolicyError",
]


class NextViewError(Exception):
    """Root of the errors a next-view decision raises."""


class UnknownPolicyError(NextViewError, KeyError):
    """A policy name that the registry does not hold."""

    def __str__(self) -> str:
        return str(self.args[0])


class PolicyMismatchError(NextViewError, ValueError):
    """The request asks for an action variant the policy does not output."""


class PolicyUnavailableError(NextViewError):
    """A policy on offer cannot decide now: its file, loaded at its first decision, changed
    since its hash was checked, or does not load (the service's fault, not the request's)."""


class NoReachableViewError(NextViewError):
    """Neither the policy's view nor any searched neighbour is reachable along a planned path.

    Attributes:
        reason: the last failure reason of the cell (e.g. "out_of_reach", "collision", "no_path").
        tried: how many candidate views were checked.
    """

    def __init__(self, reason: str, tried: int) -> None:
        super().__init__(f"no reachable view among {tried} candidates (last reason: {reason})")
        self.reason = reason
        self.tried = tried
