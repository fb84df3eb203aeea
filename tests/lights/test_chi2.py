"""Chi-square tests of every light sampling routine against its own pdf.

Each case draws directions with a sampling routine and compares their histogram over a
(cos θ, φ) grid with the routine's pdf integrated over each cell (see
:mod:`tests.sampling.sampling_harness`). A routine that samples one density but reports
another (a wrong Jacobian, a missing sin θ, a lobe about the wrong axis) fails. The BSDF's
sampling routines get the same test in ``tests/materials/test_chi2.py``.
"""
from __future__ import annotations

import numpy as np
import pytest

from inei.lights import (DiskLight, EnvironmentMap, GradientSky, MeshEmitter, RectLight, SphereLight, SunLight,
                         UniformSky, pack_lights)

from tests.sampling.sampling_harness import chi_square, emitter_pdf_batch, sample_emitter_batch

SAMPLES = 400_000
UP = (0.0, 0.0, 1.0)


def _unit(v):
    v = np.asarray(v, float)
    return tuple(float(c) for c in v / np.linalg.norm(v))


REFERENCE_POINT = (0.1, -0.2, 0.0)


def _emissive_mesh():
    """Two triangles of a tilted quad above the reference point, emitting downward."""
    corners = np.array([[-0.6, -0.5, 1.2], [0.7, -0.4, 1.0], [0.6, 0.6, 1.3], [-0.5, 0.5, 1.5]])
    faces = np.array([[0, 2, 1], [0, 3, 2]])                      # clockwise seen from above: faces down
    v0 = corners[faces[:, 0]]
    triangles = np.stack([v0, corners[faces[:, 1]] - v0, corners[faces[:, 2]] - v0], axis=1).astype(np.float32)
    areas = 0.5 * np.linalg.norm(np.cross(triangles[:, 1].astype(float), triangles[:, 2].astype(float)), axis=1)
    return triangles, areas


def _envmap():
    rng = np.random.default_rng(3)
    image = rng.random((8, 16, 3)).astype(np.float32) ** 3 * 4
    image[2, 5] = 40.0     # a bright "sun" texel
    image[6, :4] = 0.0     # and a dark patch
    return EnvironmentMap(path="synthetic", intensity=1.5, rotation=30.0, image=image)


LIGHT_CASES = {
    "rect": RectLight(position=(0.2, 0.1, 1.0), normal=_unit((0.1, 0.2, -1.0)), size=(1.2, 0.7)),
    "rect two-sided, seen from behind": RectLight(position=(0.0, 0.0, 1.0), normal=(0.0, 0.3, 1.0), size=(1.0, 1.0),
                                                 two_sided=True),
    "disk": DiskLight(position=(-0.3, 0.2, 0.8), normal=_unit((0.3, 0.0, -1.0)), radius=0.6),
    "sphere": SphereLight(position=(0.4, 0.3, 1.1), radius=0.5),
    "uniform sky": UniformSky(radiance=(1.0, 0.9, 0.8)),
    "gradient sky": GradientSky(up=_unit((0.2, 0.0, 1.0))),
    "sun": SunLight(direction=_unit((0.3, -0.2, -1.0)), angular_diameter=15.0),
    "envmap": "envmap",
    "emissive mesh": "mesh",
}


@pytest.mark.slow
@pytest.mark.parametrize("name", sorted(LIGHT_CASES))
def test_light_sampling_matches_its_pdf(name):
    case = LIGHT_CASES[name]
    triangles = np.zeros((0, 3, 3), np.float32)
    triangle_emitters = np.zeros(0, np.int32)
    subdivisions, refined = 8, 128
    if case == "mesh":
        triangles, areas = _emissive_mesh()
        em = pack_lights([MeshEmitter(np.arange(2), areas, (1.0, 1.0, 1.0))])
        triangle_emitters = np.zeros(2, np.int32)
    elif case == "envmap":
        em = pack_lights([_envmap()])
        refined = 48           # texel edges everywhere: every cell is refined
    else:
        em = pack_lights([case])
    u = np.random.default_rng(7).random((SAMPLES, 2))
    directions, radiance, pdf, distance = sample_emitter_batch(em, triangles, 0, REFERENCE_POINT, UP, u)

    def density(d):
        return emitter_pdf_batch(em, triangles, triangle_emitters, 0, REFERENCE_POINT, UP, d)

    result = chi_square(directions, density, subdivisions, refined)
    assert result.passed, f"{name}: {result}"
    assert result.integral == pytest.approx(result.accepted_fraction, abs=5e-3), str(result)
    # The reported pdf of each sample is the density at its direction
    ok = np.all(np.isfinite(directions), axis=1)
    np.testing.assert_allclose(pdf[ok][:2000], density(np.ascontiguousarray(directions[ok][:2000])), rtol=1e-6)
