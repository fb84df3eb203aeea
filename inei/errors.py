"""The one error type that bad input raises.

Every problem with user input (a scene file, a mesh, a command-line value) becomes an
``InputError`` that names the file, the field and the problem, so that the CLI can print
one line and exit with status 2.
"""
from __future__ import annotations

from os import PathLike


class InputError(ValueError):
    """Bad user input: ``file: field: problem`` on one line."""

    def __init__(self, file: str | PathLike | None, field: str | None, problem: str):
        self.file = str(file) if file is not None else None
        self.field = field
        self.problem = problem
        super().__init__(self.line())

    def line(self) -> str:
        parts = [p for p in (self.file, self.field) if p]
        return ": ".join(parts + [self.problem])
