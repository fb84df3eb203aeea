"""The fused kernels against the readable reference, on seeded random scenes.

Each case draws points, normals, lights of every kind and materials (with back materials),
shades them with :func:`inei.shading.kernels.shade_points` (float32) and with
:func:`inei.shading.reference.terms` (float64, on the same float32 inputs), and asks for
agreement within ``TOLERANCE`` (relative where a value exceeds 1).

Points where a term switches discontinuously (N·L, R·V or N·H at 0, a spot cone's edge,
N·V at 0 deciding a back face) are left out: there float32 and float64 can fall on
different sides. They are a small fraction, and each case checks that most points remain.
"""
import itertools

import numpy as np
import pytest

from inei.lights import ATTENUATION_PRESETS, DirectionalLight, PointLight, SpotLight
from inei.lights.falloff import NO_CONE, distance_attenuation, spot_factor
from inei.materials import Material
from inei.shading import kernels
from inei.shading import reference as ref
from inei.workers import run_workers

TOLERANCE = 1e-5
# |value| below which a switching quantity counts as "at the switch".
SWITCH_MARGIN = 1e-4
POINT_COUNT = 600
MAX_SHININESS = 128.0


def random_colour(rng, high=1.0):
    return tuple(rng.uniform(0.0, high, 3))


def random_light(rng, kind):
    colours = dict(ambient=random_colour(rng, 0.3), diffuse=random_colour(rng), specular=random_colour(rng))
    attenuation = (ATTENUATION_PRESETS[rng.choice(list(ATTENUATION_PRESETS))] if rng.random() < 0.3
                   else tuple(rng.uniform(0.0, 0.5, 3) + np.array([0.5, 0.0, 0.0])))
    # float32-representable, so that a point placed at the light is exactly there for both.
    position = tuple(rng.uniform(-3.0, 3.0, 3).astype(np.float32).astype(float))
    if kind == "directional":
        return DirectionalLight(direction=tuple(rng.normal(size=3)), **colours)
    if kind == "point":
        return PointLight(position=position, attenuation=attenuation, **colours)
    cutoff = 180.0 if rng.random() < 0.25 else rng.uniform(5.0, 90.0)
    exponent = 0.0 if rng.random() < 0.2 else rng.uniform(0.0, 40.0)
    return SpotLight(position=position, direction=tuple(rng.normal(size=3)), spot_exponent=exponent,
                     spot_cutoff=cutoff, attenuation=attenuation, **colours)


def random_material(rng, model=None, with_back=False):
    shininess = 0.0 if rng.random() < 0.15 else rng.uniform(0.0, MAX_SHININESS)
    back = random_material(rng) if with_back else None
    return Material(ambient=random_colour(rng), diffuse=random_colour(rng), specular=random_colour(rng),
                    shininess=shininess, emission=random_colour(rng, 0.2), specular_model=model, back=back)


def random_scene(seed, light_count, material_count=3):
    rng = np.random.default_rng(seed)
    kinds = ["directional", "point", "spot"]
    lights = [random_light(rng, kinds[k % 3] if k < 3 else rng.choice(kinds)) for k in range(light_count)]
    models = [None, "blinn", "phong"]
    materials = [random_material(rng, models[m % 3], with_back=m % 2 == 0) for m in range(material_count)]
    points = rng.uniform(-1.5, 1.5, (POINT_COUNT, 3)).astype(np.float32)
    normals = rng.normal(size=(POINT_COUNT, 3)).astype(np.float32)
    normals[:5] = 0.0  # degenerate normals shade as zero vectors
    local_lights = [light for light in lights if not isinstance(light, DirectionalLight)]
    if local_lights:
        points[5:8] = np.float32(local_lights[0].position)  # a point at a light: L = 0, r = 0
    material_ids = rng.integers(0, material_count, POINT_COUNT).astype(np.int32)
    back_facing = rng.random(POINT_COUNT) < 0.3
    eye = rng.uniform(-4.0, 4.0, 3)
    return lights, materials, points, normals, material_ids, back_facing, eye


def reference_terms(points, normals, material_ids, back_facing, eye, lights, materials, settings):
    """ShadingTerms pieces per point, material by material (the reference takes one)."""
    points64, normals64 = points.astype(np.float64), normals.astype(np.float64)
    keywords = dict(global_ambient=settings.global_ambient, specular=settings.specular,
                    convention=settings.convention, local_viewer=settings.local_viewer,
                    viewer_direction=settings.viewer_direction, two_sided=settings.two_sided, clamp=settings.clamp,
                    separate_specular=settings.separate_specular)
    count, light_count = len(points), len(lights)
    out = dict(total=np.zeros((count, 3)), unclamped=np.zeros((count, 3)), emission=np.zeros((count, 3)),
               global_ambient=np.zeros((count, 3)), ambient=np.zeros((light_count, count, 3)),
               diffuse=np.zeros((light_count, count, 3)), specular=np.zeros((light_count, count, 3)),
               spot=np.zeros((light_count, count)), attenuation=np.zeros((light_count, count)),
               near_switch=np.zeros(count, bool))
    for m, material in enumerate(materials):
        mask = material_ids == m
        if not mask.any():
            continue
        terms = ref.terms(points64[mask], normals64[mask], eye, material, lights,
                          back_facing=None if back_facing is None else back_facing[mask], **keywords)
        out["total"][mask] = terms.total()
        out["unclamped"][mask] = terms.unclamped_total()
        out["emission"][mask] = terms.emission
        out["global_ambient"][mask] = terms.global_ambient
        near = np.zeros(mask.sum(), bool)
        if settings.two_sided and back_facing is None:
            near |= np.abs(ref.dot(ref.normalize(normals64[mask]), terms.to_eye)) < SWITCH_MARGIN
        for k, (light, light_terms) in enumerate(zip(lights, terms.lights)):
            out["ambient"][k][mask] = light_terms.weighted_ambient
            out["diffuse"][k][mask] = light_terms.weighted_diffuse
            out["specular"][k][mask] = light_terms.weighted_specular
            out["spot"][k][mask] = light_terms.spot
            out["attenuation"][k][mask] = light_terms.attenuation
            for switching in (light_terms.N_dot_L, light_terms.R_dot_V, light_terms.N_dot_H):
                near |= np.abs(switching) < SWITCH_MARGIN
            if isinstance(light, SpotLight) and light.cos_cutoff > -1.0:
                cos_to_axis = -ref.dot(light_terms.to_light, np.asarray(light.direction))
                near |= np.abs(cos_to_axis - light.cos_cutoff) < SWITCH_MARGIN
        out["near_switch"][mask] = near
    return out


def assert_agrees(actual, expected, keep, what):
    actual, expected = np.asarray(actual, np.float64)[keep], np.asarray(expected)[keep]
    error = np.abs(actual - expected) / np.maximum(1.0, np.abs(expected))
    worst = np.unravel_index(np.argmax(error), error.shape) if error.size else ()
    assert error.size == 0 or error.max() <= TOLERANCE, (
        f"{what}: error {error.max():.3g} at {worst}: kernel {actual[worst]!r}, reference {expected[worst]!r}")


def settings_cases():
    cases = []
    for convention, specular, local_viewer, two_sided in itertools.product(
            ("lecture", "opengl"), (None, "blinn", "phong"), (True, False), (False, True)):
        cases.append(dict(convention=convention, specular=specular, local_viewer=local_viewer,
                          two_sided=two_sided))
    cases += [dict(convention="opengl", clamp=False), dict(convention="lecture", clamp=True),
              dict(convention="opengl", separate_specular=True),
              dict(convention="opengl", separate_specular=True, two_sided=True, local_viewer=False),
              dict(convention="lecture", clamp=True, separate_specular=True)]
    return cases


def make_settings(seed, case):
    rng = np.random.default_rng(seed + 1000)
    viewer = None if case.get("local_viewer", True) else tuple(rng.normal(size=3))
    return kernels.ShadingSettings(viewer_direction=viewer, global_ambient=random_colour(rng, 0.3), **case)


@pytest.mark.parametrize("index,case", list(enumerate(settings_cases())))
def test_beauty_agrees_with_reference(index, case):
    lights, materials, points, normals, ids, back, eye = random_scene(index, light_count=3 + index % 6)
    settings = make_settings(index, case)
    give_back_facing = index % 3 != 0  # sometimes let the kernel decide N·V < 0 itself
    back_arg = back if give_back_facing else None
    expected = reference_terms(points, normals, ids, back_arg, eye, lights, materials, settings)
    actual = kernels.shade_points(points, normals, ids, back_arg, eye, kernels.light_table(lights),
                                  kernels.material_table(materials), settings)
    keep = ~expected["near_switch"]
    assert keep.mean() > 0.8
    assert actual.dtype == np.float32 and actual.shape == points.shape
    assert_agrees(actual, expected["total"], keep, "beauty")


@pytest.mark.parametrize("convention", ["lecture", "opengl"])
@pytest.mark.parametrize("two_sided", [False, True])
def test_terms_agree_with_reference_and_add_up(convention, two_sided):
    seed = 7 + 2 * (convention == "opengl") + two_sided
    lights, materials, points, normals, ids, back, eye = random_scene(seed, light_count=7)
    settings = make_settings(seed, dict(convention=convention, two_sided=two_sided, clamp=True,
                                        separate_specular=convention == "opengl"))
    expected = reference_terms(points, normals, ids, back, eye, lights, materials, settings)
    light_table = kernels.light_table(lights)
    material_table = kernels.material_table(materials)
    aovs = kernels.shade_points_with_aovs(points, normals, ids, back, eye, light_table, material_table, settings)
    keep = ~expected["near_switch"]
    assert keep.mean() > 0.8
    assert_agrees(aovs.beauty, expected["total"], keep, "beauty")
    assert_agrees(aovs.emission, expected["emission"], keep, "emission")
    assert_agrees(aovs.global_ambient, expected["global_ambient"], keep, "global ambient")
    for name in ("ambient", "diffuse", "specular", "spot", "attenuation"):
        assert getattr(aovs, name).shape[0] == len(lights)
        for k in range(len(lights)):
            assert_agrees(getattr(aovs, name)[k], expected[name][k], keep, f"light {k} {name}")
    # The term buffers add up to the unclamped beauty.
    summed = aovs.emission + aovs.global_ambient + (aovs.ambient + aovs.diffuse + aovs.specular).sum(axis=0)
    assert_agrees(summed, expected["unclamped"], keep, "sum of the terms")
    # And the lean kernel gives the same beauty as the AOV kernel.
    beauty = kernels.shade_points(points, normals, ids, back, eye, light_table, material_table, settings)
    np.testing.assert_allclose(beauty, aovs.beauty, rtol=TOLERANCE, atol=TOLERANCE)


def test_many_lights_and_a_gbuffer():
    lights, materials, points, normals, ids, back, eye = random_scene(99, light_count=40)
    settings = kernels.ShadingSettings(two_sided=True)
    expected = reference_terms(points, normals, ids, back, eye, lights, materials, settings)
    gbuffer = kernels.GBuffer(points, normals, ids, back)
    out = np.empty_like(points)
    actual = kernels.shade_gbuffer(gbuffer, eye, kernels.light_table(lights),
                                   kernels.material_table(materials), settings, out=out)
    assert actual is out
    assert_agrees(actual, expected["total"], ~expected["near_switch"], "beauty with 40 lights")


def test_one_material_blocks_and_no_lights():
    """Blocks of a single material take the no-gather path; with no lights only L_emi + L_glob K_amb remain."""
    rng = np.random.default_rng(3)
    count = 3 * kernels.BLOCK_SIZE + 17
    points = rng.uniform(-1, 1, (count, 3)).astype(np.float32)
    normals = rng.normal(size=(count, 3)).astype(np.float32)
    materials = [random_material(rng), random_material(rng)]
    ids = np.zeros(count, np.int32)
    ids[kernels.BLOCK_SIZE + 5] = 1  # one mixed block among uniform ones
    settings = kernels.ShadingSettings(global_ambient=(0.1, 0.2, 0.3))
    table = kernels.material_table(materials)
    for lights in ([], [PointLight(position=(0, 0, 3), attenuation=(1, 0.2, 0.1))]):
        expected = reference_terms(points, normals, ids, None, (0, 0, 5), lights, materials, settings)
        actual = kernels.shade_points(points, normals, ids, None, (0, 0, 5), kernels.light_table(lights),
                                      table, settings)
        assert_agrees(actual, expected["total"], ~expected["near_switch"], f"{len(lights)} lights")


def test_the_kernel_without_spot_lights_shades_as_the_general_one():
    """Without spot lights in the table, shade_points runs a kernel compiled without their
    loop (``spot_lights`` None); the kernel with it gives the same image bit for bit."""
    lights, materials, points, normals, ids, back, eye = random_scene(7, light_count=9)
    lights = [light for light in lights if not isinstance(light, SpotLight)]
    assert {type(light) for light in lights} == {PointLight, DirectionalLight}
    for settings in (kernels.ShadingSettings(two_sided=True), kernels.ShadingSettings(convention="opengl")):
        table, material_table = kernels.light_table(lights), kernels.material_table(materials)
        chosen = kernels.shade_points(points, normals, ids, back, eye, table, material_table, settings)
        inputs = kernels._kernel_inputs(points, normals, ids, back, eye, table, material_table, settings)
        general = np.empty(chosen.size, np.float32)
        run_workers(kernels._shade_worker, kernels._block_count(len(points)), *inputs, general, True,
                    scratch=kernels._block_scratch)
        assert np.array_equal(chosen.reshape(-1), general)


def test_positive_power_matches_the_lecture():
    """max(x, 0)^K with 0^0 = 1, across the exponent range, for x in [-1, 1]."""
    rng = np.random.default_rng(5)
    x = np.concatenate([rng.uniform(-1, 1, 4000), 1 - rng.uniform(0, 1e-3, 1000), [0.0, -0.0, 1.0, 1e-30]])
    x = x.astype(np.float32)
    for exponent in (0.0, 0.5, 1.0, 7.3, 64.0, MAX_SHININESS):
        actual = np.array([kernels.positive_power(np.float32(value), np.float32(exponent)) for value in x[:50]]
                          + [kernels.positive_power(np.float32(v), np.float32(exponent)) for v in x[-4:]])
        expected = ref.positive_power(np.concatenate([x[:50], x[-4:]]).astype(np.float64), exponent)
        np.testing.assert_allclose(actual, expected, rtol=2e-6, atol=1e-7)


def test_float32_falloff_matches_the_scalar_falloff():
    """The kernels' float32 twin of d and C_spot (the AOV buffers) against lights.falloff's
    scalar functions, over many r, cosines, cutoffs and exponents: no cone, 0^0, r = 0."""
    rng = np.random.default_rng(17)
    lights = [SpotLight(position=tuple(rng.uniform(-1, 1, 3)), direction=tuple(rng.normal(size=3)),
                        spot_exponent=0.0 if k % 5 == 0 else rng.uniform(0.0, 64.0),
                        spot_cutoff=180.0 if k % 4 == 0 else rng.uniform(1.0, 90.0),
                        attenuation=(ATTENUATION_PRESETS[rng.choice(list(ATTENUATION_PRESETS))] if k % 3 == 0
                                     else tuple(rng.uniform(0.0, 1.0, 3))))
              for k in range(40)]
    lights += [PointLight(position=tuple(rng.uniform(-1, 1, 3)), attenuation=tuple(rng.uniform(0.0, 1.0, 3)))
               for _ in range(4)] + [DirectionalLight(direction=tuple(rng.normal(size=3)))]
    table = kernels.light_table(lights)
    # Points from 1e-3 to 1e2 away from the origin in every direction, and at every light (r = 0).
    directions = rng.normal(size=(3000, 3))
    radii = 10.0 ** rng.uniform(-3.0, 2.0, (3000, 1))
    points = np.concatenate([directions / np.linalg.norm(directions, axis=1, keepdims=True) * radii,
                             table.position[:44]]).astype(np.float32)
    normals = rng.normal(size=points.shape).astype(np.float32)
    aovs = kernels.shade_points_with_aovs(points, normals, None, None, (0, 0, 5), table,
                                          kernels.material_table([Material()]))
    checked = dict(no_cone=0, zero_to_the_zero=0, at_the_light=0)
    for k, light in enumerate(lights):
        to_light = table.position[k].astype(np.float64) - points
        r = np.linalg.norm(to_light, axis=1)
        L = to_light / np.where(r > 0.0, r, 1.0)[:, None]  # L = 0 at r = 0, as in the kernel
        if isinstance(light, DirectionalLight):
            expected_d, expected_spot, keep = np.ones(len(points)), np.ones(len(points)), slice(None)
        else:
            s_c, s_l, s_q = table.attenuation[k].astype(np.float64)
            expected_d = np.array([distance_attenuation(s_c, s_l, s_q, distance) for distance in r])
            expected_spot, keep = np.ones(len(points)), np.ones(len(points), bool)
        if isinstance(light, SpotLight):
            cos_cutoff, exponent = float(table.cos_cutoff[k]), float(table.spot_exponent[k])
            cos_to_axis = -(L @ table.direction[k].astype(np.float64))
            expected_spot = np.array([spot_factor(c, cos_cutoff, exponent) for c in cos_to_axis])
            keep = (np.abs(cos_to_axis - cos_cutoff) > SWITCH_MARGIN) | (cos_cutoff <= NO_CONE)
            checked["no_cone"] += cos_cutoff <= NO_CONE
            checked["zero_to_the_zero"] += int(np.sum((exponent == 0.0) & (cos_to_axis < 0.0) & keep))
            checked["at_the_light"] += int(np.sum(r == 0.0))
        np.testing.assert_allclose(aovs.attenuation[k][keep], expected_d[keep], rtol=1e-5, err_msg=f"d, light {k}")
        np.testing.assert_allclose(aovs.spot[k][keep], expected_spot[keep], rtol=2e-5, atol=1e-7,
                                   err_msg=f"C_spot, light {k}")
    assert checked["no_cone"] >= 5 and checked["zero_to_the_zero"] >= 100 and checked["at_the_light"] >= 10


def test_tables_pack_lights_and_materials():
    spot = SpotLight(position=(1, 2, 3), direction=(0, 0, -2), spot_exponent=4, spot_cutoff=60,
                     attenuation="inverse")
    table = kernels.light_table([DirectionalLight(direction=(0, -1, 0)), PointLight(), spot])
    np.testing.assert_array_equal(table.kind, [kernels.DIRECTIONAL, kernels.POINT, kernels.SPOT])
    assert table.position.dtype == np.float32
    np.testing.assert_allclose(table.direction[0], [0, -1, 0])
    np.testing.assert_allclose(table.direction[2], [0, 0, -1])
    np.testing.assert_allclose(table.cos_cutoff, [-1, -1, 0.5], atol=1e-7)
    np.testing.assert_allclose(table.attenuation[2], [0, 1, 0])
    front, back = Material(specular_model="phong", shininess=3), Material(shininess=9)
    materials = kernels.material_table([front.with_(back=back), Material()])
    assert materials.material_count == 2
    np.testing.assert_allclose(materials.shininess, [3, 0, 9, 0])
    np.testing.assert_array_equal(materials.with_specular(None).phong, [True, False, True, False])
    np.testing.assert_array_equal(materials.with_specular("blinn").phong, [False] * 4)
    with pytest.raises(ValueError):
        kernels.ShadingSettings(convention="vulkan")
    with pytest.raises(ValueError):
        kernels.ShadingSettings(local_viewer=False)
    with pytest.raises(ValueError):
        kernels.shade_points(np.zeros((2, 3)), np.ones((2, 3)), [0, 5], None, (0, 0, 1), table, materials)


def test_no_points():
    empty = np.zeros((0, 3), np.float32)
    lights = kernels.light_table([PointLight()])
    materials = kernels.material_table([Material()])
    assert kernels.shade_points(empty, empty, None, None, (0, 0, 1), lights, materials).shape == (0, 3)
    aovs = kernels.shade_points_with_aovs(empty, empty, None, None, (0, 0, 1), lights, materials)
    assert aovs.beauty.shape == (0, 3) and aovs.ambient.shape == (1, 0, 3) and aovs.spot.shape == (1, 0)
