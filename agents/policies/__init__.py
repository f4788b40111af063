"""Learned policies on disk: the PCN point-cloud encoder, the one loader of SB3 policies (and
the lock that guards their pickles), the survey start and its yaw estimator.

``agents.policies.pcn.PCNExtractor`` is pickled by path inside the shipped ``.zip`` files: it
stays where it is. The planners that serve these policies are in ``agents.planning``.

The names that need torch (the loader, the encoder) are imported at their first use (PEP 562):
a process that only checks a policy folder and reads its configs (``agents.policies.files``), as
a service worker does at start, never imports torch.
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING, Any

from agents.policies.errors import PolicyError, PolicyLockError
from agents.policies.files import LoadedPolicy, read_policy_config, verify_policy_lock

if TYPE_CHECKING:
    from agents.policies.load import ALGORITHMS, load_policy, pin_torch_threads
    from agents.policies.pcn import PCNExtractor

__all__ = [
    "ALGORITHMS",
    "LoadedPolicy",
    "PCNExtractor",
    "PolicyError",
    "PolicyLockError",
    "load_policy",
    "pin_torch_threads",
    "read_policy_config",
    "verify_policy_lock",
]

_TORCH_NAMES = {
    "ALGORITHMS": "agents.policies.load",
    "load_policy": "agents.policies.load",
    "pin_torch_threads": "agents.policies.load",
    "PCNExtractor": "agents.policies.pcn",
}


def __getattr__(name: str) -> Any:
    module = _TORCH_NAMES.get(name)
    if module is None:
        raise AttributeError(f"module 'agents.policies' has no attribute {name!r}")
    return getattr(importlib.import_module(module), name)
