"""Rendering one item where a worker runs it: the scene variant, its images and buffers, and its manifest row.

Everything here runs on a worker (a local process or a Dask worker) and writes its files
into the output folder itself, atomically, so a worker that dies leaves no half-written
file; the row it returns carries each file's checksum. A worker warms the compiled kernels
once, with a tiny render of its first item, before it renders items.
"""
from __future__ import annotations

import math
import threading
import time
import warnings
from dataclasses import dataclass
from pathlib import Path
from typing import Optional

import numpy as np

from .. import api
from ..result import RenderResult
from .manifest import file_sha256
from .scenes import load_item_scene_and_description

WARM_SIZE = 4                 # pixels across the render that compiles a worker's kernels
_warmed: set = set()          # (integrator, term buffers, local buffers) this process has compiled
_warm_lock = threading.Lock()


class ItemInterrupted(RuntimeError):
    """The render of an item was stopped (Ctrl-C) before it finished; nothing was written."""


@dataclass(frozen=True)
class ItemTask:
    """What a worker needs to render one item: the item, the output folder and what to write."""

    index: int
    name: str
    key: str
    scene: str
    scene_label: str
    changes: dict
    parameters: dict
    frame: Optional[int]
    fps: Optional[float]
    output: str
    formats: tuple
    buffers: tuple
    root: Optional[str] = None      # the job's: the scene and what it names must lie inside


def warm_kernels(scene, aovs: bool = False, local_buffers: bool = False) -> None:
    """Compile (or load) the kernels ``scene`` renders with in this process, once, with a tiny render.

    One thread at a time: the first calls of the ray-tracing kernels from two threads of
    one process at once (a Dask worker with several threads) have been seen to give wrong
    pixels, and after one finished call they agree.
    """
    done_key = (scene.settings.integrator, aovs, local_buffers)
    with _warm_lock:
        if done_key in _warmed:
            return
        tiny = api.apply_overrides(scene, width=WARM_SIZE, height=WARM_SIZE)
        api.render(tiny, aovs=aovs)
        if local_buffers:
            _local_buffers(tiny)
        _warmed.add(done_key)


def warm(task: ItemTask, scene) -> None:
    """Warm the kernels of the task's integrator (and of its buffers) in this process, once."""
    local = scene.settings.integrator == "local"
    warm_kernels(scene, aovs=bool(task.buffers) and local, local_buffers=bool(task.buffers) and not local)


def geometry_buffers(result: RenderResult) -> dict:
    """``normal`` (unit, world space), ``depth`` (along the view axis, 0 where nothing is hit) and ``mask`` (1 on a surface)."""
    depth = np.asarray(result.aovs["depth"], np.float32)
    mask = np.isfinite(depth).astype(np.float32)
    return {"normal": np.nan_to_num(np.asarray(result.aovs["normal"], np.float32)),
            "depth": np.where(mask > 0, depth, 0.0).astype(np.float32), "mask": mask}


def camera_metadata(scene) -> dict:
    """The camera's pose (position, look-at, up, the 4×4 camera-to-world matrix, row-major) and pinhole intrinsics in pixels."""
    camera = scene.camera
    focal = 0.5 * camera.height / math.tan(math.radians(camera.fov) / 2.0)
    camera_to_world = np.linalg.inv(camera.view_matrix())
    return {"width": camera.width, "height": camera.height, "camera.position": list(camera.position),
            "camera.look_at": list(camera.look_at), "camera.up": list(camera.up), "camera.fov": camera.fov,
            "camera.fx": focal, "camera.fy": focal, "camera.cx": 0.5 * camera.width, "camera.cy": 0.5 * camera.height,
            "camera.to_world": [float(v) for v in camera_to_world.ravel()]}


LIGHT_FIELDS = ("direction", "position", "color", "intensity")


def light_metadata(description: dict) -> dict:
    """Each light of the scene file as it was rendered: ``light0.type``, ``light0.direction`` (unit), colour, intensity."""
    row = {}
    for k, light in enumerate(description.get("lights", [])):
        row[f"light{k}.type"] = light.get("type")
        for name in LIGHT_FIELDS:
            value = light.get(name)
            if name == "direction" and value is not None:
                value = (np.asarray(value, float) / np.linalg.norm(value)).tolist()
            elif name in ("color", "intensity") and value is None:
                value = 1.0
            elif isinstance(value, tuple):
                value = list(value)
            row[f"light{k}.{name}"] = value
    return row


def _local_buffers(scene) -> RenderResult:
    """The local model's render with term buffers, for the geometry buffers of another integrator's item."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")     # the path tracer's settings mean nothing to the local model
        return api.render(scene, aovs=True, integrator="local", spp=1)


def _plain(value):
    """Tuples as lists, NumPy scalars as Python numbers: values a manifest column can hold."""
    if isinstance(value, (tuple, list)):
        return [_plain(v) for v in value]
    if isinstance(value, np.generic):
        return value.item()
    return value


def render_item(task: ItemTask) -> dict:
    """Render one item, write its files and return its manifest row."""
    scene, description = load_item_scene_and_description(task.scene, task.changes, task.root)
    warm(task, scene)
    local = scene.settings.integrator == "local"
    started = time.perf_counter()
    result = api.render(scene, aovs=bool(task.buffers) and local)
    seconds = time.perf_counter() - started
    if result.interrupted:
        raise ItemInterrupted(f"{task.name}: interrupted")
    folder = Path(task.output)
    written = {}
    for suffix in task.formats:
        written[suffix] = result.save(folder / f"{task.name}.{suffix}")
    if task.buffers:
        geometry = result if local else _local_buffers(scene)
        for name, buffer in geometry_buffers(geometry).items():
            if name in task.buffers:
                rgb = buffer if buffer.ndim == 3 else np.repeat(buffer[..., None], 3, axis=2)
                written[name] = RenderResult(image=rgb).save(folder / f"{task.name}.{name}.exr")
    row = {"index": task.index, "item": task.name, "key": task.key, "scene": task.scene_label,
           "frame": task.frame, "time": None if task.frame is None else task.frame / task.fps}
    row |= {key: _plain(value) for key, value in task.parameters.items()}
    row |= {"integrator": scene.settings.integrator, "spp": result.spp, "render_seconds": seconds}
    row |= camera_metadata(scene)
    row |= light_metadata(description)
    for name, path in written.items():
        row[f"{name}_path"] = path.name
        row[f"{name}_sha256"] = file_sha256(path)
    return {key: _plain(value) for key, value in row.items()}
