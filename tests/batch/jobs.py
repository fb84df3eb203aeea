"""A tiny scene and job files written into a test's folder: 16×16 images of one sphere under one light."""
from __future__ import annotations

import textwrap
from pathlib import Path

SIZE = 16

SCENE = f"""
[camera]
position = [0, 0, 5]
fov = 30
resolution = [{SIZE}, {SIZE}]

[render]
spp = 1

[materials.red]
ambient = 0.0
diffuse = [0.8, 0.2, 0.2]
specular = 0.5
shininess = 10

[materials.blue]
diffuse = [0.2, 0.2, 0.8]

[[lights]]
type = "point"
position = [2, 2, 4]

[[objects]]
primitive = "sphere"
material = "red"
"""

# A path-traced box with an area light, for the split render.
PATH_SCENE = f"""
[camera]
position = [0, 1, 3.5]
look_at = [0, 1, 0]
fov = 45
resolution = [{SIZE}, {SIZE}]

[render]
integrator = "path"
spp = 12
max_depth = 4
seed = 7

[materials.white]
diffuse = 0.7

[materials.gold]
diffuse = [0.7, 0.5, 0.2]
specular = 0.4
shininess = 40

[[lights]]
type = "rect"
position = [0, 1.99, 0]
size = [0.6, 0.6]
normal = [0, -1, 0]
radiance = 10

[[objects]]
primitive = "plane"
material = "white"
size = [4, 4]

[[objects]]
primitive = "sphere"
material = "gold"
radius = 0.5
translate = [0, 0.5, 0]
"""


def write_scene(folder: Path, text: str = SCENE, name: str = "scene.toml") -> Path:
    path = folder / name
    path.write_text(textwrap.dedent(text))
    return path


def write_job(folder: Path, body: str, name: str = "job.toml", scene_text: str = SCENE) -> Path:
    """A job over ``scene.toml`` in ``folder``; ``body`` is the rest of the job file."""
    write_scene(folder, scene_text)
    path = folder / name
    path.write_text('scene = "scene.toml"\noutput = "out"\n' + textwrap.dedent(body))
    return path
