"""What :func:`inei.render` returns: the linear image, its term buffers, and saving them to files.

:class:`RenderResult` holds an image of :mod:`inei.image` and writes it through
:mod:`inei.io` (PNG, OpenEXR, NumPy), so it sits above io, at the api layer. It is a module
of its own rather than part of :mod:`inei.api` because it is plain data that needs no scene
or integrator: tools and tests build one directly (the gallery's tests do), and
:mod:`inei.api` stays the one place that turns scenes into results.
"""
from __future__ import annotations

import io
import json
import warnings
from dataclasses import dataclass, field
from pathlib import Path
from typing import Optional

import numpy as np

from .errors import InputWarning
from .image import DEFAULT_TONEMAP, EIGHT_BIT_MAX, encode_8bit, tonemap, uniform_extreme
from .io.files import atomic_write
from .io.images import write_exr, write_jpeg, write_png

EIGHT_BIT_SUFFIXES = (".png", ".jpg", ".jpeg")
IMAGE_SUFFIXES = EIGHT_BIT_SUFFIXES + (".exr", ".npy")
SETTINGS_KEY = "inei:settings"      # the PNG text chunk (and JPEG comment) holding the render settings as JSON


class ResultWarning(InputWarning):
    """A result that is probably not what was meant: a file that is all black or all clamped."""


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
    settings : dict
        The render settings it was made with (written into PNG and JPEG files).
    exposure : float
        Stops applied before the tone curve in 8-bit files (:func:`inei.image.tonemap`).
    tonemap : {"clamp", "reinhard", "aces"}
        The tone curve of 8-bit files; float files keep the linear values.
    """

    image: np.ndarray
    aovs: dict = field(default_factory=dict)
    encoding: str = "srgb"
    spp: int = 1
    interrupted: bool = False
    seconds: float = 0.0
    settings: dict = field(default_factory=dict)
    exposure: float = 0.0
    tonemap: str = DEFAULT_TONEMAP

    def metadata(self, encoding: Optional[str] = None) -> dict:
        """The settings an 8-bit file records: the render settings, spp, encoding, exposure and tone curve."""
        return {**self.settings, "spp": self.spp, "encoding": encoding or self.encoding,
                "exposure": self.exposure, "tonemap": self.tonemap}

    def display_image(self) -> np.ndarray:
        """The linear image after exposure and the tone curve: what 8-bit files encode."""
        return tonemap(self.image, self.tonemap, self.exposure)

    def save(self, path, encoding: Optional[str] = None) -> Path:
        """Write the image by suffix: ``.png`` / ``.jpg`` (8-bit, ``encoding``, exposure and tone curve,
        the settings in the file's metadata), ``.exr`` (linear float, with AOVs) or ``.npy`` (linear).

        A file that comes out all black or all clamped is written, with a :class:`ResultWarning`.
        """
        path = Path(path)
        suffix = path.suffix.lower()
        if suffix in EIGHT_BIT_SUFFIXES:
            encoding = encoding or self.encoding
            shown = self.display_image()
            _warn_if_extreme(path, encode_8bit(shown, encoding), EIGHT_BIT_MAX)
            settings = json.dumps(self.metadata(encoding), sort_keys=True)
            if suffix == ".png":
                return write_png(path, shown, encoding, text={SETTINGS_KEY: settings})
            return write_jpeg(path, shown, encoding, comment=f"{SETTINGS_KEY} {settings}")
        if suffix == ".exr":
            _warn_if_extreme(path, self.image, np.inf)
            return write_exr(path, self.image, channels=self.aovs)
        if suffix == ".npy":
            _warn_if_extreme(path, self.image, np.inf)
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
        return encode_8bit(self.display_image(), encoding or self.encoding)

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


def _warn_if_extreme(path: Path, pixels: np.ndarray, top: float) -> None:
    """Warn when every value written is 0 (all black) or ``top`` (all clamped)."""
    problem = uniform_extreme(pixels, top)
    if problem == "all black":
        warnings.warn(f"{path}: image: all black (no light reaches the camera?)", ResultWarning, stacklevel=3)
    elif problem == "all clamped":
        warnings.warn(f"{path}: image: all clamped at white (try --exposure -2 or --tonemap aces)", ResultWarning,
                      stacklevel=3)
