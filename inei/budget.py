"""The memory budget: refuse an allocation before making it.

Every step that allocates in proportion to its input (a primitive's subdivisions, the
image resolution, an environment map, a texture, a mesh file's counts) first estimates
the bytes it would take and calls :func:`require`. Past the limit it raises an
``InputError`` that says what the allocation would take, instead of growing until the
operating system kills the process.

The limit is :data:`DEFAULT_MEMORY_FRACTION` of physical memory, changed for a block of
code with :func:`memory_limit` (the CLI's ``--max-memory``)::

    with memory_limit(parse_size("2GiB")):
        inei.render(scene)
"""
from __future__ import annotations

import os
import re
from contextlib import contextmanager
from contextvars import ContextVar
from typing import Iterator, Optional

from .errors import InputError

DEFAULT_MEMORY_FRACTION = 0.5          # of physical memory, when no limit is set
_FALLBACK_PHYSICAL_BYTES = 8 * 2**30    # where the system does not say

_limit_bytes: ContextVar[Optional[int]] = ContextVar("inei_memory_limit", default=None)

_UNITS = {"": 1, "b": 1, "k": 2**10, "kb": 10**3, "kib": 2**10, "m": 2**20, "mb": 10**6, "mib": 2**20,
          "g": 2**30, "gb": 10**9, "gib": 2**30, "t": 2**40, "tb": 10**12, "tib": 2**40}
_SIZE = re.compile(r"^\s*([0-9]+(?:\.[0-9]*)?)\s*([a-zA-Z]*)\s*$")


def physical_memory_bytes() -> int:
    """Bytes of physical memory on this machine."""
    try:
        return os.sysconf("SC_PHYS_PAGES") * os.sysconf("SC_PAGE_SIZE")
    except (ValueError, OSError, AttributeError):
        return _FALLBACK_PHYSICAL_BYTES


def limit_bytes() -> int:
    """The memory limit now in force, in bytes."""
    limit = _limit_bytes.get()
    return limit if limit is not None else int(DEFAULT_MEMORY_FRACTION * physical_memory_bytes())


@contextmanager
def memory_limit(max_bytes: Optional[int]) -> Iterator[None]:
    """Use ``max_bytes`` as the limit inside the block (``None``: the default)."""
    token = _limit_bytes.set(max_bytes)
    try:
        yield
    finally:
        _limit_bytes.reset(token)


def parse_size(text: str, field: str = "--max-memory") -> int:
    """Bytes from a size such as ``512MiB``, ``2GB``, ``1.5g`` or ``1000000``."""
    match = _SIZE.match(str(text))
    unit = match.group(2).lower() if match else None
    if not match or unit not in _UNITS:
        raise InputError(None, field, f"not a size such as 512MiB or 2GB: {str(text)[:40]!r}")
    size = int(float(match.group(1)) * _UNITS[unit])
    if size < 1:
        raise InputError(None, field, "must be at least 1 byte")
    return size


def format_bytes(count: float) -> str:
    """``3.2 GiB``: a byte count for a message."""
    for unit in ("B", "KiB", "MiB", "GiB", "TiB"):
        if count < 1024 or unit == "TiB":
            return f"{count:.0f} {unit}" if unit == "B" else f"{count:.1f} {unit}"
        count /= 1024
    raise AssertionError("unreachable")


def require(nbytes: float, what: str, file=None, field: Optional[str] = None) -> None:
    """Raise an InputError if allocating ``nbytes`` for ``what`` would pass the limit.

    ``what`` says what is being allocated ("a 100000 x 100000 image"); ``file`` and
    ``field`` name where the size came from, as in every InputError.
    """
    limit = limit_bytes()
    if not nbytes <= limit:  # also refuses nan
        raise InputError(file, field, f"{what} would take {format_bytes(nbytes)}, over the memory limit of "
                                      f"{format_bytes(limit)} (set it with --max-memory)")
