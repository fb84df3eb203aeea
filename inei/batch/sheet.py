"""The contact sheet: a job's images laid out as a labelled grid, as the lecture's comparison figures are.

With two swept axes (a zip group is one) the grid's rows step through the first and its
columns through the second; otherwise the items fill a near-square grid in order. Each cell is an
item's PNG with the values that vary across the job written under it.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from PIL import Image, ImageDraw, ImageFont

from ..io.files import atomic_write
from .job import Job
from .plan import Item, _axes

SHEET_NAME = "contact_sheet.png"
PADDING = 4                  # pixels between cells and around the sheet
LINE_HEIGHT = 12             # pixels per label line (PIL's default bitmap font)
BACKGROUND = (255, 255, 255)
TEXT_COLOUR = (0, 0, 0)
VALUE_DIGITS = 3


@dataclass
class SheetLayout:
    """Where each item goes: ``columns`` cells across, each ``cell`` (w, h) pixels with ``label_lines`` of text."""

    columns: int
    rows: int
    cell: tuple[int, int]
    label_lines: int

    @property
    def size(self) -> tuple[int, int]:
        """(width, height) of the sheet in pixels."""
        width = PADDING + self.columns * (self.cell[0] + PADDING)
        height = PADDING + self.rows * (self.cell[1] + self.label_lines * LINE_HEIGHT + PADDING)
        return width, height

    def origin(self, position: int) -> tuple[int, int]:
        """Top-left pixel of the image of the ``position``-th cell."""
        row, column = divmod(position, self.columns)
        return (PADDING + column * (self.cell[0] + PADDING),
                PADDING + row * (self.cell[1] + self.label_lines * LINE_HEIGHT + PADDING))


def format_value(value) -> str:
    """A parameter value, short: numbers to :data:`VALUE_DIGITS` significant digits, vectors in brackets."""
    if isinstance(value, (list, tuple)):
        return "[" + ", ".join(format_value(v) for v in value) + "]"
    if isinstance(value, float):
        return f"{value:.{VALUE_DIGITS}g}"
    return str(value)


def cell_label(item: Item) -> list[str]:
    """One line per varying key: the key's last part (``shininess``) and the item's value."""
    return [f"{key.split('.')[-1]} = {format_value(value)}" for key, value in item.parameters.items()]


def sheet_layout(job: Job, items: list[Item], cell: tuple[int, int]) -> SheetLayout:
    axes = _axes(job)
    frames = job.spec.animation.frames if job.spec.animation else 1
    if len(axes) == 2 and frames == 1:
        columns = len(axes[-1])
    else:
        columns = math.ceil(math.sqrt(len(items)))
    rows = math.ceil(len(items) / columns)
    label_lines = max((len(cell_label(item)) for item in items), default=0)
    return SheetLayout(columns, rows, cell, label_lines)


def contact_sheet(job: Job, items: list[Item], images: list[np.ndarray]) -> tuple[Image.Image, SheetLayout, list]:
    """The sheet of ``images`` (uint8 (H, W, 3), one per item, None where an item failed), its layout and labels.

    A cell is as wide as the widest image or label line, and an image sits centred at its top.
    """
    font = ImageFont.load_default()
    measure = ImageDraw.Draw(Image.new("RGB", (1, 1)))
    labels = [cell_label(item) for item in items]
    shapes = [image.shape for image in images if image is not None] or [(1, 1, 3)]
    label_width = max((measure.textlength(line, font=font) for lines in labels for line in lines), default=0)
    image_width = max(s[1] for s in shapes)
    cell = (max(image_width, math.ceil(label_width)), max(s[0] for s in shapes))
    layout = sheet_layout(job, items, cell)
    sheet = Image.new("RGB", layout.size, BACKGROUND)
    draw = ImageDraw.Draw(sheet)
    for position, (lines, image) in enumerate(zip(labels, images)):
        x, y = layout.origin(position)
        if image is not None:   # centred in its cell
            sheet.paste(Image.fromarray(image), (x + (cell[0] - image.shape[1]) // 2, y))
        for k, line in enumerate(lines):
            draw.text((x, y + cell[1] + k * LINE_HEIGHT), line, fill=TEXT_COLOUR, font=font)
    return sheet, layout, labels


def write_contact_sheet(job: Job, items: list[Item], rows: dict, folder: Path) -> Path:
    """Write ``folder/contact_sheet.png`` from the items' PNGs (rendered, or listed in ``rows``)."""
    images = []
    for item in items:
        row = rows.get(item.index)
        path = folder / row["png_path"] if row and row.get("png_path") else None
        images.append(np.asarray(Image.open(path).convert("RGB")) if path is not None and path.is_file() else None)
    sheet, _, _ = contact_sheet(job, items, images)
    path = folder / SHEET_NAME
    with atomic_write(path) as temp:
        sheet.save(temp, format="PNG")
    return path
