"""A typed Python client of the next-view service, synchronous (``VppClient``) and asynchronous
(``AsyncVppClient``), with the same methods.

Clouds travel as binary PLY (float32, the scanner's own values; no JSON encoding of thousands of
floats), the other fields as query parameters; answers come back as the service's own pydantic
records (``vppservice.schemas``). Retries, with exponential back-off, only where they are safe:

- idempotent calls (``health``, ``policies``, ``next_view``: a pure function of its request,
  ``session``, ``end_session``, and ``add_scan``: each scan carries an ``Idempotency-Key``, fresh
  per call and the same on each of its tries, so the service adds it once and answers a retry
  with the stored answer) are retried on transport errors (a worker or a replica killed
  mid-request, a timeout), on 503 (loading, every cell busy, store unreachable) and on a load
  balancer's 502 and 504 (its upstream died or stalled);
- ``start_session`` is retried only when it surely had no effect: the connection was never made,
  or the service answered 503.

A 503's ``Retry-After`` is honoured (the wait is at least what the service asked for). Every try of
one call carries the same ``X-Request-ID``, so the service's log lines of a retried call share it.
Any other refusal raises ``ServiceCallError`` with the status code, the service's ``detail`` and
the request id (``ErrorResponse``). With an API token (the ``token`` argument, else the
``VPP_API_TOKEN`` environment variable) every call sends ``Authorization: Bearer <token>``.
"""

from __future__ import annotations

import asyncio
import os
import time
import uuid
from collections.abc import Sequence
from types import TracebackType
from typing import Any, NamedTuple, TypeVar

import httpx
import numpy as np
from pydantic import BaseModel, TypeAdapter

from vppservice.condition_schemas import ConditionOut
from vppservice.ply import write_ply_points
from vppservice.schemas import (
    HealthResponse,
    NextViewResponse,
    PolicyInfo,
    ScanResponse,
    SessionOut,
)

__all__ = ["DEFAULT_RETRY", "AsyncVppClient", "RetryPolicy", "ServiceCallError", "VppClient"]

Out = TypeVar("Out")
_PLY = {"Content-Type": "application/octet-stream"}
# What a load balancer answers when its upstream died (502) or did not answer in time (504).
_GATEWAY_STATUSES = (502, 504)


class ServiceCallError(Exception):
    """The service refused a call (or stayed unavailable through the retries).

    Attributes:
        status_code: the HTTP status (0: no answer at all).
        detail: the answer's ``detail`` (a message, or the list of field errors).
        request_id: the call's ``X-Request-ID`` (finds the service's log lines of it).
    """

    def __init__(
        self, status_code: int, detail: Any, method: str, path: str, request_id: str = ""
    ) -> None:
        super().__init__(f"{method} {path}: {status_code} {detail} (request id {request_id})")
        self.status_code = status_code
        self.detail = detail
        self.request_id = request_id


class RetryPolicy(NamedTuple):
    """How often and how patiently calls are retried.

    Attributes:
        attempts: tries per call, the first included.
        backoff_s: wait before the first retry [s], doubled after each.
    """

    attempts: int = 4
    backoff_s: float = 0.25


DEFAULT_RETRY = RetryPolicy()


class _Call(NamedTuple):
    """One HTTP call, built once and sent by either client."""

    method: str
    path: str
    params: dict[str, str] | None
    content: bytes | None
    json: dict[str, Any] | None
    headers: dict[str, str] | None
    idempotent: bool
    out: Any  # pydantic model class or TypeAdapter; None for no body


def _csv(values: Sequence[Any]) -> str:
    return ",".join(repr(float(v)) if not isinstance(v, str) else v for v in values)


def _station_params(
    joints: Sequence[float],
    turntable_deg: float,
    frame: str,
    units: str,
    joint_names: Sequence[str] | None,
) -> dict[str, str]:
    params = {"joints": _csv(joints), "turntable_deg": repr(float(turntable_deg)),
              "frame": frame, "units": units}  # fmt: skip
    if joint_names is not None:
        params["joint_names"] = ",".join(joint_names)
    return params


def _ply(points: np.ndarray | None) -> bytes:
    return write_ply_points(np.zeros((0, 3)) if points is None else np.asarray(points))


class _Calls:
    """The service's calls as ``_Call`` records: shared by the two clients."""

    @staticmethod
    def health() -> _Call:
        return _Call("GET", "/health", None, None, None, None, True, HealthResponse)

    @staticmethod
    def policies() -> _Call:
        adapter = TypeAdapter(list[PolicyInfo])
        return _Call("GET", "/policies", None, None, None, None, True, adapter)

    @staticmethod
    def next_view(
        points: np.ndarray | None,
        joints: Sequence[float],
        turntable_deg: float,
        frame: str = "object",
        units: str = "m",
        joint_names: Sequence[str] | None = None,
        scans_done: int = 0,
        policy: str | None = None,
        action_type: str | None = None,
    ) -> _Call:
        params = _station_params(joints, turntable_deg, frame, units, joint_names)
        params["scans_done"] = str(int(scans_done))
        params.update({k: v for k, v in (("policy", policy), ("action_type", action_type)) if v})
        return _Call("POST", "/next-view", params, _ply(points), None, _PLY, True,
                     NextViewResponse)  # fmt: skip

    @staticmethod
    def start_session(
        policy: str | None = None, action_type: str | None = None, part_id: str | None = None
    ) -> _Call:
        body = {"policy": policy, "action_type": action_type, "part_id": part_id}
        return _Call("POST", "/sessions", None, None, body, None, False, SessionOut)

    @staticmethod
    def add_scan(
        session_id: str,
        points: np.ndarray | None,
        joints: Sequence[float],
        turntable_deg: float,
        frame: str = "camera",
        units: str = "m",
        joint_names: Sequence[str] | None = None,
        idempotency_key: str | None = None,
    ) -> _Call:
        params = _station_params(joints, turntable_deg, frame, units, joint_names)
        # Made once per call, so that all of its tries carry the same key.
        headers = {**_PLY, "Idempotency-Key": idempotency_key or uuid.uuid4().hex}
        return _Call("POST", f"/sessions/{session_id}/scans", params, _ply(points), None, headers,
                     True, ScanResponse)  # fmt: skip

    @staticmethod
    def session(session_id: str, points: bool = False) -> _Call:
        params = {"points": "true"} if points else None
        return _Call("GET", f"/sessions/{session_id}", params, None, None, None, True, SessionOut)

    @staticmethod
    def condition(session_id: str) -> _Call:
        return _Call("GET", f"/sessions/{session_id}/condition", None, None, None, None, True,
                     ConditionOut)  # fmt: skip

    @staticmethod
    def end_session(session_id: str) -> _Call:
        return _Call("DELETE", f"/sessions/{session_id}", None, None, None, None, True, None)


def _retry_on(call: _Call, exc: Exception | None, response: httpx.Response | None) -> bool:
    """Whether this outcome may be retried (see the module docstring)."""
    if response is not None:
        return response.status_code == 503 or (
            call.idempotent and response.status_code in _GATEWAY_STATUSES
        )
    if isinstance(exc, httpx.ConnectError | httpx.ConnectTimeout):
        return True  # nothing reached the service
    return call.idempotent and isinstance(exc, httpx.TransportError)


def _pause_s(wait_s: float, response: httpx.Response | None) -> float:
    """The back-off, or the service's ``Retry-After`` when it asks for longer [s]."""
    asked = response.headers.get("Retry-After", "") if response is not None else ""
    return max(wait_s, float(asked)) if asked.isdigit() else wait_s


def _decode(call: _Call, response: httpx.Response, request_id: str) -> Any:
    if call.method == "DELETE" and response.status_code == 404:
        return None  # already gone (e.g. a retried DELETE whose first answer was lost)
    if response.status_code >= 400:
        try:
            detail = response.json().get("detail")
        except (ValueError, AttributeError):
            detail = response.text[:500]
        request_id = response.headers.get("X-Request-ID", request_id)
        raise ServiceCallError(response.status_code, detail, call.method, call.path, request_id)
    if call.out is None:
        return None
    if isinstance(call.out, TypeAdapter):
        return call.out.validate_json(response.content)
    model: type[BaseModel] = call.out
    return model.model_validate_json(response.content)


def _auth_headers(token: str | None) -> dict[str, str]:
    """The ``Authorization`` header of ``token``, else of ``VPP_API_TOKEN`` (none if neither)."""
    token = token or os.environ.get("VPP_API_TOKEN") or None
    return {"Authorization": f"Bearer {token}"} if token else {}


def _request_args(call: _Call, request_id: str) -> dict[str, Any]:
    return {"params": call.params, "content": call.content, "json": call.json,
            "headers": {**(call.headers or {}), "X-Request-ID": request_id}}  # fmt: skip


class VppClient:
    """The synchronous client.

    Args:
        base_url: the service, e.g. ``http://127.0.0.1:8000``.
        timeout_s: per request [s] (a decision with the fallback search takes up to ~1 s).
        retry: the retry policy.
        transport: an httpx transport (tests: ``httpx.ASGITransport`` is for the async client).
        token: the service's API token; None reads ``VPP_API_TOKEN`` (neither: none sent).
    """

    def __init__(
        self,
        base_url: str,
        timeout_s: float = 60.0,
        retry: RetryPolicy = DEFAULT_RETRY,
        transport: httpx.BaseTransport | None = None,
        token: str | None = None,
    ) -> None:
        self.retry = retry
        self._http = httpx.Client(base_url=base_url, timeout=timeout_s, transport=transport,
                                  headers=_auth_headers(token))  # fmt: skip

    def _send(self, call: _Call) -> Any:
        wait, request_id = self.retry.backoff_s, uuid.uuid4().hex
        for attempt in range(1, self.retry.attempts + 1):
            response, error = None, None
            try:
                response = self._http.request(
                    call.method, call.path, **_request_args(call, request_id)
                )
            except httpx.TransportError as exc:
                error = exc
            last = attempt == self.retry.attempts
            if last or not _retry_on(call, error, response):
                break
            time.sleep(_pause_s(wait, response))
            wait *= 2.0
        if response is None:
            raise ServiceCallError(0, str(error), call.method, call.path, request_id) from error
        return _decode(call, response, request_id)

    def health(self) -> HealthResponse:
        """``GET /health`` (ServiceCallError with 503 while loading, after the retries)."""
        return self._send(_Calls.health())

    def policies(self) -> list[PolicyInfo]:
        """``GET /policies``."""
        return self._send(_Calls.policies())

    def next_view(self, points: np.ndarray | None, joints: Sequence[float], turntable_deg: float,
                  **kwargs: Any) -> NextViewResponse:  # fmt: skip
        """Stateless ``POST /next-view``: the whole cloud (see ``_Calls.next_view`` for the
        keyword fields: frame, units, joint_names, scans_done, policy, action_type)."""
        return self._send(_Calls.next_view(points, joints, turntable_deg, **kwargs))

    def start_session(self, policy: str | None = None, action_type: str | None = None,
                      part_id: str | None = None) -> SessionOut:  # fmt: skip
        """``POST /sessions``: a new part."""
        return self._send(_Calls.start_session(policy, action_type, part_id))

    def add_scan(self, session_id: str, points: np.ndarray | None, joints: Sequence[float],
                 turntable_deg: float, **kwargs: Any) -> ScanResponse:  # fmt: skip
        """``POST /sessions/{id}/scans``: the newest scan only (camera frame by default; keyword
        fields frame, units, joint_names, and ``idempotency_key``: a fresh one per call unless
        given, e.g. to resend a scan after the controller restarted); None or empty before the
        first scan."""
        return self._send(_Calls.add_scan(session_id, points, joints, turntable_deg, **kwargs))

    def session(self, session_id: str, points: bool = False) -> SessionOut:
        """``GET /sessions/{id}`` (with the cumulative cloud's centroids if ``points``)."""
        return self._send(_Calls.session(session_id, points))

    def condition(self, session_id: str) -> ConditionOut:
        """``GET /sessions/{id}/condition``: the part's condition report from its scans."""
        return self._send(_Calls.condition(session_id))

    def end_session(self, session_id: str) -> None:
        """``DELETE /sessions/{id}`` (a session already gone is not an error)."""
        self._send(_Calls.end_session(session_id))

    def close(self) -> None:
        self._http.close()

    def __enter__(self) -> VppClient:
        return self

    def __exit__(
        self, exc_type: type[BaseException] | None, exc: BaseException | None,
        tb: TracebackType | None,
    ) -> None:  # fmt: skip
        self.close()


class AsyncVppClient:
    """The asynchronous client: ``VppClient``'s methods as coroutines (same arguments).

    Args:
        base_url: the service.
        timeout_s: per request [s].
        retry: the retry policy.
        transport: an httpx async transport (e.g. ``httpx.ASGITransport(app)`` in tests).
        token: the service's API token; None reads ``VPP_API_TOKEN`` (neither: none sent).
    """

    def __init__(
        self,
        base_url: str,
        timeout_s: float = 60.0,
        retry: RetryPolicy = DEFAULT_RETRY,
        transport: httpx.AsyncBaseTransport | None = None,
        token: str | None = None,
    ) -> None:
        self.retry = retry
        self._http = httpx.AsyncClient(base_url=base_url, timeout=timeout_s, transport=transport,
                                       headers=_auth_headers(token))  # fmt: skip

    async def _send(self, call: _Call) -> Any:
        wait, request_id = self.retry.backoff_s, uuid.uuid4().hex
        for attempt in range(1, self.retry.attempts + 1):
            response, error = None, None
            try:
                response = await self._http.request(
                    call.method, call.path, **_request_args(call, request_id)
                )
            except httpx.TransportError as exc:
                error = exc
            if attempt == self.retry.attempts or not _retry_on(call, error, response):
                break
            await asyncio.sleep(_pause_s(wait, response))
            wait *= 2.0
        if response is None:
            raise ServiceCallError(0, str(error), call.method, call.path, request_id) from error
        return _decode(call, response, request_id)

    async def health(self) -> HealthResponse:
        return await self._send(_Calls.health())

    async def policies(self) -> list[PolicyInfo]:
        return await self._send(_Calls.policies())

    async def next_view(self, points: np.ndarray | None, joints: Sequence[float],
                        turntable_deg: float, **kwargs: Any) -> NextViewResponse:  # fmt: skip
        return await self._send(_Calls.next_view(points, joints, turntable_deg, **kwargs))

    async def start_session(self, policy: str | None = None, action_type: str | None = None,
                            part_id: str | None = None) -> SessionOut:  # fmt: skip
        return await self._send(_Calls.start_session(policy, action_type, part_id))

    async def add_scan(self, session_id: str, points: np.ndarray | None, joints: Sequence[float],
                       turntable_deg: float, **kwargs: Any) -> ScanResponse:  # fmt: skip
        call = _Calls.add_scan(session_id, points, joints, turntable_deg, **kwargs)
        return await self._send(call)

    async def session(self, session_id: str, points: bool = False) -> SessionOut:
        return await self._send(_Calls.session(session_id, points))

    async def condition(self, session_id: str) -> ConditionOut:
        return await self._send(_Calls.condition(session_id))

    async def end_session(self, session_id: str) -> None:
        await self._send(_Calls.end_session(session_id))

    async def aclose(self) -> None:
        await self._http.aclose()

    async def __aenter__(self) -> AsyncVppClient:
        return self

    async def __aexit__(
        self, exc_type: type[BaseException] | None, exc: BaseException | None,
        tb: TracebackType | None,
    ) -> None:  # fmt: skip
        await self.aclose()
