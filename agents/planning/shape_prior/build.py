"""Build a shape prior (``agents.planning.shape_prior``) from training parts: ``vpp-build-prior``.

Renders the first ``--parts`` training-split parts of each ``--motors`` folder lying and standing
at the prior's sub-step yaws from every candidate view (about 0.5 s a clamping on one core). With
no ``--motors``, the library is the training split of the returns suite's part runs: the nominal
generator settings and the mixed family of returns (``agents.env.conditions``), generated and
cached on first use; the suite's held-out parts are never in it.

    vpp-build-prior --out runs/prior/shape_prior.npz --parts 10
    vpp-build-prior --motors my_parts/ --units mm --parts 24 --out runs/prior/my_prior.npz

A folder of a user's own parts (STL, OBJ, PLY, ... one part per file) is split like any folder
(``agents.env.motors``): the training split builds the library, the held-out split stays for
``vpp-eval --agent runs/prior/my_prior.npz --motors my_parts/ --split heldout``.
"""

from __future__ import annotations

import argparse
import time
from collections.abc import Sequence
from pathlib import Path

from agents.cell import Cell
from agents.common.cli_checks import HelpFormatter, add_version, check_output_file, command_args
from agents.env.actions import ViewRanges
from agents.env.motors import UNITS_TO_M, MotorSet, MotorSetError
from agents.planning.shape_prior import PriorConfig, ShapePrior
from agents.scanner import CameraModel

__all__ = ["library_parts", "main"]


def library_parts(
    folders: Sequence[Path], per_folder: int, units: str = "mm"
) -> list[tuple[str, object]]:
    """(part id, mesh) of the first ``per_folder`` training parts of each folder; a part's id
    is ``<folder name>/<motor id>`` (two motorgen runs both have a ``motor_0003``); ``units``:
    of a folder of mesh files (a motorgen folder is in millimetres whatever it says).

    Raises:
        MotorSetError: a folder is missing or has no training part.
    """
    parts = []
    for folder in folders:
        motors = MotorSet(folder, split="train", units=units)
        for index in range(min(per_folder, len(motors))):
            parts.append((f"{folder.name}/{motors.entries[index].motor_id}", motors.mesh(index)))
    return parts


def _suite_folders(per_folder: int) -> list[Path]:
    from agents.env.conditions import CONDITIONS, condition_motors

    options = [CONDITIONS["nominal"].parts, CONDITIONS["mixed"].parts]
    return [condition_motors(o, per_folder, split="train") for o in options]


def _parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog="vpp-build-prior", description=__doc__.splitlines()[0], formatter_class=HelpFormatter
    )
    add_version(p)
    p.add_argument("--motors", type=Path, action="append",
                   help="a motorgen directory or a folder of parts (repeatable); default: the "
                        "returns suite's training parts")  # fmt: skip
    p.add_argument("--parts", type=int, default=10, help="training parts per folder")
    p.add_argument("--units", choices=sorted(UNITS_TO_M), default="mm",
                   help="length unit of a folder of mesh files (CAD exports: usually mm)")
    p.add_argument("--samples", type=int, default=PriorConfig.n_samples,
                   help="surface samples per part and clamping (a multiple of 8)")  # fmt: skip
    p.add_argument("--out", type=Path, required=True, help="the prior's .npz (its .json beside)")
    return p


def main(argv: Sequence[str] | None = None) -> int:
    parser = _parser()
    args = parser.parse_args(argv)
    if args.parts < 1:
        parser.error(f"--parts {args.parts} must be >= 1")
    try:
        config = PriorConfig(n_samples=args.samples)
    except ValueError as exc:
        parser.error(f"--samples: {exc}")
    check_output_file(parser, "--out", args.out, (".npz",))
    folders = args.motors or _suite_folders(args.parts)
    try:
        parts = library_parts(folders, args.parts, args.units)
    except MotorSetError as exc:
        parser.error(f"--motors: {exc}")
    cell, camera = Cell.default(), CameraModel.load()
    ranges = ViewRanges(r_m=(camera.min_distance_m, camera.max_distance_m))
    t0 = time.perf_counter()
    prior = ShapePrior.build(parts, cell, camera, ranges, config)
    extra = {
        "library": {"folders": [f.name for f in folders], "parts_per_folder": args.parts,
                    "parts": [part_id for part_id, _ in parts]},
        "build_s": round(time.perf_counter() - t0, 1),
        "command": f"vpp-build-prior {command_args(argv)}",
    }  # fmt: skip
    prior.save(args.out, extra)
    print(f"vpp-build-prior: wrote {args.out} ({len(prior.sets)} clampings x "
          f"{len(prior.views)} views, {extra['build_s']:.0f} s)")  # fmt: skip
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
