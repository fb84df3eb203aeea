"""An animation's frames assembled into an MP4 (H.264 through imageio-ffmpeg's own ffmpeg)."""
from __future__ import annotations

from pathlib import Path

import numpy as np
from PIL import Image

from ..io.files import atomic_write
from .job import Job
from .plan import Item

VIDEO_NAME = "animation.mp4"
MACRO_BLOCK = 16        # H.264 codes blocks of 16×16 pixels: frames are padded up to a multiple


def _imageio_ffmpeg():
    try:
        import imageio_ffmpeg
    except ImportError:
        raise RuntimeError("--video needs imageio-ffmpeg: pip install imageio-ffmpeg") from None
    return imageio_ffmpeg


def write_frames(path, frames: list[np.ndarray], fps: float) -> Path:
    """Write uint8 (H, W, 3) ``frames`` as an MP4 at ``fps`` frames per second, atomically."""
    imageio_ffmpeg = _imageio_ffmpeg()
    height, width = frames[0].shape[:2]
    path = Path(path)
    with atomic_write(path) as temp:
        writer = imageio_ffmpeg.write_frames(str(temp), (width, height), fps=fps, codec="libx264",
                                             pix_fmt_out="yuv420p", macro_block_size=MACRO_BLOCK,
                                             ffmpeg_log_level="error")
        writer.send(None)   # start the encoder
        for frame in frames:
            writer.send(np.ascontiguousarray(frame, dtype=np.uint8))
        writer.close()
    return path


def write_video(job: Job, items: list[Item], rows: dict, folder: Path) -> Path:
    """Write ``folder/animation.mp4`` from the items' PNGs in order (an item that failed is left out)."""
    if job.spec.animation is None:
        from ..errors import InputError

        raise InputError(job.path, "animation", "--video needs an [animation] in the job")
    frames = []
    for item in items:
        row = rows.get(item.index)
        if row and row.get("png_path") and (folder / row["png_path"]).is_file():
            frames.append(np.asarray(Image.open(folder / row["png_path"]).convert("RGB")))
    if not frames:
        raise RuntimeError("no frames were rendered")
    return write_frames(folder / VIDEO_NAME, frames, job.spec.animation.fps)
