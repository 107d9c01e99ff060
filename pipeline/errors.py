"""The project's own error types: everything a user can cause ends in one of these.

The CLI and the stage scripts catch :class:`AssemMateError` and print its message (no
traceback); anything else is a bug.
"""

from __future__ import annotations

from pathlib import Path


class AssemMateError(Exception):
    """Base class of errors caused by input or configuration, shown to users as-is."""


class DocumentError(AssemMateError):
    """A problem in an assembly document, located by file and line.

    ``line`` is 1-based; 0 means the problem concerns the whole file.
    """

    def __init__(self, path: str | Path, line: int, message: str):
        self.path = str(path)
        self.line = line
        self.message = message
        where = f"{self.path}:{line}" if line else self.path
        super().__init__(f"{where}: {message}")


class DocumentErrors(AssemMateError):
    """Several document errors reported together (validate reports all, not only the first)."""

    def __init__(self, errors: list[DocumentError]):
        self.errors = errors
        super().__init__("\n".join(str(e) for e in errors))


class GraphError(AssemMateError):
    """A graph (interchange file or in memory) that violates the schema of DESIGN.md."""


class ConfigError(AssemMateError):
    """A bad or missing parameter in params.yaml."""
