"""Exceptions of the scanner package: one root, specific subclasses."""


class ScannerError(Exception):
    """Root of every error raised by `agents.scanner`."""


class CameraConfigError(ScannerError, ValueError):
    """A camera model file or parameter is missing, malformed or out of range."""


class EmbreeMissingError(ScannerError, RuntimeError):
    """Embree (the `embreex` package) is not importable; rays would be ~50x slower."""


class EmptyCloudError(ScannerError, ValueError):
    """A point-cloud operation needs at least one point and got none."""
