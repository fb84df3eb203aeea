"""Conformance of the ``opengl`` convention against real OpenGL: Mesa's fixed-function lighting.

The oracle, ``tests/oracles/mesa_lighting.py``, runs in a subprocess under
``PYOPENGL_PLATFORM=osmesa`` (so that choice never reaches tests that use EGL in this
process). It lights vertices with Mesa's fixed-function pipeline and reads the lit colours
back with ``glRenderMode(GL_FEEDBACK)`` / ``GL_3D_COLOR``, vertex colour clamping off via
``glClampColor(GL_CLAMP_VERTEX_COLOR, GL_FALSE)``. Modelview is the identity, so eye space is
world space: the eye sits at the origin looking down −z, and the infinite viewer of
``GL_LIGHT_MODEL_LOCAL_VIEWER = false`` is inei's ``viewer_direction = (0, 0, 1)``.

Every case is randomised from a fixed seed and compared with
``inei.shading.shade(..., convention="opengl")`` within ``TOLERANCE``, absolute for values up
to 1 and relative above.

What feedback cannot show, and how it is tested instead:

* Separate specular colour: ``GL_3D_COLOR`` reports the primary colour only (the secondary is
  added at rasterisation), so feedback is compared with the primary terms, and the full colour
  sum is read from 1-pixel points rendered into OSMesa's float RGBA framebuffer.
* Two-sided lighting: feedback of triangles reports, for a polygon facing away in window
  space, its back colour (lit with the flipped normal and the ``GL_BACK`` material).

Known Mesa bug, left out of the random cases: with shininess exactly 0 and any light that is
attenuated (coefficients other than (1, 0, 0)) or a spot light (cutoff other than 180°), Mesa
22.3's fixed-function program (``ffvertex_prog.c``) never loads the shininess into the LIT
instruction's exponent, which then holds N·L, so the specular factor is (N·L)^(N·L) instead of
(N·H)^0 = 1. ``test_mesa_shininess_zero_bug_is_still_there`` pins the behaviour down, so the
exclusion can be lifted once Mesa is fixed. See docs/conventions.md.

Set ``INEI_SKIP_MESA=1`` to skip when OSMesa is missing; otherwise a missing OSMesa fails.
"""
from __future__ import annotations

import json
import os
import subprocess
import sys
from dataclasses import dataclass, field
from typing import Optional

import numpy as np
import pytest

from inei import DirectionalLight, Material, PointLight, SpotLight
from inei.shading import shade, terms
from tests.paths import ROOT

pytestmark = [pytest.mark.oracle, pytest.mark.slow]  # slow: one Mesa run for the whole module, 10–25 s

ORACLE = ROOT / "tests" / "oracles" / "mesa_lighting.py"
SEED = 20240531
# |mesa - inei| <= TOLERANCE * max(1, |inei|)
TOLERANCE = 1e-5
# The 8-bit cross-check rounds to 1/255: half a step, plus the float tolerance.
EIGHT_BIT_TOLERANCE = 0.5 / 255 + TOLERANCE
MAX_LIGHTS = 8
MAX_SHININESS = 128.0
MAX_SPOT_EXPONENT = 128.0
POINTS_PER_CASE = 48
# Inputs closer than this to a discontinuity of the equation (N·L = 0 for the f rule and the
# diffuse kink, −L·L_dir = cos cutoff for the spot cone) are redrawn: float32 in Mesa and
# float64 here may fall on different sides of it.
DISCONTINUITY_MARGIN = 1e-3
MIN_LIGHT_DISTANCE = 0.5
# Eye-space region of the shaded points: inside the oracle's view volume, in front of the eye.
POINT_BOX = (np.array([-3.0, -3.0, -8.0]), np.array([3.0, 3.0, -1.0]))
LIGHT_BOX = (np.array([-6.0, -6.0, -9.0]), np.array([6.0, 6.0, 4.0]))
NO_ATTENUATION = (1.0, 0.0, 0.0)


# --- cases ------------------------------------------------------------------------------

@dataclass
class Case:
    """One oracle run: a material, lights, a light model and the vertices they light."""

    family: str
    material: Material
    lights: list
    points: np.ndarray
    normals: np.ndarray
    global_ambient: tuple = (0.0, 0.0, 0.0)
    local_viewer: bool = True
    two_sided: bool = False
    clamp: bool = False
    separate_specular: bool = False
    primitive: str = "points"
    readback: str = "feedback"
    back_facing: Optional[np.ndarray] = None
    # "total" (what the colour buffer holds) or "primary" (what feedback holds under
    # separate specular); "mesa_shininess_zero_bug" emulates the bug.
    expect: str = "total"
    # Per-vertex RGBA Mesa reported, and feedback's window coordinates, filled in by the fixture.
    result: Optional[np.ndarray] = field(default=None, repr=False)
    window: Optional[np.ndarray] = field(default=None, repr=False)

    @property
    def tolerance(self) -> float:
        return EIGHT_BIT_TOLERANCE if self.readback == "pixels8" else TOLERANCE

    def shading_arguments(self) -> dict:
        return dict(global_ambient=self.global_ambient, convention="opengl",
                    local_viewer=self.local_viewer,
                    viewer_direction=None if self.local_viewer else (0.0, 0.0, 1.0),
                    two_sided=self.two_sided, back_facing=self.back_facing, clamp=self.clamp,
                    separate_specular=self.separate_specular)

    def expected(self) -> np.ndarray:
        """inei's colours for the vertices, (n, 3)."""
        if self.expect == "total":
            return shade(self.points, self.normals, (0.0, 0.0, 0.0), self.material, self.lights,
                         **self.shading_arguments())
        shading = terms(self.points, self.normals, (0.0, 0.0, 0.0), self.material, self.lights,
                        **self.shading_arguments())
        primary = shading.primary()
        return np.clip(primary, 0.0, 1.0) if self.clamp else primary

    def gl(self) -> dict:
        """The case in OpenGL's terms, for the oracle."""
        return dict(lights=[gl_light(light) for light in self.lights],
                    front=gl_material(self.material),
                    back=None if self.material.back is None else gl_material(self.material.back),
                    global_ambient=rgba(self.global_ambient), local_viewer=self.local_viewer,
                    two_side=self.two_sided, separate_specular=self.separate_specular,
                    clamp=self.clamp, primitive=self.primitive, readback=self.readback,
                    positions=self.points.tolist(), normals=self.normals.tolist())


def rgba(rgb) -> list:
    return [float(c) for c in rgb] + [1.0]


def gl_light(light) -> dict:
    """glLight parameters of an inei light (eye space = world space)."""
    spot_direction, spot_exponent, spot_cutoff = [0.0, 0.0, -1.0], 0.0, 180.0
    if isinstance(light, DirectionalLight):
        # direction is the way the light travels; GL's w = 0 position points toward the light.
        position = [-c for c in light.direction] + [0.0]
        attenuation = NO_ATTENUATION
    else:
        position = list(light.position) + [1.0]
        attenuation = light.attenuation
    if isinstance(light, SpotLight):
        spot_direction = list(light.direction)
        spot_exponent, spot_cutoff = light.spot_exponent, light.spot_cutoff
    return dict(position=position, ambient=rgba(light.ambient), diffuse=rgba(light.diffuse),
                specular=rgba(light.specular), spot_direction=spot_direction,
                spot_exponent=spot_exponent, spot_cutoff=spot_cutoff, attenuation=list(attenuation))


def gl_material(material: Material) -> dict:
    return dict(ambient=rgba(material.ambient), diffuse=rgba(material.diffuse),
                specular=rgba(material.specular), emission=rgba(material.emission),
                shininess=material.shininess)


class CaseMaker:
    """Random lights, materials and vertices from one seeded generator."""

    def __init__(self, seed: int):
        self.rng = np.random.default_rng(seed)

    def uniform(self, low, high, size=None):
        return self.rng.uniform(low, high, size)

    def unit(self, count: int) -> np.ndarray:
        v = self.rng.normal(size=(count, 3))
        return v / np.linalg.norm(v, axis=-1, keepdims=True)

    def colour(self, high=1.0) -> tuple:
        return tuple(self.uniform(0.0, high, 3))

    def points(self, count: int) -> np.ndarray:
        return self.uniform(*POINT_BOX, size=(count, 3))

    def shininess(self, allow_zero: bool) -> float:
        choice = self.rng.integers(6)
        if choice == 0 and allow_zero:
            return 0.0
        if choice == 1:
            return float(self.rng.integers(1, 129))
        if choice == 2:
            return MAX_SHININESS
        return float(self.uniform(0.0, MAX_SHININESS))

    def material(self, allow_zero_shininess: bool = True, back: bool = False) -> Material:
        material = Material(ambient=self.colour(), diffuse=self.colour(), specular=self.colour(),
                            shininess=self.shininess(allow_zero_shininess), emission=self.colour(0.3))
        if back:
            material = material.with_(back=self.material(allow_zero_shininess))
        return material

    def attenuation(self) -> tuple:
        choice = self.rng.integers(5)
        if choice == 0:
            return NO_ATTENUATION
        if choice == 1:
            return (0.0, 1.0, 0.0)  # the "inverse" preset
        if choice == 2:
            return (0.0, 0.0, 1.0)  # the "physical" preset
        return (float(self.uniform(0.2, 1.5)), float(self.uniform(0.0, 0.5)), float(self.uniform(0.0, 0.2)))

    def light_position(self, points: np.ndarray) -> np.ndarray:
        while True:
            position = self.uniform(*LIGHT_BOX)
            if np.min(np.linalg.norm(points - position, axis=-1)) > MIN_LIGHT_DISTANCE:
                return position

    def light(self, kind: str, points: np.ndarray):
        colours = dict(ambient=self.colour(0.5), diffuse=self.colour(1.2), specular=self.colour(1.2))
        if kind == "directional":
            return DirectionalLight(direction=tuple(self.unit(1)[0]), **colours)
        position = self.light_position(points)
        if kind == "point":
            return PointLight(position=tuple(position), attenuation=self.attenuation(), **colours)
        # Aim the spot near the points so that the cone catches some of them.
        target = points[self.rng.integers(len(points))]
        axis = target - position
        axis = axis / np.linalg.norm(axis) + 0.3 * self.unit(1)[0]
        cutoff = NO_CUTOFF if self.rng.random() < 0.25 else float(self.uniform(0.0, 90.0))
        exponent = 0.0 if self.rng.random() < 0.15 else float(self.uniform(0.0, MAX_SPOT_EXPONENT))
        return SpotLight(position=tuple(position), direction=tuple(axis), spot_exponent=exponent,
                         spot_cutoff=cutoff, attenuation=self.attenuation(), **colours)

    def lights(self, kinds: list[str], points: np.ndarray) -> list:
        return [self.light(kind, points) for kind in kinds]

    def random_kinds(self, count: int) -> list[str]:
        return list(self.rng.choice(LIGHT_KINDS, size=count))


NO_CUTOFF = 180.0
LIGHT_KINDS = ("directional", "point", "spot")


def is_attenuated_or_spot(light) -> bool:
    """The lights that trigger Mesa's shininess-0 bug."""
    if isinstance(light, DirectionalLight):
        return False
    if isinstance(light, SpotLight) and light.spot_cutoff != NO_CUTOFF:
        return True
    return tuple(light.attenuation) != NO_ATTENUATION


def to_light_directions(light, points: np.ndarray) -> np.ndarray:
    if isinstance(light, DirectionalLight):
        return np.broadcast_to(-np.asarray(light.direction), points.shape)
    offset = np.asarray(light.position) - points
    return offset / np.linalg.norm(offset, axis=-1, keepdims=True)


def away_from_discontinuities(lights: list, points: np.ndarray, normals: np.ndarray,
                              flipped: Optional[np.ndarray] = None) -> np.ndarray:
    """Which vertices are safely away from N·L = 0 and from every spot cone's edge."""
    if flipped is not None:
        normals = np.where(flipped[:, None], -normals, normals)
    safe = np.ones(len(points), dtype=bool)
    for light in lights:
        to_light = to_light_directions(light, points)
        safe &= np.abs(np.sum(normals * to_light, axis=-1)) > DISCONTINUITY_MARGIN
        if isinstance(light, SpotLight) and light.spot_cutoff != NO_CUTOFF:
            cos_to_axis = -np.sum(to_light * np.asarray(light.direction), axis=-1)
            safe &= np.abs(cos_to_axis - light.cos_cutoff) > DISCONTINUITY_MARGIN
    return safe


def point_case(maker: CaseMaker, family: str, kinds: list[str], *, count=POINTS_PER_CASE,
               **settings) -> Case:
    """Random points with random unit normals, lit by lights of the given kinds."""
    points = maker.points(count)
    lights = maker.lights(kinds, points)
    allow_zero = not any(is_attenuated_or_spot(light) for light in lights)
    material = maker.material(allow_zero_shininess=allow_zero)
    normals = maker.unit(count)
    safe = away_from_discontinuities(lights, points, normals)
    settings.setdefault("global_ambient", maker.colour(0.3))
    settings.setdefault("local_viewer", bool(maker.rng.integers(2)))
    return Case(family, material, lights, points[safe], normals[safe], **settings)


def triangle_case(maker: CaseMaker, family: str, kinds: list[str], *, triangles=16,
                  separate_back: bool = True, **settings) -> Case:
    """Random triangles, about half of them facing away, under two-sided lighting."""
    corners = maker.points(3 * triangles).reshape(triangles, 3, 3)
    # Facing is decided by the winding in window space: the orthographic view keeps x and y.
    edge_1, edge_2 = corners[:, 1, :2] - corners[:, 0, :2], corners[:, 2, :2] - corners[:, 0, :2]
    signed_area = edge_1[:, 0] * edge_2[:, 1] - edge_1[:, 1] * edge_2[:, 0]
    keep = np.abs(signed_area) > 0.5  # no sliver whose facing is in doubt
    corners, signed_area = corners[keep], signed_area[keep]
    points = corners.reshape(-1, 3)
    back_facing = np.repeat(signed_area < 0, 3)
    lights = maker.lights(kinds, points)
    allow_zero = not any(is_attenuated_or_spot(light) for light in lights)
    material = maker.material(allow_zero_shininess=allow_zero, back=separate_back)
    normals = maker.unit(len(points))
    # Drop whole triangles with a vertex near a discontinuity.
    safe = away_from_discontinuities(lights, points, normals, flipped=back_facing)
    safe = np.repeat(safe.reshape(-1, 3).all(axis=1), 3)
    settings.setdefault("global_ambient", maker.colour(0.3))
    settings.setdefault("local_viewer", bool(maker.rng.integers(2)))
    return Case(family, material, lights, points[safe], normals[safe], two_sided=True,
                primitive="triangles", back_facing=back_facing[safe], **settings)


def make_cases() -> list[Case]:
    maker = CaseMaker(SEED)
    cases: list[Case] = []
    for kind in LIGHT_KINDS:
        for local_viewer in (True, False):
            cases += [point_case(maker, f"single {kind}", [kind], local_viewer=local_viewer)
                      for _ in range(6)]
    for kind in LIGHT_KINDS:
        cases += [point_case(maker, f"several {kind}", [kind] * int(maker.rng.integers(2, MAX_LIGHTS + 1)))
                  for _ in range(6)]
    cases += [point_case(maker, "mixed", maker.random_kinds(int(maker.rng.integers(2, MAX_LIGHTS + 1))))
              for _ in range(16)]
    cases += [point_case(maker, "eight lights", maker.random_kinds(MAX_LIGHTS)) for _ in range(6)]
    # OpenGL ignores the spot exponent of a light without a cone (cutoff 180°): C_spot = 1.
    for _ in range(4):
        case = point_case(maker, "spot cutoff 180 with exponent", ["spot"] * 3)
        case.lights = [SpotLight(light.position, light.direction, spot_exponent=float(maker.uniform(1.0, 128.0)),
                                 spot_cutoff=NO_CUTOFF, attenuation=light.attenuation, ambient=light.ambient,
                                 diffuse=light.diffuse, specular=light.specular) for light in case.lights]
        cases.append(case)
    cases += [point_case(maker, "shininess zero", [kind] * int(maker.rng.integers(1, 4)))
              for kind in ("directional", "directional", "point") for _ in range(3)]
    for case in cases[-9:]:  # point lights of that family must be unattenuated
        case.lights = [light if isinstance(light, DirectionalLight) else
                       PointLight(light.position, NO_ATTENUATION, light.ambient, light.diffuse, light.specular)
                       for light in case.lights]
        case.material = case.material.with_(shininess=0.0)
    cases += [point_case(maker, "clamped", maker.random_kinds(int(maker.rng.integers(1, MAX_LIGHTS + 1))),
                         clamp=True) for _ in range(10)]
    for clamp in (False, True):
        cases += [point_case(maker, "separate specular, feedback (primary)",
                             maker.random_kinds(int(maker.rng.integers(1, MAX_LIGHTS + 1))),
                             separate_specular=True, clamp=clamp, expect="primary") for _ in range(4)]
        cases += [point_case(maker, "separate specular, pixels",
                             maker.random_kinds(int(maker.rng.integers(1, MAX_LIGHTS + 1))),
                             separate_specular=True, clamp=clamp, readback="pixels") for _ in range(5)]
    cases += [point_case(maker, "separate specular, 8-bit pixels",
                         maker.random_kinds(int(maker.rng.integers(1, MAX_LIGHTS + 1))),
                         separate_specular=True, clamp=True, readback="pixels8") for _ in range(3)]
    cases += [point_case(maker, "single colour, pixels",
                         maker.random_kinds(int(maker.rng.integers(1, MAX_LIGHTS + 1))),
                         clamp=bool(maker.rng.integers(2)), readback="pixels") for _ in range(4)]
    cases += [triangle_case(maker, "two-sided", maker.random_kinds(int(maker.rng.integers(1, MAX_LIGHTS + 1))),
                            clamp=bool(maker.rng.integers(2))) for _ in range(10)]
    cases += [triangle_case(maker, "two-sided, one material",
                            maker.random_kinds(int(maker.rng.integers(1, 4))), separate_back=False)
              for _ in range(4)]
    return cases


def shininess_zero_bug_cases() -> list[Case]:
    """Shininess 0 with an attenuated point light and with a spot light: Mesa's bug."""
    maker = CaseMaker(SEED + 1)
    points = maker.points(POINTS_PER_CASE)
    normals = maker.unit(POINTS_PER_CASE)
    material = Material(ambient=(0, 0, 0), diffuse=(0, 0, 0), specular=(1, 1, 1), shininess=0.0)
    lights = [PointLight(position=(1.0, 2.0, 1.0), attenuation=(1.0, 0.1, 0.0)),
              SpotLight(position=(1.0, 2.0, 1.0), direction=(0.0, -0.2, -1.0), spot_cutoff=NO_CUTOFF,
                        attenuation=(1.0, 0.1, 0.0))]
    return [Case("mesa shininess-zero bug", material, [light], points, normals,
                 expect="mesa_shininess_zero_bug") for light in lights]


# --- running the oracle -----------------------------------------------------------------

def run_oracle(cases: list[Case]) -> dict:
    """Light every case in Mesa (one subprocess) and store its colours in ``case.result``."""
    document = json.dumps({"cases": [case.gl() for case in cases]})
    environment = dict(os.environ, PYOPENGL_PLATFORM="osmesa")
    completed = subprocess.run([sys.executable, str(ORACLE)], input=document, capture_output=True,
                               text=True, env=environment, timeout=300)
    if completed.returncode != 0:
        message = f"the Mesa oracle failed (is libosmesa6 installed?):\n{completed.stderr[-4000:]}"
        if os.environ.get("INEI_SKIP_MESA") == "1":
            pytest.skip(message)
        pytest.fail(message)
    output = json.loads(completed.stdout)
    for case, result in zip(cases, output["results"], strict=True):
        case.result = np.asarray(result["colors"], dtype=np.float64)
        case.window = None if result["window"] is None else np.asarray(result["window"])
    return output["info"]


@pytest.fixture(scope="module")
def oracle():
    cases = make_cases() + shininess_zero_bug_cases()
    info = run_oracle(cases)
    return cases, info


def relative_error(actual: np.ndarray, expected: np.ndarray) -> np.ndarray:
    """|actual − expected| / max(1, |expected|): absolute up to 1, relative above."""
    return np.abs(actual - expected) / np.maximum(1.0, np.abs(expected))


FAMILIES = sorted({case.family for case in make_cases()})


def test_oracle_is_mesa_with_eight_lights(oracle):
    _, info = oracle
    assert "Mesa" in info["version"], info
    assert info["max_lights"] == MAX_LIGHTS


def test_every_vertex_comes_back_in_order(oracle):
    """Feedback must report every vertex (none clipped) in the order it was sent."""
    cases, info = oracle
    extent, viewport = info["view_extent"], info["feedback_viewport"]
    assert np.all(np.abs(np.concatenate([case.points for case in cases])) < extent)
    for case in cases:
        assert case.result.shape == (len(case.points), 4)
        if case.window is not None:
            # glOrtho(±VIEW_EXTENT) onto the oracle's square viewport: x_w = (x/extent + 1) size/2.
            expected = (case.points[:, :2] / extent + 1) * viewport / 2
            np.testing.assert_allclose(case.window[:, :2], expected, atol=1e-3)


@pytest.mark.parametrize("family", FAMILIES)
def test_opengl_convention_matches_mesa(oracle, family):
    cases, _ = oracle
    checked = 0
    for index, case in enumerate(c for c in cases if c.family == family):
        error = relative_error(case.result[:, :3], case.expected())
        worst = np.unravel_index(np.argmax(error), error.shape)
        assert error[worst] <= case.tolerance, (
            f"{family} #{index}: vertex {worst[0]} channel {worst[1]}: Mesa {case.result[worst]:.8g}, "
            f"inei {case.expected()[worst]:.8g} (error {error[worst]:.3g}); lights {case.lights}, "
            f"material {case.material}, local_viewer={case.local_viewer}, N={case.normals[worst[0]]}, "
            f"P={case.points[worst[0]]}")
        checked += len(case.points)
    assert checked > 0


def test_two_sided_cases_light_both_faces(oracle):
    """The two-sided family really has back-facing triangles, lit differently from front."""
    cases, _ = oracle
    two_sided = [case for case in cases if case.two_sided]
    back = np.concatenate([case.back_facing for case in two_sided])
    assert 0.2 < back.mean() < 0.8
    for case in two_sided:
        one_sided = shade(case.points, case.normals, (0.0, 0.0, 0.0), case.material, case.lights,
                          **dict(case.shading_arguments(), two_sided=False))
        if case.back_facing.any() and case.material.back is not None:
            assert not np.allclose(one_sided[case.back_facing], case.result[case.back_facing, :3])


def test_mesa_shininess_zero_bug_is_still_there(oracle):
    """Mesa gives (N·L)^(N·L) for the specular factor at shininess 0 with these lights.

    If this fails, Mesa has fixed the bug: lift the exclusion in ``CaseMaker`` and
    docs/conventions.md.
    """
    cases, _ = oracle
    for case in (c for c in cases if c.family == "mesa shininess-zero bug"):
        (light,) = case.lights
        to_light = to_light_directions(light, case.points)
        N_dot_L = np.sum(case.normals * to_light, axis=-1)
        distance = np.linalg.norm(np.asarray(light.position) - case.points, axis=-1)
        s_c, s_l, s_q = light.attenuation
        d = 1.0 / (s_c + s_l * distance + s_q * distance ** 2)
        lit = N_dot_L > 0
        buggy = np.where(lit, np.power(np.where(lit, N_dot_L, 1.0), N_dot_L) * d, 0.0)
        correct = shade(case.points, case.normals, (0.0, 0.0, 0.0), case.material, case.lights,
                        convention="opengl", clamp=False)
        np.testing.assert_allclose(case.result[:, 0], buggy, atol=1e-5)
        assert not np.allclose(case.result[lit, 0], correct[lit, 0], atol=1e-3)
