"""What :func:`inei.render` returns: the linear image, its term buffers, and saving them to files.

:class:`RenderResult` holds an image of :mod:`inei.image` and writes it through
:mod:`inei.io` (PNG, OpenEXR, NumPy), so it sits above io, at the api layer. It is a module
of its own rather than part of :mod:`inei.api` because it is plain data that needs no scene
or integrator: tools and tests build one directly (the gallery's tests do), and
:mod:`inei.api` stays the one place that turns scenes into results.
"""
from __future__ import annotations

import io
from dataclasses import dataclass, field
from pathlib import Path
from typing import Optional

import numpy as np

from .denoise import RAW as RAW_IMAGE
from .image import encode_8bit
from .io.files import atomic_write
from .io.images import write_exr, write_png

IMAGE_SUFFIXES = (".png", ".exr", ".npy")



@dataclass
class RenderResult:
    """What :func:`inei.render` returns.

    Attributes
    ----------
    image : (H, W, 3) float32
        Linear RGB.
    aovs : dict of str to (H, W) or (H, W, 3) float32
        Term buffers; see :mod:`inei.integrators.local` for the local model's names.
    encoding : {"clamp", "srgb"}
        How :meth:`save` writes PNG by default.
    spp : int
        Samples per pixel actually rendered.
    interrupted : bool
        True when Ctrl-C stopped a progressive render early.
    seconds : float
        Wall time of the render.
    """

    image: np.ndarray
    aovs: dict = field(default_factory=dict)
    encoding: str = "srgb"
    spp: int = 1
    interrupted: bool = False
    seconds: float = 0.0

    def save(self, path, encoding: Optional[str] = None) -> Path:
        """Write the image by suffix: ``.png`` (8-bit, ``encoding``), ``.exr`` (float, with AOVs) or ``.npy``.

        A denoised result also keeps the image as rendered: as the EXR's ``raw`` layer, or
        as ``NAME.raw.png`` beside the PNG.
        """
        path = Path(path)
        suffix = path.suffix.lower()
        if suffix == ".png":
            if RAW_IMAGE in self.aovs:   # a denoised preview: the image as rendered beside it
                write_png(path.with_name(f"{path.stem}.raw.png"), self.aovs[RAW_IMAGE], encoding or self.encoding)
            return write_png(path, self.image, encoding or self.encoding)
        if suffix == ".exr":
            return write_exr(path, self.image, channels=self.aovs)
        if suffix == ".npy":
            with atomic_write(path) as temp:
                with open(temp, "wb") as handle:
                    np.save(handle, self.image)
            return path
        raise ValueError(f"cannot write {path.name}: the suffix must be one of {', '.join(IMAGE_SUFFIXES)}")

    def save_aovs(self, directory) -> list[Path]:
        """Write every term buffer as ``directory/NAME.exr``; returns the paths."""
        directory = Path(directory)
        directory.mkdir(parents=True, exist_ok=True)
        written = []
        for name, buffer in self.aovs.items():
            buffer = np.asarray(buffer, dtype=np.float32)
            rgb = buffer if buffer.ndim == 3 else np.repeat(buffer[..., None], 3, axis=2)
            written.append(write_exr(directory / f"{name}.exr", np.nan_to_num(rgb, posinf=0.0)))
        return written

    def to_8bit(self, encoding: Optional[str] = None) -> np.ndarray:
        """The image as the uint8 values a PNG of it stores (:func:`inei.image.encode_8bit`)."""
        return encode_8bit(self.image, encoding or self.encoding)

    def _repr_png_(self) -> bytes:
        """Inline display in Jupyter."""
        from PIL import Image

        buffer = io.BytesIO()
        Image.fromarray(self.to_8bit()).save(buffer, format="PNG")
        return buffer.getvalue()

    def term_sum(self) -> np.ndarray:
        """emission + global ambient + every light's ambient, diffuse and specular buffer."""
        total = np.zeros_like(self.image, dtype=np.float64)
        for name, buffer in self.aovs.items():
            if name == "emission" or name == "global_ambient" or name.endswith((".ambient", ".diffuse", ".specular")):
                total += buffer
        return total
