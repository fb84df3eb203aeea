"""Writing output files atomically.

A reader (the gallery page, a browser, a second render) never sees a half-written file:
every writer writes to a temporary file in the destination's folder and then moves it
into place with :func:`os.replace`, which is atomic on one file system.
"""
from __future__ import annotations

import os
import secrets
from contextlib import contextmanager
from pathlib import Path
from typing import Iterator

from .inputs import read_input_bytes  # noqa: F401  (readers import it from here too)

TEMP_TOKEN_BYTES = 6


def temporary_sibling(path: str | os.PathLike) -> Path:
    """A fresh, unused name next to ``path`` that keeps its suffix.

    ``out/figure.png`` becomes ``out/.figure.<random>.tmp.png``: hidden, in the same
    folder (so the final :func:`os.replace` does not cross file systems), and still
    ending in ``.png`` for libraries that pick the format from the name.
    """
    path = Path(path)
    token = secrets.token_hex(TEMP_TOKEN_BYTES)
    return path.with_name(f".{path.stem}.{token}.tmp{path.suffix}")


@contextmanager
def atomic_write(path: str | os.PathLike) -> Iterator[Path]:
    """Yield a temporary path to write to; on success move it onto ``path``.

    The temporary file is not created in advance, so the writer creates it with the usual
    permissions. If the body raises, the temporary file is removed, ``path`` is left as
    it was (absent, or its previous contents), and the exception propagates.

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
