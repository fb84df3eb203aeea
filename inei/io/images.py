"""Image files: read any supported image as linear float RGB, write PNG and OpenEXR.

Images in memory are float arrays of shape (H, W, 3) (or (H, W) for one channel), linear
values, row 0 at the top (:mod:`inei.image`, which also owns the 8-bit encoding that PNG
files store). Writers are atomic (:func:`inei.io.files.atomic_write`).

Readers are registered by suffix in :data:`READERS`:

=========  =========================================================================
suffix     reader
=========  =========================================================================
``.png``   8- and 16-bit PNG; values as stored / (2^bits - 1), sRGB-decoded only
           when asked (``srgb=True``)
``.jpg``   through Pillow, like 8-bit PNG
``.exr``   OpenEXR (3.x Python API), channels R, G, B (or Y), any pixel type
``.npy``   a NumPy array (H, W), (H, W, 3) or (H, W, 4), taken as is
=========  =========================================================================

Alpha is dropped and one grey channel is repeated into R, G and B.

Readers refuse what is not a regular file, check the decoded size against the memory
budget (:func:`inei.budget.require`) before decoding, and turn a library's complaint
about a corrupt file into one line (OpenEXR's own output on the terminal is caught).
"""
from __future__ import annotations

import io
import os
import re
import struct
import sys
import tempfile
import zlib
from contextlib import contextmanager, redirect_stderr, redirect_stdout
from pathlib import Path
from typing import Callable, Iterator

import numpy as np

from ..errors import InputError
from ..image import EIGHT_BIT_MAX, encode_8bit, srgb_decode
from ..budget import require
from .files import atomic_write
from .inputs import check_input_file, read_input_bytes

PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"
PNG_CHANNELS_BY_COLOUR_TYPE = {0: 1, 2: 3, 4: 2, 6: 4}  # grey, RGB, grey+alpha, RGBA
SIXTEEN_BIT_MAX = 65535

RGB_CHANNELS = ("R", "G", "B")
EXR_COMPRESSION_NAME = "ZIP_COMPRESSION"
EXR_ERROR_CODE = re.compile(r"EXR_ERR_[A-Z_]+")
DECODED_BYTES_PER_SAMPLE = 16  # a float64 per channel sample while decoding, and the float32 result
JPEG_QUALITY = 95          # Pillow's scale of 1 … 95; 95 keeps the lecture's smooth gradients free of blocks


# --- writers ---------------------------------------------------------------------------

def _check_image(image, name: str = "image") -> np.ndarray:
    array = np.asarray(image)
    if array.ndim == 2 or (array.ndim == 3 and array.shape[2] in (1, 3, 4)):
        if array.shape[0] == 0 or array.shape[1] == 0:
            raise ValueError(f"{name} must not be empty, got shape {array.shape}")
        return array
    raise ValueError(f"{name} must have shape (H, W), (H, W, 3) or (H, W, 4), got {array.shape}")


def write_png(path: str | os.PathLike, image: np.ndarray, encoding: str = "srgb",
              text: dict[str, str] | None = None) -> Path:
    """Write a linear float image as an 8-bit PNG, atomically.

    Parameters
    ----------
    path : str or PathLike
        Destination file.
    image : (H, W), (H, W, 3) or (H, W, 4) float
        Linear values; 1.0 is full white. Values outside [0, 1] are clipped.
    encoding : {"srgb", "clamp"}
        ``"srgb"`` applies the IEC 61966-2-1 transfer function (for display);
        ``"clamp"`` stores round(x 255) of the clipped value unchanged.
    text : dict of str to str, optional
        PNG text chunks (``tEXt``/``iTXt``), e.g. the render settings.

    Returns
    -------
    Path
        ``path``.
    """
    from PIL import Image, PngImagePlugin

    array = _check_image(image)
    if array.ndim == 3 and array.shape[2] == 1:
        array = array[..., 0]
    pixels = encode_8bit(array, encoding)
    info = PngImagePlugin.PngInfo()
    for key, value in (text or {}).items():
        info.add_itxt(key, value)
    path = Path(path)
    with atomic_write(path) as temp:
        Image.fromarray(pixels).save(temp, format="PNG", pnginfo=info)
    return path


def write_jpeg(path: str | os.PathLike, image: np.ndarray, encoding: str = "srgb",
               comment: str | None = None) -> Path:
    """Write a linear float image as an 8-bit JPEG (quality :data:`JPEG_QUALITY`), atomically.

    Parameters are those of :func:`write_png`; alpha is dropped, and ``comment`` goes into the
    JPEG's COM segment.
    """
    from PIL import Image

    array = _check_image(image)
    if array.ndim == 3 and array.shape[2] == 4:
        array = array[..., :3]
    if array.ndim == 3 and array.shape[2] == 1:
        array = array[..., 0]
    pixels = encode_8bit(array, encoding)
    path = Path(path)
    with atomic_write(path) as temp:
        Image.fromarray(pixels).save(temp, format="JPEG", quality=JPEG_QUALITY,
                                     comment=(comment or "").encode("utf-8"))
    return path


def write_exr(
    path: str | os.PathLike,
    image: np.ndarray,
    channels: dict[str, np.ndarray] | None = None,
) -> Path:
    """Write a linear float RGB image (and extra layers) as an OpenEXR file, atomically.

    Parameters
    ----------
    path : str or PathLike
        Destination file.
    image : (H, W, 3) float
        Linear RGB, stored as float32 channels R, G, B.
    channels : dict of str to (H, W) float, optional
        Extra layers (AOVs) stored as float32 under their names (``"depth"``,
        ``"normal.X"``). An (H, W, 3) value is stored as ``name.R``, ``name.G``, ``name.B``.

    Returns
    -------
    Path
        ``path``.
    """
    import OpenEXR

    rgb = np.asarray(image, dtype=np.float32)
    if rgb.ndim != 3 or rgb.shape[2] != 3:
        raise ValueError(f"image must have shape (H, W, 3), got {rgb.shape}")
    height, width = rgb.shape[:2]
    pixels: dict[str, np.ndarray] = {"RGB": np.ascontiguousarray(rgb)}
    for name, layer in (channels or {}).items():
        layer = np.asarray(layer, dtype=np.float32)
        if name in RGB_CHANNELS or name == "RGB":
            raise ValueError(f"channel name {name!r} is taken by the RGB image")
        if layer.shape == (height, width):
            pixels[name] = np.ascontiguousarray(layer)
        elif layer.shape == (height, width, 3):
            for c, suffix in enumerate(RGB_CHANNELS):
                pixels[f"{name}.{suffix}"] = np.ascontiguousarray(layer[..., c])
        else:
            raise ValueError(
                f"channel {name!r} must have shape {(height, width)} or {(height, width, 3)}, "
                f"got {layer.shape}"
            )
    header = {
        "compression": getattr(OpenEXR, EXR_COMPRESSION_NAME),
        "type": OpenEXR.scanlineimage,
    }
    path = Path(path)
    with atomic_write(path) as temp:
        OpenEXR.File(header, pixels).write(str(temp))
    return path


# --- readers ---------------------------------------------------------------------------

def _as_rgb(array: np.ndarray, path: Path) -> np.ndarray:
    """(H, W), (H, W, 1..4) to float32 (H, W, 3): grey repeated, alpha dropped."""
    if array.ndim == 2:
        array = array[..., None]
    if array.ndim != 3 or array.shape[2] not in (1, 2, 3, 4) or 0 in array.shape:
        raise InputError(path, "image", f"expected an (H, W), (H, W, 3) or (H, W, 4) image, got shape {array.shape}")
    if array.shape[2] in (1, 2):  # grey, grey + alpha
        array = np.repeat(array[..., :1], 3, axis=2)
    return np.ascontiguousarray(array[..., :3], dtype=np.float32)


def _png_header(path: Path) -> tuple[int, int, int, int, int]:
    """(width, height, bit depth, colour type, interlace) from a PNG's IHDR chunk."""
    check_input_file(path, "image")
    with open(path, "rb") as file:
        head = file.read(len(PNG_SIGNATURE) + 8 + 13)
    if len(head) < len(PNG_SIGNATURE) + 8 + 13 or not head.startswith(PNG_SIGNATURE) or head[12:16] != b"IHDR":
        raise InputError(path, "image", "not a PNG file")
    width, height, depth, colour_type, _, _, interlace = struct.unpack(">IIBBBBB", head[16:29])
    return width, height, depth, colour_type, interlace


def _unfilter_rows_kernel():
    """Compile (once, cached) the PNG scanline unfilter; it is sequential along each row."""
    from numba import njit

    @njit(cache=True)
    def unfilter(rows, bpp):
        # rows: (H, 1 + stride) uint8, each row its filter type byte then filtered bytes
        height = rows.shape[0]
        stride = rows.shape[1] - 1
        out = np.zeros((height, stride), np.uint8)
        for y in range(height):
            kind = rows[y, 0]
            if kind > 4:
                return out, y
            for i in range(stride):
                a = np.int32(out[y, i - bpp]) if i >= bpp else np.int32(0)  # left
                b = np.int32(out[y - 1, i]) if y > 0 else np.int32(0)  # up
                c = np.int32(out[y - 1, i - bpp]) if (y > 0 and i >= bpp) else np.int32(0)
                if kind == 0:
                    predictor = 0
                elif kind == 1:
                    predictor = a
                elif kind == 2:
                    predictor = b
                elif kind == 3:
                    predictor = (a + b) // 2
                else:  # Paeth
                    p = a + b - c
                    pa, pb, pc = abs(p - a), abs(p - b), abs(p - c)
                    if pa <= pb and pa <= pc:
                        predictor = a
                    elif pb <= pc:
                        predictor = b
                    else:
                        predictor = c
                out[y, i] = (np.int32(rows[y, 1 + i]) + predictor) & 255
        return out, -1

    return unfilter


_UNFILTER = None


def _read_png16(path: Path, width: int, height: int, colour_type: int, interlace: int) -> np.ndarray:
    """A 16-bit PNG as uint16 (H, W, C): Pillow keeps only 8 bits of 16-bit colour PNGs."""
    global _UNFILTER
    if interlace:
        raise InputError(path, "image", "interlaced 16-bit PNG is not supported")
    if colour_type not in PNG_CHANNELS_BY_COLOUR_TYPE:
        raise InputError(path, "image", f"16-bit PNG with colour type {colour_type} is not valid")
    n_channels = PNG_CHANNELS_BY_COLOUR_TYPE[colour_type]
    require(width * height * n_channels * (2 + DECODED_BYTES_PER_SAMPLE), f"a {width} x {height} PNG image",
            path, "image")
    data = read_input_bytes(path, "image")
    compressed = bytearray()
    position = len(PNG_SIGNATURE)
    while position + 8 <= len(data):
        length, kind = struct.unpack(">I4s", data[position:position + 8])
        if kind == b"IDAT":
            compressed += data[position + 8:position + 8 + length]
        elif kind == b"IEND":
            break
        position += 12 + length
    bpp = 2 * n_channels
    stride = width * bpp
    try:  # no more than the header promises, however well the data compresses
        raw = zlib.decompressobj().decompress(bytes(compressed), height * (stride + 1))
    except zlib.error as error:
        raise InputError(path, "image", f"corrupt PNG data: {error}") from None
    if len(raw) < height * (stride + 1):
        raise InputError(path, "image", "PNG data is shorter than its header says")
    rows = np.frombuffer(raw, np.uint8, count=height * (stride + 1)).reshape(height, stride + 1)
    if _UNFILTER is None:
        _UNFILTER = _unfilter_rows_kernel()
    unfiltered, bad_row = _UNFILTER(rows, bpp)
    if bad_row >= 0:
        raise InputError(path, "image", f"unknown PNG filter type on row {bad_row}")
    return unfiltered.view(">u2").reshape(height, width, n_channels)


def _read_png(path: Path, *, srgb: bool = False) -> np.ndarray:
    width, height, depth, colour_type, interlace = _png_header(path)
    if depth == 16:
        values = _read_png16(path, width, height, colour_type, interlace) / SIXTEEN_BIT_MAX
        return _decode(_as_rgb(values, path), srgb)
    return _read_pillow(path, srgb=srgb)


def _read_pillow(path: Path, *, srgb: bool = False) -> np.ndarray:
    from PIL import Image, UnidentifiedImageError

    check_input_file(path, "image")
    try:
        with Image.open(path) as image:
            width, height = image.size
            require(width * height * len(RGB_CHANNELS) * DECODED_BYTES_PER_SAMPLE, f"a {width} x {height} image",
                    path, "image")
            if image.mode in ("I;16", "I;16B", "I;16L"):
                values = np.asarray(image, dtype=np.float64) / SIXTEEN_BIT_MAX
            else:
                if image.mode not in ("L", "LA", "RGB", "RGBA"):
                    image = image.convert("RGBA" if "transparency" in image.info or "A" in image.mode else "RGB")
                values = np.asarray(image, dtype=np.float64) / EIGHT_BIT_MAX
    except Image.DecompressionBombError:
        raise InputError(path, "image", "more pixels than Pillow's decompression-bomb limit allows") from None
    except UnidentifiedImageError:
        raise InputError(path, "image", "not an image file that Pillow can read") from None
    except (OSError, ValueError, SyntaxError) as error:  # truncated or corrupt data
        raise InputError(path, "image", f"corrupt image: {_one_line(error, path)}") from None
    return _decode(_as_rgb(values, path), srgb)


def _one_line(error: BaseException, path: Path) -> str:
    """A library's error as one short line, without the file name it may repeat."""
    lines = str(error).replace(str(path), "the file").strip().splitlines()
    return lines[0][:120] if lines else type(error).__name__


def _decode(rgb: np.ndarray, srgb: bool) -> np.ndarray:
    return srgb_decode(rgb).astype(np.float32) if srgb else rgb


@contextmanager
def _captured_native_output() -> Iterator[list]:
    """Catch what a library prints (file descriptors 1 and 2, and ``sys.stdout``/``stderr``).

    Yields a list that receives the text when the block ends.
    """
    captured: list = []
    sys.stdout.flush()
    sys.stderr.flush()
    saved = [os.dup(1), os.dup(2)]
    python_text = io.StringIO()
    with tempfile.TemporaryFile() as sink:
        try:
            os.dup2(sink.fileno(), 1)
            os.dup2(sink.fileno(), 2)
            with redirect_stdout(python_text), redirect_stderr(python_text):
                yield captured
        finally:
            os.dup2(saved[0], 1)
            os.dup2(saved[1], 2)
            for descriptor in saved:
                os.close(descriptor)
            sink.seek(0)
            captured.append(sink.read().decode("utf-8", errors="replace") + python_text.getvalue())


def _exr_problem(error: BaseException, native: str, path: Path) -> str:
    """One line for a corrupt EXR: OpenEXR's error code if it printed one, else its exception."""
    code = EXR_ERROR_CODE.search(native)
    if code:
        return f"corrupt OpenEXR file ({code.group()})"
    if isinstance(error, UnicodeDecodeError):
        return "corrupt OpenEXR header (an attribute that is not text)"
    if str(path) in str(error):  # "Unable to open '<path>' for read", "Invalid or missing attribute ..."
        return "not an OpenEXR file, or its header is corrupt"
    return f"cannot read OpenEXR file: {_one_line(error, path)}"


def _read_exr(path: Path, *, srgb: bool = False) -> np.ndarray:
    import OpenEXR

    check_input_file(path, "image")
    native = []
    try:
        with _captured_native_output() as native:
            header = OpenEXR.File(str(path), header_only=True).header()
            low, high = (np.asarray(corner, dtype=np.int64) for corner in header["dataWindow"])
            width, height = (high - low + 1).tolist()
            samples = width * height * max(len(header.get("channels", ())), 1)
            require(samples * DECODED_BYTES_PER_SAMPLE, f"a {width} x {height} OpenEXR image", path, "image")
            channels = OpenEXR.File(str(path), separate_channels=True).channels()
    except InputError:
        raise
    except Exception as error:  # the binding raises plain Exception subclasses
        raise InputError(path, "image", _exr_problem(error, "".join(native), path)) from None
    if all(name in channels for name in RGB_CHANNELS):
        planes = [channels[name].pixels for name in RGB_CHANNELS]
    elif "Y" in channels:
        planes = [channels["Y"].pixels] * 3
    else:
        raise InputError(path, "image", f"no R, G, B or Y channel (has {sorted(channels)})")
    return _as_rgb(np.stack(planes, axis=2).astype(np.float32), path)


def _read_npy(path: Path, *, srgb: bool = False) -> np.ndarray:
    check_input_file(path, "image")
    try:
        array = np.load(path, allow_pickle=False, mmap_mode="r")  # the header only, until used
    except (ValueError, OSError, EOFError) as error:
        raise InputError(path, "image", f"cannot read NumPy file: {_one_line(error, path)}") from None
    if not np.issubdtype(array.dtype, np.number):
        raise InputError(path, "image", f"expected numbers, got dtype {array.dtype}")
    require(array.size * DECODED_BYTES_PER_SAMPLE, f"a {array.shape} NumPy image", path, "image")
    return _as_rgb(array.astype(np.float32), path)


READERS: dict[str, Callable[..., np.ndarray]] = {
    ".png": _read_png,
    ".jpg": _read_pillow,
    ".jpeg": _read_pillow,
    ".exr": _read_exr,
    ".npy": _read_npy,
}


def read_image(path: str | os.PathLike, *, srgb: bool = False) -> np.ndarray:
    """Read an image file as float32 (H, W, 3), row 0 at the top.

    Parameters
    ----------
    path : str or PathLike
        A ``.png``, ``.jpg``, ``.exr`` or ``.npy`` file (see :data:`READERS`).
    srgb : bool
        For integer formats (PNG, JPEG) only: decode the stored values with the sRGB
        transfer function. By default values are taken as stored, divided by 255 (or
        65535 for 16-bit PNG). EXR and NPY files are read as they are.

    Raises
    ------
    InputError
        Missing file, unknown suffix or unreadable contents.
    """
    path = Path(path)
    reader = READERS.get(path.suffix.lower())
    if reader is None:
        raise InputError(path, "image", f"unknown image format {path.suffix!r}; expected one of {sorted(READERS)}")
    check_input_file(path, "image")
    return reader(path, srgb=srgb)
