"""Exceptions of the service: one root; each carries the HTTP status it answers with."""

from __future__ import annotations

__all__ = ["BadPlyError", "CellBusyError", "NotReadyError", "ServiceError"]


class ServiceError(Exception):
    """Root of the service's own errors."""

    status_code = 400


class BadPlyError(ServiceError):
    """A PLY body that cannot be read (the field: ``body``)."""

    status_code = 422


class NotReadyError(ServiceError):
    """The policies and cells are still loading (or failed to)."""

    status_code = 503


class CellBusyError(ServiceError):
    """Every cell of the pool stayed busy for the configured wait."""

    status_code = 503
