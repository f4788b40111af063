"""One inspection session's state, and its bytes for a shared store.

A scan may come with an ``Idempotency-Key``: the session then keeps, with the scan it recorded,
the key, a fingerprint of the request and the answer, so a retried scan (the client lost the
answer: a worker or replica killed, a timeout) is answered from the session instead of being
added twice. They are saved in the same value as the scan, so the two cannot disagree.
"""

from __future__ import annotations

import dataclasses
import io
import json
import time
import uuid
from typing import Any

import numpy as np

from agents.scanner import DEFAULT_VOXEL_M, VoxelGrid
from vppservice.errors import ServiceError

__all__ = [
    "KEPT_ANSWERS",
    "AnswerNotKeptError",
    "IdempotencyKeyReusedError",
    "Session",
    "new_session",
]

# Answers kept per session for retried scans (``Session.remember``).
KEPT_ANSWERS = 8

_META = ("session_id", "part_id", "policy", "action_type", "created_s", "updated_s",
         "scans_done", "history", "idempotency")  # fmt: skip


class IdempotencyKeyReusedError(ServiceError):
    """An ``Idempotency-Key`` sent again with another request (another scan, other joints)."""

    status_code = 422


class AnswerNotKeptError(ServiceError):
    """A retried scan that was added, but so long ago that its answer is no longer kept."""

    status_code = 409


@dataclasses.dataclass
class Session:
    """The running state of one part's inspection (mutable: each scan updates it).

    Attributes:
        session_id: the store's key.
        part_id: the controller's own label, if it gave one.
        policy: the decision policy's name (None: the service's default).
        action_type: the action variant (None: the policy's own).
        created_s: creation time [s since the epoch].
        updated_s: last request's time [s since the epoch]; idle expiry counts from it.
        scans_done: scans added to the cloud.
        voxels: the cumulative cloud as running voxel centroids (object frame), the same
            ``VoxelGrid`` at the same edge as the environment's.
        history: one JSON record per answered scan (``schemas.ScanRecordOut``).
        idempotency: the ``Idempotency-Key`` of each scan that came with one -> its request's
            ``fingerprint``, its ``scan`` number and (for the newest ``KEPT_ANSWERS``) its
            ``answer``: saved with the scan it records, so a retried scan is never added twice.
    """

    session_id: str
    part_id: str | None
    policy: str | None
    action_type: str | None
    created_s: float
    updated_s: float
    scans_done: int
    voxels: VoxelGrid
    history: list[dict[str, Any]]
    # A default: sessions saved before idempotency keys existed load without one.
    idempotency: dict[str, dict[str, Any]] = dataclasses.field(default_factory=dict)

    def scan_poses(self) -> list[tuple[np.ndarray, float]]:
        """(joints [rad], table angle [deg]) of every scan the cloud holds (the history's
        records whose cloud added points): the views taken, for the coverage estimate and the
        condition report."""
        return [(np.asarray(r["joints"]), r["turntable_deg"]) for r in self.history
                if r["cloud"]["used"]]  # fmt: skip

    def remember(self, key: str, fingerprint: str, answer: dict[str, Any]) -> None:
        """Record the answer of the scan that came with ``key`` (the newest one of the history).

        Older keys keep their fingerprint and scan number but drop their answer: a client
        retries its latest scan, and a session's bytes should not grow by a whole answer (its
        joint path) per scan.
        """
        self.idempotency[key] = {"fingerprint": fingerprint, "scan": len(self.history) - 1,
                                 "answer": answer}  # fmt: skip
        for old in list(self.idempotency)[:-KEPT_ANSWERS]:
            self.idempotency[old].pop("answer", None)

    def replay(self, key: str, fingerprint: str) -> dict[str, Any] | None:
        """The stored answer of the scan that came with ``key``; None if no scan came with it.

        Raises:
            IdempotencyKeyReusedError: the key came with another request.
            AnswerNotKeptError: the scan was added, its answer dropped (``remember``).
        """
        seen = self.idempotency.get(key)
        if seen is None:
            return None
        if seen["fingerprint"] != fingerprint:
            raise IdempotencyKeyReusedError(
                f"Idempotency-Key {key!r} came with another request (scan {seen['scan']} of this "
                "session): use a fresh key for each scan"
            )
        if "answer" not in seen:
            raise AnswerNotKeptError(
                f"the scan of Idempotency-Key {key!r} was added as scan {seen['scan']}; only the "
                f"answers of the newest {KEPT_ANSWERS} are kept (GET the session for its record)"
            )
        return seen["answer"]

    def to_bytes(self) -> bytes:
        """An ``.npz`` of the voxel grid and the JSON metadata (no pickle)."""
        meta = {name: getattr(self, name) for name in _META}
        keys, sums, counts = self.voxels.state()
        buffer = io.BytesIO()
        np.savez(
            buffer,
            meta=np.frombuffer(json.dumps(meta).encode(), dtype=np.uint8),
            voxel_m=np.array(self.voxels.voxel_m),
            keys=keys,
            sums=sums,
            counts=counts,
        )
        return buffer.getvalue()

    @classmethod
    def from_bytes(cls, data: bytes) -> Session:
        """The session ``to_bytes`` wrote."""
        with np.load(io.BytesIO(data), allow_pickle=False) as z:
            meta = json.loads(z["meta"].tobytes().decode())
            voxels = VoxelGrid.from_state(float(z["voxel_m"]), z["keys"], z["sums"], z["counts"])
        return cls(voxels=voxels, **meta)


def new_session(
    policy: str | None, action_type: str | None, part_id: str | None, now_s: float | None = None
) -> Session:
    """A session with an empty cloud and a fresh random id."""
    now_s = time.time() if now_s is None else now_s
    return Session(
        session_id=uuid.uuid4().hex,
        part_id=part_id,
        policy=policy,
        action_type=action_type,
        created_s=now_s,
        updated_s=now_s,
        scans_done=0,
        voxels=VoxelGrid(DEFAULT_VOXEL_M),
        history=[],
    )
