"""The test room of the path, Whitted and AO tests: a floor, a ball, optional lamps and lights, as a scene file."""
from __future__ import annotations

import numba

from inei import load_scene

ROOM = """
[camera]
position = [0, 1.2, 4]
look_at = [0, 0.5, 0]
fov = 40
resolution = [{width}, {height}]

[render]
integrator = "path"
max_depth = {depth}
background = {background}

[materials.floor]
ambient = 0.1
diffuse = 0.6

[materials.ball]
ambient = 0.1
diffuse = [0.7, 0.3, 0.2]
specular = 0.4
shininess = 20

[materials.lamp]
diffuse = 0
emission = 4

{lights}

[[objects]]
primitive = "plane"
size = [6, 6]
material = "floor"

[[objects]]
primitive = "sphere"
radius = 0.5
translate = [0, 0.5, 0]
material = "ball"
{objects}
"""

LAMP = """
[[objects]]
primitive = "plane"
size = [1, 1]
rotate = [130, 0, 0]
translate = [0.8, 1.8, -1.0]
material = "lamp"
"""

POINT = """
[[lights]]
type = "point"
position = [1, 2.5, 1.5]
attenuation = "physical"
diffuse = 6
specular = 6
ambient = 0.2
"""


def scene(tmp_path, *, lights=POINT, objects="", depth=8, width=32, height=24, background=0.0, name="scene"):
    path = tmp_path / f"{name}.toml"
    path.write_text(ROOM.format(lights=lights, objects=objects, depth=depth, width=width, height=height,
                                background=background))
    return load_scene(path)


def on_one_thread(render, *args, **kwargs):
    """``render(*args, **kwargs)`` with numba's thread count at 1 (restored afterwards)."""
    threads = numba.get_num_threads()
    try:
        numba.set_num_threads(1)
        return render(*args, **kwargs)
    finally:
        numba.set_num_threads(threads)
