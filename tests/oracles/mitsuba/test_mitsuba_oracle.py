"""The oracle's conversions, checked inside Mitsuba without inei's path tracer."""
import numpy as np
import pytest

from inei.camera import Camera
from inei.geometry.mesh import TriangleMesh
from inei.materials import Material, MetallicRoughness, Subsurface, material_from_metallic_roughness

from tests.oracles.mitsuba import mitsuba_oracle as oracle

pytestmark = pytest.mark.oracle

mi = oracle.mitsuba()

CAMERAS = [
    Camera((0.0, 1.0, 3.9), (0.0, 1.0, 0.0), (0.0, 1.0, 0.0), 39.3, 32, 32),
    Camera((2.0, -1.0, 4.0), (-0.5, 0.3, 0.2), (0.2, 1.0, 0.1), 65.0, 48, 27),  # wide, tilted, off-axis
]


@pytest.mark.parametrize("camera", CAMERAS)
def test_sensor_rays_match_inei_camera(camera):
    """Mitsuba's ray through each pixel centre is inei's ray through the same pixel centre."""
    sensor = mi.load_dict(oracle.sensor_dict(camera, spp=1))
    y, x = np.mgrid[0:camera.height, 0:camera.width] + 0.5
    film = mi.Point2f((x / camera.width).ravel(), (y / camera.height).ravel())
    rays, _ = sensor.sample_ray(0.0, 0.5, film, mi.Point2f(0.5, 0.5))
    directions = np.asarray(rays.d).T.reshape(camera.height, camera.width, 3)
    origins = np.asarray(rays.o).T
    expected = camera.ray_directions()[0]
    assert np.allclose(origins, camera.position, atol=2e-4)  # Mitsuba starts rays at the near clip
    assert np.abs(directions - expected).max() < 1e-5


@pytest.mark.parametrize("sampler, name", [("independent", "IndependentSampler"),
                                           ("ldsampler", "LowDiscrepancySampler"),
                                           ("multijitter", "MultijitterSampler")])
def test_sensor_takes_the_asked_sampler(sampler, name):
    sensor = mi.load_dict(oracle.sensor_dict(CAMERAS[0], spp=16, sampler=sampler))
    assert str(sensor.sampler()).startswith(name)
    assert sensor.sampler().sample_count() == 16


def test_mesh_arrives_intact(tmp_path):
    positions = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [1, 1, 0.5]], float)
    faces = np.array([[0, 1, 2], [1, 3, 2]])
    red, white = Material(diffuse=(0.8, 0.1, 0.1)), Material(diffuse=0.7, emission=(3.0, 2.0, 1.0))
    mesh = TriangleMesh(positions, faces, face_materials=np.array([0, 1]), materials=[red, white])
    shapes = oracle.mesh_shapes(mesh, tmp_path, "mesh")
    assert set(shapes) == {"mesh_0", "mesh_1"}
    assert shapes["mesh_1"]["emitter"]["radiance"]["value"] == [3.0, 2.0, 1.0]
    loaded = mi.load_dict(shapes["mesh_1"])
    params = mi.traverse(loaded)
    stored = np.asarray(params["vertex_positions"]).reshape(-1, 3)
    assert np.allclose(stored, positions[[1, 2, 3]])
    assert np.asarray(params["faces"]).tolist() == [0, 2, 1]
    assert loaded.surface_area()[0] == pytest.approx(mesh.face_areas[1], rel=1e-6)


def test_materials_convert_or_refuse():
    assert oracle.material_parts(Material(diffuse=0.5))["bsdf"]["type"] == "twosided"
    assert oracle.material_parts(Material(diffuse=0, mirror=1))["bsdf"]["material"] == "none"
    glass = oracle.material_parts(Material(diffuse=0, transmission=1, ior=1.5))["bsdf"]
    assert (glass["type"], glass["int_ior"], glass["ext_ior"]) == ("dielectric", 1.5, 1.0)
    skin = oracle.material_parts(Material(ior=1.4, subsurface=Subsurface(albedo=0.9, mean_free_path=0.25,
                                                                         anisotropy=0.3)))
    medium = skin["interior"]
    assert [medium["scale"] * c for c in medium["sigma_t"]["value"]] == pytest.approx([4.0] * 3)
    assert medium["phase"] == {"type": "hg", "g": 0.3}
    with pytest.raises(oracle.Unsupported):
        oracle.material_parts(Material(specular=0.5, shininess=20))
    with pytest.raises(oracle.Unsupported):
        oracle.material_parts(Material(diffuse=0.5, mirror=0.5))


def test_gltf_metals_convert_and_dielectric_bases_refuse():
    gold = material_from_metallic_roughness(MetallicRoughness(base_color=(1.0, 0.78, 0.34), metallic=1.0,
                                                              roughness=0.4))
    principled = oracle.material_parts(gold)["bsdf"]["bsdf"]
    assert (principled["type"], principled["metallic"], principled["roughness"]) == ("principled", 1.0, 0.4)
    assert principled["base_color"]["value"] == pytest.approx([1.0, 0.78, 0.34])
    with pytest.raises(oracle.Unsupported):
        oracle.material_parts(material_from_metallic_roughness(MetallicRoughness(metallic=0.5)))
