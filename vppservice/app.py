"""The FastAPI application factory: routes, middleware, error handlers, loading at startup.

Run it with ``vppservice`` (``vppservice.cli``) or ``uvicorn --factory vppservice.app:create_app``.

Every error answer is an ``ErrorResponse`` (``detail`` + ``request_id``): 4xx for what the client
sent (401 without a valid API token when tokens are set: ``vppservice.auth``), 409 when no view is
reachable, 500 for a bug, 503 with ``Retry-After`` only when the process is overloaded or not
ready.
"""

from __future__ import annotations

import logging
import re
import sys
from collections.abc import AsyncIterator
from contextlib import asynccontextmanager

from fastapi import FastAPI, Request
from fastapi.exceptions import RequestValidationError
from fastapi.responses import JSONResponse
from starlette.concurrency import run_in_threadpool
from starlette.exceptions import HTTPException

from agents.cell import CellError
from agents.planning import NextViewError, NoReachableViewError, PolicyUnavailableError
from vppservice.auth import BearerAuth, document_security
from vppservice.errors import ServiceError
from vppservice.metrics import ServiceMetrics
from vppservice.middleware import BodyLimit, RequestContext, error_response
from vppservice.routes import health, next_view, sessions
from vppservice.runtime import RuntimeLoader
from vppservice.settings import ServiceSettings

__all__ = ["DECISION_LOG", "create_app"]

# One JSON line per /next-view answer (request id, status, policy, stage timings) on stderr.
DECISION_LOG = "vppservice.decisions"


def _decision_logger() -> logging.Logger:
    logger = logging.getLogger(DECISION_LOG)
    if not logger.handlers:  # create_app may run several times in one process (tests)
        handler = logging.StreamHandler(sys.stderr)
        handler.setFormatter(logging.Formatter("%(message)s"))
        logger.addHandler(handler)
        logger.setLevel(logging.INFO)
        logger.propagate = False
    return logger


def _install_handlers(app: FastAPI) -> None:
    @app.exception_handler(ServiceError)
    async def service_error(request: Request, exc: ServiceError) -> JSONResponse:
        return error_response(request.scope, exc.status_code, str(exc), exc.retry_after_s)

    @app.exception_handler(RequestValidationError)
    async def invalid(request: Request, exc: RequestValidationError) -> JSONResponse:
        # loc, msg and type only: the input is never echoed (it may be NaN, or 100,000 points)
        errors = [{"loc": list(e["loc"]), "msg": e["msg"], "type": e["type"]}
                  for e in exc.errors()]  # fmt: skip
        return error_response(request.scope, 422, errors)

    @app.exception_handler(HTTPException)
    async def http_error(request: Request, exc: HTTPException) -> JSONResponse:
        response = error_response(request.scope, exc.status_code, str(exc.detail))
        response.headers.update(exc.headers or {})
        if exc.status_code == 405:
            response.headers["Allow"] = ", ".join(_allowed_methods(app, request.scope))
        return response

    @app.exception_handler(NoReachableViewError)
    async def no_view(request: Request, exc: NoReachableViewError) -> JSONResponse:
        detail = {"reason": "no_reachable_view", "last_failure": exc.reason, "tried": exc.tried,
                  "message": str(exc)}  # fmt: skip
        return error_response(request.scope, 409, detail)

    @app.exception_handler(PolicyUnavailableError)
    async def policy_unavailable(request: Request, exc: PolicyUnavailableError) -> JSONResponse:
        return error_response(request.scope, 503, str(exc))

    @app.exception_handler(NextViewError)
    async def next_view_error(request: Request, exc: NextViewError) -> JSONResponse:
        return error_response(request.scope, 422, str(exc))

    @app.exception_handler(CellError)
    async def cell_error(request: Request, exc: CellError) -> JSONResponse:
        return error_response(request.scope, 422, str(exc))


def _allowed_methods(app: FastAPI, scope: dict) -> list[str]:
    """Every method the OpenAPI document lists for the request's path.

    Starlette's 405 names only the methods of the first route whose path matched, so a path
    served by two routes (GET and DELETE /sessions/{id}) was advertised as GET only; RFC 9110
    wants all of them in ``Allow``, and the document is what clients read.
    """
    path = scope["path"]
    for template, operations in app.openapi()["paths"].items():
        if re.fullmatch(re.sub(r"\\\{[^/]+?\\\}", "[^/]+", re.escape(template)), path):
            return sorted(method.upper() for method in operations)
    return []


def _add_request_schema(app: FastAPI, secured: bool) -> None:
    """Put NextViewRequest into the OpenAPI components (the route parses its body itself), and
    the bearer scheme on the operations that need a token when ``secured``."""
    from fastapi.openapi.utils import get_openapi

    from vppservice.schemas import NextViewRequest

    def openapi() -> dict:
        if app.openapi_schema is None:
            schema = get_openapi(title=app.title, version=app.version, routes=app.routes,
                                 description=app.description)  # fmt: skip
            components = schema.setdefault("components", {}).setdefault("schemas", {})
            request_schema = NextViewRequest.model_json_schema(
                ref_template="#/components/schemas/{model}"
            )
            components.update(request_schema.pop("$defs", {}))
            components["NextViewRequest"] = request_schema
            app.openapi_schema = document_security(schema) if secured else schema
        return app.openapi_schema

    app.openapi = openapi


def create_app(settings: ServiceSettings | None = None) -> FastAPI:
    """The service application; its startup loads the policies and cells off the event loop.

    Args:
        settings: the settings; None reads them from ``VPP_*`` environment variables.

    Returns:
        The FastAPI app. Under uvicorn a process accepts requests only once loading ended, so
        ``/health`` speaks for the process that answers: 200 ready, or 503 failed with the reason.
    """
    settings = settings or ServiceSettings()
    loader = RuntimeLoader(settings)
    metrics = ServiceMetrics()

    @asynccontextmanager
    async def lifespan(app: FastAPI) -> AsyncIterator[None]:
        loader.start()
        await run_in_threadpool(loader.wait, None)
        yield

    app = FastAPI(
        title="motorvpp next-view service",
        version=loader.build.version,
        description="Where the inspection cell's camera goes next: a reachable pose, the table "
        "angle and a planned, collision-free, timed joint path.",
        lifespan=lifespan,
    )
    app.state.loader = loader
    app.state.metrics = metrics
    app.include_router(next_view.router)
    app.include_router(health.router)
    app.include_router(sessions.router)
    _install_handlers(app)
    tokens = [t.get_secret_value() for t in settings.api_tokens]
    _add_request_schema(app, secured=bool(tokens))
    app.add_middleware(
        BodyLimit, max_bytes=settings.max_body_bytes, max_json_bytes=settings.max_json_bytes
    )
    if tokens:
        # Inside RequestContext (the 401 has its request id, is counted and logged), outside
        # BodyLimit: a caller without a token is refused before any of its body is read.
        app.add_middleware(BearerAuth, tokens=tokens)
    decision_log = _decision_logger() if settings.decision_log else None
    app.add_middleware(RequestContext, metrics=metrics, decision_log=decision_log)
    return app
