"""A run on disk: one part's inspection, scan by scan, as a small JSON record.

A *run* is what one planner did on one part: the scans in order (coverage after each on both
bases, the new coverage, the table angle, the camera pose, the arm's path as camera positions,
path and decision times, whether the fallback was used), why it stopped, and the part's final
coverage class per face. It is written as ``<name>.run.json`` beside ``<name>.ply`` (the part
with its coverage colours, `agents.scanner.export.coverage_ply`), which holds the geometry.
A *session* is a folder of runs (what one ``vpp demo`` wrote).
"""

from __future__ import annotations

import dataclasses
import json
from pathlib import Path

import numpy as np

from agents.cell import Cell
from agents.scanner.coverage import Coverage
from agents.scanner.coverage_classes import face_classes, percentages
from agents.scanner.export import coverage_ply
from motorgen.export import atomic_write

__all__ = [
    "RUN_SUFFIX",
    "RunRecord",
    "RunRecordError",
    "ScanRecord",
    "camera_path",
    "find_runs",
    "load_run",
    "save_run",
    "write_run",
]

RUN_SUFFIX = ".run.json"
_VERSION = 1


class RunRecordError(ValueError):
    """A run file that cannot be read: missing, not JSON, or missing fields."""


@dataclasses.dataclass(frozen=True)
class ScanRecord:
    """One scan of a run.

    Attributes:
        scan: 1-based scan number.
        coverage_pct: coverage after this scan [% of the coverable surface].
        surface_pct: coverage after this scan [% of the whole surface].
        new_pct: what this scan added [% of the coverable surface].
        turntable_deg: table angle during the scan [deg].
        path_s: duration of the arm's path to this view [s].
        decision_ms: time the planner took to decide this view [ms].
        fallback: the planner's own view was not reachable and a fallback was taken.
        T_object_camera: the camera pose, 4x4 row-major, object frame [m].
        camera_path_m: the camera's positions along the arm's path, object frame [m].
        estimate: the planner's coverage estimate of this scan and its 90 % interval (value,
            low, high) [% of the coverable surface], where it gave one.
    """

    scan: int
    coverage_pct: float
    surface_pct: float
    new_pct: float
    turntable_deg: float
    path_s: float
    decision_ms: float
    fallback: bool
    T_object_camera: tuple[tuple[float, ...], ...]
    camera_path_m: tuple[tuple[float, float, float], ...] = ()
    estimate: tuple[float, float, float] | None = None


@dataclasses.dataclass(frozen=True)
class RunRecord:
    """One planner's inspection of one part.

    Attributes:
        motor_id: the part.
        planner: who chose the views (a policy name or a baseline).
        stopped: why the run ended ("goal 90 % reached", "max scans", a refusal).
        goal_pct: the coverage goal [% of the coverable surface].
        coverable_pct: the coverable ceiling [% of the whole surface].
        fov_deg: the camera's (horizontal, vertical) field of view [deg].
        part_ply: file name of the coloured part mesh, relative to the run file.
        face_classes: coverage class of every face of the part after the run, one digit each
            (0 covered, 1 coverable but missed, 2 never coverable).
        scans: the scans in order.
        condition: the part's condition (returns suites), "" if none.
        condition_report: what the scans said of the part's condition (the JSON form of
            ``agents.inspection.ConditionReport``), None where no report was made.
    """

    motor_id: str
    planner: str
    stopped: str
    goal_pct: float
    coverable_pct: float
    fov_deg: tuple[float, float]
    part_ply: str
    face_classes: str
    scans: tuple[ScanRecord, ...]
    condition: str = ""
    condition_report: dict | None = None

    def classes(self) -> np.ndarray:
        """(F,) int8 coverage class per face."""
        return np.frombuffer(self.face_classes.encode(), dtype=np.uint8).astype(np.int8) - 48


def save_run(record: RunRecord, path: str | Path) -> Path:
    """Write a run as JSON (atomic); the path should end in `RUN_SUFFIX`."""
    path = Path(path)
    payload = {"version": _VERSION, **dataclasses.asdict(record)}
    atomic_write(path, json.dumps(payload, indent=None, separators=(",", ":")).encode())
    return path


def load_run(path: str | Path) -> RunRecord:
    """Read a run written by `save_run`.

    Raises:
        RunRecordError: the file is missing, not JSON or lacks a field (named in the message).
    """
    path = Path(path)
    try:
        data = json.loads(path.read_text())
        data.pop("version", None)
        scans = tuple(_scan(s) for s in data.pop("scans"))
        data["fov_deg"] = tuple(data["fov_deg"])
        return RunRecord(scans=scans, **data)
    except FileNotFoundError as err:
        raise RunRecordError(f"run file {path} does not exist") from err
    except (json.JSONDecodeError, UnicodeDecodeError) as err:
        raise RunRecordError(f"run file {path} is not JSON: {err}") from err
    except (KeyError, TypeError, AttributeError) as err:
        raise RunRecordError(f"run file {path} is not a run record: {err}") from err


def _scan(data: dict) -> ScanRecord:
    data = dict(data)
    data["T_object_camera"] = tuple(tuple(row) for row in data["T_object_camera"])
    data["camera_path_m"] = tuple(tuple(p) for p in data.get("camera_path_m", ()))
    if data.get("estimate") is not None:
        data["estimate"] = tuple(float(v) for v in data["estimate"])
    return ScanRecord(**data)


def write_run(
    directory: str | Path,
    coverage: Coverage,
    coverable: np.ndarray,
    scans: tuple[ScanRecord, ...],
    **fields: object,
) -> Path:
    """Write a finished run: ``<motor_id>.ply`` (the coloured part) and ``<motor_id>.run.json``.

    Args:
        directory: where to write.
        coverage: the part's coverage after the run (its mesh is the part).
        coverable: (n_samples,) the coverable ceiling of the coverage samples.
        scans: the scans in order.
        **fields: the other `RunRecord` fields (motor_id, planner, stopped, goal_pct, ...).

    Returns:
        The run file.
    """
    directory = Path(directory)
    motor_id = str(fields["motor_id"])
    classes = face_classes(coverage, coverable)
    ply = coverage_ply(coverage.scene.mesh, classes, directory / f"{motor_id}.ply")
    record = RunRecord(
        coverable_pct=percentages(coverage, coverable).coverable_of_surface,
        fov_deg=coverage.camera.fov_deg,
        part_ply=ply.name,
        face_classes=(classes.astype(np.uint8) + 48).tobytes().decode(),
        scans=tuple(scans),
        **fields,
    )
    return save_run(record, directory / f"{motor_id}{RUN_SUFFIX}")


def find_runs(path: str | Path) -> list[tuple[RunRecord, Path]]:
    """The runs of a run file or of a session folder (every ``*.run.json`` in it, sorted).

    Raises:
        RunRecordError: nothing readable there.
    """
    path = Path(path)
    files = sorted(path.glob(f"*{RUN_SUFFIX}")) if path.is_dir() else [path]
    if not files:
        raise RunRecordError(f"{path} holds no run files (*{RUN_SUFFIX})")
    return [(load_run(f), f) for f in files]


def camera_path(
    cell: Cell, q_path: np.ndarray, turntable_deg: float, max_points: int = 24
) -> tuple[tuple[float, float, float], ...]:
    """The camera's positions along a joint path, in the object frame at the table angle [m].

    Args:
        cell: the station (its forward kinematics).
        q_path: (N, 6) joint path [rad].
        turntable_deg: the table angle during the motion [deg].
        max_points: at most this many positions, evenly picked, ends kept.
    """
    q_path = np.asarray(q_path, dtype=float)
    keep = np.unique(np.linspace(0, len(q_path) - 1, min(max_points, len(q_path))).astype(int))
    T_object_base = np.linalg.inv(cell.T_base_object(turntable_deg))
    return tuple(tuple(float(v) for v in (T_object_base @ cell.fk(q))[:3, 3]) for q in q_path[keep])
