"""ASGI middleware of the service: request ids, answer counts, the decision log, body limits.

``RequestContext`` is the outermost layer of the application: every answer, an unexpected
failure's 500 included, carries the request's ``X-Request-ID`` (the client's, or one made here),
is counted in the metrics, and a decision's answer (``/next-view``, a session's scan) writes one
JSON log line.
"""

from __future__ import annotations

import json
import logging
import re
import time
import uuid
from typing import Any

from fastapi.responses import JSONResponse
from starlette.datastructures import MutableHeaders
from starlette.types import ASGIApp, Message, Receive, Scope, Send

from vppservice.metrics import ServiceMetrics, route_of

__all__ = ["BodyLimit", "RequestContext", "error_response", "request_id_of"]

log = logging.getLogger("vppservice")
_REQUEST_ID = re.compile(r"[A-Za-z0-9._:-]{1,128}")
_JSON_TYPES = ("application/json",)
# The routes that decide, and the ``event`` of their log line.
_DECISION_EVENTS = {"/next-view": "next_view", "/sessions/{id}/scans": "session_scan"}


def request_id_of(scope: Scope) -> str:
    """The request id ``RequestContext`` gave this request ("-" outside it)."""
    return str(scope.get("state", {}).get("request_id", "-"))


def error_response(
    scope: Scope, status: int, detail: object, retry_after_s: int | None = None
) -> JSONResponse:
    """An ``ErrorResponse`` body (detail + request id), with ``Retry-After`` for a 503."""
    headers = {"Retry-After": str(retry_after_s)} if retry_after_s is not None else None
    body = {"detail": detail, "request_id": request_id_of(scope)}
    return JSONResponse(body, status_code=status, headers=headers)


def _header(scope: Scope, name: bytes) -> str | None:
    for key, value in scope["headers"]:
        if key == name:
            return value.decode("latin-1")
    return None


class RequestContext:
    """Request id in and out, answers counted, one log line per decision, bugs as 500.

    A client's ``X-Request-ID`` is kept when it is 1..128 characters of ``[A-Za-z0-9._:-]``
    (anything else could forge log lines), otherwise a new one is made.

    Args:
        app: the application.
        metrics: where answers are counted.
        decision_log: the logger of the per-decision JSON lines, or None for none.
    """

    def __init__(
        self, app: ASGIApp, metrics: ServiceMetrics, decision_log: logging.Logger | None
    ) -> None:
        self.app = app
        self.metrics = metrics
        self.decision_log = decision_log

    async def __call__(self, scope: Scope, receive: Receive, send: Send) -> None:
        if scope["type"] != "http":
            await self.app(scope, receive, send)
            return
        given = _header(scope, b"x-request-id")
        request_id = given if given and _REQUEST_ID.fullmatch(given) else uuid.uuid4().hex
        state = scope.setdefault("state", {})
        state["request_id"] = request_id
        start = time.perf_counter()
        status = 500
        started = False

        async def send_with_id(message: Message) -> None:
            nonlocal status, started
            if message["type"] == "http.response.start":
                status, started = message["status"], True
                headers = MutableHeaders(scope=message)
                headers.append("X-Request-ID", request_id)
                if state.get("reconnect"):
                    headers.append("Connection", "close")
            await send(message)

        try:
            await self.app(scope, receive, send_with_id)
        except Exception:
            # Known failures have their handlers; this is a bug. 500, never 503: a retry would
            # hit the same bug. The id finds the traceback in the log.
            log.exception("unexpected failure, request id %s", request_id)
            if not started:
                detail = f"internal error; request id {request_id} in the service log"
                await error_response(scope, 500, detail)(scope, receive, send_with_id)
        finally:
            self.metrics.answer(scope["path"], status)
            event = _DECISION_EVENTS.get(route_of(scope["path"]))
            if event is not None and scope["method"] == "POST" and self.decision_log is not None:
                self._log(event, state, status, time.perf_counter() - start)

    def _log(self, event: str, state: dict[str, Any], status: int, elapsed_s: float) -> None:
        line = {
            "event": event,
            "request_id": state["request_id"],
            "status": status,
            "elapsed_ms": round(elapsed_s * 1000.0, 2),
            **state.get("decision", {}),
        }
        self.decision_log.info(json.dumps(line, separators=(",", ":")))


class BodyLimit:
    """413 for a body over its media type's limit, declared or streamed (chunked).

    JSON bodies have their own, smaller limit: parsing JSON holds the interpreter lock for the
    whole body, so its size bounds how long one request can stall the others.

    Args:
        app: the application.
        max_bytes: the limit of every body but JSON.
        max_json_bytes: the limit of a JSON body.
    """

    def __init__(self, app: ASGIApp, max_bytes: int, max_json_bytes: int) -> None:
        self.app = app
        self.max_bytes = max_bytes
        self.max_json_bytes = max_json_bytes

    async def __call__(self, scope: Scope, receive: Receive, send: Send) -> None:
        if scope["type"] != "http":
            await self.app(scope, receive, send)
            return
        media = (_header(scope, b"content-type") or "application/json").split(";")[0].strip()
        limit = self.max_json_bytes if media.lower() in _JSON_TYPES else self.max_bytes
        declared = _header(scope, b"content-length")
        if declared is not None and declared.isdigit() and int(declared) > limit:
            await self._refuse(scope, send, limit, media)
            return
        seen = 0
        started = False

        async def limited_receive() -> Message:
            nonlocal seen
            message = await receive()
            seen += len(message.get("body", b""))
            if seen > limit:
                raise _TooLargeError
            return message

        async def tracking_send(message: Message) -> None:
            nonlocal started
            started = started or message["type"] == "http.response.start"
            await send(message)

        try:
            await self.app(scope, limited_receive, tracking_send)
        except _TooLargeError:
            if not started:
                await self._refuse(scope, send, limit, media)

    async def _refuse(self, scope: Scope, send: Send, limit: int, media: str) -> None:
        hint = "; send large clouds as binary PLY" if media.lower() in _JSON_TYPES else ""
        detail = f"{media} body larger than {limit} bytes{hint}"
        await error_response(scope, 413, detail)(scope, _no_receive, send)


class _TooLargeError(Exception):
    pass


async def _no_receive() -> Message:
    return {"type": "http.disconnect"}
