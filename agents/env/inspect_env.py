"""The view-planning Markov decision process: choose the next reachable scan of a starter motor."""

from __future__ import annotations

import time
from dataclasses import replace
from pathlib import Path
from typing import Any, ClassVar, NamedTuple

import gymnasium as gym
import numpy as np

from agents.cell import Cell
from agents.env.actions import (
    MAPPERS,
    T_base_camera,
    T_object_camera,
    View,
    ViewRanges,
    absolute_view,
    action_for_view,
)
from agents.env.artefacts import artefact_model, draw_artefacts
from agents.env.config import EnvConfig
from agents.env.info import step_info
from agents.env.motor_assets import MotorAssets
from agents.env.motors import MotorSet
from agents.env.observation import encode_observation, observation_space, observation_yaw_deg
from agents.env.pickling import env_state, restore_env
from agents.env.placement import NOMINAL, Placement, episode_placement, resolve_placement
from agents.env.render import coverage_frame
from agents.env.rewards import REWARDS, RewardInput
from agents.env.survey import SurveyStart
from agents.scanner import DEFAULT_VOXEL_M, ArtefactEpisode, CameraModel, VoxelGrid, acquire

# EnvConfig lives in agents.env.config; named here too, the path pickled envs refer to
__all__ = ["EnvConfig", "InspectEnv"]

# built parts kept per environment: a random placement builds a new one every episode
_MAX_ASSETS = 32


class _Move(NamedTuple):
    """Whether the cell could take a view, and why not."""

    ok: bool
    reason: str


class InspectEnv(gym.Env):
    """Scan a starter motor on a rotary table with a UR10e-mounted structured-light camera.

    Registered as ``motorvpp/Inspect-v0`` (import ``agents.env`` first). Each episode clamps one
    motor of the data set on the turntable; every step picks a camera view, which the cell turns
    into a configuration (closed-form IK + collision check, optionally an OMPL path), and the
    simulated scanner acquires it. The goal is ``goal_pct`` surface coverage in few scans.

    ## Action space: Box(-1, 1, (k,), float32), mapped linearly onto the ranges

    | variant | index | meaning                               | range            |
    |---------|-------|---------------------------------------|------------------|
    | 3t1r    | 0     | phi, azimuth from turntable +x        | 45 .. 135.5 deg  |
    |         | 1     | theta, polar angle from turntable +z  | 22.5 .. 67.5 deg |
    |         | 2     | r, distance to the look-at point      | scanner's working distance [m] |
    |         | 3     | table turn (see ``turntable=``)       | 0 .. 360 deg     |
    | 3t3r    | 0-2   | phi, theta, r as above                |                  |
    |         | 3, 4  | alpha, beta: camera x / y corrections | -10 .. 10 deg    |
    |         | 5     | table turn (see ``turntable=``)       | 0 .. 360 deg     |

    ``turntable="relative"`` (default): the table component is the rotation added to the current
    table angle; ``"absolute"`` (the published definition): the angle to turn to.

    phi = 90 deg faces the robot. The camera looks at the part's centre, roll fixed (gamma = 0).

    ## Observation: Dict
    - ``cloud``: Box(-2, 2, (n_points, 3), float32): the cumulative point cloud of the episode
      relative to the part's centre, divided by 0.2 m, downsampled to ``n_points`` rows (see
      ``agents.env.observation``), in the table-aligned frame (the object frame turned by the
      current table angle) for relative turns, in the object frame for absolute ones. Before the
      first scan it is all zeros.
    - ``progress``: Box(0, 1, (2,), float32): [steps, scans] / max_steps (an unreachable pick
      changes the state, so a deterministic policy cannot loop on it).

    ## Coverage Psi (``goal_basis=``)
    - ``coverable`` (default): the measured share of the surface that ANY view of the sector can
      measure (the part's coverage ceiling, ~76-85 % of a starter motor's whole surface; see
      ``agents.env.ceiling``). The method's 90 % goal on the whole surface is out of reach from
      this sector, so the goal is taken against the ceiling.
    - ``surface``: the measured share of the whole surface (unseeable surface in the denominator).

    ## Reward (``reward=``)
    - ``dense``: R = delta Psi / (100 - Psi_prev) after each step (0 for an unreachable pick).
    - ``sparse``: 0 during the episode; at its end Psi / n_scans if Psi >= goal, else -1.

    ## Episode end
    Terminated when Psi >= ``goal_pct``; truncated after ``max_steps`` steps.
    An unreachable pick (no IK solution, collision, no path) takes no scan but counts as a step.

    ## Info
    ``coverage`` (Psi on the goal basis) [%], ``coverage_surface``, ``coverage_coverable``,
    ``ceiling_pct`` (coverable share of the surface) [%], ``goal_reached``, ``new_coverage`` [%],
    ``scans``, ``steps``, ``reachable``, ``reason``, ``unreachable`` (unreachable picks so far),
    ``q`` (joint configuration after the step), ``turntable_deg``, ``path_length_rad``,
    ``path_duration_s`` (sums over the episode), ``motor_id``, ``camera_object_m`` (where the
    step's scan was taken from: the camera's position in the object frame [m]; None when the step
    took no scan). Everything in it is a function of
    the seed and the actions; the wall time of the last step is the attribute ``last_step_time_s``.

    ## Rendering
    ``render_mode="rgb_array"``: ``render()`` returns the coverage state, the part's samples from
    above and from the side (``agents.env.render``: measured green, measurable red, hidden grey).

    ## Arguments (``EnvConfig``)
    ``motors`` (a motorgen directory, or a folder of STL/PLY/OBJ parts; None: a default set
    generated once into a cache), ``split`` ("train" | "heldout" | "all"), ``units`` (of a part
    folder's files: "mm" | "cm" | "m" | "in"), ``action_type`` ("3t1r" | "3t3r"), ``reward``
    ("dense" | "sparse"), ``n_points`` (256), ``max_steps`` (10), ``goal_pct`` (90),
    ``plan_paths`` (plan every move with OMPL; off for fast training, on in evaluation),
    ``scanner`` (camera model name),
    ``binning`` (pixel binning of the simulated camera), ``n_samples`` (coverage samples per part),
    ``depth_noise``, ``cell_yaml`` (another cell layout), ``goal_basis`` ("coverable" | "surface"),
    ``turntable`` ("relative" | "absolute"), ``placement`` (how the part lies in the clamp:
    "nominal" (default: as motorgen writes it), "random" (a seeded draw per episode: yaw 0..360 deg,
    offset along the jaws, side or standing), a ``Placement`` or a ``PlacementDistribution``;
    see ``agents.env.placement``; ``reset(options={"placement": Placement(...)})`` sets one
    episode's), ``ceiling`` ("exact" (default): the coverable ceiling of the episode's clamping;
    "unturned": a turned part takes the ceiling of the same part with yaw 0, same slide and pose,
    so training on random yaws computes one ceiling per part and pose, not one per episode. Part,
    jaws and look-at turn together, so the two differ only by the clamp plate and the table
    top, which do not turn, and by where the ceiling's 15 deg table grid falls: 0 to 0.05 % of the
    samples, tests/env/test_placement.py; for training, never for evaluation),
    ``survey`` ((phi, theta, r) of a survey start, ``agents.env.survey``; None: episodes start
    at home with nothing seen): every reset then takes the survey scan and, for a lying part
    turned more than the threshold, its retake with the table at minus the clamping's yaw plus
    Gaussian noise of ``survey_yaw_noise_deg`` (what the run-time estimate's error looks like),
    each a step of the episode as a planner's would be; for training the canonical planner,
    whose evaluation takes both views itself from its estimate.

    ``info["placement"]`` = ``{yaw_deg, offset_m, pose}`` of the episode's clamping.
    """

    metadata: ClassVar[dict[str, Any]] = {"render_modes": ["rgb_array"], "render_fps": 2}

    def __init__(self, render_mode: str | None = None, **kwargs: Any) -> None:
        if render_mode not in (None, *self.metadata["render_modes"]):
            raise ValueError(f"render_mode {render_mode!r} must be None or 'rgb_array'")
        self.render_mode = render_mode
        self.config = EnvConfig(**kwargs)
        cfg = self.config
        self.mapper = MAPPERS[cfg.action_type]
        self.reward_fn = REWARDS[cfg.reward]
        self.cell = Cell.from_yaml(cfg.cell_yaml) if cfg.cell_yaml else Cell.default()
        self.camera = CameraModel.load(cfg.scanner).replace(binning=cfg.binning)
        self.ranges = ViewRanges(r_m=(self.camera.min_distance_m, self.camera.max_distance_m))
        directory = Path(cfg.motors) if cfg.motors else _default_motor_dir()
        self.motors = MotorSet(directory, cfg.split, cfg.units)
        self.action_space = gym.spaces.Box(-1.0, 1.0, (self.mapper.dim,), dtype=np.float32)
        self.observation_space = observation_space(cfg.n_points)
        self._placement = resolve_placement(cfg.placement)
        self._assets: dict[tuple[int, Placement], MotorAssets] = {}
        self._motor_index = -1
        self.placement = NOMINAL
        self._artefact_model = artefact_model(cfg)
        self._clear_episode()

    # --- gymnasium API -------------------------------------------------------------------------

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[np.ndarray, dict[str, Any]]:
        """Start an episode on a motor of the split (``options["motor_index"]`` picks one,
        ``options["placement"]`` its clamping; otherwise both are drawn from the seeded generator,
        the placement from the environment's ``placement``)."""
        super().reset(seed=seed)
        options = options or {}
        index = options.get("motor_index")
        if index is None:
            index = int(self.np_random.integers(len(self.motors)))
        if not 0 <= int(index) < len(self.motors):
            raise ValueError(f"motor_index {index} must be in [0, {len(self.motors)})")
        placement = episode_placement(options.get("placement"), self._placement, self.np_random)
        self._select_motor(int(index), placement)
        self._clear_episode()
        self._artefacts = self._draw_artefacts()
        self.assets.coverage.reset()
        if self.config.survey is not None:
            self._survey_start(SurveyStart(*self.config.survey))
        observation = self._observation()
        return observation, step_info(self, reachable=True, reason="reset", new_pct=self.psi)

    def step(self, action: np.ndarray) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        if self._motor_index < 0:
            raise RuntimeError("call reset() before step()")
        t0 = time.perf_counter()
        view = absolute_view(
            self.mapper.to_view(action, self.ranges), self.config.turntable, self.turntable_deg
        )
        psi_prev = self.psi
        moved = self._move_to(view)
        self.camera_object_m = None
        if moved.ok:
            self._scan(view)
        else:
            self.unreachable += 1
        self.steps += 1
        psi = self.psi
        terminated = self.goal_reached and self.config.end_at_goal
        truncated = not terminated and self.steps >= self.config.max_steps
        reward = self.reward_fn(
            RewardInput(psi_prev, psi, self.scans, terminated or truncated, self.config.goal_pct)
        )
        self.last_step_time_s = time.perf_counter() - t0
        info = step_info(self, moved.ok, moved.reason, psi - psi_prev)
        return self._observation(), float(reward), terminated, truncated, info

    def render(self) -> np.ndarray | None:
        """The coverage state as an RGB frame (``render_mode="rgb_array"``), else None."""
        if self.render_mode is None:
            return None
        if self._motor_index < 0:
            raise RuntimeError("call reset() before render()")
        coverage = self.assets.coverage
        return coverage_frame(coverage.points, coverage.covered, self.counted_samples())

    def _survey_start(self, survey: SurveyStart) -> None:
        """The survey scan (the table at 0: the orientation it sees is the yaw), then its retake
        at the (noisy) canonical table angle if reachable."""
        self._forced_step(survey.view)
        noise = self.config.survey_yaw_noise_deg
        yaw = self.placement.yaw_deg + (float(self.np_random.normal(0.0, noise)) if noise else 0.0)
        turn = survey.retake_turn_deg(yaw, lying=self.placement.pose == "side")
        if turn is None:
            return
        retake = absolute_view(survey.view._replace(turntable_deg=turn), "relative",
                               self.turntable_deg)  # fmt: skip
        if self.can_take(retake):
            self._retaken = VoxelGrid(DEFAULT_VOXEL_M)  # from the retake on: a nominal episode
            self._forced_step(retake)

    def _forced_step(self, view: View) -> None:
        if self._move_to(view).ok:
            self._scan(view)
        else:
            self.unreachable += 1
        self.steps += 1

    def can_take(self, view: View) -> bool:
        """Whether the cell reaches ``view`` from the current state and may turn the table to it
        (what a planner checks before it commits to a view; the path is planned by the step)."""
        reach = self.cell.reach(self.T_base_camera(view), view.turntable_deg, self.q)
        return bool(reach.ok and self.cell.is_valid(self.q, view.turntable_deg))

    # --- the parts of a step -------------------------------------------------------------------

    def action_for(self, view: View) -> np.ndarray:
        """The action that takes the absolute ``view`` from the current state (for planners that
        think in views: the heuristic, set cover)."""
        return action_for_view(self.mapper, view, self.ranges, self.config.turntable,
                               self.turntable_deg)  # fmt: skip

    def T_base_camera(self, view: View) -> np.ndarray:
        """The camera pose a view asks for, in the robot base frame."""
        return T_base_camera(self.cell, view, self.assets.p_object_centre)

    def T_object_camera(self, view: View) -> np.ndarray:
        """The camera pose a view asks for, in the object frame at the view's table angle."""
        return T_object_camera(self.cell, view, self.assets.p_object_centre)

    def visible_mask(self, view: View) -> np.ndarray | None:
        """Coverage samples a view would capture if the cell can reach it, else None (an oracle).

        Does not change the episode; the set-cover baseline scores candidate views with it.
        """
        reach = self.cell.reach(self.T_base_camera(view), view.turntable_deg, self.q)
        if not reach.ok:
            return None
        return self.assets.coverage.visible_mask(self.T_object_camera(view))

    def _move_to(self, view: View) -> _Move:
        reach = self.cell.reach(self.T_base_camera(view), view.turntable_deg, self.q)
        if not reach.ok:
            return _Move(False, reach.reason)
        if not self.cell.is_valid(self.q, view.turntable_deg):
            return _Move(False, "table_turn_blocked")
        length, duration = 0.0, 0.0
        q_goal = reach.q
        if self.config.plan_paths:
            q_goal = self.cell.move_goal(self.T_base_camera(view), view.turntable_deg, self.q,
                                         reach.q)  # fmt: skip
            plan = self.cell.plan(self.q, q_goal, view.turntable_deg)
            if not plan.ok:
                return _Move(False, f"no_path: {plan.reason}")
            length, duration = float(plan.length_rad), float(plan.duration_s)
        else:
            length = float(np.abs(np.asarray(reach.q) - self.q).sum())
        self.q = np.asarray(q_goal, dtype=np.float64)
        self.turntable_deg = float(view.turntable_deg)
        self.path_length_rad += length
        self.path_duration_s += duration
        return _Move(True, "ok")

    def _scan(self, view: View) -> None:
        T_object_camera = self.T_object_camera(view)
        # artefacts draw from the generator even without depth noise; off, nothing changes
        use_rng = self.config.depth_noise or self._artefacts is not None
        scan = acquire(
            self.assets.scene,
            T_object_camera,
            camera=self.camera,
            rng=self.np_random if use_rng else None,
            artefacts=self._artefacts,
        )
        self.camera_object_m = T_object_camera[:3, 3].tolist()
        self.T_object_scans.append(T_object_camera)
        self._voxels.add(scan.points)
        if self._retaken is not None:
            self._retaken.add(scan.points)
        self.scans += 1
        self.assets.coverage.update(T_object_camera)

    # --- state ---------------------------------------------------------------------------------

    @property
    def psi(self) -> float:
        """Coverage Psi [%] on the goal basis (what rewards and termination use)."""
        return self.assets.psi(self.config.goal_basis)

    @property
    def goal_reached(self) -> bool:
        """Psi has reached ``goal_pct`` (the one success test: termination, training logs, eval)."""
        return bool(self.psi >= self.config.goal_pct)

    def counted_samples(self) -> np.ndarray:
        """Coverage samples that count towards the goal (all, or the coverable ones)."""
        if self.config.goal_basis == "surface":
            return np.ones(self.assets.coverage.n_samples, dtype=bool)
        return self.assets.coverable

    @property
    def assets(self) -> MotorAssets:
        return self._assets[(self._motor_index, self.placement)]

    @property
    def motor_id(self) -> str:
        return self.motors.entries[self._motor_index].motor_id

    def cloud(self) -> np.ndarray:
        """The episode's cumulative captured cloud in the object frame [m], as the centroids of
        its occupied ``DEFAULT_VOXEL_M`` voxels (what the observation samples from)."""
        return self._voxels.centroids()

    def _built(self, index: int, placement: Placement) -> MotorAssets:
        key = (index, placement)
        if key not in self._assets:
            coverable = None
            if self.config.ceiling == "unturned" and placement.yaw_deg != 0.0:
                coverable = self._built(index, replace(placement, yaw_deg=0.0)).coverable
            if len(self._assets) >= _MAX_ASSETS:
                del self._assets[next(iter(self._assets))]  # the oldest: dicts keep insertion order
            entry = self.motors.entries[index]
            self._assets[key] = MotorAssets(
                self.motors.mesh(index),
                self.cell,
                self.camera,
                self.config.n_samples,
                seed=entry.seed,
                ceiling_dir=self.motors.ceiling_dir,
                placement=placement,
                coverable=coverable,
            )
        return self._assets[key]

    def _select_motor(self, index: int, placement: Placement) -> None:
        self._built(index, placement)
        self._motor_index = index
        self.placement = placement
        self.cell.set_body(self.assets.body)

    def _clear_episode(self) -> None:
        self.q = np.asarray(self.cell.q_home, dtype=np.float64)
        self.turntable_deg = 0.0
        self.steps = 0
        self.scans = 0
        self.unreachable = 0
        self.path_length_rad = 0.0
        self.path_duration_s = 0.0
        self.last_step_time_s = 0.0
        self.camera_object_m: list[float] | None = None
        # each scan's camera pose in the object frame (a cloud-reading planner's views taken)
        self.T_object_scans: list[np.ndarray] = []
        self._voxels = VoxelGrid(DEFAULT_VOXEL_M)
        self._retaken: VoxelGrid | None = None
        # the episode's fixed artefacts (patches, hand-eye error); drawn by reset, None when off
        self._artefacts: ArtefactEpisode | None = None

    def _draw_artefacts(self) -> ArtefactEpisode | None:
        """The episode's artefacts on the selected part, from the seeded generator (no draw when
        artefacts are off, so an ideal episode's random stream is unchanged)."""
        if self._artefact_model is None:
            return None
        return draw_artefacts(self._artefact_model, self.cell, self.assets.mesh, self.np_random)

    def _observation(self) -> dict[str, np.ndarray]:
        return self._encode(self.cloud(), self.steps, self.scans)

    def _encode(self, cloud: np.ndarray, steps: int, scans: int) -> dict[str, np.ndarray]:
        return encode_observation(
            cloud,
            self.assets.p_object_centre,
            self.config.n_points,
            self.np_random,
            steps,
            scans,
            self.config.max_steps,
            observation_yaw_deg(self.config.turntable, self.turntable_deg),
            voxel_m=None,
        )

    def canonical_observation(self) -> dict[str, np.ndarray]:
        """The observation of the nominal episode this one stands for (a survey start's teacher).

        After a survey retake the part shows what a nominal part showed from the policy's first
        view on, so the episode minus the survey's scan (and its step) is a nominal episode: a
        policy trained on nominal parts acts well on this observation (docs/results.md). It
        needs the survey's scan kept apart, which a stateless request cannot do: it is what a
        policy that sees the whole cloud is distilled from (``agents.learning.distill``). Without a
        retake it is the observation itself.
        """
        if self._retaken is None:
            return self._observation()
        return self._encode(self._retaken.centroids(), self.steps - 1, self.scans - 1)

    # --- pickling: rebuild the native models, carry the episode over ----------------------------

    def __getstate__(self) -> dict[str, Any]:
        return env_state(self)

    def __setstate__(self, state: dict[str, Any]) -> None:
        restore_env(self, state)


def _default_motor_dir() -> Path:
    from agents.env.default_motors import default_motor_dir

    return default_motor_dir()
