"""The glTF loader on the peers' real files: lights, cameras, meshes, materials, and bad input."""
import json
import math

import numpy as np
import pytest
from typer.testing import CliRunner

from inei.api import load_scene
from inei.cli import app
from inei.errors import InputError
from inei.io.gltf import read_gltf
from inei.lights import DirectionalLight, PointLight, SpotLight
from tests.paths import ASSETS

LIGHTS = ASSETS / "gltf-validator" / "test" / "ext" / "KHR_lights_punctual" / "data"
GLTF2 = ASSETS / "assimp" / "test" / "models" / "glTF2"
BOXES = [ASSETS / "gltf-blender-io" / "tests" / "gltf" / "Box.gltf",
         ASSETS / "gltf-blender-io" / "tests" / "gltf" / "Box.glb",
         ASSETS / "vulkan-gltf-pbr" / "data" / "models" / "Box" / "glTF-Embedded" / "Box.gltf"]
ANIMATE_ALL = ASSETS / "gltf-blender-io" / "tests" / "roundtrip" / "24_animation_pointer" / "24_animation_pointer.gltf"
IRAY = ASSETS / "tinygltf" / "models" / "Extensions-overwrite-issue261" / "issue-261.gltf"


def report_errors(path):
    """The validator's error codes (severity 0) for one of its files."""
    report = json.loads(path.with_name(path.name + ".report.json").read_text())
    return [m["code"] for m in report["issues"]["messages"] if m["severity"] == 0]


def test_the_validators_valid_spot_light():
    (light,) = read_gltf(LIGHTS / "light" / "valid.gltf").light_descriptions
    assert isinstance(light, SpotLight)
    assert light.cone_falloff == "smooth" and light.distance_falloff == "windowed"
    assert light.inner_cone == pytest.approx(math.degrees(0.2)) and light.spot_cutoff == pytest.approx(math.degrees(1.0))
    assert light.range == 10
    # colour × intensity (candela) is the path tracer's intensity π L_diff
    assert np.allclose(np.multiply(light.diffuse, math.pi), np.multiply((0.75, 0.3, 1.0), 2.45))


def test_a_directional_lights_range_is_ignored():
    (light,) = read_gltf(LIGHTS / "light" / "directional_light_with_range.gltf").light_descriptions
    assert isinstance(light, DirectionalLight)


VALIDATOR_FILES = sorted(LIGHTS.glob("*/*.gltf"))


@pytest.mark.parametrize("path", VALIDATOR_FILES, ids=lambda p: f"{p.parent.name}/{p.stem}")
def test_validator_files_load_exactly_when_valid(path):
    """Files with an error in the validator's report are refused with one line; the others load."""
    if report_errors(path):
        with pytest.raises(InputError) as caught:
            read_gltf(path)
        line = str(caught.value)
        assert "\n" not in line and line.startswith(str(path))
        assert "KHR_lights_punctual" in line or "light" in line
    else:
        with pytest.warns() if path.stem == "unknown_type" else _no_warning():
            read_gltf(path)


class _no_warning:
    def __enter__(self):
        return self

    def __exit__(self, *exc):
        return False


def test_a_node_places_its_light():
    (light,) = read_gltf(LIGHTS / "node" / "valid.gltf").lights
    assert isinstance(light, PointLight) and light.position == (0.0, 0.0, 0.0) and math.isinf(light.range)


def test_the_iray_export_with_unknown_vendor_extensions():
    scene = read_gltf(IRAY)
    (light,) = scene.lights
    assert isinstance(light, PointLight)
    assert np.allclose(np.multiply(light.diffuse, math.pi), 1000.0)
    assert scene.camera is not None and len(scene.mesh.faces) == 12


def test_animate_all_the_things_has_one_directional_and_three_spot_lights():
    lights = read_gltf(ANIMATE_ALL).lights
    assert [type(light) for light in lights] == [DirectionalLight, SpotLight, SpotLight, SpotLight]
    spots = lights[1:]
    assert [s.range for s in spots] == pytest.approx([10.0, 3.473857, 10.0])
    assert spots[0].inner_cone == pytest.approx(math.degrees(0.106483668))
    assert spots[0].spot_cutoff == pytest.approx(math.degrees(0.133104578))
    assert spots[2].diffuse[1] == 0 and spots[2].diffuse[0] == pytest.approx(12.534955 / math.pi)
    for light in lights:   # each node's −z, a unit vector
        assert np.linalg.norm(light.direction) == pytest.approx(1.0)


def test_the_box_as_gltf_glb_and_embedded_is_the_same_box():
    meshes = [read_gltf(path).mesh for path in BOXES]
    for mesh in meshes:
        assert len(mesh.faces) == 12 and len(mesh.positions) == 24
        # Box's node turns Z-up into Y-up: the unit cube stays centred on the origin
        assert np.allclose(mesh.positions.min(axis=0), -0.5) and np.allclose(mesh.positions.max(axis=0), 0.5)
        (material,) = mesh.materials
        assert material.metallic_roughness.base_color == pytest.approx((0.8, 0.0, 0.0))
    for mesh in meshes[1:]:
        assert np.allclose(mesh.positions, meshes[0].positions)
        assert np.array_equal(mesh.faces, meshes[0].faces)


def test_trs_and_matrix_give_the_same_node():
    """A node's column-major matrix and its T·R·S are the same transform."""
    from inei.io.gltf import node_matrix

    class Node:
        matrix = None
        translation, rotation, scale = (1.0, 2.0, 3.0), (0.0, 0.0, math.sin(math.pi / 4), math.cos(math.pi / 4)), \
            (2.0, 2.0, 2.0)

    expected = np.array([[0, -2, 0, 1], [2, 0, 0, 2], [0, 0, 2, 3], [0, 0, 0, 1]], float)  # 90° about z, × 2
    assert np.allclose(node_matrix(Node, "nodes[0]", "x.gltf"), expected)
    Node.matrix = list(expected.T.ravel())
    assert np.allclose(node_matrix(Node, "nodes[0]", "x.gltf"), expected)


@pytest.mark.parametrize("path, fragment", [
    (GLTF2 / "IndexOutOfRange" / "IndexOutOfRange.gltf", "indices: an index is out of range"),
    (GLTF2 / "IndexOutOfRange" / "AllIndicesOutOfRange.gltf", "indices: an index is out of range"),
    (GLTF2 / "MissingBin" / "BoxTextured.gltf", "buffers[0].uri: file not found"),
    (GLTF2 / "RecursiveNodes" / "RecursiveNodes.gltf", "cycle"),
    (GLTF2 / "TestNoRootNode" / "NoScene.gltf", "scene"),
    (GLTF2 / "wrongTypes" / "badNumber.gltf", "json"),
    (ASSETS / "tinygltf" / "models" / "BoundsChecking" / "integer-out-of-bounds.gltf", "runs past the end"),
    (ASSETS / "gltf-validator" / "test" / "base" / "data" / "glb" / "truncated_chunk_data.glb", "glb"),
])
def test_malformed_files_are_one_line_errors(path, fragment):
    with pytest.raises(InputError) as caught:
        read_gltf(path)
    assert fragment in str(caught.value) and "\n" not in str(caught.value)


def _box_with(tmp_path, **changes):
    document = json.loads(BOXES[0].read_text())
    document.update(changes)
    (tmp_path / "Box0.bin").write_bytes(BOXES[0].with_name("Box0.bin").read_bytes())
    path = tmp_path / "box.gltf"
    path.write_text(json.dumps(document))
    return path


def test_a_required_extension_inei_lacks_is_refused(tmp_path):
    path = _box_with(tmp_path, extensionsRequired=["KHR_draco_mesh_compression"])
    with pytest.raises(InputError, match="extensionsRequired: inei does not support KHR_draco_mesh_compression"):
        read_gltf(path)


def test_bad_gltf_through_the_cli_is_one_line_exit_2_and_no_output(tmp_path):
    out = tmp_path / "out.png"
    result = CliRunner().invoke(app, ["render", str(GLTF2 / "RecursiveNodes" / "RecursiveNodes.gltf"), "-o", str(out)])
    assert result.exit_code == 2
    assert "\n" not in result.output.strip() and "Traceback" not in result.output
    assert not out.exists()


def test_a_missing_image_is_refused(tmp_path):
    document = json.loads(BOXES[0].read_text())
    document["images"] = [{"uri": "nowhere.png"}]
    document["textures"] = [{"source": 0}]
    document["materials"][0]["pbrMetallicRoughness"]["baseColorTexture"] = {"index": 0}
    (tmp_path / "Box0.bin").write_bytes(BOXES[0].with_name("Box0.bin").read_bytes())
    path = tmp_path / "box.gltf"
    path.write_text(json.dumps(document))
    with pytest.raises(InputError, match=r"images\[0\].uri: file not found"):
        read_gltf(path)


def test_texture_references_keep_their_sampler(tmp_path):
    scene = read_gltf(GLTF2 / "BoxTextured-glTF" / "BoxTextured.gltf")
    material = scene.mesh.materials[0]
    texture = material.metallic_roughness.base_color_texture
    assert texture.path.endswith("CesiumLogoFlat.png") and texture.image is not None
    assert material.textures.diffuse is texture and material.textures.ambient is texture   # K_amb = K_diff
    assert texture.colour_space == "srgb" and texture.texcoord == 0
    document = json.loads((GLTF2 / "BoxTextured-glTF" / "BoxTextured.gltf").read_text())
    sampler = document["samplers"][document["textures"][0]["sampler"]]
    assert texture.mag_filter == {9728: "nearest", 9729: "linear"}[sampler["magFilter"]]
    assert scene.mesh.uvs is not None


def test_a_glb_loads_as_a_whole_scene_and_as_an_object(tmp_path):
    whole = load_scene(BOXES[1])
    assert len(whole.objects) == 1 and whole.lights   # a headlight, the file having no lights
    scene_file = tmp_path / "scene.toml"
    scene_file.write_text(f'[[objects]]\nmesh = "{BOXES[1].as_posix()}"\ntranslate = [1, 0, 0]\n')
    placed = load_scene(scene_file)
    assert np.allclose(placed.objects[0].mesh.positions.mean(axis=0), whole.objects[0].mesh.positions.mean(axis=0)
                       + (1, 0, 0))


def test_cameras_from_the_file():
    camera = read_gltf(GLTF2 / "cameras" / "Cameras.gltf").camera
    document = json.loads((GLTF2 / "cameras" / "Cameras.gltf").read_text())
    first = document["cameras"][0]
    if first["type"] == "perspective":
        assert camera.fov == pytest.approx(math.degrees(first["perspective"]["yfov"]))
    else:
        assert camera.view_height == pytest.approx(2 * first["orthographic"]["ymag"])


def test_an_orthographic_camera(tmp_path):
    path = _box_with(tmp_path, cameras=[{"type": "orthographic",
                                        "orthographic": {"xmag": 2.0, "ymag": 1.0, "znear": 0.1, "zfar": 10}}])
    document = json.loads(path.read_text())
    document["nodes"].append({"camera": 0, "translation": [0, 0, 5]})
    document["scenes"][0]["nodes"].append(len(document["nodes"]) - 1)
    path.write_text(json.dumps(document))
    camera = read_gltf(path).camera
    assert camera.orthographic and camera.view_height == 2.0 and camera.width == 2 * camera.height
    assert camera.position == (0.0, 0.0, 5.0) and np.allclose(camera.basis()[2], (0, 0, 1))


def test_a_buffer_outside_the_root_is_refused(tmp_path):
    """Confinement: a glTF file inside ``root`` may not name a buffer outside it."""
    import shutil

    root = tmp_path / "root"
    root.mkdir()
    document = json.loads(BOXES[0].read_text())
    shutil.copy(BOXES[0].with_name(document["buffers"][0]["uri"]), tmp_path / "outside.bin")
    document["buffers"][0]["uri"] = "../outside.bin"
    (root / "box.gltf").write_text(json.dumps(document))
    assert read_gltf(root / "box.gltf").mesh is not None          # the CLI's freedom
    with pytest.raises(InputError, match=r"buffers\[0\]\.uri: '../outside.bin' resolves outside the allowed folder"):
        load_scene(root / "box.gltf", root=root)
