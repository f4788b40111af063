"""Inspection sessions: the service keeps a part's cumulative cloud, the controller sends scans.

``POST /sessions`` starts one part; each ``POST /sessions/{id}/scans`` carries only the newest
scan (the camera frame at the joints it was taken from is the natural one; empty before the
first scan) with the joints and the table angle, adds it to the session's running voxel grid and
answers the next view (``NextViewResponse`` and the session's counts); ``GET`` returns the state
and history, ``DELETE`` ends it. A scan whose decision is refused (409, 422) is not added, so the
controller may send it again. The store is ``settings.session_store`` (``vppservice.sessions``).

A scan is admitted, parsed off the event loop, counted in the metrics and logged as one JSON line
exactly as ``POST /next-view`` is (``routes.next_view.admitted_body``, ``parse_station``,
``record_decision``); every error is an ``ErrorResponse`` with the request id.

A scan sent with an ``Idempotency-Key`` header is added once: the session keeps the key, a
fingerprint of the request and the answer with the scan, in the same save (``Session.remember``,
``SessionStore.apply``), and the same key again is answered from there (``Idempotent-Replayed:
true``) without a decision; the key with another request is a 422. The client sends a fresh key
per scan, so it may retry a scan whose answer it lost (a killed worker or replica, a timeout).
"""

from __future__ import annotations

import hashlib
import re
import sys
import threading
import time

from fastapi import APIRouter, Query, Request, Response
from fastapi.exceptions import RequestValidationError
from pydantic import ValidationError
from starlette.concurrency import run_in_threadpool

from agents.planning import Decision, PolicyMismatchError, UnknownPolicyError
from vppservice.condition_schemas import ConditionOut
from vppservice.routes.next_view import (
    ERROR_RESPONSES,
    OPENAPI_BODY,
    ReceivedBody,
    admitted_body,
    decision_fields,
    estimate_fields,
    normalise,
    parse_station,
    record_decision,
    ur_joints,
)
from vppservice.runtime import Runtime
from vppservice.schemas import (
    CloudOut,
    ErrorResponse,
    ScanRecordOut,
    ScanRequest,
    ScanResponse,
    SessionCreate,
    SessionOut,
)
from vppservice.sessions import (
    Session,
    SessionNotFoundError,
    SessionStore,
    new_session,
    open_store,
)

__all__ = ["router"]

router = APIRouter(tags=["sessions"])
_STORE_GUARD = threading.Lock()
_IDEMPOTENCY_KEY = re.compile(r"[A-Za-z0-9._:-]{1,128}")  # a UUID, or the client's own label

_SESSION_ERRORS = {
    404: {"model": ErrorResponse, "description": "no such session (or it expired)"},
    409: {"model": ErrorResponse, "description": "no reachable view, or a concurrent scan"},
    503: {
        **ERROR_RESPONSES[503],
        "description": "overloaded, not ready, or the session store is down; retry after "
        "Retry-After seconds",
    },
}


# /next-view's body and query parameters, less the fields a session keeps itself.
_SCAN_OPENAPI = {
    "requestBody": {**OPENAPI_BODY["requestBody"], "content": {
        **OPENAPI_BODY["requestBody"]["content"],
        "application/json": {"schema": ScanRequest.model_json_schema()}}},
    "parameters": [p for p in OPENAPI_BODY["parameters"] if p["name"] in ScanRequest.model_fields]
    + [{"name": "Idempotency-Key", "in": "header", "required": False,
        "schema": {"type": "string", "pattern": f"^{_IDEMPOTENCY_KEY.pattern}$"},
        "description": "a fresh key per scan: the same key again gets the stored answer, and "
                       "the scan is never added twice"}],
}  # fmt: skip


class _Replayed(Exception):  # noqa: N818 (not an error: the stored answer of a retried scan)
    """Leaves ``SessionStore.apply`` without saving: the scan's answer is stored already."""

    def __init__(self, response: ScanResponse) -> None:
        super().__init__()
        self.response = response


def _store(request: Request) -> SessionStore:
    """The app's session store, opened on first use from the settings."""
    state = request.app.state
    with _STORE_GUARD:
        if getattr(state, "session_store", None) is None:
            settings = state.loader.settings
            password = settings.session_store_password
            state.session_store = open_store(
                settings.session_store, settings.session_ttl_s,
                password.get_secret_value() if password is not None else None,
            )  # fmt: skip
    return state.session_store


def _out(session: Session, store: SessionStore, with_points: bool) -> SessionOut:
    now = time.time()
    return SessionOut(
        session_id=session.session_id,
        part_id=session.part_id,
        policy=session.policy,
        action_type=session.action_type,
        scans_done=session.scans_done,
        voxels=len(session.voxels),
        voxel_m=session.voxels.voxel_m,
        idle_s=max(0.0, now - session.updated_s),
        expires_in_s=store.expires_in_s(session, now),
        history=[ScanRecordOut(**h) for h in session.history],
        points=session.voxels.centroids().round(6).tolist() if with_points else None,
    )


async def _create_body(request: Request) -> SessionCreate:
    body = await request.body()
    try:
        return SessionCreate.model_validate_json(body or b"{}")
    except ValidationError as exc:
        errors = [{"loc": ("body", *e["loc"]), "msg": e["msg"], "type": e["type"]}
                  for e in exc.errors(include_url=False)]  # fmt: skip
        raise RequestValidationError(errors) from None


@router.post(
    "/sessions",
    status_code=201,
    response_model=SessionOut,
    responses={422: ERROR_RESPONSES[422], 503: _SESSION_ERRORS[503]},
    openapi_extra={"requestBody": {"required": False, "content": {"application/json": {
        "schema": SessionCreate.model_json_schema()}}}},
    summary="Start the inspection of one part",
)  # fmt: skip
async def create_session(request: Request) -> SessionOut:
    """A new session with an empty cloud; its scans go to ``/sessions/{id}/scans``."""
    runtime: Runtime = request.app.state.loader.get()
    body = await _create_body(request)
    try:
        policy = runtime.policy(body.policy)
    except UnknownPolicyError as exc:
        raise RequestValidationError(
            [{"loc": ("body", "policy"), "msg": str(exc), "type": "value_error"}]
        ) from None
    if body.action_type is not None and body.action_type not in policy.action_types:
        message = f"policy {policy.name!r} outputs {list(policy.action_types)} actions"
        raise RequestValidationError(
            [{"loc": ("body", "action_type"), "msg": message, "type": "value_error"}]
        )
    store = _store(request)
    session = new_session(body.policy, body.action_type, body.part_id)
    await run_in_threadpool(store.create, session)
    return _out(session, store, with_points=False)


def _idempotency_key(request: Request) -> str | None:
    key = request.headers.get("idempotency-key")
    if key is not None and not _IDEMPOTENCY_KEY.fullmatch(key):
        message = "must be 1-128 characters of [A-Za-z0-9._:-]"
        raise RequestValidationError(
            [{"loc": ("header", "Idempotency-Key"), "msg": message, "type": "value_error"}]
        )
    return key


def _fingerprint(request: Request, received: ReceivedBody) -> str:
    """What makes a retried scan the same request: its query, media type and body."""
    digest = hashlib.sha256(request.url.query.encode())
    digest.update(b"\0" + request.headers.get("content-type", "").encode("latin-1") + b"\0")
    digest.update(received.body)
    return digest.hexdigest()


def _scan(
    request: Request, runtime: Runtime, store: SessionStore, session_id: str,
    received: ReceivedBody, key: str | None,
) -> tuple[Decision | None, ScanResponse]:  # fmt: skip
    """The decision and the answer; no decision when the answer is a stored one (``key``)."""
    parsed = parse_station(request, received, runtime, ScanRequest)
    q = ur_joints(parsed, runtime)
    t0 = time.perf_counter()
    # No downsampling here: the session's voxel grid is the downsampling.
    cloud = normalise(parsed, q, runtime, max_points=sys.maxsize)
    cloud_ms = 1e3 * (time.perf_counter() - t0)
    fields: ScanRequest = parsed.fields  # type: ignore[assignment]
    fingerprint = _fingerprint(request, received) if key is not None else ""

    def add(session: Session) -> tuple[Decision, ScanResponse]:
        # Checked on the copy being updated, under the session's lock: a retry that raced its
        # first try either finds its answer here or its save fails (SessionStore.apply).
        stored = session.replay(key, fingerprint) if key is not None else None
        if stored is not None:
            raise _Replayed(ScanResponse.model_validate(stored))
        if len(cloud.points_object):
            session.voxels.add(cloud.points_object)
            session.scans_done += 1
        poses = session.scan_poses()
        if len(cloud.points_object):
            poses.append((q, fields.turntable_deg))
        points = session.voxels.centroids()
        decision = runtime.decide(
            points, "object", q, fields.turntable_deg, session.scans_done,
            session.policy, session.action_type, poses,
        )  # fmt: skip
        t0 = time.perf_counter()
        estimated = runtime.estimate(points, session.scans_done, poses)
        estimate_ms = 1e3 * (time.perf_counter() - t0)
        status = estimate_fields(estimated)
        record = ScanRecordOut(
            scan=len(session.history),
            cloud=CloudOut(**cloud.report._asdict()),
            joints=q.tolist(),
            turntable_deg=fields.turntable_deg,
            next_joint_target=decision.q_target.tolist(),
            next_turntable_deg=decision.turntable_deg,
            fallback_used=decision.fallback_used,
            coverage_estimate=status["coverage_estimate"],
            done=status["done"],
        )
        session.history.append(record.model_dump())
        extra = {"receive": parsed.receive_ms, "parse": parsed.parse_ms, "cloud": cloud_ms,
                 "estimate": estimate_ms}  # fmt: skip
        answer = decision_fields(decision, cloud.report, fields.joint_names, extra, estimated)
        response = ScanResponse.model_validate(
            answer | {"session_id": session.session_id, "scans_done": session.scans_done,
                      "voxels": len(session.voxels)}
        )  # fmt: skip
        if key is not None:
            session.remember(key, fingerprint, response.model_dump(mode="json"))
        return decision, response

    try:
        return store.apply(session_id, add)
    except _Replayed as replayed:
        return None, replayed.response


@router.post(
    "/sessions/{session_id}/scans",
    response_model=ScanResponse,
    responses={**ERROR_RESPONSES, **_SESSION_ERRORS},
    openapi_extra=_SCAN_OPENAPI,
    summary="Add the newest scan to the session's cloud and get the next view",
)  # fmt: skip
async def add_scan(session_id: str, request: Request, response: Response) -> ScanResponse:
    """The session's next view after this scan (JSON or PLY body, as for ``/next-view``)."""
    runtime: Runtime = request.app.state.loader.get()
    store = _store(request)
    key = _idempotency_key(request)
    async with admitted_body(request, runtime) as received:
        try:
            answer = await run_in_threadpool(_scan, request, runtime, store, session_id,
                                             received, key)  # fmt: skip
        except (UnknownPolicyError, PolicyMismatchError) as exc:
            # The session's policy went away (another policy folder): the session cannot go on.
            raise RequestValidationError(
                [{"loc": ("path", "session_id"), "msg": str(exc), "type": "value_error"}]
            ) from None
    decision, scan_response = answer
    if decision is None:
        response.headers["Idempotent-Replayed"] = "true"
        request.state.decision["replayed"] = True
    else:
        record_decision(request, decision, scan_response.timings_ms)
    request.state.decision["session_id"] = session_id
    return scan_response


@router.get(
    "/sessions/{session_id}",
    response_model=SessionOut,
    responses={404: _SESSION_ERRORS[404], 503: _SESSION_ERRORS[503]},
    summary="A session's state and history",
)
async def get_session(
    session_id: str,
    request: Request,
    points: bool = Query(False, description="include the cumulative cloud's voxel centroids"),
) -> SessionOut:
    """The session (reading it does not count as activity for the idle expiry)."""
    store = _store(request)
    session = await run_in_threadpool(store.get, session_id)
    return _out(session, store, with_points=points)


def _condition(runtime: Runtime, store: SessionStore, session_id: str) -> ConditionOut:
    session = store.get(session_id)
    if session.scans_done < 1:
        raise RequestValidationError([{"loc": ("path", "session_id"), "type": "value_error",
                                       "msg": f"session {session_id!r} has no scan yet: a "
                                              "condition report needs at least one"}])  # fmt: skip
    t0 = time.perf_counter()
    try:
        report = runtime.condition(session.voxels.centroids(), session.scan_poses())
    except ValueError as exc:
        raise RequestValidationError(
            [{"loc": ("path", "session_id"), "msg": str(exc), "type": "value_error"}]
        ) from None
    return ConditionOut.model_validate(
        report.as_dict() | {"session_id": session_id, "part_id": session.part_id,
                            "scans_done": session.scans_done,
                            "report_ms": round(1e3 * (time.perf_counter() - t0), 1)}
    )  # fmt: skip


@router.get(
    "/sessions/{session_id}/condition",
    response_model=ConditionOut,
    responses={404: _SESSION_ERRORS[404], 422: ERROR_RESPONSES[422], 503: _SESSION_ERRORS[503]},
    summary="The condition report of the session's part, from its scans so far",
)
async def get_condition(session_id: str, request: Request) -> ConditionOut:
    """What the scans say of the part: per component present, missing, damaged or unseen, the
    condition tags in the generator's vocabulary, and where the part differs (object frame).
    The first report of a worker builds its intact references (seconds; cached after)."""
    runtime: Runtime = request.app.state.loader.get()
    store = _store(request)
    return await run_in_threadpool(_condition, runtime, store, session_id)


@router.delete(
    "/sessions/{session_id}",
    status_code=204,
    responses={404: _SESSION_ERRORS[404], 503: _SESSION_ERRORS[503]},
    summary="End a session",
)
async def delete_session(session_id: str, request: Request) -> Response:
    """Forget the session and its cloud."""
    store = _store(request)
    if not await run_in_threadpool(store.delete, session_id):
        raise SessionNotFoundError(f"session {session_id!r} does not exist (or expired)")
    return Response(status_code=204)
