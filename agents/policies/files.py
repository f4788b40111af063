"""A policy folder without torch: its lock, and each policy's configuration.

A policy is an SB3 ``.zip`` with a ``<name>.json`` beside it holding the training config (algorithm,
action variant, observation size, environment arguments). The config says how to build the
observation the policy expects, so every user encodes clouds the same way.

A ``.zip`` is a pickle: loading it runs code. ``verify_policy_lock`` is the trust boundary of a
policy folder: ``policies.lock`` beside the files lists each file's sha256 (``sha256sum``'s
format, so ``sha256sum -c policies.lock`` checks it too), and a file that is unlisted or changed
is refused before anything unpickles it, unless the operator allows it explicitly.

Nothing here imports torch or SB3 (``agents.policies.load`` does): a service worker checks its
folder and reads what each policy was trained for at start, and imports torch (~2 s of a
worker's start on 2 cores) only when a request first names a learned policy.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from agents.policies.errors import PolicyError, PolicyLockError
from motorgen.card import sha256_file

if TYPE_CHECKING:
    from stable_baselines3.common.base_class import BaseAlgorithm

    from agents.policies.canonical import SurveyPlan

__all__ = [
    "ALGORITHM_NAMES",
    "LOCK_NAME",
    "LoadedPolicy",
    "read_policy_config",
    "verify_policy_lock",
]

ALGORITHM_NAMES = ("ppo", "sac")  # the SB3 classes: ``agents.policies.load.ALGORITHMS``
LOCK_NAME = "policies.lock"
# the pickled policies, their configs, the tensor files beside them (yaw estimators), shape priors
_LOCKED_SUFFIXES = (".zip", ".json", ".pt", ".npz")


def _read_lock(lock_path: Path) -> dict[str, str]:
    listed: dict[str, str] = {}
    for number, line in enumerate(lock_path.read_text().splitlines(), 1):
        if not line.strip() or line.startswith("#"):
            continue
        digest, _, name = line.partition("  ")
        if len(digest) != 64 or not name.strip():
            raise PolicyLockError(f"{lock_path}:{number}: expected '<sha256>  <file name>'")
        listed[name.strip()] = digest.lower()
    return listed


def verify_policy_lock(policy_dir: str | Path, allow_unlocked: bool = False) -> dict[str, str]:
    """Check every policy file of a folder against its lock file, before any is unpickled.

    Args:
        policy_dir: the folder of ``<name>.zip`` + ``<name>.json`` policies.
        allow_unlocked: the operator's explicit consent to load unlisted or changed files (they
            are then only reported by the returned hashes).

    Returns:
        file name -> sha256 of every ``.zip``, ``.json`` and ``.pt`` in the folder.

    Raises:
        PolicyLockError: a file is unlisted or its hash differs (or the lock file is missing
            while the folder holds policies), and ``allow_unlocked`` is False.
    """
    policy_dir = Path(policy_dir)
    files = sorted(p for p in policy_dir.glob("*") if p.suffix in _LOCKED_SUFFIXES)
    hashes = {p.name: sha256_file(p) for p in files}
    lock_path = policy_dir / LOCK_NAME
    listed = _read_lock(lock_path) if lock_path.is_file() else {}
    bad = [name for name, digest in hashes.items() if listed.get(name) != digest]
    if bad and not allow_unlocked:
        what = "not listed in" if lock_path.is_file() else "unchecked: there is no"
        raise PolicyLockError(
            f"policy files {bad} are {what} {lock_path} or changed since it was written; "
            "refusing to unpickle them (regenerate the lock after reviewing them, or allow "
            "unlocked policies explicitly)"
        )
    return hashes


@dataclass(frozen=True)
class LoadedPolicy:
    """A policy and what it was trained for.

    Attributes:
        name: the file stem, e.g. "sac_dense_3t1r".
        model: the SB3 algorithm (only ``predict`` is used); None for a configuration read
            alone (``read_policy_config``).
        config: the training config written next to the model.
        survey: the first two views of a policy trained with a survey start
            (``agents.policies.canonical.SurveyPlan``); None for the others.
    """

    name: str
    model: BaseAlgorithm | None
    config: dict[str, Any]
    survey: SurveyPlan | None = None

    @property
    def action_type(self) -> str:
        return str(self.config["env"]["action_type"])

    @property
    def n_points(self) -> int:
        return int(self.config["env"]["n_points"])

    @property
    def max_steps(self) -> int:
        """The step budget of the episodes it was trained on (its progress feature's scale)."""
        return int(self.config["env"].get("max_steps", 10))

    @property
    def turntable(self) -> str:
        """How its table component is read ("absolute" for policies trained before the option)."""
        return str(self.config["env"].get("turntable", "absolute"))

    def act(self, observation: dict[str, np.ndarray]) -> np.ndarray:
        """Deterministic action for one observation of ``agents.env.observation_space``."""
        if self.model is None:
            raise PolicyError(f"policy {self.name!r}: its configuration alone, no model")
        action, _ = self.model.predict(observation, deterministic=True)
        return np.asarray(action, dtype=np.float32)


def _config_path(path: Path) -> Path:
    return path.with_suffix(".json")


def read_policy_config(path: str | Path) -> LoadedPolicy:
    """``<path>.json``, the config of ``<path>.zip``, without loading the model (``model`` is
    None): what the policy was trained for, checked as ``load_policy`` checks it.

    Raises:
        PolicyError: either file is missing or the config is not a policy's.
    """
    path = Path(path)
    if not path.is_file():
        raise PolicyError(f"policy {path} not found")
    config_path = _config_path(path)
    if not config_path.is_file():
        raise PolicyError(f"policy config {config_path} not found (written by vpp-train)")
    try:
        config = json.loads(config_path.read_text())
        settings = LoadedPolicy(path.stem, None, config)
        _read = (settings.action_type, settings.n_points, settings.max_steps, settings.turntable)
    except (OSError, ValueError, KeyError, TypeError, AttributeError) as exc:
        raise PolicyError(f"{config_path}: not a policy config ({exc})") from exc
    algo = config.get("algo")
    if algo not in ALGORITHM_NAMES:
        raise PolicyError(f"{config_path}: algo {algo!r} must be one of {sorted(ALGORITHM_NAMES)}")
    return settings
