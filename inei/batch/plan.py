"""A job's items: every combination of its sweeps, times every frame of its animation.

Each item is one render: a scene file and the keys changed in it (``set`` first, then the
sweep's values, then the animation's). Its ``key`` is a digest of exactly that, so a re-run
finds the items it has already rendered even when the job file has grown.
"""
from __future__ import annotations

import hashlib
import itertools
import json
import math
import os
import re
from dataclasses import dataclass, field
from pathlib import Path
from typing import Optional

import numpy as np

from ..errors import InputError
from ..io.inputs import resolve_inside
from .job import MAX_ITEMS, SCENE_KEY, DirectionsSpec, Job, TrackSpec
from .scenes import MissingKey, changed_description, load_item_scene, scene_description

GOLDEN_ANGLE = math.pi * (3.0 - math.sqrt(5.0))
ITEM_NAME_DIGITS = 5


@dataclass(frozen=True)
class Item:
    """One render of a job.

    Attributes
    ----------
    index : int
        Position in the job's order (sweep combinations, then frames, row-major).
    scene : Path
        The scene file.
    changes : dict of str to value
        Dotted scene keys and the values this item gives them.
    parameters : dict of str to value
        The values that vary across the job (swept and animated keys, ``scene`` when swept).
    frame : int or None
        The animation frame.
    """

    index: int
    scene: Path
    changes: dict = field(default_factory=dict)
    parameters: dict = field(default_factory=dict)
    frame: Optional[int] = None

    @property
    def name(self) -> str:
        """``item_00042``: the stem of the item's files."""
        return f"item_{self.index:0{ITEM_NAME_DIGITS}d}"

    def key(self, folder: Path) -> str:
        """SHA-256 of the scene (relative to ``folder``, the job's) and the changes: what the item renders."""
        scene = _relative(self.scene, folder)
        text = json.dumps({"scene": scene, "changes": self.changes}, sort_keys=True, default=list)
        return hashlib.sha256(text.encode()).hexdigest()


def _relative(path: Path, folder: Path) -> str:
    """``path`` relative to ``folder`` (``../teapot.toml``), POSIX-style."""
    return Path(os.path.relpath(Path(path).resolve(), Path(folder).resolve())).as_posix()


# --- values of an axis ------------------------------------------------------------------

def fibonacci_directions(count: int, pole=(0.0, 0.0, 1.0), hemisphere: bool = False) -> list[list[float]]:
    """``count`` unit vectors spread evenly over the sphere (or the hemisphere d · pole ≥ 0).

    The Fibonacci lattice: heights z_i = 1 − (2i + 1)/count (hemisphere: 1 − (i + ½)/count)
    along ``pole``, turned by the golden angle from one to the next; every point stands for
    an equal area.
    """
    w = np.asarray(pole, float) / np.linalg.norm(pole)
    helper = np.array([1.0, 0.0, 0.0]) if abs(w[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
    u = np.cross(helper, w)
    u /= np.linalg.norm(u)
    v = np.cross(w, u)
    i = np.arange(count) + 0.5
    z = 1.0 - i / count if hemisphere else 1.0 - 2.0 * i / count
    r = np.sqrt(np.clip(1.0 - z * z, 0.0, 1.0))
    phi = GOLDEN_ANGLE * np.arange(count)
    directions = (r * np.cos(phi))[:, None] * u + (r * np.sin(phi))[:, None] * v + z[:, None] * w
    return [[round(float(c), 12) for c in d] for d in directions]


def axis_values(axis) -> list:
    """The values of one swept key: a list as given, or generated directions."""
    if isinstance(axis, DirectionsSpec):
        if axis.sphere is not None:
            return fibonacci_directions(axis.sphere, axis.pole)
        return fibonacci_directions(axis.hemisphere, axis.pole, hemisphere=True)
    return list(axis)


# --- animation ----------------------------------------------------------------------------

def interpolate_keyframes(keyframes, frame: float):
    """The value at ``frame``: linear between keyframes (numbers and vectors), held before the first and after the last.

    Values that are not numbers (a material name) hold until the next keyframe.
    """
    frames = [f for f, _ in keyframes]
    if frame <= frames[0]:
        return keyframes[0][1]
    if frame >= frames[-1]:
        return keyframes[-1][1]
    k = int(np.searchsorted(frames, frame, side="right")) - 1
    (f0, a), (f1, b) = keyframes[k], keyframes[k + 1]
    t = (frame - f0) / (f1 - f0)
    try:
        mixed = (1.0 - t) * np.asarray(a, float) + t * np.asarray(b, float)
    except (TypeError, ValueError):
        return a
    return mixed.tolist() if mixed.ndim else float(mixed)


def orbit_point(point, center, axis, angle: float) -> list[float]:
    """``point`` turned by ``angle`` radians about ``axis`` through ``center`` (Rodrigues' formula)."""
    k = np.asarray(axis, float) / np.linalg.norm(axis)
    p = np.asarray(point, float) - np.asarray(center, float)
    turned = p * math.cos(angle) + np.cross(k, p) * math.sin(angle) + k * np.dot(k, p) * (1.0 - math.cos(angle))
    return (turned + np.asarray(center, float)).tolist()


def track_value(track: TrackSpec, frame: int, frames: int, start_value):
    """The animated key's value at ``frame`` of ``frames``; an orbit turns ``start_value``, the scene's own."""
    if track.keyframes is not None:
        return interpolate_keyframes(track.keyframes, frame)
    orbit = track.orbit
    return orbit_point(start_value, orbit.center, orbit.axis, math.radians(orbit.degrees) * frame / frames)


def _value_at(description: dict, key: str):
    node = description
    for part in key.split("."):
        node = node[int(part)] if isinstance(node, list) else node[part]
    return node


# --- planning -------------------------------------------------------------------------------

def _axes(job: Job) -> list[list[dict]]:
    """The sweep's axes, each a list of {key: value} steps (a zip group is one axis)."""
    sweep = job.spec.sweep
    if sweep is None:
        return []
    axes = [[{key: value} for value in axis_values(axis)] for key, axis in sweep.product.items()]
    if sweep.zip:
        columns = {key: axis_values(axis) for key, axis in sweep.zip.items()}
        lengths = {key: len(values) for key, values in columns.items()}
        if len(set(lengths.values())) > 1:
            described = ", ".join(f"{key} has {n}" for key, n in lengths.items())
            raise InputError(job.path, "sweep.zip", f"zipped lists must have one length: {described}")
        count = next(iter(lengths.values()))
        axes.append([{key: columns[key][i] for key in columns} for i in range(count)])
    return axes


def item_count(job: Job) -> int:
    """How many items the job stands for (without planning them)."""
    count = math.prod(len(axis) for axis in _axes(job))
    return count * (job.spec.animation.frames if job.spec.animation else 1)


def _field_of(job: Job, key: str) -> str:
    spec = job.spec
    if spec.sweep is not None and key in spec.sweep.product:
        return f"sweep.product.{key}"
    if spec.sweep is not None and key in spec.sweep.zip:
        return f"sweep.zip.{key}"
    if spec.animation is not None and any(track.key == key for track in spec.animation.tracks):
        return f"animation.tracks.{key}"
    return f"set.{key}"


def plan_items(job: Job, *, yes: bool = False) -> list[Item]:
    """Every item of ``job``, in order; bad keys and oversized jobs are one-line :class:`InputError` s.

    More than :data:`MAX_ITEMS` items are refused unless ``yes``.
    """
    count = item_count(job)
    if count > MAX_ITEMS and not yes:
        raise InputError(job.path, "sweep", f"{count} items is more than {MAX_ITEMS}; pass --yes to render them all")
    animation = job.spec.animation
    frames = range(animation.frames) if animation is not None else [None]
    sweep = job.spec.sweep
    scene_swept = sweep is not None and (SCENE_KEY in sweep.product or SCENE_KEY in sweep.zip)
    items = []
    for steps in itertools.product(*_axes(job), frames):
        frame = steps[-1]
        swept = {key: value for step in steps[:-1] for key, value in step.items()}
        scene = job.resolve(swept.pop(SCENE_KEY)) if SCENE_KEY in swept else job.resolve(job.spec.scene)
        changes = dict(job.spec.set) | swept
        parameters = ({SCENE_KEY: _relative(scene, job.folder)} if scene_swept else {}) | swept
        if animation is not None:
            start = None
            for track in animation.tracks:
                if track.orbit is not None and start is None:
                    start = _start_description(job, scene, changes, track.key)
                value = track_value(track, frame, animation.frames,
                                    _value_at(start, track.key) if track.orbit is not None else None)
                changes[track.key] = parameters[track.key] = value
        items.append(Item(len(items), scene, changes, parameters, frame))
    return items


def _start_description(job: Job, scene: Path, changes: dict, key: str) -> dict:
    try:
        description = changed_description(scene, changes)
        _value_at(description, key)
    except MissingKey as error:
        raise InputError(job.path, _field_of(job, key), str(error)) from None
    except (KeyError, IndexError):
        raise InputError(job.path, _field_of(job, key), "an orbit turns the scene's own value, and the scene "
                         "does not set it") from None
    return description


def check_items(job: Job, items: list[Item]) -> None:
    """Build the first item of every scene, so a key the scene schema does not know is an error before rendering.

    The error names the job file and the job's field (``sweep.product.materials.red.shininess``).
    """
    first_of_scene = {}
    for item in items:
        first_of_scene.setdefault(item.scene, item)
    for item in first_of_scene.values():
        resolve_inside(job.root, item.scene, job.path, "scene", written=_relative(item.scene, job.folder))
        if not Path(item.scene).is_file():
            raise InputError(job.path, "scene", f"scene file not found: {_relative(item.scene, job.folder)}")
        for key in item.changes:
            try:
                changed_description(item.scene, {key: item.changes[key]})
            except MissingKey as error:
                raise InputError(job.path, _field_of(job, key), str(error)) from None
        try:
            load_item_scene(item.scene, item.changes, job.root)
        except InputError as error:
            field = re.sub(r"\[(\d+)\]", r".\1", error.field or "scene")
            known = [key for key in item.changes if field == key or field.startswith(key + ".")
                     or key.startswith(field + ".")]
            where = _field_of(job, known[0]) if known else field
            raise InputError(job.path, where, f"{error.problem} (in {Path(item.scene).name})") from None
