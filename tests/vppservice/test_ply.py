"""PLY reading: binary in both byte orders, ascii, extra properties, and refusals."""

from __future__ import annotations

import numpy as np
import pytest

from vppservice.errors import BadPlyError
from vppservice.ply import read_ply_points, write_ply_points

POINTS = np.random.default_rng(0).normal(size=(50, 3)).astype(np.float32)


def _ply(fmt: str, props: str, body: bytes, count: int = 50, extra: str = "") -> bytes:
    return (
        f"ply\nformat {fmt} 1.0\n{extra}element vertex {count}\n{props}end_header\n"
    ).encode() + body


def test_binary_round_trip_is_exact():
    assert np.array_equal(read_ply_points(write_ply_points(POINTS), 100), POINTS)


def test_big_endian_doubles_with_extra_properties_read_the_same_points():
    table = np.zeros(50, dtype=[("x", ">f8"), ("y", ">f8"), ("z", ">f8"), ("red", "u1")])
    table["x"], table["y"], table["z"] = POINTS.T
    props = "property double x\nproperty double y\nproperty double z\nproperty uchar red\n"
    data = _ply("binary_big_endian", props, table.tobytes())
    assert np.array_equal(read_ply_points(data, 100), POINTS)


def test_an_element_before_the_vertices_is_skipped():
    other = np.arange(4, dtype="<i4").tobytes()
    props = "property float x\nproperty float y\nproperty float z\n"
    header = "element camera 1\nproperty int a\nproperty int b\nproperty int c\nproperty int d\n"
    data = _ply("binary_little_endian", props, other + POINTS.astype("<f4").tobytes(), extra=header)
    assert np.array_equal(read_ply_points(data, 100), POINTS)


def test_ascii_reads_the_same_points():
    rows = "\n".join(" ".join(repr(float(v)) for v in p) for p in POINTS).encode()
    props = "property float x\nproperty float y\nproperty float z\n"
    assert np.array_equal(read_ply_points(_ply("ascii", props, rows), 100), POINTS)


@pytest.mark.parametrize(
    ("data", "message"),
    [
        (b"solid stl", "not a PLY"),
        (write_ply_points(POINTS)[:-1], "need"),
        (_ply("binary_little_endian", "property float x\nproperty float y\n", b""), "x, y and z"),
        (_ply("binary_middle_endian", "property float x\n", b""), "format"),
        (_ply("ascii", "property list uchar int x\n", b""), "scalar"),
        (_ply("ascii", "property float x\nproperty float y\nproperty float z\n", b"1 2\n", 1),
         "numeric rows"),
        (write_ply_points(np.zeros((101, 3))), "at most 100"),
    ],
)  # fmt: skip
def test_malformed_files_are_refused_with_the_reason(data, message):
    with pytest.raises(BadPlyError, match=message):
        read_ply_points(data, 100)
