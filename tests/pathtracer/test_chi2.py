"""Chi-square tests of every BSDF and light sampling routine against its own pdf.

Each case draws directions with a sampling routine and compares their histogram over a
(cos θ, φ) grid with the routine's pdf integrated over each cell (see
:mod:`tests.pathtracer.sampling_harness`). A routine that samples one density but reports
another (a wrong Jacobian, a missing sin θ, a lobe about the wrong axis) fails.
"""
from __future__ import annotations


import numpy as np
import pytest

from inei.materials import pack_materials
from inei.lights import (DiskLight, EnvironmentMap, GradientSky, MeshEmitter, RectLight, SphereLight, SunLight,
                         UniformSky, pack_lights)
from inei.materials import Material

from .sampling_harness import (chi_square, emitter_pdf_batch, eval_bsdf_batch, sample_bsdf_batch,
                               sample_emitter_batch)

SAMPLES = 400_000
UP = (0.0, 0.0, 1.0)


def _unit(v):
    v = np.asarray(v, float)
    return tuple(float(c) for c in v / np.linalg.norm(v))


BSDF_CASES = {
    "lambert": (Material(diffuse=0.7), _unit((0.3, 0.2, 0.9))),
    "phong n=20": (Material(diffuse=0.0, specular=0.8, shininess=20, specular_model="phong"), _unit((0.5, 0.1, 0.8))),
    "phong n=2 grazing": (Material(diffuse=0.0, specular=0.8, shininess=2, specular_model="phong"),
                          _unit((0.95, 0.0, 0.15))),
    "blinn n=30": (Material(diffuse=0.0, specular=0.8, shininess=30, specular_model="blinn"), _unit((-0.4, 0.3, 0.8))),
    "blinn n=4 grazing": (Material(diffuse=0.0, specular=0.8, shininess=4, specular_model="blinn"),
                          _unit((0.9, 0.3, 0.1))),
    "diffuse + phong": (Material(diffuse=0.5, specular=0.3, shininess=15, specular_model="phong"), _unit((0.2, 0.6, 0.7))),
    "diffuse + blinn": (Material(diffuse=0.4, specular=0.5, shininess=40, specular_model="blinn"), _unit((0.6, -0.2, 0.7))),
    "back side": (Material(diffuse=0.6, specular=0.4, shininess=10, specular_model="blinn"), _unit((0.2, 0.3, -0.9))),
}


@pytest.mark.parametrize("name", sorted(BSDF_CASES))
def test_bsdf_sampling_matches_its_pdf(name):
    material, wo = BSDF_CASES[name]
    mats = pack_materials([material])
    u = np.random.default_rng(1).random((SAMPLES, 3))
    directions, weight, pdf, delta = sample_bsdf_batch(mats, 0, UP, UP, wo, u)
    assert not delta.any()

    def density(wi):
        return eval_bsdf_batch(mats, 0, UP, UP, wo, wi)[1]

    result = chi_square(directions, density)
    assert result.passed, f"{name}: {result}"
    # The density integrates to the fraction of samples that were kept
    assert result.integral == pytest.approx(result.accepted_fraction, abs=5e-3), str(result)


def test_bsdf_weight_is_f_cos_over_pdf():
    material = Material(diffuse=(0.5, 0.4, 0.3), specular=0.3, shininess=12, specular_model="phong")
    mats = pack_materials([material])
    wo = _unit((0.3, -0.4, 0.8))
    u = np.random.default_rng(2).random((2000, 3))
    directions, weight, pdf, _ = sample_bsdf_batch(mats, 0, UP, UP, wo, u)
    ok = np.all(np.isfinite(directions), axis=1)
    f, pdf_eval = eval_bsdf_batch(mats, 0, UP, UP, wo, np.ascontiguousarray(directions[ok]))
    np.testing.assert_allclose(pdf[ok], pdf_eval, rtol=1e-9)
    np.testing.assert_allclose(weight[ok], f * directions[ok, 2:3] / pdf_eval[:, None], rtol=1e-9)


# --- lights ---------------------------------------------------------------------------------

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
    u = np.random.default_rng(4).random((SAMPLES, 2))
    directions, radiance, pdf, distance = sample_emitter_batch(em, triangles, 0, REFERENCE_POINT, UP, u)

    def density(d):
        return emitter_pdf_batch(em, triangles, triangle_emitters, 0, REFERENCE_POINT, UP, d)

    result = chi_square(directions, density, subdivisions, refined)
    assert result.passed, f"{name}: {result}"
    assert result.integral == pytest.approx(result.accepted_fraction, abs=5e-3), str(result)
    # The reported pdf of each sample is the density at its direction
    ok = np.all(np.isfinite(directions), axis=1)
    np.testing.assert_allclose(pdf[ok][:2000], density(np.ascontiguousarray(directions[ok][:2000])), rtol=1e-6)
