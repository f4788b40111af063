"""The default planner's prior, built at first use instead of stored in git.

The prior is a generated file (10 MB): its recipe is fixed here (the returns suite's nominal and
mixed training parts, ``PARTS_PER_FOLDER`` each, ``PriorConfig()``), so it is rebuilt, not
downloaded: at first use into the user cache (``cache_dir("policies")``, about 1-2 min on one core,
with progress on stderr) and at image build (``Dockerfile``). One process builds while the others
wait on a file lock. The result is checked against ``assets/policies/shape_prior.fingerprint.json``:
its exact digest where the build reproduces it bit for bit, else the arrays' shapes and sums
within a tolerance (ray casting on another CPU may move the last bits of a point), so a rebuild
that went wrong never serves silently.
"""

from __future__ import annotations

import fcntl
import hashlib
import json
import sys
from pathlib import Path
from typing import Any

import numpy as np

from agents.common.assets import asset_path, cache_dir
from agents.policies.errors import PolicyLockError

__all__ = [
    "PARTS_PER_FOLDER",
    "build_default_prior",
    "check_fingerprint",
    "default_prior_path",
    "fingerprint",
    "verify_default_prior",
]

NAME = "shape_prior"
PARTS_PER_FOLDER = 10
FINGERPRINT = "shape_prior.fingerprint.json"
_REL_TOL = 1e-4  # relative tolerance of the arrays' sums against the reference build


def default_prior_path(directory: Path | None = None) -> Path:
    """``<cache>/policies/shape_prior.npz``, built first when missing (and verified).

    Raises:
        PolicyLockError: the built prior does not match the reference fingerprint.
    """
    directory = directory or cache_dir("policies")
    path = directory / f"{NAME}.npz"
    if _current(path):
        verify_default_prior(path)
        return path
    directory.mkdir(parents=True, exist_ok=True)
    with open(directory / f".{NAME}.lock", "w") as lock:
        fcntl.flock(lock, fcntl.LOCK_EX)  # another process may be building it: wait for it
        if not _current(path):
            build_default_prior(path)
    return path


def _current(path: Path) -> bool:
    """Whether a built default prior is there in this motorvpp's format (one an older motorvpp
    built, without meshes, is rebuilt: the recipe is the same, the file holds more)."""
    from agents.planning.shape_prior.config import FORMAT

    try:
        record = json.loads(path.with_suffix(".json").read_text())
        return path.is_file() and record.get("format") == FORMAT
    except (OSError, ValueError, AttributeError):
        return False


def build_default_prior(path: Path, check: bool = True) -> dict[str, Any]:
    """Build the default prior into ``path`` (``.npz`` + ``.json``) and check it.

    Args:
        path: where the ``.npz`` goes.
        check: compare with the shipped fingerprint (off only to write a new one when the
            recipe changes: ``json.dumps(build_default_prior(path, check=False))``).

    Returns:
        The built prior's fingerprint.

    Raises:
        PolicyLockError: the build does not match the reference (the files are removed).
    """
    from agents.cell import Cell
    from agents.env.actions import ViewRanges
    from agents.env.conditions import CONDITIONS, condition_motors
    from agents.planning.shape_prior.build import library_parts
    from agents.planning.shape_prior.config import PriorConfig
    from agents.planning.shape_prior.prior import ShapePrior
    from agents.scanner import CameraModel

    print(f"shape prior: building the default planner's prior into {path} (once; ~1-2 min)",
          file=sys.stderr, flush=True)  # fmt: skip
    options = [CONDITIONS["nominal"].parts, CONDITIONS["mixed"].parts]
    folders = [condition_motors(o, PARTS_PER_FOLDER, split="train") for o in options]
    parts = library_parts(folders, PARTS_PER_FOLDER)
    cell, camera = Cell.default(), CameraModel.load()
    ranges = ViewRanges(r_m=(camera.min_distance_m, camera.max_distance_m))
    prior = ShapePrior.build(parts, cell, camera, ranges, PriorConfig())
    extra = {
        "library": {"folders": [f.name for f in folders], "parts_per_folder": PARTS_PER_FOLDER,
                    "parts": [part_id for part_id, _ in parts]},
        "command": "built at first use (agents.planning.shape_prior.default)",
    }  # fmt: skip
    prior.save(path, extra)
    if not check:
        return fingerprint(path)
    try:
        return verify_default_prior(path)
    except PolicyLockError:
        for p in (path, path.with_suffix(".json")):
            p.unlink(missing_ok=True)
        raise


def verify_default_prior(path: Path) -> dict[str, Any]:
    """Check a built default prior against the shipped fingerprint (its digest first: ~20 ms).

    Returns:
        The reference fingerprint on an exact match, else the built prior's.

    Raises:
        PolicyLockError: it matches neither exactly nor within the tolerance.
    """
    reference = json.loads(asset_path("policies", FINGERPRINT).read_text())
    if _sha256(path) == reference["npz_sha256"]:
        return reference
    built = fingerprint(path)
    try:
        check_fingerprint(built, reference)
    except PolicyLockError as exc:
        raise PolicyLockError(f"{path}: {exc}; delete it to rebuild") from None
    return built


def fingerprint(path: Path) -> dict[str, Any]:
    """The digests of a prior's two files and its arrays' shapes and sums."""
    arrays = {}
    with np.load(path, allow_pickle=False) as npz:
        for name in sorted(npz.files):
            a = npz[name]
            arrays[name] = {"shape": list(a.shape), "dtype": str(a.dtype),
                            "sum": float(a.astype(np.float64).sum()),
                            "abs_sum": float(np.abs(a.astype(np.float64)).sum())}  # fmt: skip
    record = json.loads(path.with_suffix(".json").read_text())
    return {
        "npz_sha256": _sha256(path),
        "json_sha256": _sha256(path.with_suffix(".json")),
        "sets": record["sets"],
        "arrays": arrays,
    }


def check_fingerprint(built: dict[str, Any], reference: dict[str, Any]) -> None:
    """Accept an exact rebuild, or one whose library and arrays match within ``_REL_TOL``.

    Raises:
        PolicyLockError: the library or an array's shape, dtype or sums differ.
    """
    if built["npz_sha256"] == reference["npz_sha256"]:
        return
    if built["sets"] != reference["sets"]:
        raise PolicyLockError("the built shape prior renders other parts or clampings than the "
                              "reference build (motorgen or the recipe changed)")  # fmt: skip
    for name, ref in reference["arrays"].items():
        got = built["arrays"].get(name)
        if got is None or got["shape"] != ref["shape"] or got["dtype"] != ref["dtype"]:
            raise PolicyLockError(f"the built shape prior's {name!r} is {got}, the reference "
                                  f"{ref}")  # fmt: skip
        for key in ("sum", "abs_sum"):
            if not np.isclose(got[key], ref[key], rtol=_REL_TOL, atol=1e-6):
                raise PolicyLockError(f"the built shape prior's {name!r} {key} {got[key]:.6g} "
                                      f"differs from the reference {ref[key]:.6g}")  # fmt: skip


def _sha256(path: Path) -> str:
    digest = hashlib.sha256()
    with open(path, "rb") as f:
        for block in iter(lambda: f.read(1 << 20), b""):
            digest.update(block)
    return digest.hexdigest()
