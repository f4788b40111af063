"""Parts of other products, for the question "what does the cell do with a part its library has
never seen?": pump housings, gearbox casings and valve bodies, seeded, as a folder of
millimetre STLs (``MotorSet`` reads it like a user's own parts).

They are not starter motors in any size or condition: the shape prior's hypotheses explain them
badly, and the coverage estimate must widen its interval rather than declare them done
(``agents.inspection``). Validation parts (seed 0) tune nothing but are looked at while
building; the reported figures use another seed.

    vpp-foreign-parts --out runs/foreign-parts --parts 12 --seed 1
"""

from __future__ import annotations

import argparse
from collections.abc import Sequence
from pathlib import Path

import manifold3d as m3d
import numpy as np
import trimesh

from agents.common.cli_checks import HelpFormatter, add_version
from motorgen.export import atomic_write

__all__ = ["KINDS", "foreign_part", "main", "write_foreign_parts"]

KINDS = ("pump", "gearbox", "valve")


def _cylinder(r: float, h: float, z0: float = 0.0, axis: str = "z") -> m3d.Manifold:
    c = m3d.Manifold.cylinder(h, r, r, 48).translate((0.0, 0.0, z0))
    if axis == "x":
        return c.rotate((0.0, 90.0, 0.0))
    if axis == "y":
        return c.rotate((90.0, 0.0, 0.0))
    return c


def _box(size, centre) -> m3d.Manifold:
    return m3d.Manifold.cube(tuple(size), True).translate(tuple(centre))


def foreign_part(kind: str, rng: np.random.Generator) -> trimesh.Trimesh:
    """One part of ``kind`` [mm], standing on z = 0, about 100-250 mm across."""
    u = lambda lo, hi: float(rng.uniform(lo, hi))  # noqa: E731
    if kind == "pump":
        r, h = u(45, 70), u(70, 110)
        body = _cylinder(r, h)
        flange = _box((2.6 * r, 0.5 * r, 14.0), (0.0, 0.0, 7.0))
        outlet = _cylinder(u(14, 22), u(50, 80), axis="x").translate((0.0, 0.0, 0.6 * h))
        part = body + flange + outlet - _cylinder(0.5 * r, h + 2.0, -1.0)
    elif kind == "gearbox":
        a, b, c = u(110, 170), u(70, 110), u(60, 100)
        part = _box((a, b, c), (0.0, 0.0, c / 2))
        for x in (-a / 4, a / 4):
            part += _cylinder(u(15, 25), u(20, 35), axis="y").translate((x, b / 2 + 10.0, c / 2))
        part += _box((a + 40.0, b * 0.8, 10.0), (0.0, 0.0, 5.0))
    elif kind == "valve":
        r = u(30, 45)
        part = _cylinder(r, u(60, 90), axis="x").translate((-40.0, 0.0, r + 5.0))
        part += m3d.Manifold.sphere(r * 1.3, 48).translate((0.0, 0.0, r + 5.0))
        stem = _cylinder(8.0, u(60, 90), z0=r + 5.0)
        wheel = _cylinder(u(35, 50), 8.0, z0=r + 5.0 + 60.0)
        part += stem + wheel + _box((2.4 * r, 2.4 * r, 10.0), (0.0, 0.0, 5.0))
    else:
        raise ValueError(f"kind {kind!r} must be one of {KINDS}")
    mesh = part.to_mesh()
    return trimesh.Trimesh(mesh.vert_properties[:, :3], mesh.tri_verts, process=True)


def write_foreign_parts(out: Path, n: int, seed: int = 0) -> Path:
    """``n`` parts (kinds in turn) as ``<kind>_<k>.stl`` in ``out``; an existing file is kept."""
    out.mkdir(parents=True, exist_ok=True)
    rng = np.random.default_rng(seed)
    for k in range(n):
        kind = KINDS[k % len(KINDS)]
        mesh = foreign_part(kind, rng)
        path = out / f"{kind}_{seed}_{k:03d}.stl"
        if not path.is_file():
            atomic_write(path, trimesh.exchange.stl.export_stl(mesh))
    return out


def _parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="vpp-foreign-parts", description=__doc__.splitlines()[0],
                                formatter_class=HelpFormatter)  # fmt: skip
    add_version(p)
    p.add_argument("--out", type=Path, required=True, help="the folder of STLs [mm]")
    p.add_argument("--parts", type=int, default=12, help=f"parts ({', '.join(KINDS)} in turn)")
    p.add_argument("--seed", type=int, default=1, help="0: the validation parts")
    return p


def main(argv: Sequence[str] | None = None) -> int:
    parser = _parser()
    args = parser.parse_args(argv)
    if args.parts < 1 or args.seed < 0:
        parser.error("--parts must be >= 1 and --seed >= 0")
    if args.out.exists() and not args.out.is_dir():
        parser.error(f"--out {args.out}: not a folder")
    write_foreign_parts(args.out, args.parts, args.seed)
    print(f"vpp-foreign-parts: {args.parts} parts (seed {args.seed}) in {args.out}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
