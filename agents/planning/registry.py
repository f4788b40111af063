"""Which planners are on offer and how a file becomes one: the one place that reads a planner
file's suffix.

A planner file is a trained policy (``<name>.zip`` with its ``<name>.json``) or a shape prior
(``<name>.npz`` with its ``<name>.json``). The service, the ROS 2 node, the demo and the evaluation
all resolve names and files here; the default planner, the shape prior, is built into the user
cache at first use when no file of that name is in the policy folder
(``agents.planning.shape_prior.default``).
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from pathlib import Path
from typing import TYPE_CHECKING

from agents.baselines.heuristic import HeuristicPlanner
from agents.common.assets import asset_path
from agents.planning.errors import UnknownPolicyError
from agents.planning.learned import LearnedPlanner
from agents.planning.shape_prior.default import FINGERPRINT
from agents.planning.shape_prior.planner import ShapePriorPlanner

if TYPE_CHECKING:
    from agents.planning.planner import NextViewPlanner
    from agents.scanner import CameraModel

__all__ = [
    "DEFAULT_POLICY",
    "LOADERS",
    "POLICY_DIR",
    "discover_planners",
    "load_planner",
    "planner_files",
    "resolve_planner_file",
]

POLICY_DIR = asset_path("policies")
# The shape prior decides in about 5 scans on every returns condition where the PPO policies need
# 6-7 and fail on standing parts (docs/results.md, "Held-out returns").
DEFAULT_POLICY = "shape_prior"

LOADERS: dict[str, Callable[[Path], NextViewPlanner]] = {
    ".zip": LearnedPlanner.load,
    ".npz": ShapePriorPlanner.load,
}


def planner_files(policy_dir: str | Path = POLICY_DIR) -> list[Path]:
    """The planner files of a folder, sorted (a survey policy's ``.yaw.pt`` estimator is part of
    its ``.zip`` and not a planner of its own)."""
    directory = Path(policy_dir)
    if not directory.is_dir():
        return []
    return sorted(p for p in directory.iterdir() if p.suffix.lower() in LOADERS and p.is_file())


def resolve_planner_file(name: str, policy_dir: str | Path = POLICY_DIR) -> Path | None:
    """The file a planner name or path stands for: an existing ``.zip``/``.npz`` path as it is,
    ``<policy_dir>/<name>.zip|.npz``, or the default prior built into the cache for
    ``DEFAULT_POLICY``; None when there is none."""
    path = Path(name)
    if path.suffix.lower() in LOADERS:
        return path if path.is_file() else None
    for suffix in LOADERS:
        candidate = Path(policy_dir) / f"{name}{suffix}"
        if candidate.is_file():
            return candidate
    if name == DEFAULT_POLICY:
        from agents.planning.shape_prior.default import default_prior_path

        return default_prior_path()
    return None


def load_planner(path: str | Path) -> NextViewPlanner:
    """The planner of one file, chosen by its suffix.

    Raises:
        UnknownPolicyError: the suffix names no planner kind.
        PolicyError, ValueError, OSError: the file does not load (see the loaders).
    """
    path = Path(path)
    loader = LOADERS.get(path.suffix.lower())
    if loader is None:
        raise UnknownPolicyError(f"{path.name}: not a planner file (one of {sorted(LOADERS)})")
    return loader(path)


def discover_planners(
    camera: CameraModel,
    policy_dir: str | Path = POLICY_DIR,
    default: bool | None = None,
    deferred: Mapping[str, str] | None = None,
    torch_threads: int | None = None,
) -> dict[str, NextViewPlanner]:
    """The planners on offer: every planner file of ``policy_dir``, the default shape prior
    (built into the cache when the folder has none and ``default`` is set) and the heuristic.

    Args:
        camera: the scanner model (the heuristic looks from its focus distance).
        policy_dir: folder of planner files.
        default: add the default prior when the folder holds no ``DEFAULT_POLICY`` file; None:
            when the folder holds the default prior's fingerprint (the shipped folder and its
            copies; a deployment's own folder offers what it holds).
        deferred: with the folder's checked hashes (file name -> sha256, ``verify_policy_lock``),
            the learned policies' models load at their first decision
            (``LearnedPlanner.deferred``), each checked against its hash again then.
        torch_threads: torch's intra-op threads, pinned when a learned policy loads.

    Returns:
        name -> planner; the heuristic under "heuristic".
    """
    heuristic = HeuristicPlanner.served(camera)
    planners: dict[str, NextViewPlanner] = {heuristic.name: heuristic}
    files = planner_files(policy_dir)
    if default is None:  # the shipped folder, or a copy of it (a container's)
        default = (Path(policy_dir) / FINGERPRINT).is_file()
    if default and all(p.stem != DEFAULT_POLICY for p in files):
        files.append(resolve_planner_file(DEFAULT_POLICY, policy_dir))
    for path in files:
        if deferred is not None and path.suffix.lower() == ".zip":
            planners[path.stem] = LearnedPlanner.deferred(
                path, deferred.get(path.name), torch_threads
            )
        elif path.suffix.lower() == ".zip":
            planners[path.stem] = LearnedPlanner.load(path, torch_threads)
        else:
            planners[path.stem] = load_planner(path)
    return planners
