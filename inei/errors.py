"""The one error type that bad input raises.

Every problem with user input (a scene file, a mesh, a command-line value) becomes an
``InputError`` that names the file, the field and the problem, so that the CLI can print
one line and exit with status 2. Warnings about input are one line too: ``inei: warning:
FILE: field: problem`` (:func:`use_one_line_warnings`).
"""
from __future__ import annotations

import os
import warnings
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


class InputWarning(UserWarning):
    """Input that renders, but probably not as meant: one line, ``file: field: problem``.

    The image is never changed by a warning; ``inei --quiet`` hides them and ``--strict``
    turns them into errors (exit status 2).
    """


WARNING_PREFIX = "inei: warning: "
_PACKAGE_FOLDER = os.path.dirname(os.path.abspath(__file__)) + os.sep


def warning_line(message) -> str:
    """A warning as one line, ``inei: warning: FILE: field: problem`` (line breaks become spaces)."""
    return WARNING_PREFIX + " ".join(str(message).splitlines())


def is_inei_warning(category: type, filename: str) -> bool:
    """True for a warning of a category inei defines, or one raised (or reported) in inei's own code."""
    return getattr(category, "__module__", "").startswith("inei.") or \
        os.path.abspath(str(filename)).startswith(_PACKAGE_FOLDER)


def _one_line_formatwarning(message, category, filename, lineno, line=None):
    if is_inei_warning(category, filename):
        return warning_line(message) + "\n"
    return _one_line_formatwarning.previous(message, category, filename, lineno, line)


def use_one_line_warnings() -> None:
    """Show inei's warnings as one line each, wherever Python shows warnings (scripts, notebooks).

    Only :func:`warnings.formatwarning` changes, and only for inei's warnings (see
    :func:`is_inei_warning`): other libraries' warnings keep Python's format, and filters
    (``warnings.simplefilter``, ``-W``) work as before. Calling it again does nothing.
    """
    if warnings.formatwarning is not _one_line_formatwarning:
        _one_line_formatwarning.previous = warnings.formatwarning
        warnings.formatwarning = _one_line_formatwarning
