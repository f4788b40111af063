"""The next-view HTTP service for the cell controller, and the end-to-end demo.

``create_app`` builds the FastAPI application (``vppservice`` runs it with uvicorn),
``ServiceSettings`` holds its settings (``VPP_*`` environment variables), ``ServiceProcess`` starts
it as a child process (the demo, the tests and the benchmark use it). The decision itself is
``agents.nextview.decide``.
"""

from vppservice.app import create_app
from vppservice.server import ServiceProcess, ServiceStartError
from vppservice.settings import ServiceSettings

__all__ = ["ServiceProcess", "ServiceSettings", "ServiceStartError", "create_app"]
