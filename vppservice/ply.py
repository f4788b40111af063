"""Point clouds as PLY: the vertices of an ascii or binary PLY (what scanner SDKs export).

Only the ``vertex`` element's ``x``, ``y``, ``z`` are read; other vertex properties (colour,
normals, SNR) are skipped. Elements before ``vertex`` must have fixed-size properties; elements
after it may hold list properties (the ``face`` element of a meshed or organised export), which
are never read. The header must describe the body exactly: a count that disagrees with the bytes
(or rows) that follow is refused, never read as the first few points (a body with list
properties is only checked to hold at least its fixed-size part). An organised export (Zivid's
ordered layout: one vertex per pixel, row by row, NaN where a pixel has no depth) is an ordinary
vertex list here; the NaNs are the caller's (``vppservice.cloud_input``).
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np

from vppservice.errors import BadPlyError

__all__ = ["read_ply_points", "write_organised_ply", "write_ply_points"]

_TYPES = {
    "char": "i1", "int8": "i1", "uchar": "u1", "uint8": "u1",
    "short": "i2", "int16": "i2", "ushort": "u2", "uint16": "u2",
    "int": "i4", "int32": "i4", "uint": "u4", "uint32": "u4",
    "float": "f4", "float32": "f4", "double": "f8", "float64": "f8",
}  # fmt: skip
_BYTE_ORDER = {"binary_little_endian": "<", "binary_big_endian": ">", "ascii": "<"}
_MAX_HEADER_BYTES = 64 * 1024


def _header(data: bytes) -> tuple[list[str], int]:
    end = data.find(b"end_header", 0, _MAX_HEADER_BYTES)
    if not data.startswith(b"ply") or end < 0:
        raise BadPlyError("not a PLY file: it must start with 'ply' and have an 'end_header' line")
    newline = data.find(b"\n", end)
    body_start = len(data) if newline < 0 else newline + 1
    try:
        lines = data[:end].decode("ascii").splitlines()
    except UnicodeDecodeError as exc:
        raise BadPlyError("PLY header is not ASCII") from exc
    return [line.strip() for line in lines if line.strip()], body_start


def _elements(lines: list[str]) -> tuple[str, list[tuple[str, int, list[tuple[str, str]]]]]:
    fmt, elements = "", []
    for line in lines[1:]:
        words = line.split()
        if words[0] == "format" and len(words) >= 2:
            fmt = words[1]
        elif words[0] == "element" and len(words) == 3 and words[2].isdigit():
            elements.append((words[1], int(words[2]), []))
        elif words[0] == "property" and elements:
            prop = _property(words, line)
            if any(name == prop[0] for name, _ in elements[-1][2]):
                raise BadPlyError(f"PLY property {prop[0]!r} is declared twice")
            elements[-1][2].append(prop)
        elif words[0] not in ("comment", "obj_info"):
            raise BadPlyError(f"PLY header line {line!r} is not understood")
    if fmt not in _BYTE_ORDER:
        raise BadPlyError(f"PLY format {fmt!r} must be one of {sorted(_BYTE_ORDER)}")
    return fmt, elements


# The dtype recorded for a list property: its size varies per row, so no element holding one can
# be skipped or read as a table; only elements after the vertices may hold one.
_LIST = "list"


def _property(words: list[str], line: str) -> tuple[str, str]:
    """(name, numpy type) of a ``property`` line; list properties get ``_LIST``."""
    if len(words) > 1 and words[1] == "list":
        if len(words) != 5 or words[2] not in _TYPES or words[3] not in _TYPES:
            raise BadPlyError(f"PLY property {line!r}: list counts and items must be scalar types")
        return words[4], _LIST
    if len(words) != 3 or words[1] not in _TYPES:
        raise BadPlyError(
            f"PLY property {line!r}: 'property <type> <name>' with a scalar type of "
            f"{sorted(_TYPES)}"
        )
    return words[2], _TYPES[words[1]]


def _refuse_lists(name: str, props: list[tuple[str, str]]) -> None:
    lists = [p for p, t in props if t == _LIST]
    if lists:
        raise BadPlyError(
            f"PLY element {name!r} has list properties {lists}: only scalar types are read "
            "in and before the vertex element"
        )


def read_ply_points(data: bytes, max_points: int) -> np.ndarray:
    """The vertex positions of a PLY file.

    Args:
        data: the whole file.
        max_points: most vertices accepted (checked on the header, before parsing).

    Returns:
        (N, 3) float32 positions, in the units the file holds; read-only, and for a binary
        little-endian float file a strided view into ``data`` (no copy: the cloud's
        normalisation copies what it keeps, column by column).

    Raises:
        BadPlyError: the file is malformed, truncated, lacks x/y/z, or has too many vertices.
    """
    lines, offset = _header(data)
    fmt, elements = _elements(lines)
    order = _BYTE_ORDER[fmt]
    names = [name for name, _, _ in elements]
    if names.count("vertex") != 1:
        raise BadPlyError("PLY must have exactly one vertex element")
    k = names.index("vertex")
    for name, _, props in elements[: k + 1]:
        _refuse_lists(name, props)
    count = elements[k][1]
    if count > max_points:
        raise BadPlyError(f"PLY has {count} vertices; at most {max_points} are accepted")
    dtypes = [np.dtype([(p, order + t) for p, t in props]) for _, _, props in elements[: k + 1]]
    dtype = dtypes[k]
    if not {"x", "y", "z"} <= set(dtype.names or ()):
        raise BadPlyError("PLY vertex element needs x, y and z properties")
    if fmt == "ascii" and k > 0:
        raise BadPlyError("ascii PLY: the vertex element must come first")
    sizes = [n * d.itemsize for (_, n, _), d in zip(elements, dtypes, strict=False)]
    if fmt != "ascii":
        _check_body_size(len(data) - offset, sum(sizes), elements[k + 1 :], order)
    body = memoryview(data)[offset + sum(sizes[:k]) :]  # a view: a frame's body is ~95 MB
    xyz = _xyz_view(body, fmt, dtype, count)
    if xyz is not None:
        return xyz if xyz.dtype == np.float32 else xyz.astype(np.float32)
    table = _vertex_table(body, fmt, dtype, count, more_elements=k + 1 < len(elements))
    points = np.stack([table["x"], table["y"], table["z"]], axis=1)
    return points.astype(np.float32, copy=False)  # a float32 file: no second copy


def _xyz_view(body: memoryview, fmt: str, dtype: np.dtype, count: int) -> np.ndarray | None:
    """The (N, 3) positions as a view of the binary body when x, y, z are three consecutive
    values of one type (every scanner's layout), else None.

    The view replaces a copy of the body, three strided field copies and their stack (a full
    2448 x 2048 frame: 216 ms before, bench/service_bench.py).
    """
    if fmt == "ascii":
        return None
    fields = dtype.fields or {}
    (tx, ox), (ty, oy), (tz, oz) = (fields[n][:2] for n in ("x", "y", "z"))
    if not (tx == ty == tz and oy == ox + tx.itemsize and oz == oy + tx.itemsize):
        return None
    xyz = np.dtype({"names": ["xyz"], "formats": [(tx, 3)], "offsets": [ox],
                    "itemsize": dtype.itemsize})  # fmt: skip
    return np.frombuffer(body, dtype=xyz, count=count)["xyz"]


def _check_body_size(
    body: int, through_vertices: int, after: list[tuple[str, int, list[tuple[str, str]]]],
    order: str,
) -> None:
    """Refuse a binary body that is not what the header declares.

    Fixed-size elements give an exact size; an element after the vertices with a list property
    (faces) varies per row, so there only a lower bound (no list items) is known.
    """
    need, exact = through_vertices, True
    for _, n, props in after:
        if any(t == _LIST for _, t in props):
            exact = False
            continue  # its rows' sizes are not known before parsing them
        need += n * np.dtype([(p, order + t) for p, t in props]).itemsize
    if (exact and body != need) or (not exact and body < need):
        raise BadPlyError(
            f"PLY body holds {body} bytes; its header's elements need "
            f"{'' if exact else 'at least '}{need}"
        )


def _vertex_table(
    body: memoryview, fmt: str, dtype: np.dtype, count: int, more_elements: bool
) -> Mapping[str, np.ndarray]:
    names = dtype.names or ()
    if fmt == "ascii":
        rows = bytes(body).decode("ascii", errors="replace").split("\n")
        if not more_elements and any(r.strip() for r in rows[count:]):
            raise BadPlyError(f"ascii PLY: more than the {count} vertex rows its header declares")
        rows = rows[:count]
        try:
            values = np.array([[float(v) for v in r.split()] for r in rows], dtype=np.float64)
            values = values.reshape(len(rows), len(names))
        except ValueError as exc:
            raise BadPlyError(
                f"ascii PLY: expected {count} numeric rows of {len(names)} values ({exc})"
            ) from exc
        if len(values) != count:
            raise BadPlyError(f"ascii PLY: expected {count} vertex rows, found {len(values)}")
        return {n: values[:, k] for k, n in enumerate(names)}
    return np.frombuffer(body, dtype=dtype, count=count)


def write_ply_points(points: np.ndarray) -> bytes:
    """A binary little-endian PLY of float32 vertices.

    Args:
        points: (N, 3) positions.

    Returns:
        The file's bytes.
    """
    pts = np.ascontiguousarray(np.asarray(points, dtype="<f4").reshape(-1, 3))
    header = (
        "ply\nformat binary_little_endian 1.0\ncomment written by vppservice\n"
        f"element vertex {len(pts)}\nproperty float x\nproperty float y\nproperty float z\n"
        "end_header\n"
    )
    return header.encode("ascii") + pts.tobytes()


# --- the organised layout of a scanner's export (Zivid's ordered PLY) ----------------------------


def write_organised_ply(
    xyz: np.ndarray,
    rgb: np.ndarray | None = None,
    snr: np.ndarray | None = None,
    faces: np.ndarray | None = None,
) -> bytes:
    """A binary PLY in a scanner's organised layout: one vertex per pixel, row by row.

    The layout of Zivid's ordered PLY export: ``float x y z`` (NaN where the pixel has no depth,
    in the SDK's millimetres), ``uchar red green blue``, ``float snr``, then optionally a
    ``face`` element of triangles between neighbouring pixels (``list uchar int``).

    Args:
        xyz: (H, W, 3) positions, NaN for missing pixels.
        rgb: (H, W, 3) uint8 colours; None: grey.
        snr: (H, W) signal-to-noise ratios; None: zeros.
        faces: (F, 3) vertex indices of triangles; None: no face element.

    Returns:
        The file's bytes.
    """
    rows, cols = xyz.shape[:2]
    n = rows * cols
    table = np.empty(n, dtype=[("x", "<f4"), ("y", "<f4"), ("z", "<f4"), ("red", "u1"),
                               ("green", "u1"), ("blue", "u1"), ("snr", "<f4")])  # fmt: skip
    flat = np.asarray(xyz, dtype="<f4").reshape(n, 3)
    table["x"], table["y"], table["z"] = flat[:, 0], flat[:, 1], flat[:, 2]
    colours = np.full((n, 3), 128, np.uint8) if rgb is None else np.asarray(rgb).reshape(n, 3)
    table["red"], table["green"], table["blue"] = colours.T
    table["snr"] = 0.0 if snr is None else np.asarray(snr).reshape(n)
    header = [
        "ply", "format binary_little_endian 1.0",
        f"comment organised {cols} x {rows} (ordered layout: vertex = row * {cols} + column)",
        f"element vertex {n}",
        *(f"property float {p}" for p in "xyz"),
        *(f"property uchar {p}" for p in ("red", "green", "blue")),
        "property float snr",
    ]  # fmt: skip
    body = table.tobytes()
    if faces is not None:
        tri = np.empty(len(faces), dtype=[("n", "u1"), ("v", "<i4", (3,))])
        tri["n"], tri["v"] = 3, faces
        header += [f"element face {len(faces)}", "property list uchar int vertex_indices"]
        body += tri.tobytes()
    return ("\n".join([*header, "end_header"]) + "\n").encode("ascii") + body
