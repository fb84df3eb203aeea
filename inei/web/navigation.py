"""Moving the camera and the lights with the pointer, as changes of the scene's ``[camera]`` and ``[[lights]]``.

Orbit turns the eye about the look-at point (left-right about the camera's up vector, up-down
about its right axis, stopping short of the poles); pan moves eye and look-at point together
in the image plane, so the point under the pointer follows it; zoom moves the eye along its
line of sight. A light dragged in the image keeps its depth from the camera.
"""
from __future__ import annotations

import math

import numpy as np

from ..camera import Camera

ORBIT_RADIANS_PER_IMAGE = 2.0 * math.pi
"""A drag across the whole image width turns the eye once around."""
MAX_ELEVATION_COSINE = 0.995
"""Orbit stops where the line of sight comes this close to the up vector (the view would flip)."""
ZOOM_PER_PIXEL = 0.002
"""A wheel or drag step of one pixel moves the eye by this fraction of its distance (exponentially)."""
MIN_DISTANCE = 1e-3


def _vector(values) -> np.ndarray:
    return np.asarray(values, dtype=np.float64)


def _plain(vector) -> list:
    return [float(c) for c in vector]


def _rotated(vector: np.ndarray, axis: np.ndarray, angle: float) -> np.ndarray:
    """``vector`` turned by ``angle`` about the unit ``axis`` (Rodrigues' formula)."""
    c, s = math.cos(angle), math.sin(angle)
    return vector * c + np.cross(axis, vector) * s + axis * np.dot(axis, vector) * (1.0 - c)


def orbit(camera: Camera, dx: float, dy: float) -> dict:
    """New ``position`` for a drag of (dx, dy) pixels: right turns the view left around the object."""
    target, up = _vector(camera.look_at), _vector(camera.up) / np.linalg.norm(camera.up)
    offset = _vector(camera.position) - target
    right = camera.basis()[0]
    per_pixel = ORBIT_RADIANS_PER_IMAGE / camera.width
    turned = _rotated(offset, up, -dx * per_pixel)
    tilted = _rotated(turned, right if np.dot(right, right) else up, -dy * per_pixel)
    if abs(np.dot(tilted, up)) <= MAX_ELEVATION_COSINE * np.linalg.norm(tilted):
        turned = tilted
    return {"position": _plain(target + turned)}


def _world_per_pixel(camera: Camera) -> float:
    """Scene units per pixel in the plane of the look-at point."""
    if camera.orthographic:
        return camera.view_height / camera.height
    distance = np.linalg.norm(_vector(camera.position) - _vector(camera.look_at))
    return 2.0 * distance * camera.tan_half_fov / camera.height


def pan(camera: Camera, dx: float, dy: float) -> dict:
    """New ``position`` and ``look_at`` for a drag of (dx, dy) pixels: the scene follows the pointer."""
    right, up, _ = camera.basis()
    shift = (-dx * right + dy * up) * _world_per_pixel(camera)
    return {"position": _plain(_vector(camera.position) + shift), "look_at": _plain(_vector(camera.look_at) + shift)}


def zoom(camera: Camera, dx: float, dy: float) -> dict:
    """New ``position`` (perspective) or ``view_height`` (orthographic): positive ``dy`` moves away."""
    factor = math.exp(max(min(dy * ZOOM_PER_PIXEL, 5.0), -5.0))
    if camera.orthographic:
        return {"view_height": float(camera.view_height * factor)}
    target = _vector(camera.look_at)
    offset = _vector(camera.position) - target
    distance = max(np.linalg.norm(offset) * factor, MIN_DISTANCE)
    return {"position": _plain(target + offset / np.linalg.norm(offset) * distance)}


CAMERA_MOVES = {"orbit": orbit, "pan": pan, "zoom": zoom}


def under_pixel(camera: Camera, x: float, y: float, point) -> list:
    """The point under pixel (x, y) at the depth of ``point`` along the camera's view axis."""
    right, up, backward = camera.basis()
    half_width, half_height = camera.half_extent
    ndc_x = (x / camera.width * 2.0 - 1.0) * half_width
    ndc_y = (1.0 - y / camera.height * 2.0) * half_height
    eye = _vector(camera.position)
    depth = max(float(np.dot(eye - _vector(point), backward)), MIN_DISTANCE)
    if camera.orthographic:
        return _plain(eye + ndc_x * right + ndc_y * up - depth * backward)
    return _plain(eye + depth * (ndc_x * right + ndc_y * up - backward))
