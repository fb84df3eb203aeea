"""Writing output files atomically, and checking before a render that they can be written.

A reader (the gallery page, a browser, a second render) never sees a half-written file:
every writer writes to a temporary file in the destination's folder and then moves it
into place with :func:`os.replace`, which is atomic on one file system.

:func:`check_output_file` and :func:`check_output_folder` find an output that cannot be
written (a folder in the file's place, a folder under a file, a read-only file system, a
dangling symbolic link) before the work starts, with one ``InputError`` line.
"""
from __future__ import annotations

import os
import secrets
from contextlib import contextmanager
from pathlib import Path
from typing import Iterable, Iterator, Optional

from ..errors import InputError

from .inputs import read_input_bytes  # noqa: F401  (readers import it from here too)

TEMP_TOKEN_BYTES = 6
NAME_MAX_BYTES = 255      # the longest file name (in bytes) of Linux, macOS and Windows file systems


def _shorten_utf8(text: str, max_bytes: int) -> str:
    """The longest prefix of ``text`` whose UTF-8 encoding fits in ``max_bytes`` (no split characters)."""
    return text.encode("utf-8", "surrogateescape")[:max(max_bytes, 0)].decode("utf-8", "ignore")


def temporary_sibling(path: str | os.PathLike) -> Path:
    """A fresh, unused name next to ``path`` that keeps its suffix.

    ``out/figure.png`` becomes ``out/.figure.<random>.tmp.png``: hidden, in the same
    folder (so the final :func:`os.replace` does not cross file systems), and still
    ending in ``.png`` for libraries that pick the format from the name. The stem is
    shortened so the name stays within :data:`NAME_MAX_BYTES` when ``path``'s own name does.
    """
    path = Path(path)
    token = secrets.token_hex(TEMP_TOKEN_BYTES)
    fixed = f"..{token}.tmp{path.suffix}"
    stem = _shorten_utf8(path.stem, NAME_MAX_BYTES - len(fixed.encode("utf-8", "surrogateescape")))
    return path.with_name(f".{stem}.{token}.tmp{path.suffix}")


@contextmanager
def atomic_write(path: str | os.PathLike) -> Iterator[Path]:
    """Yield a temporary path to write to; on success move it onto ``path``.

    The temporary file is not created in advance, so the writer creates it with the usual
    permissions. If the body raises anything (also ``KeyboardInterrupt`` or ``SystemExit``
    from a signal), the temporary file is removed, ``path`` is left as it was (absent, or
    its previous contents), and the exception propagates.

    Examples
    --------
    >>> with atomic_write("out/figure.png") as temp:      # doctest: +SKIP
    ...     figure.savefig(temp, format="png")
    """
    path = Path(path)
    temp = temporary_sibling(path)
    try:
        yield temp
        if not temp.exists():
            raise FileNotFoundError(f"atomic_write: nothing was written to {temp} for {path}")
        os.replace(temp, path)
    finally:
        # Only left behind when the body or the replace failed.
        temp.unlink(missing_ok=True)


def _reason(error: OSError) -> str:
    return error.strerror or type(error).__name__


def _probe_folder(folder: Path, file, field: str) -> None:
    """Create and remove a temporary file in ``folder``: the one sure test that it can be written."""
    probe = temporary_sibling(folder / "probe")
    try:
        with open(probe, "xb"):
            pass
    except OSError as error:
        raise InputError(file, field, f"cannot write in the folder {folder}: {_reason(error)}") from None
    finally:
        probe.unlink(missing_ok=True)


def check_output_folder(folder: str | os.PathLike, field: str, file=None) -> Path:
    """Make sure ``folder`` is a folder that can be written, creating it (and its parents) if missing.

    Raises
    ------
    InputError
        ``folder`` is a file, lies under a file, is a dangling symbolic link, or cannot be
        written (permissions, a read-only file system).
    """
    folder = Path(folder)
    file = folder if file is None else file
    try:
        _check_folder(folder, file, field)
    except OSError as error:   # a stat that failed: a name too long, no permission to look
        raise InputError(file, field, f"cannot use the folder {folder}: {_reason(error)}") from None
    return folder


def _check_folder(folder: Path, file, field: str) -> None:
    where = "is" if Path(file) == folder else f"lies in {folder}, which is"
    if folder.is_symlink() and not folder.exists():
        raise InputError(file, field, f"{where} a symbolic link to nothing (dangling or a loop)")
    if folder.exists() and not folder.is_dir():
        raise InputError(file, field, f"{where} a file, not a folder")
    try:
        folder.mkdir(parents=True, exist_ok=True)
    except (FileExistsError, NotADirectoryError):
        raise InputError(file, field, f"{where} under a file, not a folder") from None
    except OSError as error:
        raise InputError(file, field, f"cannot create the folder {folder}: {_reason(error)}") from None
    _probe_folder(folder, file, field)


def check_output_file(path: str | os.PathLike, field: str, inputs: Iterable[Optional[os.PathLike]] = ()) -> Path:
    """Make sure ``path`` can be written atomically, before the work that produces it starts.

    A missing folder is created. ``inputs`` are the files the work reads (the scene file):
    writing onto one of them is refused.

    Raises
    ------
    InputError
        ``path`` is a folder, a dangling or looping symbolic link, one of ``inputs``, has a
        name past the file-name limit, or lies in a folder that cannot be written.
    """
    path = Path(path)
    try:
        _check_file(path, field, inputs)
    except OSError as error:
        raise InputError(path, field, f"cannot use: {_reason(error)}") from None
    return path


def _check_file(path: Path, field: str, inputs) -> None:
    if len(path.name.encode("utf-8", "surrogateescape")) > NAME_MAX_BYTES:
        raise InputError(path, field, f"the file name is longer than {NAME_MAX_BYTES} bytes")
    if path.is_symlink() and not path.exists():
        raise InputError(path, field, "is a symbolic link to nothing (dangling or a loop)")
    if path.is_dir():
        raise InputError(path, field, "is a folder, not a file")
    for source in inputs:
        if source is not None and path.exists() and Path(source).exists() and os.path.samefile(path, source):
            raise InputError(path, field, f"is the input file {source}; choose another output")
    check_output_folder(path.parent, field, file=path)

