"""Schemathesis against /openapi.json: generated requests of every operation, no server error."""

from __future__ import annotations

import schemathesis
from hypothesis import HealthCheck, settings
from schemathesis.checks import not_a_server_error

from vppservice.app import create_app
from vppservice.settings import ServiceSettings

APP = create_app(ServiceSettings(cells=1, max_points=2000, cell_wait_s=30.0))
# Fuzz the ready service (503 while loading is tested elsewhere), and wait for it here, before
# collection goes on: the loader thread imports torch, whose import calls ast.parse, and on
# CPython 3.11 the AST constructor's recursion counter is shared by all threads, so Hypothesis
# parsing its lambdas at the same time fails at random with "AST constructor recursion depth
# mismatch" (seen in CI; cpython gh-106905).
APP.state.loader.start()
LOADED = APP.state.loader.wait(120.0)
schema = schemathesis.openapi.from_asgi("/openapi.json", APP)


@schema.parametrize()
@settings(max_examples=25, deadline=None, suppress_health_check=list(HealthCheck))
def test_no_generated_request_gets_a_server_error(case):
    assert LOADED, APP.state.loader.error
    case.call_and_validate(checks=[not_a_server_error])
