"""The Point Completion Network encoder as a stable-baselines3 features extractor.

PCN (Yuan et al., 2018) encodes a point cloud with two PointNet stages: a shared per-point MLP and
a max pool give a global feature, which is concatenated back onto every point's feature; a second
shared MLP and max pool give the final global feature. The method we implement uses it as the
agent's state encoder. A max pool over points makes the feature invariant to the order of the
points, which is what a set of scanned points needs.
"""

from __future__ import annotations

import itertools
from collections.abc import Sequence

import gymnasium as gym
import torch
from stable_baselines3.common.torch_layers import BaseFeaturesExtractor
from torch import nn

__all__ = ["PCNExtractor"]


def _shared_mlp(widths: Sequence[int], last_activation: bool) -> nn.Sequential:
    """Point-wise MLP over the last axis (a 1x1 convolution in PCN's terms)."""
    layers: list[nn.Module] = []
    for i, (w_in, w_out) in enumerate(itertools.pairwise(widths)):
        layers.append(nn.Linear(w_in, w_out))
        if last_activation or i < len(widths) - 2:
            layers.append(nn.ReLU())
    return nn.Sequential(*layers)


class PCNExtractor(BaseFeaturesExtractor):
    """Point-cloud observations -> features: PCN on the cloud, with the progress appended.

    Accepts the environment's Dict observation (``cloud`` (N, 3) and ``progress`` (k,)): the
    features are the PCN global feature concatenated with the progress vector. A plain (N, 3)
    Box works too (the features are then PCN's alone).

    Args:
        observation_space: Dict with "cloud" (N, 3) [and "progress" (k,)], or a Box (N, 3).
        stage1: widths of the first shared MLP after the 3 input coordinates (PCN: 128, 256).
        stage2: widths of the second shared MLP (PCN: 512, 1024); its input is twice stage1[-1].
    """

    def __init__(
        self,
        observation_space: gym.spaces.Dict | gym.spaces.Box,
        stage1: Sequence[int] = (64, 128),
        stage2: Sequence[int] = (256, 256),
    ) -> None:
        cloud_space, extra = _split_space(observation_space)
        if len(cloud_space.shape) != 2 or cloud_space.shape[1] != 3:
            raise ValueError(f"PCNExtractor needs (N, 3) point clouds, got {cloud_space.shape}")
        if not stage1 or not stage2:
            raise ValueError("stage1 and stage2 need at least one width each")
        super().__init__(observation_space, features_dim=int(stage2[-1]) + extra)
        self.stage1 = _shared_mlp([3, *stage1], last_activation=False)
        self.stage2 = _shared_mlp([2 * stage1[-1], *stage2], last_activation=False)

    def encode_cloud(self, cloud: torch.Tensor) -> torch.Tensor:
        """(B, N, 3) -> (B, stage2[-1]): PCN's two stages with the global feature fed back."""
        point_feat = self.stage1(cloud)  # (B, N, c1)
        global_feat = point_feat.max(dim=1, keepdim=True).values  # (B, 1, c1)
        both = torch.cat([point_feat, global_feat.expand_as(point_feat)], dim=-1)
        return self.stage2(both).max(dim=1).values  # (B, c2)

    def forward(self, observations: torch.Tensor | dict[str, torch.Tensor]) -> torch.Tensor:
        if isinstance(observations, dict):
            features = self.encode_cloud(observations["cloud"])
            if "progress" in observations:
                features = torch.cat([features, observations["progress"]], dim=-1)
            return features
        return self.encode_cloud(observations)


def _split_space(space: gym.spaces.Dict | gym.spaces.Box) -> tuple[gym.spaces.Box, int]:
    """The cloud's Box and the width of the extra (progress) vector."""
    if isinstance(space, gym.spaces.Dict):
        if "cloud" not in space.spaces:
            raise ValueError(f"PCNExtractor needs a 'cloud' entry, got {list(space.spaces)}")
        extra = space.spaces.get("progress")
        return space.spaces["cloud"], 0 if extra is None else int(extra.shape[0])
    return space, 0
