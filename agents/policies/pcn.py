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
    """(batch, N, 3) point clouds -> (batch, stage2[-1]) features.

    Args:
        observation_space: Box of shape (N, 3).
        stage1: widths of the first shared MLP after the 3 input coordinates (PCN: 128, 256).
        stage2: widths of the second shared MLP (PCN: 512, 1024); its input is twice stage1[-1].
    """

    def __init__(
        self,
        observation_space: gym.spaces.Box,
        stage1: Sequence[int] = (64, 128),
        stage2: Sequence[int] = (256, 256),
    ) -> None:
        if len(observation_space.shape) != 2 or observation_space.shape[1] != 3:
            raise ValueError(
                f"PCNExtractor needs (N, 3) observations, got {observation_space.shape}"
            )
        if not stage1 or not stage2:
            raise ValueError("stage1 and stage2 need at least one width each")
        super().__init__(observation_space, features_dim=int(stage2[-1]))
        self.stage1 = _shared_mlp([3, *stage1], last_activation=False)
        self.stage2 = _shared_mlp([2 * stage1[-1], *stage2], last_activation=False)

    def forward(self, observations: torch.Tensor) -> torch.Tensor:
        point_feat = self.stage1(observations)  # (B, N, c1)
        global_feat = point_feat.max(dim=1, keepdim=True).values  # (B, 1, c1)
        both = torch.cat([point_feat, global_feat.expand_as(point_feat)], dim=-1)
        return self.stage2(both).max(dim=1).values  # (B, c2)
