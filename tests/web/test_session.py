"""A page's scene state, driven directly: edits, frames, term views, downloads and progressive refinement."""
from __future__ import annotations

import io
import json
import tomllib

import numpy as np
import pytest
from PIL import Image

import inei
from inei.web.protocol import Bounds
from inei.web.session import ExplorerSession, list_scenes, scene_list

from tests.web.conftest import write_scenes


@pytest.fixture(scope="module")
def folder(tmp_path_factory):
    return write_scenes(tmp_path_factory.mktemp("served"))


@pytest.fixture
def session(folder):
    session = ExplorerSession(folder)
    replies = step(session, {"type": "open", "scene": "spheres.toml"})
    assert [r[0]["type"] if isinstance(r, tuple) else r["type"] for r in replies] == ["frame", "state"]
    return session


def step(session, *messages):
    return session.step([json.dumps(m) if isinstance(m, dict) else m for m in messages])


def frame_of(replies) -> tuple[dict, np.ndarray]:
    (header, payload), = [r for r in replies if isinstance(r, tuple) and r[0]["type"] == "frame"]
    return header, np.frombuffer(payload, np.uint8).reshape(header["height"], header["width"], 3)


def errors_of(replies) -> list[str]:
    return [r["message"] for r in replies if isinstance(r, dict) and r["type"] == "error"]


def test_an_opened_scene_renders_a_frame_of_its_size(session):
    header, pixels = frame_of(step(session, {"type": "set", "path": ["render", "spp"], "value": 1, "seq": 7}))
    assert (header["width"], header["height"], header["seq"]) == (160, 120, 7)
    assert pixels.max() > 0


def test_camera_moves_together_give_one_frame_then_one_state(session):
    replies = step(session, *({"type": "camera", "op": "orbit", "dx": 4, "dy": 0} for _ in range(5)))
    assert [r[0]["type"] if isinstance(r, tuple) else r["type"] for r in replies] == ["frame", "state"]


def test_messages_that_arrive_together_give_one_frame_of_the_newest_state(session):
    replies = step(session, *({"type": "set", "path": ["lights", 0, "diffuse"], "value": [v, v, v], "seq": n}
                              for n, v in enumerate((0.1, 0.5, 0.9), start=1)))
    header, newest = frame_of(replies)
    assert header["seq"] == 3
    _, alone = frame_of(step(session, {"type": "set", "path": ["lights", 0, "diffuse"], "value": [0.9] * 3}))
    assert np.array_equal(newest, alone)


def test_nothing_changed_means_no_frame(session):
    assert step(session) == []


def test_a_refused_edit_changes_nothing_and_says_which_key(session):
    _, before = frame_of(step(session, {"type": "set", "path": ["render", "convention"], "value": "opengl"}))
    replies = step(session, {"type": "set", "path": ["materials", "red", "shininess"], "value": -3})
    assert errors_of(replies) == ["spheres.toml: materials.red.shininess: Input should be greater than or equal to 0"]
    assert session.description["materials"]["red"]["shininess"] == 40
    assert not any(isinstance(r, tuple) for r in replies)


def test_the_downloaded_scene_is_the_state_and_renders_to_the_frame(session, folder):
    step(session, {"type": "set", "path": ["render", "specular"], "value": "phong"},
         {"type": "set", "path": ["materials", "floor", "diffuse"], "value": [0.2, 0.5, 0.3]},
         {"type": "switch_light", "index": 0, "on": False},
         {"type": "camera", "op": "orbit", "dx": 12, "dy": -4})
    _, shown = frame_of(step(session, {"type": "set", "path": ["lights", 1, "spot_exponent"], "value": 9}))
    (header, payload), = step(session, {"type": "download", "format": "toml"})
    assert header["name"] == "spheres-explored.toml"
    saved = tomllib.loads(payload.decode("utf-8"))
    assert len(saved["lights"]) == 1 and saved["lights"][0]["spot_exponent"] == 9
    path = folder / header["name"]
    path.write_bytes(payload)
    result = inei.render(path)
    assert np.array_equal(result.to_8bit(), shown[..., :3])
    (png_header, png), = step(session, {"type": "download", "format": "png"})
    assert np.array_equal(np.asarray(Image.open(io.BytesIO(png)))[..., :3], shown[..., :3])


def test_term_views_add_up_to_the_image(session):
    step(session, {"type": "set", "path": ["materials", "red", "emission"], "value": [0.1, 0.0, 0.0]})
    scene = session.scene()
    renderer = session.renderer(scene)
    terms = renderer.render(aovs=True).aovs
    from inei.web.session import term_view

    views = {mode: term_view(terms, mode, 0, 2, "clamp")[0].astype(int) for mode in ("ambient", "diffuse", "specular")}
    beauty = renderer.render().image
    linear_sum = sum(terms[f"light{k}.{t}"] for k in range(2) for t in ("ambient", "diffuse", "specular")) + \
        terms["emission"] + terms["global_ambient"] + terms["background"]
    assert np.allclose(linear_sum, beauty, atol=1e-5)
    assert all(view.shape == (120, 160, 3) for view in views.values())
    _, spot = frame_of(step(session, {"type": "view", "mode": "spot", "light": 1}))
    header, _ = frame_of(step(session, {"type": "view", "mode": "attenuation", "light": 0}))
    assert header["sides"][0]["colorbar"]["high"] >= 1.0
    assert len({tuple(p) for p in spot[..., :3].reshape(-1, 3)}) > 2   # a heat map, not a flat colour


def test_a_split_view_joins_the_left_of_one_render_to_the_right_of_the_other(session):
    _, phong = frame_of(step(session, {"type": "set", "path": ["render", "specular"], "value": "phong"}))
    _, blinn = frame_of(step(session, {"type": "set", "path": ["render", "specular"], "value": "blinn"}))
    header, split = frame_of(step(session, {"type": "view", "split": "specular"}))
    assert [side["label"] for side in header["sides"]] == ["Phong", "Blinn-Phong"]
    assert np.array_equal(split[:, :80], phong[:, :80]) and np.array_equal(split[:, 80:], blinn[:, 80:])


def test_the_path_view_refines_pass_by_pass_to_the_scenes_spp(session):
    step(session, {"type": "set", "path": ["camera", "resolution"], "value": [32, 24]},
         {"type": "set", "path": ["render", "spp"], "value": 3})
    header, _ = frame_of(step(session, {"type": "set", "path": ["render", "integrator"], "value": "path"}))
    counts = [header["sides"][0]["samples"]]
    while session.refining:
        counts.append(frame_of(step(session))[0]["sides"][0]["samples"])
    assert counts == [1, 2, 3]
    refined = session._progressive[("", False)].image()
    rendered = inei.render(session.scene()).image
    assert np.allclose(refined, rendered, atol=1e-5)


def test_an_adaptive_scenes_path_view_refines_with_every_pixel_alike(session):
    step(session, {"type": "set", "path": ["camera", "resolution"], "value": [32, 24]},
         {"type": "set", "path": ["render", "spp"], "value": 3},
         {"type": "set", "path": ["render", "sampling"], "value": "adaptive"})
    frame_of(step(session, {"type": "set", "path": ["render", "integrator"], "value": "path"}))
    while session.refining:
        step(session)
    refined = session._progressive[("", False)].image()
    uniform = inei.render(session.scene(), sampling="uniform").image
    assert np.allclose(refined, uniform, atol=1e-5)


def test_adding_moving_and_removing_lights(session):
    step(session, {"type": "add_light", "kind": "point"})
    assert len(session.description["lights"]) == 3
    camera = session.scene().camera
    step(session, {"type": "move_light", "index": 2, "x": 30.5, "y": 40.5})
    x, y, _ = camera.project(np.array(session.description["lights"][2]["position"]))
    assert (x, y) == pytest.approx((30.5, 40.5), abs=1e-6)
    errors = errors_of(step(session, {"type": "move_light", "index": 9, "x": 1, "y": 1}))
    assert errors == ["index: there are 3 lights"]
    step(session, {"type": "switch_light", "index": 2, "on": False}, {"type": "remove_light", "index": 0})
    assert len(session.description["lights"]) == 2 and session.off == {1}
    assert [light.position for light in session.scene().lights] == [(-2.0, 3.0, 2.0)]   # the spot, still on


def test_changing_a_lights_type_keeps_the_keys_the_new_type_has(session):
    replies = step(session, {"type": "set", "path": ["lights", 1, "type"], "value": "point"})
    assert replies[-1]["type"] == "state"
    light = session.description["lights"][1]
    assert light["type"] == "point" and "direction" not in light and light["position"] == (-2.0, 3.0, 2.0)


def test_bounds_are_errors_in_the_page(folder):
    session = ExplorerSession(folder, Bounds(max_resolution=256, max_local_spp=4, max_lights=3))
    step(session, {"type": "open", "scene": "spheres.toml"})
    assert errors_of(step(session, {"type": "set", "path": ["camera", "resolution"], "value": [512, 512]})) == [
        "spheres.toml: camera.resolution: the explorer renders at most 256 pixels a side (got 512x512)"]
    assert errors_of(step(session, {"type": "set", "path": ["render", "spp"], "value": 9})) == [
        "spheres.toml: render.spp: the explorer's local view takes at most 4 spp (got 9)"]
    assert errors_of(step(session, {"type": "add_light"}, {"type": "add_light"})) == [
        "spheres.toml: lights: the explorer takes at most 3 lights"]


def test_files_outside_the_served_folder_are_refused(folder, tmp_path):
    outside = tmp_path / "outside.toml"
    outside.write_text((folder / "spheres.toml").read_text())
    (folder / "link.toml").symlink_to(outside)
    session = ExplorerSession(folder)
    for name in ("../outside.toml", str(outside), "link.toml"):
        (error,) = errors_of(step(session, {"type": "open", "scene": name}))
        assert "resolves outside the allowed folder" in error, error
    assert session.base is None
    assert "link.toml" not in list_scenes(folder)


def test_the_scene_list_has_the_folders_scenes(folder):
    listed = scene_list(folder)
    assert {"spheres.toml", "bad_mesh.toml", "more/spheres_copy.toml"} <= set(listed["scenes"])


def test_gallery_entries_open_with_their_overrides():
    from inei.io.examples import EXAMPLES_DIR

    entries = scene_list(EXAMPLES_DIR)["gallery"]
    fit = next(e for e in entries if e["entry"].endswith("blinn_match = fit: Phong | Blinn fitted"))
    session = ExplorerSession(EXAMPLES_DIR)
    (*_, state) = step(session, {"type": "open", **fit})
    assert state["values"]["render"]["blinn_match"] == "fit"


def test_the_exr_download_holds_the_linear_image_and_the_term_buffers(session, tmp_path):
    from inei.io.images import read_image

    (header, data), = step(session, {"type": "download", "format": "exr"})
    path = tmp_path / header["name"]
    path.write_bytes(data)
    assert np.allclose(read_image(path), session.renderer(session.scene()).render().image)
    import OpenEXR

    with OpenEXR.File(str(path)) as exr:
        names = set(exr.channels())
    assert any(name.startswith("light1.diffuse") for name in names), sorted(names)[:10]


def test_the_denoised_path_view_and_a_path_pixel_explained(session):
    step(session, {"type": "set", "path": ["camera", "resolution"], "value": [32, 24]},
         {"type": "set", "path": ["render", "spp"], "value": 2}, {"type": "set", "path": ["render", "integrator"],
                                                                     "value": "path"})
    while session.refining:
        step(session)
    _, noisy = frame_of(step(session, {"type": "view", "denoise": False}))
    header, denoised = frame_of(step(session, {"type": "view", "denoise": True}))
    while session.refining:
        header, denoised = frame_of(step(session))
    assert header["sides"][0]["samples"] == 2
    assert np.any(denoised != noisy)
    (explained,) = step(session, {"type": "explain", "x": 10, "y": 12})
    assert explained["text"].startswith("pixel (10, 12): path integrator") and "± " in explained["text"]


def test_a_per_light_view_whose_light_goes_off_returns_to_the_image(session):
    step(session, {"type": "view", "mode": "spot", "light": 1})
    replies = step(session, {"type": "switch_light", "index": 1, "on": False})
    assert errors_of(replies) == [] and session.view.mode == "beauty"
    frame_of(replies)
    assert errors_of(step(session, {"type": "view", "mode": "light", "light": 1})) == [
        "view.light: lights switched on: 1"]


@pytest.mark.slow
def test_every_example_opens_renders_and_explains_a_pixel():
    from inei.io.examples import EXAMPLES_DIR

    listed = list_scenes(EXAMPLES_DIR)
    assert not any(name.startswith("jobs/") for name in listed)      # batch jobs are not scenes
    for name in listed:
        session = ExplorerSession(EXAMPLES_DIR)
        opened = step(session, {"type": "open", "scene": name})
        explained = step(session, {"type": "explain", "x": 5, "y": 5})    # a progressive view also refines
        assert errors_of(opened + explained) == [], name
        frame_of(opened)
        assert explained[0]["type"] == "explain" and explained[0]["text"].startswith("pixel (5, 5)"), name


def test_a_gltf_file_of_the_served_folder_opens_and_its_download_renders_to_the_frame(tmp_path):
    import shutil

    from tests.paths import ASSETS

    shutil.copy(ASSETS / "gltf-blender-io" / "tests" / "gltf" / "Box.glb", tmp_path / "Box.glb")
    assert list_scenes(tmp_path) == ["Box.glb"]
    session = ExplorerSession(tmp_path)
    opened = step(session, {"type": "open", "scene": "Box.glb"})
    assert errors_of(opened) == []
    assert session.description["objects"] == [{"mesh": "Box.glb"}] and session.description["lights"]
    assert any("Box.glb" in notice and "not editable here" in notice for notice in session.notices)  # metallic-roughness
    step(session, {"type": "set", "path": ["camera", "resolution"], "value": [48, 40]},
         {"type": "camera", "op": "orbit", "dx": 6, "dy": 3})
    _, shown = frame_of(step(session, {"type": "set", "path": ["lights", 0, "diffuse"], "value": [0.9, 0.6, 0.3]}))
    (header, payload), = step(session, {"type": "download", "format": "toml"})
    assert header["name"] == "Box-explored.toml"
    path = tmp_path / header["name"]
    path.write_bytes(payload)
    assert np.array_equal(inei.render(path).to_8bit(), shown)


TWO_MATERIAL_OBJ = "mtllib two.mtl\nv -1 -1 0\nv 1 -1 0\nv -1 1 0\nv 1 1 0\nusemtl red\nf 1 2 3\nusemtl blue\nf 2 4 3\n"
TWO_MATERIAL_MTL = "newmtl red\nKd 0.8 0.1 0.1\nnewmtl blue\nKd 0.1 0.1 0.8\nKs 0.5 0.5 0.5\nNs 20\n"


def test_a_mesh_files_materials_are_edited_and_the_download_renders_the_edit(tmp_path):
    (tmp_path / "two.obj").write_text(TWO_MATERIAL_OBJ)
    (tmp_path / "two.mtl").write_text(TWO_MATERIAL_MTL)
    (tmp_path / "quad.toml").write_text('[camera]\nresolution = [40, 32]\n\n[materials.red]\ndiffuse = 0.5\n\n'
                                        '[[lights]]\ntype = "point"\nposition = [0, 0, 3]\n\n'
                                        '[[objects]]\nmesh = "two.obj"\n')
    session = ExplorerSession(tmp_path)
    _, before = frame_of(step(session, {"type": "open", "scene": "quad.toml"}))
    assert session.description["objects"][0]["materials"] == {"red": "red_1", "blue": "blue"}   # "red" was taken
    assert session.description["materials"]["blue"]["shininess"] == 20
    edited = step(session, {"type": "set", "path": ["materials", "blue", "diffuse"], "value": [0.9, 0.9, 0.1]})
    _, shown = frame_of(edited)
    assert not np.array_equal(shown, before)
    (header, payload), = step(session, {"type": "download", "format": "toml"})
    path = tmp_path / header["name"]
    path.write_bytes(payload)
    assert np.array_equal(inei.render(path).to_8bit(), shown)
    import tomli_w

    unedited = tomllib.loads(payload.decode("utf-8"))
    unedited["materials"]["blue"]["diffuse"] = [0.1, 0.1, 0.8]
    (tmp_path / "unedited.toml").write_text(tomli_w.dumps(unedited))
    assert np.array_equal(inei.render(tmp_path / "unedited.toml").to_8bit(), before)   # as the MTL had it
