"""``motorgen``: generate starter motors, describe the spec, or preview a motor.

Usage::

    motorgen --n 100 out/ [--seed S] [--workers W] [--parts]
    motorgen --describe
    motorgen --preview out/ motor_0007 [-o motor_0007.png]
"""

from __future__ import annotations

import argparse
import os
import re
from collections.abc import Sequence
from concurrent.futures import ProcessPoolExecutor, as_completed
from pathlib import Path

from tqdm import tqdm

from motorgen.export import (
    is_finished,
    read_manifest,
    remove_stale_temporaries,
    write_manifest,
    write_motor,
)
from motorgen.preview import preview
from motorgen.spec import describe

DEFAULT_SEED = 0
MAX_MOTORS = 100_000
_MOTOR_ID = re.compile(r"motor_\d{4,}")


def _parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="motorgen", description=__doc__.split("\n\n")[0])
    parser.add_argument("out", nargs="?", type=Path, help="output folder for --n")
    parser.add_argument("--n", type=int, help=f"number of motors to generate (1..{MAX_MOTORS})")
    parser.add_argument("--seed", type=int, default=DEFAULT_SEED, help="run seed (>= 0)")
    parser.add_argument("--workers", type=int, default=os.cpu_count() or 1, help="processes (>= 1)")
    parser.add_argument("--parts", action="store_true", help="also write each component's STL")
    parser.add_argument("--describe", action="store_true", help="print parameters and relations")
    parser.add_argument("--preview", nargs=2, metavar=("DIR", "ID"), help="render DIR/ID.stl")
    parser.add_argument("-o", "--output", type=Path, help="PNG path for --preview")
    return parser


def _check(parser: argparse.ArgumentParser, args: argparse.Namespace) -> None:
    modes = [args.n is not None, args.describe, args.preview is not None]
    if sum(modes) != 1:
        parser.error("give exactly one of --n N OUT, --describe, --preview DIR ID")
    if args.n is not None:
        if not 1 <= args.n <= MAX_MOTORS:
            parser.error(f"--n must be in [1, {MAX_MOTORS}], got {args.n}")
        if args.out is None:
            parser.error("--n needs an output folder, e.g. motorgen --n 100 out/")
        if args.out.exists() and not args.out.is_dir():
            parser.error(f"output {args.out} exists and is not a folder")
    elif args.out is not None:
        parser.error(f"unexpected argument {args.out} (an output folder only goes with --n)")
    if args.seed < 0:
        parser.error(f"--seed must be >= 0, got {args.seed}")
    if args.workers < 1:
        parser.error(f"--workers must be >= 1, got {args.workers}")
    if args.preview is not None:
        folder, motor = Path(args.preview[0]), args.preview[1]
        if not _MOTOR_ID.fullmatch(motor):
            parser.error(f"motor id must look like motor_0007, got {motor!r}")
        if not (folder / f"{motor}.stl").is_file():
            parser.error(f"no such motor: {folder / (motor + '.stl')}")


def generate(out: Path, n: int, seed: int, workers: int, parts: bool) -> int:
    """Generate motors 0..n-1 of a run into ``out``, skipping those already finished.

    Args:
        out: Output folder (created if missing).
        n: Number of motors.
        seed: Run seed.
        workers: Worker processes; 1 runs in this process.
        parts: Also write each component's STL.

    Returns:
        How many motors were built (not skipped).
    """
    out.mkdir(parents=True, exist_ok=True)
    remove_stale_temporaries(out)
    records = read_manifest(out)
    todo = [i for i in range(n) if not is_finished(out, i, seed, records, parts)]
    bar = tqdm(total=n, initial=n - len(todo), unit="motor", desc="motorgen")
    if workers == 1 or len(todo) <= 1:
        for i in todo:
            record = write_motor(out, i, seed, parts)
            records[record["id"]] = record
            write_manifest(out, records.values())
            bar.update()
    else:
        with ProcessPoolExecutor(max_workers=workers) as pool:
            futures = [pool.submit(write_motor, out, i, seed, parts) for i in todo]
            for future in as_completed(futures):
                record = future.result()
                records[record["id"]] = record
                write_manifest(out, records.values())
                bar.update()
    bar.close()
    return len(todo)


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``motorgen`` console script; returns the exit status."""
    parser = _parser()
    args = parser.parse_args(argv)
    _check(parser, args)
    if args.describe:
        print(describe())
    elif args.preview is not None:
        folder, motor = Path(args.preview[0]), args.preview[1]
        png = args.output or Path(f"{motor}.png")
        preview(folder, motor, png)
        print(f"wrote {png}")
    else:
        built = generate(args.out, args.n, args.seed, args.workers, args.parts)
        print(f"{built} built, {args.n - built} already there, in {args.out}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
