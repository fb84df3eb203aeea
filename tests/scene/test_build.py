"""Building a scene from its file: what is refused when the file is loaded."""
from __future__ import annotations

import pytest

from inei.errors import InputError
from tests.integrators.room import scene


def test_subsurface_needs_a_closed_mesh(tmp_path):
    open_plane = """
[materials.wax]
ior = 1.4
subsurface = { albedo = 0.9, mean_free_path = 0.1 }

[[objects]]
primitive = "plane"
size = [1, 1]
translate = [0, 1, 0]
material = "wax"
"""
    with pytest.raises(InputError) as error:
        scene(tmp_path, objects=open_plane)                  # refused when the file is loaded
    assert "closed" in error.value.problem and error.value.field == "objects[2]"
    assert error.value.file.endswith("scene.toml")
