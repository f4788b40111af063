"""Collision model of the cell: the robot's bodies (robot_geometry.py), the station's
primitives and the object, coal through pinocchio's GeometryModel, the pair list given by the
self-collision matrix of the cell YAML, and validity asked through pinocchio's broad phase
(coal's dynamic AABB tree) over those pairs."""

from __future__ import annotations

from collections.abc import Callable, Sequence
from itertools import combinations, product
from typing import NamedTuple

import coal
import numpy as np
import pinocchio as pin
import trimesh

from agents.cell.config import CellConfig
from agents.cell.errors import CellConfigError
from agents.cell.model import Kinematics
from agents.cell.object_body import ObjectBody
from agents.cell.resolution import MotionBound, densify
from agents.cell.robot_geometry import ROBOT, Body

STATION = ("table", "turntable", "plate", "jaw", "object")


class CollisionModel(NamedTuple):
    """Geometry model with its pair list, each object's group and each pair's margin [m].

    A mesh object is checked in two stages: its bounding box takes part in every query, and
    only when a robot body comes within the margin of the box is the exact mesh (BVH) asked
    (`exact_of[k]`: the exact pair of box pair k). A far-away convex-versus-BVH query costs
    ~100x a convex-versus-box one in coal.

    ``wrist`` lists the pairs of ``bound.wrist_pairs`` (the dense check samples them by their
    own, smaller bound). ``pairs`` holds each pair's two object indices, as pinocchio lists
    them (``geom_model.collisionPairs``).
    """

    geom_model: pin.GeometryModel
    groups: tuple[str, ...]
    margins: tuple[float, ...]
    exact_of: dict[int, int]
    bound: MotionBound
    wrist: frozenset[int]
    pairs: np.ndarray


def jaw_boxes(cfg: CellConfig, body: ObjectBody | None) -> list[tuple[np.ndarray, np.ndarray]]:
    """The two clamp jaws as (size, 4x4 T_object_jaw) boxes in the OBJECT frame [m].

    With `jaws_follow_object` the jaws close on the body's y extent, as a vise does: at the
    body's x centre, or, when the body carries a clamp frame (a part clamped turned or slid along
    the jaws), at that frame's origin along its x axis, closing on the body's extent in it;
    otherwise they stand at the configured gap.
    """
    sx, sy, sz = cfg.layout.jaw_size
    T_object_clamp = np.eye(4)
    if body is not None and cfg.layout.jaws_follow_object:
        if body.T_object_clamp is None:
            (x0, y0, _), (x1, y1, _) = body.bounds
            x_mid, y_lo, y_hi = 0.5 * (x0 + x1), y0, y1
        else:
            T_object_clamp = body.T_object_clamp
            R, t = T_object_clamp[:3, :3], T_object_clamp[:3, 3]
            y_clamp = (body.vertices - t) @ R[:, 1]
            x_mid, y_lo, y_hi = 0.0, float(y_clamp.min()), float(y_clamp.max())
    else:
        x_mid, y_lo, y_hi = 0.0, -0.5 * cfg.layout.jaw_gap, 0.5 * cfg.layout.jaw_gap
    size = np.array([sx, sy, sz])
    out = []
    for y in (y_hi + 0.5 * sy, y_lo - 0.5 * sy):
        T = np.eye(4)
        T[:3, 3] = [x_mid, y, 0.5 * sz]
        out.append((size, T_object_clamp @ T))
    return out


def fixture_boxes_turntable(
    cfg: CellConfig, body: ObjectBody | None
) -> list[tuple[str, np.ndarray, np.ndarray]]:
    """Plate and jaws as (group, size, 4x4 T_turntable_box) boxes in the TURNTABLE frame [m]
    (the plate turned as the object seat is, the jaws as their clamp frame)."""
    T_t_o = np.array(cfg.layout.T_turntable_object0)
    px, py, pz = cfg.layout.plate_size
    T_plate = np.eye(4)
    T_plate[:3, :3], T_plate[:3, 3] = T_t_o[:3, :3], [0.0, 0.0, 0.5 * pz]
    out = [("plate", np.array([px, py, pz]), T_plate)]
    for size, T_object_jaw in jaw_boxes(cfg, body):
        out.append(("jaw", size, T_t_o @ T_object_jaw))
    return out


def fixture_mesh_turntable(cfg: CellConfig, body: ObjectBody | None) -> trimesh.Trimesh:
    """Turntable top, plate and jaws as one mesh in the TURNTABLE frame [m]."""
    h, r = cfg.layout.turntable_height, cfg.layout.turntable_radius
    parts = [
        trimesh.creation.cylinder(
            radius=r,
            height=h,
            sections=64,
            transform=pin.SE3(np.eye(3), np.array([0, 0, -h / 2])).homogeneous,
        )
    ]
    for _, size, T in fixture_boxes_turntable(cfg, body):
        parts.append(trimesh.creation.box(extents=size, transform=T))
    return trimesh.util.concatenate(parts)


def _add(
    gm: pin.GeometryModel,
    groups: list[str],
    group: str,
    joint: int,
    placement: pin.SE3,
    geometry: coal.CollisionGeometry,
) -> int:
    geometry.computeLocalAABB()  # the broad phase culls by it (CollisionChecker)
    k = gm.addGeometryObject(
        pin.GeometryObject(f"{group}_{len(groups)}", joint, placement, geometry)
    )
    groups.append(group)
    return k


def _add_station(
    kin: Kinematics, cfg: CellConfig, body: ObjectBody | None, gm: pin.GeometryModel,
    groups: list[str],
) -> int | None:  # fmt: skip
    """Table, turntable, plate, jaws and the object's bounding box; returns the index of the
    exact object geometry (added under the group "object_exact"), or None."""
    lay = cfg.layout
    _add(gm, groups, "table", 0, pin.SE3(np.eye(3), np.array(lay.table_centre)),
         coal.Box(*lay.table_size))  # fmt: skip
    h = lay.turntable_height
    _add(gm, groups, "turntable", kin.turntable_joint,
         pin.SE3(np.eye(3), np.array([0.0, 0.0, -h / 2])),
         coal.Cylinder(lay.turntable_radius, h))  # fmt: skip
    for group, size, T in fixture_boxes_turntable(cfg, body):
        _add(gm, groups, group, kin.turntable_joint, pin.SE3(T), coal.Box(*size))
    if body is None:
        return None
    T_object = pin.SE3(kin.T_turntable_object0)
    if body.is_hull:  # already convex: no second stage
        _add(gm, groups, "object", kin.turntable_joint, T_object, body.geometry)
        return None
    lo, hi = body.bounds
    box = pin.SE3(np.eye(3), 0.5 * (lo + hi))
    _add(gm, groups, "object", kin.turntable_joint, T_object * box,
         coal.Box(*np.maximum(hi - lo, 1e-6)))  # fmt: skip
    return _add(gm, groups, "object_exact", kin.turntable_joint, T_object, body.geometry)


def checked_pairs(cfg: CellConfig) -> set[frozenset[str]]:
    """Group pairs to check: every robot-robot and robot-station pair the matrix keeps.

    Raises:
        CellConfigError: the matrix names a body that does not exist.
    """
    known = set(ROBOT) | set(STATION)
    disabled = set()
    for pair in cfg.collision.disabled_pairs:
        bad = {pair.first, pair.second} - known
        if bad:
            raise CellConfigError(
                f"cell config: collision.disabled_pairs names {sorted(bad)}; "
                f"bodies: {sorted(known)}"
            )
        disabled.add(frozenset((pair.first, pair.second)))
    wanted = {frozenset(p) for p in combinations(ROBOT, 2)}
    wanted |= {frozenset(p) for p in product(ROBOT, STATION)}
    return wanted - disabled


def build_collision(
    kin: Kinematics,
    cfg: CellConfig,
    robot: Sequence[Body],
    body: ObjectBody | None,
    bound: MotionBound,
) -> CollisionModel:
    """Geometry model of robot, scanner, station and object with the explicit pair list.

    Args:
        kin: the kinematic model (arm + turntable joint).
        cfg: the cell configuration (station sizes, margins, self-collision matrix).
        robot: the robot's bodies (`robot_geometry.robot_bodies`).
        body: the object's collision body, or None for an empty clamp.
        bound: the robot's motion bounds (resolution.py), which do not depend on the object:
            the cell computes them once, not at every clamping.

    Returns:
        The geometry model, each object's group, each pair's security margin [m], the
        exact pair behind each object-box pair, the motion bounds and the wrist's pairs.
    """
    gm = pin.GeometryModel()
    groups: list[str] = []
    for b in robot:
        _add(gm, groups, b.group, b.joint, b.placement, b.geometry)
    exact = _add_station(kin, cfg, body, gm, groups)
    wanted = checked_pairs(cfg)
    col = cfg.collision
    margins, exact_of, pairs = [], {}, []
    for i, j in combinations(range(len(groups)), 2):
        gi, gj = groups[i], groups[j]
        if frozenset((gi, gj)) not in wanted:
            continue
        pairs.append((i, j))
        gm.addCollisionPair(pin.CollisionPair(i, j))
        if "object" in (gi, gj):
            margins.append(col.environment_margin + body.margin_m)
        elif gi in STATION or gj in STATION:
            margins.append(col.environment_margin)
        else:
            margins.append(0.0 if cfg.robot.geometry == "capsules" else col.link_margin)
    if exact is not None:
        box = groups.index("object")
        for k, (i, j) in enumerate(list(pairs)):
            if j == box:
                exact_of[k] = len(margins)
                gm.addCollisionPair(pin.CollisionPair(i, exact))
                pairs.append((i, exact))
                margins.append(margins[k])
    wrist = frozenset(
        k for k, (i, j) in enumerate(pairs)
        if frozenset((groups[i], groups[j])) in bound.wrist_pairs
    )  # fmt: skip
    return CollisionModel(
        gm, tuple(groups), tuple(margins), exact_of, bound, wrist, np.array(pairs).reshape(-1, 2)
    )


_BroadPhase = pin.BroadPhaseManager_DynamicAABBTreeCollisionManager


def _geometry_data(
    cm: CollisionModel, active: Callable[[int], bool], extra_m: float = 0.0
) -> pin.GeometryData:
    """Collision data of ``cm`` with the pairs ``active`` says, each at its margin plus
    ``extra_m`` [m], set in two calls (pair by pair from Python: 0.3 of 0.5 ms a data)."""
    gm = cm.geom_model
    gd = pin.GeometryData(gm)
    first, second = cm.pairs.T
    margins = np.zeros((gm.ngeoms, gm.ngeoms))
    margins[first, second] = np.asarray(cm.margins) + extra_m
    gd.setSecurityMargins(gm, margins, True, False)
    on = np.zeros((gm.ngeoms, gm.ngeoms), dtype=bool)
    on[first, second] = [active(k) for k in range(len(cm.margins))]
    gd.setActiveCollisionPairs(gm, on, True)
    return gd


def _two_pass(
    q_path: np.ndarray, radii: np.ndarray, slack_m: float, coarse_m: float,
    near: Callable[[np.ndarray], bool], hits: Callable[[np.ndarray], bool],
) -> bool:  # fmt: skip
    """True if the straight joint segments between the rows of ``q_path`` [rad] keep a set of
    pairs beyond their margin minus ``slack_m`` [m], points moving by at most ``radii``
    (resolution.py) [m/rad].

    Samples 2 (slack_m + coarse_m) apart that keep every pair beyond its margin plus coarse_m
    (``near`` False) settle the piece between them: each of its points lies within
    slack_m + coarse_m of one of them. A piece with an end that does not is checked at its fine
    samples, 2 slack_m apart, each at the margins (``hits``). Far from contact, most of a move,
    that asks (slack_m + coarse_m) / slack_m times fewer configurations.
    """
    coarse = densify(q_path, radii, 2.0 * (slack_m + coarse_m))
    clear_before = not near(coarse[0])
    if len(coarse) == 1:
        return clear_before or not hits(coarse[0])
    for k in range(1, len(coarse)):
        clear = not near(coarse[k])
        if not (clear_before and clear):
            fine = densify(coarse[k - 1 : k + 1], radii, 2.0 * slack_m)
            # the piece's first sample is settled (clear, or the last piece's fine end)
            # unless it starts the path
            first = 0 if k == 1 and not clear_before else 1
            if any(hits(q) for q in fine[first:]):
                return False
        clear_before = clear
    return True


class WristPairs:
    """The wrist's own pairs (``MotionBound.wrist_pairs``: forearm, wrist links, scanner) in
    two broad phases of their own: at their margins (``fine``) and at their margins plus the
    wrist's coarse margin (``coarse``).

    They involve neither the station nor the object, so a cell builds these once from its
    object-free collision model, not at every clamping: a service decision builds its
    collision data from the cloud at every request, and these were two of its five. The
    checker asks them with its own kinematics data (``CollisionChecker.path_is_free``).
    """

    def __init__(self, kin: Kinematics, cm: CollisionModel, coarse_margin_m: float) -> None:
        self.coarse_margin_m = coarse_margin_m
        # the model and data stay referenced beside the broad phases that read them
        self._gm = cm.geom_model
        self._gd = _geometry_data(cm, lambda k: k in cm.wrist)
        self._gd_coarse = _geometry_data(cm, lambda k: k in cm.wrist, coarse_margin_m)
        self.fine = _BroadPhase(kin.model, self._gm, self._gd)
        self.coarse = _BroadPhase(kin.model, self._gm, self._gd_coarse)


class CollisionChecker:
    """Per-instance data for fast validity and clearance queries on one CollisionModel."""

    def __init__(
        self, kin: Kinematics, cm: CollisionModel, coarse_margin_m: float, wrist: WristPairs
    ) -> None:
        """Create pinocchio and coal data for kin and cm (the wrist's pairs: ``wrist``).

        Validity is answered without reading pair results in Python (~4 us a pair): every
        pair, stopping at the first contact (the one pass a free configuration needs); then,
        with a mesh object and only when that pass found a contact, the pairs without the
        object's box and, failing them, the box pairs, each box contact settled by its exact
        mesh (a cloud's hull has no second stage: its data is not built). The first two passes
        go through coal's dynamic AABB tree (pinocchio's broad phase, which grows each box by
        its pair's margin): it skips the far pairs and halves a free configuration's check
        (bench/cell_bench.py); tests/cell check it against the pair-by-pair answer. The dense
        path check (`path_is_free`) asks ``wrist`` for the wrist's pairs, and one more pass
        here for every other pair, asked to keep ``coarse_margin_m`` [m] more than its margin.
        """
        self._model = kin.model
        self._data = kin.model.createData()
        self._gm = cm.geom_model
        exact = set(cm.exact_of.values())
        self._exact_of = cm.exact_of
        self._gd = _geometry_data(cm, lambda k: k not in exact)
        self._broad = _BroadPhase(self._model, self._gm, self._gd)
        if cm.exact_of:
            self._gd_box = _geometry_data(cm, lambda k: k in cm.exact_of)
            self._broad_robot = _BroadPhase(
                self._model,
                self._gm,
                _geometry_data(cm, lambda k: k not in exact and k not in cm.exact_of),
            )
        self._wrist = wrist
        self._coarse_m = coarse_margin_m
        self._gd_coarse = _geometry_data(
            cm, lambda k: k not in exact and k not in cm.wrist, coarse_margin_m
        )
        self._broad_coarse = _BroadPhase(self._model, self._gm, self._gd_coarse)
        self._active = [k for k in range(len(cm.margins)) if k not in exact]
        self._bound = cm.bound
        self._groups = cm.groups
        self._q = np.zeros(kin.model.nq)

    def _set(self, q: np.ndarray, turntable_rad: float) -> np.ndarray:
        self._q[:6] = q
        self._q[6] = turntable_rad
        return self._q

    def _hits(self) -> list[int]:
        """Pairs in collision after a full computeCollisions, the object's by its exact mesh."""
        out = []
        for k in self._active:
            if self._gd.collisionResults[k].isCollision():
                exact = self._exact_of.get(k)
                if exact is None or pin.computeCollision(self._gm, self._gd, exact):
                    out.append(k if exact is None else exact)
        return out

    def collides(self, q: np.ndarray, turntable_rad: float) -> bool:
        """True if any listed pair is closer than its margin at arm q [rad], table angle [rad]."""
        q7 = self._set(q, turntable_rad)
        model, data, gm = self._model, self._data, self._gm
        if not pin.computeCollisions(model, data, self._broad, q7, True):
            return False
        if not self._exact_of or pin.computeCollisions(model, data, self._broad_robot, q7, True):
            return True
        pin.computeCollisions(model, data, gm, self._gd_box, q7, False)
        return any(
            self._gd_box.collisionResults[k].isCollision()
            and pin.computeCollision(gm, self._gd_box, exact)
            for k, exact in self._exact_of.items()
        )

    def path_is_free(self, q_path: np.ndarray, turntable_rad: float, slack_m: float) -> bool:
        """Dense check of a joint path (straight joint-space segments between the rows [rad]):
        True only if no pair comes closer than its margin minus slack_m [m] anywhere on it
        (resolution.py), in two halves, each in two passes (``_two_pass``) that give that
        guarantee with fewer configurations.

        The wrist's pairs (``WristPairs``): under their own bound, coarse samples keeping the
        wrist's coarse margin. Every other pair: under the whole arm's bound, coarse samples
        keeping the coarse margin, a failing piece's fine samples checked as `collides` does.
        """
        wrist = self._wrist
        free_wrist = _two_pass(
            q_path, self._bound.wrist, slack_m, wrist.coarse_margin_m,
            lambda q: self._hit(wrist.coarse, q, turntable_rad),
            lambda q: self._hit(wrist.fine, q, turntable_rad),
        )  # fmt: skip
        return free_wrist and _two_pass(
            q_path, self._bound.all, slack_m, self._coarse_m,
            lambda q: self._hit(self._broad_coarse, q, turntable_rad),
            lambda q: self.collides(q, turntable_rad),
        )  # fmt: skip

    def _hit(self, broad: _BroadPhase, q: np.ndarray, turntable_rad: float) -> bool:
        """True if a pair of ``broad``'s data is within its margin at q [rad], angle [rad]."""
        q7 = self._set(q, turntable_rad)
        return pin.computeCollisions(self._model, self._data, broad, q7, True)

    def min_distance(self, q: np.ndarray, turntable_rad: float) -> float:
        """The smallest distance [m] between the bodies of any listed pair at q [rad], angle
        [rad], a mesh object counted by its bounding box (so a lower bound near it)."""
        q7 = self._set(q, turntable_rad)
        k = pin.computeDistances(self._model, self._data, self._gm, self._gd, q7)
        return float(pin.computeDistance(self._gm, self._gd, k).min_distance)

    def colliding_groups(self, q: np.ndarray, turntable_rad: float) -> list[tuple[str, str]]:
        """The group pairs in collision at q [rad], turntable angle [rad] (for reasons, tests)."""
        q7 = self._set(q, turntable_rad)
        pin.computeCollisions(self._model, self._data, self._gm, self._gd, q7, False)
        out = []
        for k in self._hits():
            pair = self._gm.collisionPairs[k]
            first, second = self._groups[pair.first], self._groups[pair.second]
            out.append((first, "object" if second == "object_exact" else second))
        return out

    def placements(
        self, q: np.ndarray, turntable_rad: float
    ) -> list[tuple[str, object, np.ndarray]]:
        """(group, coal geometry, 4x4 T_base_geometry) of every body at q [rad], angle [rad]
        (the object once, by its exact geometry)."""
        q7 = self._set(q, turntable_rad)
        pin.forwardKinematics(self._model, self._data, q7)
        pin.updateGeometryPlacements(self._model, self._data, self._gm, self._gd)
        out = []
        for k, obj in enumerate(self._gm.geometryObjects):
            group = self._groups[k]
            if group == "object" and "object_exact" in self._groups:
                continue
            name = "object" if group == "object_exact" else group
            out.append((name, obj.geometry, self._gd.oMg[k].homogeneous.copy()))
        return out
