"""Exceptions of the inspection cell: one root, specific subclasses."""


class CellError(Exception):
    """Root of every error raised by agents.cell."""


class CellConfigError(CellError, ValueError):
    """A cell YAML or config value is missing or outside its allowed range."""


class CellInputError(CellError, ValueError):
    """A call received a value of the wrong shape or outside its allowed range."""
