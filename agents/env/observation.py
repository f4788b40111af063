"""The agent's state: the cumulative point cloud, downsampled to a fixed size and normalised,
and the episode's progress.

Frame and normalisation: points are expressed in the OBJECT frame (the part's own frame, which
turns with the table), relative to the look-at centre of the part, divided by ``OBS_SCALE_M`` and
clipped to +-``OBS_CLIP``. The object frame makes the state independent of the table angle at which
a point was captured, and matches what the service receives from a cell controller
(``frame="object"``). The scale is fixed, not per cloud, so the agent sees the part's true size.

Progress: ``[steps / max_steps, scans / max_steps]``. The cloud alone is not a Markov state: an
unreachable pick takes no scan, so the cloud does not change, and a deterministic policy that
picked an unreachable view would pick it again until the step budget runs out (observed in
training). With the step count in the state, the state changes with every pick, and the time
limit becomes part of it (Pardo et al., "Time Limits in Reinforcement Learning", 2018). The
service passes ``scans_done`` for both (it never returns an unreachable view).

Empty state: before the first successful scan (at reset, or after only unreachable picks) the
observation is all zeros: every slot at the look-at centre. A real cloud never collapses to a single
point, so the agent can tell "nothing seen yet"; with fewer captured points than slots, points are
drawn with replacement (duplicates do not change a max-pooled point feature).
"""

from __future__ import annotations

import gymnasium as gym
import numpy as np

from agents.scanner import DEFAULT_VOXEL_M, fixed_size

__all__ = [
    "NOMINAL_HEIGHT_M",
    "OBS_CLIP",
    "OBS_SCALE_M",
    "encode_cloud",
    "encode_observation",
    "observation_space",
    "observation_yaw_deg",
    "p_object_centre",
]

OBS_SCALE_M = 0.2  # half the length of a large starter motor [m]
OBS_CLIP = 2.0
# Height of a part [m] assumed before anything is seen (the first request has an empty cloud):
# the generated starter motors stand 0.147-0.174 m tall (motorgen seeds 0-7).
NOMINAL_HEIGHT_M = 0.16


def p_object_centre(points_object: np.ndarray) -> np.ndarray:
    """The look-at centre of a part in the object frame: (0, 0, z_top / 2) [m].

    The object frame puts z = 0 at the part's lowest point (it rests in the clamp) and x, y = 0 on
    its axis' centre, so the centre needs only the top, which every view from above sees first:
    the simulation passes the mesh's vertices, the service the observed cloud. The same formula on
    both sides keeps the policy's look-at and normalisation identical in training and production.

    Args:
        points_object: (M, 3) points in the object frame [m]; with M = 0 the nominal height is used.

    Returns:
        (3,) centre [m].
    """
    points = np.asarray(points_object, dtype=np.float64).reshape(-1, 3)
    z_top = float(points[:, 2].max()) if len(points) else NOMINAL_HEIGHT_M
    return np.array([0.0, 0.0, 0.5 * z_top])


def encode_cloud(
    points_object: np.ndarray,
    p_object_centre: np.ndarray,
    n_points: int,
    rng: np.random.Generator,
    yaw_deg: float = 0.0,
    voxel_m: float | None = DEFAULT_VOXEL_M,
) -> np.ndarray:
    """Fixed-size, normalised observation from a cumulative cloud.

    Args:
        points_object: (M, 3) captured points in the object frame [m]; M may be 0.
        p_object_centre: the look-at centre of the part in the object frame [m].
        n_points: number of rows of the observation.
        rng: the sampler's random generator (the environment's, for determinism).
        yaw_deg: turn the cloud by this angle about the part's vertical axis (through the centre)
            [deg]: the table angle expresses it in the table-aligned frame (axes of the fixed
            turntable frame, origin at the part's centre), 0 keeps the object frame.
        voxel_m: voxel edge of the density-evening step [m]; None when the points already are
            voxel centroids (the environment keeps a running ``VoxelGrid``).

    Returns:
        (n_points, 3) float32 array in [-OBS_CLIP, OBS_CLIP].
    """
    if len(points_object) == 0:
        return np.zeros((n_points, 3), dtype=np.float32)
    sampled = fixed_size(points_object, n_points, rng, voxel_m) - p_object_centre
    if yaw_deg:
        c, s = np.cos(np.radians(yaw_deg)), np.sin(np.radians(yaw_deg))
        sampled = sampled @ np.array([[c, s, 0.0], [-s, c, 0.0], [0.0, 0.0, 1.0]])
    normalised = sampled / OBS_SCALE_M
    return np.clip(normalised, -OBS_CLIP, OBS_CLIP).astype(np.float32)


def observation_yaw_deg(turntable_mode: str, turntable_deg: float) -> float:
    """The ``yaw_deg`` of ``encode_cloud`` for a policy's table mode: relative turns observe in
    the table-aligned frame (the current table angle), absolute ones in the object frame (0).

    One rule for the environment and the service, so a policy sees the same frame in both.
    """
    return turntable_deg if turntable_mode == "relative" else 0.0


def observation_space(n_points: int) -> gym.spaces.Dict:
    """The observation space: ``cloud`` (n_points, 3) and ``progress`` (2,)."""
    return gym.spaces.Dict(
        {
            "cloud": gym.spaces.Box(-OBS_CLIP, OBS_CLIP, (n_points, 3), dtype=np.float32),
            "progress": gym.spaces.Box(0.0, 1.0, (2,), dtype=np.float32),
        }
    )


def encode_observation(
    points_object: np.ndarray,
    p_object_centre: np.ndarray,
    n_points: int,
    rng: np.random.Generator,
    steps: int,
    scans: int,
    max_steps: int,
    yaw_deg: float = 0.0,
    voxel_m: float | None = DEFAULT_VOXEL_M,
) -> dict[str, np.ndarray]:
    """The observation of ``observation_space(n_points)``: the encoded cloud and the progress.

    Args:
        points_object: (M, 3) captured points in the object frame [m]; M may be 0.
        p_object_centre: the look-at centre of the part in the object frame [m].
        n_points: rows of the cloud.
        rng: the sampler's random generator.
        steps: picks so far in the episode (reachable or not).
        scans: acquisitions so far.
        max_steps: the episode's step budget.
        yaw_deg: see ``encode_cloud`` (the table angle for the table-aligned frame).
        voxel_m: see ``encode_cloud``.
    """
    progress = np.clip(np.array([steps, scans], dtype=np.float32) / max_steps, 0.0, 1.0)
    return {
        "cloud": encode_cloud(points_object, p_object_centre, n_points, rng, yaw_deg, voxel_m),
        "progress": progress,
    }
