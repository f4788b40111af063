"""Schemathesis against /openapi.json: generated requests of every operation, no server error."""

from __future__ import annotations

import schemathesis
from hypothesis import HealthCheck, settings
from schemathesis.checks import not_a_server_error

from vppservice.app import create_app
from vppservice.settings import ServiceSettings

APP = create_app(ServiceSettings(cells=1, max_points=2000, cell_wait_s=30.0))
APP.state.loader.start()  # fuzz the ready service (503 while loading is tested elsewhere)
schema = schemathesis.openapi.from_asgi("/openapi.json", APP)


@schema.parametrize()
@settings(max_examples=25, deadline=None, suppress_health_check=list(HealthCheck))
def test_no_generated_request_gets_a_server_error(case):
    assert APP.state.loader.wait(120.0), APP.state.loader.error
    case.call_and_validate(checks=[not_a_server_error])
