"""A pinhole or orthographic camera: pixels to rays.

Pixel (x, y) covers [x, x+1) × [y, y+1) in raster space, with y growing downwards (row 0
is the top of the image); a sample offset (0.5, 0.5) is the pixel centre. The camera looks
along −backward, OpenGL's eye space: right = +x, up = +y, backward = +z.

A sample at normalised device coordinates (ndc_x, ndc_y) in [−1, 1]² has the ray

    perspective    o = eye,                                  d ∝ ndc_x t a right + ndc_y t up − backward
    orthographic   o = eye + ndc_x (h/2) a right + ndc_y (h/2) up,   d = −backward

with t = tan(fov/2), a = width/height and h = ``view_height`` (glTF's 2 ymag).
"""
from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np


PROJECTIONS = ("perspective", "orthographic")


@dataclass(frozen=True)
class Camera:
    """Position, look-at point, up vector, vertical field of view (degrees) and resolution.

    ``projection = "orthographic"`` replaces the field of view by ``view_height``, the
    height of the view in scene units (its width is ``view_height`` × aspect).
    """

    position: tuple[float, float, float] = (0.0, 0.0, 5.0)
    look_at: tuple[float, float, float] = (0.0, 0.0, 0.0)
    up: tuple[float, float, float] = (0.0, 1.0, 0.0)
    fov: float = 40.0
    width: int = 512
    height: int = 512
    projection: str = "perspective"
    view_height: float = 2.0

    def __post_init__(self):
        for name in ("position", "look_at", "up"):
            value = np.asarray(getattr(self, name), dtype=float)
            if value.shape != (3,) or not np.all(np.isfinite(value)):
                raise ValueError(f"{name} must be a finite 3-vector, got {getattr(self, name)!r}")
            object.__setattr__(self, name, tuple(float(c) for c in value))
        if not 0.0 < self.fov < 180.0:
            raise ValueError(f"fov must lie in (0, 180) degrees, got {self.fov!r}")
        if self.projection not in PROJECTIONS:
            raise ValueError(f"projection must be one of {PROJECTIONS}, got {self.projection!r}")
        if not (math.isfinite(self.view_height) and self.view_height > 0):
            raise ValueError(f"view_height must be > 0, got {self.view_height!r}")
        if int(self.width) < 1 or int(self.height) < 1:
            raise ValueError(f"resolution must be positive, got {self.width}x{self.height}")
        object.__setattr__(self, "width", int(self.width))
        object.__setattr__(self, "height", int(self.height))
        forward = np.subtract(self.look_at, self.position)
        if np.linalg.norm(forward) == 0:
            raise ValueError("look_at must differ from position")
        if np.linalg.norm(np.cross(forward, self.up)) == 0:
            raise ValueError("up must not be parallel to the viewing direction")

    def with_resolution(self, width: int, height: int) -> "Camera":
        return replace(self, width=width, height=height)

    @property
    def orthographic(self) -> bool:
        return self.projection == "orthographic"

    @property
    def half_extent(self) -> tuple[float, float]:
        """Half the image plane's (width, height): at unit distance (perspective) or in scene units (orthographic)."""
        half_height = self.view_height / 2.0 if self.orthographic else self.tan_half_fov
        return half_height * self.aspect, half_height

    @property
    def aspect(self) -> float:
        return self.width / self.height

    def basis(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Orthonormal (right, up, backward) world-space axes of the camera."""
        backward = np.subtract(self.position, self.look_at)
        backward = backward / np.linalg.norm(backward)
        right = np.cross(self.up, backward)
        right = right / np.linalg.norm(right)
        up = np.cross(backward, right)
        return right, up, backward

    @property
    def tan_half_fov(self) -> float:
        return math.tan(math.radians(self.fov) / 2.0)

    def view_matrix(self) -> np.ndarray:
        """4×4 world-to-eye matrix (eye space: camera at origin looking down −z)."""
        right, up, backward = self.basis()
        rotation = np.stack([right, up, backward])
        view = np.eye(4)
        view[:3, :3] = rotation
        view[:3, 3] = -rotation @ np.asarray(self.position)
        return view

    def _image_plane_offsets(self, sample_offsets) -> np.ndarray:
        """ndc_x (w_x) right + ndc_y (w_y) up ``(S, H, W, 3)`` for each sample, (w_x, w_y) = half_extent."""
        offsets = np.asarray(sample_offsets, dtype=np.float64).reshape(-1, 2)
        right, up, _ = self.basis()
        half_width, half_height = self.half_extent
        xs = np.arange(self.width, dtype=np.float64)
        ys = np.arange(self.height, dtype=np.float64)
        planes = np.empty((len(offsets), self.height, self.width, 3))
        for s, (ox, oy) in enumerate(offsets):
            ndc_x = ((xs + ox) / self.width * 2.0 - 1.0) * half_width
            ndc_y = (1.0 - (ys + oy) / self.height * 2.0) * half_height
            planes[s] = ndc_x[None, :, None] * right + ndc_y[:, None, None] * up
        return planes

    def ray_directions(self, sample_offsets=((0.5, 0.5),)) -> np.ndarray:
        """Unit world-space directions ``(S, H, W, 3)`` through each pixel's sample offsets."""
        backward = self.basis()[2]
        if self.orthographic:
            count = np.asarray(sample_offsets, dtype=np.float64).reshape(-1, 2).shape[0]
            return np.broadcast_to(-backward, (count, self.height, self.width, 3)).copy()
        d = self._image_plane_offsets(sample_offsets) - backward
        return d / np.linalg.norm(d, axis=-1, keepdims=True)

    def ray_origins(self, sample_offsets=((0.5, 0.5),)) -> np.ndarray:
        """World-space ray origins ``(S, H, W, 3)``: the eye, or a point of the orthographic image plane."""
        if self.orthographic:
            return np.asarray(self.position) + self._image_plane_offsets(sample_offsets)
        count = np.asarray(sample_offsets, dtype=np.float64).reshape(-1, 2).shape[0]
        return np.broadcast_to(np.asarray(self.position), (count, self.height, self.width, 3)).copy()

    def project(self, points: np.ndarray) -> np.ndarray:
        """World points ``(..., 3)`` to raster coordinates ``(..., 3)``: x, y in pixels and eye depth."""
        view = self.view_matrix()
        eye = np.asarray(points) @ view[:3, :3].T + view[:3, 3]
        depth = -eye[..., 2]
        half_width, half_height = self.half_extent
        scale = np.ones_like(depth) if self.orthographic else depth
        with np.errstate(divide="ignore", invalid="ignore"):
            x = (eye[..., 0] / (scale * half_width) + 1.0) * 0.5 * self.width
            y = (1.0 - eye[..., 1] / (scale * half_height)) * 0.5 * self.height
        return np.stack([x, y, depth], axis=-1)


def stratified_offsets(samples_per_pixel: int) -> np.ndarray:
    """Sub-pixel sample offsets ``(S, 2)`` on a stratified n×m grid (n·m = spp, as square as possible)."""
    if samples_per_pixel < 1:
        raise ValueError(f"samples per pixel must be >= 1, got {samples_per_pixel}")
    columns = int(math.floor(math.sqrt(samples_per_pixel)))
    while samples_per_pixel % columns:
        columns -= 1
    rows = samples_per_pixel // columns
    gx, gy = np.meshgrid((np.arange(columns) + 0.5) / columns, (np.arange(rows) + 0.5) / rows)
    return np.stack([gx.ravel(), gy.ravel()], axis=1)
