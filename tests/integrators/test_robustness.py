"""Extreme but accepted input renders a finite image: ior at its bounds, throughput that overflows."""
from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

import inei
from inei.limits import MAX_COLOUR, MAX_DEPTH, MAX_IOR, MAX_PIXEL_VALUE, MIN_IOR

GLASS = """
[camera]
position = [0, 0, 4]
resolution = [8, 8]

[render]
max_depth = 16

[materials.glass]
diffuse = 0
transmission = 1
ior = {ior}

[materials.wall]
diffuse = 0.5

[[lights]]
type = "point"
position = [1, 2, 3]

[[lights]]
type = "sky"
radiance = 0.5

[[objects]]
primitive = "sphere"
material = "glass"

[[objects]]
primitive = "plane"
size = 8
rotate = [90, 0, 0]
translate = [0, 0, -2]
material = "wall"
"""


def _glass_scene(tmp_path, ior):
    path = tmp_path / "glass.toml"
    path.write_text(GLASS.format(ior=ior))
    return inei.load_scene(path)


@pytest.mark.parametrize("integrator", ["path", "whitted"])
@pytest.mark.parametrize("ior", [MIN_IOR, MAX_IOR])
def test_glass_at_the_ior_bounds_renders_finite(tmp_path, integrator, ior):
    image = inei.render(_glass_scene(tmp_path, ior), integrator=integrator, spp=2).image
    assert np.all(np.isfinite(image))


@pytest.mark.parametrize("integrator, ior", [("path", 1e-300), ("whitted", 1e300)])
def test_an_ior_past_the_checks_does_not_divide_by_zero_in_the_kernels(tmp_path, integrator, ior):
    """Once a SystemError (ZeroDivisionError inside numba): η² underflowed to 0."""
    scene = _glass_scene(tmp_path, 1.5)
    glass = scene.materials["glass"]
    object.__setattr__(glass, "ior", ior)          # as a Material edited behind its checks
    image = inei.render(scene, integrator=integrator, spp=2).image
    assert np.all(np.isfinite(image))


MIRRORS = """
[camera]
position = [0, 0, 0]
look_at = [0, 0, -1]
resolution = [6, 6]

[render]
max_depth = {depth}

[materials.mirror]
diffuse = 0
ambient = 0
emission = {emission}
mirror = 1

[[objects]]
primitive = "box"
size = 4
scale = -1
material = "mirror"
"""

DIFFUSE_BOX = """
[camera]
position = [0, 0, 0]
look_at = [0, 0, -1]
resolution = [6, 6]

[render]
max_depth = {depth}

[materials.wall]
diffuse = {diffuse}

[[lights]]
type = "point"
position = [0, 1, 0]

[[objects]]
primitive = "box"
size = 4
material = "wall"
"""


def test_whitted_in_a_box_of_perfect_mirrors_sums_every_bounce(tmp_path):
    """Mirrors are fractions (MAX_REFLECTANCE = 1): each of the max_depth + 1 hits adds L_emi, nothing overflows."""
    path = tmp_path / "mirrors.toml"
    path.write_text(MIRRORS.format(depth=MAX_DEPTH, emission=MAX_COLOUR))
    image = inei.render(inei.load_scene(path), integrator="whitted", spp=1).image
    assert np.allclose(image, MAX_COLOUR * (MAX_DEPTH + 1), rtol=1e-5)


def test_an_amplifying_diffuse_box_gives_finite_pixels(tmp_path):
    """(1e6)^n overflows any float after a few dozen bounces (and inf · 0 is NaN): the last guard
    leaves finite pixels within ±MAX_PIXEL_VALUE."""
    path = tmp_path / "box.toml"
    path.write_text(DIFFUSE_BOX.format(depth=MAX_DEPTH, diffuse=MAX_COLOUR))
    image = inei.render(inei.load_scene(path), integrator="path", spp=4).image
    assert np.all(np.isfinite(image)) and np.abs(image).max() <= MAX_PIXEL_VALUE
