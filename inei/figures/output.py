"""Writing matplotlib figures: PNG or SVG by suffix, atomically, without timestamps."""
from __future__ import annotations

import os
from pathlib import Path

from ..errors import InputError
from ..io.files import atomic_write

FIGURE_FORMATS = (".png", ".svg")
FIGURE_DPI = 150


def check_figure_path(path: str | os.PathLike) -> Path:
    """``path`` as a Path; :class:`InputError` unless it ends in ``.png`` or ``.svg``."""
    path = Path(path)
    if path.suffix.lower() not in FIGURE_FORMATS:
        raise InputError(path, "output", f"figure format must be one of {FIGURE_FORMATS}, got {path.suffix!r}")
    return path


def save_figure(figure, path: str | os.PathLike, dpi: int = FIGURE_DPI) -> Path:
    """Write a :class:`matplotlib.figure.Figure` atomically; the suffix picks PNG or SVG.

    No creation date or software version is embedded, so an unchanged figure gives an
    unchanged file.
    """
    path = check_figure_path(path)
    file_format = path.suffix.lower().lstrip(".")
    metadata = {"Date": None} if file_format == "svg" else {"Software": None}
    with atomic_write(path) as temp:
        figure.savefig(temp, format=file_format, dpi=dpi, metadata=metadata)
    return path


def new_figure(width_in: float, height_in: float):
    """A stand-alone figure (Agg canvas, no pyplot state, nothing displayed)."""
    from matplotlib.figure import Figure

    return Figure(figsize=(width_in, height_in), layout="constrained")
