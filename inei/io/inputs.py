"""Opening input files safely: regular files only, bounded sizes, paths confined to a root.

Every reader takes its bytes from :func:`read_input_bytes` (or checks a path it hands to a
library with :func:`check_input_file`), so a FIFO, ``/dev/zero``, a directory or a huge
sparse file is refused with one line before anything blocks or allocates:

* the file is opened with ``O_NONBLOCK`` (a FIFO does not wait for a writer) and must be a
  regular file (``fstat``);
* its size must be within the stated maximum of its kind (:data:`SCENE_FILE_MAX_BYTES`,
  :data:`MTL_FILE_MAX_BYTES`) or, for meshes and images, within the memory budget
  (:func:`inei.budget.require`) once multiplied by what parsing makes of each byte;
* at most ``limit + 1`` bytes are read, so a file that grows, or one that says it is empty
  (``/proc``), still cannot exceed the limit.

Messages quote at most a short token from a file (:func:`quoted`, :data:`MAX_QUOTED`), and
nothing from a file that is not of the expected format.

Confinement (:func:`resolve_inside`): where input comes from other people, a scene and every
file it names must resolve, symlinks followed, inside one ``root`` folder.
"""
from __future__ import annotations

import os
import stat
from pathlib import Path
from typing import Optional

from ..budget import format_bytes, limit_bytes, require
from ..errors import InputError

SCENE_FILE_MAX_BYTES = 16 * 2**20
"""Largest scene (TOML) file read."""
MTL_FILE_MAX_BYTES = 16 * 2**20
"""Largest MTL material library read."""
MAX_QUOTED = 40
"""Most characters of a file's text that a message quotes."""

_OPEN_FLAGS = os.O_RDONLY | getattr(os, "O_NONBLOCK", 0) | getattr(os, "O_NOCTTY", 0) | getattr(os, "O_BINARY", 0)


def _check_size(size: int, path: Path, field: str, max_bytes: Optional[int], expansion: float) -> int:
    """The number of bytes that may be read; refuses a file over its limit."""
    if max_bytes is not None:
        if size > max_bytes:
            raise InputError(path, field, f"file is {format_bytes(size)}, over the limit of {format_bytes(max_bytes)}")
        return max_bytes
    require(size * expansion, f"reading a {format_bytes(size)} file", path, field)
    return int(limit_bytes() / expansion)


def _os_error(path: Path, field: str, error: OSError) -> InputError:
    if isinstance(error, FileNotFoundError):
        return InputError(path, field, "file not found")
    return InputError(path, field, f"cannot read: {error.strerror or type(error).__name__}")


def check_input_file(path: str | os.PathLike, field: str, max_bytes: Optional[int] = None,
                     expansion: float = 1.0) -> Path:
    """Check, without opening it, that ``path`` is a regular file within its size limit.

    For files read by a library that opens them itself (Pillow, OpenEXR).

    Parameters
    ----------
    path : path-like
        The file.
    field : str
        Named in the error.
    max_bytes : int, optional
        The stated maximum size; ``None``: the memory budget, for ``size * expansion`` bytes.
    expansion : float
        Bytes in memory per byte of file while it is read.
    """
    path = Path(path)
    try:
        info = os.stat(path)
    except OSError as error:
        raise _os_error(path, field, error) from None
    if not stat.S_ISREG(info.st_mode):
        raise InputError(path, field, "not a regular file")
    _check_size(info.st_size, path, field, max_bytes, expansion)
    return path


def read_input_bytes(path: str | os.PathLike, field: str, max_bytes: Optional[int] = None,
                     expansion: float = 1.0) -> bytes:
    """The bytes of a regular input file, read through a size limit.

    Parameters are those of :func:`check_input_file`.

    Raises
    ------
    InputError
        ``(path, field, problem)``: missing, unreadable, not a regular file (FIFO, device,
        folder), or larger than its limit.
    """
    path = Path(path)
    try:
        descriptor = os.open(path, _OPEN_FLAGS)
    except OSError as error:
        raise _os_error(path, field, error) from None
    try:
        info = os.fstat(descriptor)
        if not stat.S_ISREG(info.st_mode):
            raise InputError(path, field, "not a regular file")
        limit = _check_size(info.st_size, path, field, max_bytes, expansion)
        chunks, remaining = [], limit + 1
        while remaining > 0:
            chunk = os.read(descriptor, min(remaining, 2**24))
            if not chunk:
                break
            chunks.append(chunk)
            remaining -= len(chunk)
    except OSError as error:
        raise _os_error(path, field, error) from None
    finally:
        os.close(descriptor)
    data = b"".join(chunks)
    if len(data) > limit:
        raise InputError(path, field, f"file is larger than the limit of {format_bytes(limit)}")
    return data


def resolve_inside(root: str | os.PathLike | None, path: str | os.PathLike, file=None,
                   field: Optional[str] = None, written: Optional[str] = None) -> Path:
    """``path`` with symlinks resolved, refused unless it lies inside ``root``.

    ``root=None`` confines nothing and returns ``path`` as given. Otherwise the real path
    (:func:`os.path.realpath`, so ``..`` and every symlink on the way are followed) must
    be ``root``'s real path or lie below it; absolute paths are allowed only if they do.

    ``written`` is the reference as the file spells it, for the message (default ``path``).

    Raises
    ------
    InputError
        ``(file, field, "... resolves outside the allowed folder")``; the message names
        the reference as written, never what it points at.
    """
    if root is None:
        return Path(path)
    real_root = os.path.realpath(root)
    real = os.path.realpath(path)
    if os.path.commonpath([real_root, real]) != real_root:
        raise InputError(file, field, f"{quoted(written if written is not None else path, keep_end=True)} resolves outside the allowed folder")
    return Path(real)


def quoted(token, keep_end: bool = False) -> str:
    """``'token'`` for a message, cut to :data:`MAX_QUOTED` characters (``'abc…'``).

    ``keep_end`` keeps the last characters instead (``'…/textures/wood.png'``), for file names.
    """
    text = os.fspath(token) if isinstance(token, os.PathLike) else str(token)
    if len(text) <= MAX_QUOTED:
        return repr(text)
    return repr("…" + text[1 - MAX_QUOTED:] if keep_end else text[:MAX_QUOTED - 1] + "…")
