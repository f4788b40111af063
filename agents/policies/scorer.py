"""A learned next-view scorer: from the cloud, the coverage gain of every candidate view.

Why this and not only an RL policy: a policy trained on one clamping learns one routine (the
shipped PPO policies replay the same four views whatever the cloud shows, docs/results.md). A
scorer is trained by supervision on what the simulator's oracle knows for each state
(``agents.scorer_labels``): for every table-relative candidate view, the surface it would add and
how many views a greedy finish would still need after it. At run time it sees only the cloud, ranks
the candidates and takes the best one the cell can reach, so what it does follows from what the
cloud shows, not from a memorised sequence.

The network is the project's PCN encoder (``agents.policies.pcn``) on the environment's own
observation (cloud in the table-aligned frame + progress), with an MLP head that outputs two
values per candidate: the gain [% points of the coverable surface] and the views still needed.

Files: ``<name>.pt`` holds only tensors (``torch.load(weights_only=True)`` reads it: no pickled
code), ``<name>.json`` the configuration and training record.
"""

from __future__ import annotations

import itertools
import threading
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
import torch
from torch import nn

from agents.baselines.setcover import SetCoverGrid
from agents.env.observation import observation_space
from agents.policies.candidates import CandidateViews
from agents.policies.pcn import PCNExtractor
from agents.policies.torch_files import load_net, save_net

if TYPE_CHECKING:
    from agents.env import InspectEnv

__all__ = ["SCORE_MODES", "ScorerConfig", "ScorerNet", "ScorerPlanner", "load_scorer"]

GAIN_SCALE = 10.0  # gains are % points (0..~40): scaled to ~unit size for the loss
SCORE_MODES = ("gain", "lookahead")


@dataclass(frozen=True)
class ScorerConfig:
    """The network and how its outputs rank candidates.

    Attributes:
        n_points: observation rows (the environment's ``n_points``).
        stage1, stage2: PCN widths.
        head: widths of the MLP after the encoder.
        grid: the candidate grid (``agents.policies.candidates``).
        score: "gain" (largest predicted gain) or "lookahead" (of the ``shortlist`` largest
            predicted gains, the fewest predicted views still needed after the candidate).
        shortlist: candidates "lookahead" re-ranks (the labels' ``togo_top``).
        max_steps: the environment's step budget (the progress input's denominator).
    """

    n_points: int = 256
    # the PCN widths of the shipped RL policies (agents.train), sized for 2 CPU cores
    stage1: tuple[int, ...] = (32, 64)
    stage2: tuple[int, ...] = (128, 128)
    head: tuple[int, ...] = (256,)
    grid: SetCoverGrid = field(default_factory=SetCoverGrid)
    # "gain" ranked better when both were measured (8.33 against 9.33 scans, docs/results.md)
    score: str = "gain"
    shortlist: int = 16
    max_steps: int = 10

    def __post_init__(self) -> None:
        if self.score not in SCORE_MODES:
            raise ValueError(f"score {self.score!r} must be one of {SCORE_MODES}")

    @property
    def candidates(self) -> CandidateViews:
        return CandidateViews(self.grid)

    @classmethod
    def from_dict(cls, raw: dict[str, Any]) -> ScorerConfig:
        raw = dict(raw)
        raw["grid"] = SetCoverGrid(**raw.get("grid", {}))
        for key in ("stage1", "stage2", "head"):
            if key in raw:
                raw[key] = tuple(raw[key])
        return cls(**raw)


class ScorerNet(nn.Module):
    """Observation -> (gain, views still needed) per candidate, each (B, K)."""

    def __init__(self, config: ScorerConfig) -> None:
        super().__init__()
        self.config = config
        self.encoder = PCNExtractor(
            observation_space(config.n_points), config.stage1, config.stage2
        )
        widths = [self.encoder.features_dim, *config.head]
        layers: list[nn.Module] = []
        for w_in, w_out in itertools.pairwise(widths):
            layers += [nn.Linear(w_in, w_out), nn.ReLU()]
        self.k = len(config.candidates)
        layers.append(nn.Linear(widths[-1], 2 * self.k))
        self.head = nn.Sequential(*layers)

    def forward(self, cloud: torch.Tensor, progress: torch.Tensor) -> tuple[torch.Tensor, ...]:
        out = self.head(self.encoder({"cloud": cloud, "progress": progress}))
        return out[:, : self.k], out[:, self.k :]

    def rank(self, gain: torch.Tensor, togo: torch.Tensor) -> torch.Tensor:
        """Ranking score per candidate from the two heads (higher is better).

        "lookahead": the ``shortlist`` candidates of highest predicted gain, by fewest predicted
        views still needed (ties by gain), then all others by gain. Only a shortlist: the views
        still needed are labelled for the oracle's top candidates of each state
        (``agents.scorer_labels``), so the head knows nothing reliable about the rest.
        """
        if self.config.score == "gain":
            return gain
        k = min(self.config.shortlist, gain.shape[-1])
        top = torch.zeros_like(gain, dtype=torch.bool).scatter(
            -1, gain.topk(k, dim=-1).indices, True
        )
        return torch.where(top, 1e3 - togo + 0.01 * gain, gain)

    def scores(self, observation: dict[str, np.ndarray]) -> np.ndarray:
        """Ranking score per candidate for one observation (higher is better)."""
        with torch.no_grad():
            cloud = torch.as_tensor(observation["cloud"], dtype=torch.float32)[None]
            progress = torch.as_tensor(observation["progress"], dtype=torch.float32)[None]
            return self.rank(*self(cloud, progress))[0].numpy()


def load_scorer(path: str | Path) -> tuple[ScorerNet, dict[str, Any]]:
    """A scorer from ``<name>.pt`` and its ``<name>.json``; returns the net and the json record.

    Raises:
        PolicyError: every way the load fails (``agents.policies.torch_files.load_net``).
    """
    net, record = load_net(path, lambda raw: ScorerNet(ScorerConfig.from_dict(raw)), "a scorer")
    return net, record  # type: ignore[return-value]


def save_scorer(net: ScorerNet, path: Path, extra: dict[str, Any]) -> None:
    """Weights (tensors only) and the json record, both written atomically."""
    save_net(net, net.config, path, extra)


class ScorerPlanner:
    """Takes the best-scored candidate the cell can reach (``Planner`` protocol).

    Args:
        net: the trained scorer.
        name: the name in result tables.
        max_tries: candidates checked for reachability, best first, before giving the best one
            anyway (the environment then counts an unreachable pick).
    """

    def __init__(self, net: ScorerNet, name: str = "scorer", max_tries: int = 40) -> None:
        self.net, self.name, self.max_tries = net, name, max_tries
        self._env: InspectEnv | None = None
        self._lock = threading.Lock()

    @classmethod
    def load(cls, path: str | Path) -> ScorerPlanner:
        net, _ = load_scorer(path)
        return cls(net, Path(path).stem)

    def env_kwargs(self) -> dict[str, Any]:
        """What the environment must be for this scorer: its observation and action."""
        return {"n_points": self.net.config.n_points, "action_type": "3t1r",
                "turntable": "relative"}  # fmt: skip

    def begin_episode(self, env: InspectEnv, seed: int) -> None:
        self._env = env

    def ranked_views(self, observation: dict[str, np.ndarray], ranges: Any, table_deg: float
                     ) -> Sequence[Any]:  # fmt: skip
        """Every candidate's absolute view, best first."""
        with self._lock:  # one forward pass at a time per network
            scores = self.net.scores(observation)
        views = self.net.config.candidates.views(ranges, table_deg)
        return [views[k] for k in np.argsort(-scores, kind="stable")]

    def act(self, obs: dict[str, np.ndarray], info: dict[str, Any]) -> np.ndarray:
        env = self._env
        if env is None:
            raise RuntimeError("call begin_episode() before act()")
        ranked = self.ranked_views(obs, env.ranges, env.turntable_deg)
        for view in ranked[: self.max_tries]:
            if env.can_take(view):
                return env.action_for(view)
        return env.action_for(ranked[0])


class ScorerPolicy:
    """A scorer as the service's decision policy (``agents.nextview.DecisionPolicy``).

    It proposes every candidate, best first, as a (K, 4) array of 3T1R relative-turn actions:
    ``decide`` checks them in that order and takes the first the cell reaches along a planned
    path, so the fallback is the scorer's own second choice, not a random perturbation.

    Args:
        net: the trained scorer.
        ranges: the action ranges (the scanner's working distance).
        name: the registry name.
    """

    kind = "scorer"
    action_types = ("3t1r",)
    turntable = "relative"

    def __init__(self, net: ScorerNet, ranges: Any, name: str) -> None:
        self.net, self.ranges, self.name = net, ranges, name
        self.n_points = net.config.n_points
        self.max_steps = net.config.max_steps
        self._lock = threading.Lock()

    def propose(self, observation: dict[str, np.ndarray], scans_done: int, mapper: Any
                ) -> np.ndarray:  # fmt: skip
        with self._lock:  # one forward pass at a time per network
            scores = self.net.scores(observation)
        views = self.net.config.candidates.views(self.ranges, 0.0)  # turns relative to now
        return np.stack([mapper.to_action(views[k], self.ranges)
                         for k in np.argsort(-scores, kind="stable")])  # fmt: skip
