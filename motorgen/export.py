"""Encoding motors as files (binary STL, label arrays, point clouds) and writing files atomically.

Layout of an output folder::

    out/motor_0000.stl            binary STL of the motor [mm], object frame
    out/motor_0000.labels.npy     uint8 component index per STL facet (spec.COMPONENTS order)
    out/motor_0000.cloud.npz      (with --clouds) labelled surface points with normals
    out/parts/motor_0000/<part>.stl   (with --parts) each component alone, same frame
    out/manifest.jsonl            one JSON object per motor, sorted by id

Every file is written to a temporary name in the same folder, flushed to disk and moved into
place with ``os.replace``, then the folder is flushed too, so neither a killed run nor a power cut
leaves a half-written file under a final name.
"""

from __future__ import annotations

import csv
import io
import json
import os
import tempfile
import zipfile
from collections.abc import Iterable, Mapping
from pathlib import Path
from typing import Any

import numpy as np
import trimesh

from motorgen.params import MotorParams
from motorgen.variant import Variant

MANIFEST = "manifest.jsonl"
# motorgen's own temporaries end in this, so its clean-up of a killed run can never match a file
# that another program (or atomic_write's other callers) left in the same folder.
DATASET_TMP_SUFFIX = ".motorgen.tmp"
_STL_HEADER = b"motorgen binary STL, millimetres, object frame".ljust(80, b" ")
_STL_DTYPE = np.dtype([("normal", "<f4", 3), ("vertices", "<f4", (3, 3)), ("attr", "<u2")])
_ZIP_EPOCH = (1980, 1, 1, 0, 0, 0)  # fixed member time: equal arrays give equal .npz bytes


def motor_id(index: int) -> str:
    """Identifier of motor ``index``: ``motor_0007``."""
    return f"motor_{index:04d}"


def _read_umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


# mkstemp creates its file 0600, which os.replace would carry to the final name: a dataset or a
# policy then reads as unreadable to a teammate or to a container's non-root user. Read once, at
# import: os.umask can only be read by setting it, which is not safe while other threads write.
_UMASK = _read_umask()


def _fsync_dir(folder: Path) -> None:
    fd = os.open(folder, os.O_RDONLY)
    try:
        os.fsync(fd)
    finally:
        os.close(fd)


def _replace_atomically(path: Path, data: bytes, suffix: str) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    mode = path.stat().st_mode & 0o777 if path.exists() else 0o666 & ~_UMASK
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=suffix)
    try:
        os.fchmod(fd, mode)
        with os.fdopen(fd, "wb") as f:
            f.write(data)
            f.flush()
            os.fsync(f.fileno())  # the bytes reach the disk before the name points at them
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
    _fsync_dir(path.parent)  # and the rename itself survives a power cut


def atomic_write(path: Path, data: bytes) -> None:
    """Write bytes to ``path`` through a temporary file, fsync and ``os.replace``.

    The file gets the mode a plain ``open(path, "wb")`` would give it: the mode of the file it
    replaces, or 0666 less the umask for a new one.
    """
    _replace_atomically(path, data, ".tmp")


def atomic_write_csv(path: Path, rows: Iterable[Mapping[str, Any]]) -> None:
    """Rows of dicts as a CSV file (``atomic_write``); the columns are every key, in the order
    first seen, so a row may lack some (an empty cell)."""
    rows = list(rows)
    text = io.StringIO()
    writer = csv.DictWriter(text, fieldnames=list(dict.fromkeys(k for row in rows for k in row)))
    writer.writeheader()
    writer.writerows(rows)
    atomic_write(path, text.getvalue().encode())


def write_dataset_file(path: Path, data: bytes) -> None:
    """:func:`atomic_write` for the files of a motorgen dataset (temporaries named as motorgen's).

    A killed run leaves at most ``.<name>.<random>.motorgen.tmp`` files, which
    :func:`remove_stale_temporaries` removes and nothing else matches.
    """
    _replace_atomically(path, data, DATASET_TMP_SUFFIX)


def probe_writable(folder: Path) -> None:
    """Create and remove a motorgen temporary in ``folder``: fails (OSError) if it is unwritable.

    A permission check (``os.access``) is not enough: root passes it on a read-only mount.
    """
    fd, probe = tempfile.mkstemp(dir=folder, prefix=".probe.", suffix=DATASET_TMP_SUFFIX)
    os.close(fd)
    os.unlink(probe)


def figure_png(fig: Any) -> bytes:
    """A matplotlib figure as PNG bytes (to write with ``atomic_write``)."""
    buffer = io.BytesIO()
    fig.savefig(buffer, format="png")
    return buffer.getvalue()


def remove_stale_temporaries(folders: Iterable[Path]) -> int:
    """Delete motorgen's own temporaries a killed run left directly in ``folders``; return how many.

    Only files named by :func:`write_dataset_file` are matched, and only directly inside the
    given folders (never below them): a dataset folder may hold other programs' files.
    """
    stale = [
        p
        for folder in folders
        if folder.is_dir()
        for p in folder.glob(f".*{DATASET_TMP_SUFFIX}")
        if p.is_file() and not p.is_symlink()
    ]
    for path in stale:
        path.unlink(missing_ok=True)
    return len(stale)


def stl_bytes(mesh: trimesh.Trimesh) -> bytes:
    """Binary STL of a mesh with a fixed header, so equal meshes give equal bytes."""
    triangles = np.asarray(mesh.vertices, dtype=np.float32)[mesh.faces]
    normals = np.cross(triangles[:, 1] - triangles[:, 0], triangles[:, 2] - triangles[:, 0])
    lengths = np.linalg.norm(normals, axis=1, keepdims=True)
    normals = np.divide(normals, lengths, out=np.zeros_like(normals), where=lengths > 0)
    records = np.zeros(len(triangles), dtype=_STL_DTYPE)
    records["normal"] = normals
    records["vertices"] = triangles
    return _STL_HEADER + np.uint32(len(triangles)).tobytes() + records.tobytes()


def npy_bytes(array: np.ndarray) -> bytes:
    """An array as ``.npy`` bytes (no pickles)."""
    buffer = io.BytesIO()
    np.save(buffer, array, allow_pickle=False)
    return buffer.getvalue()


def npz_bytes(arrays: Mapping[str, np.ndarray]) -> bytes:
    """Arrays as a compressed ``.npz`` whose bytes depend on the arrays only.

    ``np.savez_compressed`` stamps every member with the current time; this writes the same
    format (``np.load`` reads it) with a fixed time, so two runs give byte-identical files.
    """
    buffer = io.BytesIO()
    with zipfile.ZipFile(buffer, "w") as archive:
        for name, array in arrays.items():
            info = zipfile.ZipInfo(f"{name}.npy", date_time=_ZIP_EPOCH)
            info.compress_type = zipfile.ZIP_DEFLATED
            archive.writestr(info, npy_bytes(array))
    return buffer.getvalue()


def variant_fields(variant: Variant | None) -> dict[str, Any]:
    """The manifest's ``family``, ``scale`` and ``condition`` of a variant.

    ``None`` (a run with the default variant options) gives no fields, so a default manifest
    stays byte-identical to the one before variants existed; a reader takes absent fields as
    ``classic``, ``1.0`` and ``[]``.
    """
    if variant is None:
        return {}
    return {"family": variant.family, "scale": variant.scale, "condition": variant.condition}


def manifest_record(
    name: str,
    seed: int,
    params: MotorParams,
    mesh: trimesh.Trimesh,
    variant: Variant | None = None,
) -> dict[str, Any]:
    """One manifest line as a dict, keys in a fixed order (see :func:`variant_fields`)."""
    return {
        "id": name,
        "seed": seed,
        **variant_fields(variant),
        **params.to_dict(),
        "triangles": len(mesh.faces),
        "volume_mm3": round(float(mesh.volume), 3),
        "area_mm2": round(float(mesh.area), 3),
    }


def read_manifest(out: Path) -> dict[str, dict[str, Any]]:
    """Records of an output folder by id; unreadable lines are ignored (they get rebuilt)."""
    path = out / MANIFEST
    records: dict[str, dict[str, Any]] = {}
    if not path.exists():
        return records
    for line in path.read_text().splitlines():
        try:
            record = json.loads(line)
        except json.JSONDecodeError:
            continue
        if isinstance(record, dict) and "id" in record:
            records[record["id"]] = record
    return records


def manifest_bytes(records: Iterable[dict[str, Any]]) -> bytes:
    """The manifest: one compact JSON line per record, sorted by id."""
    lines = [json.dumps(r, separators=(",", ":")) for r in sorted(records, key=lambda r: r["id"])]
    return ("\n".join(lines) + "\n").encode() if lines else b""


def write_manifest(out: Path, records: Iterable[dict[str, Any]]) -> None:
    """Write the manifest atomically, one line per record, sorted by id."""
    write_dataset_file(out / MANIFEST, manifest_bytes(records))
