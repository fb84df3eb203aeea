"""Sweeps plan the right items: products, zips, generated directions, animations and scene sweeps."""
from __future__ import annotations

import itertools
import math

import numpy as np
import pytest

from inei.batch.job import read_job
from inei.batch.plan import fibonacci_directions, interpolate_keyframes, orbit_point, plan_items
from inei.batch.scenes import load_item_scene

from tests.batch.jobs import SCENE, write_job, write_scene


def plan(tmp_path, body):
    return plan_items(read_job(write_job(tmp_path, body)))


def test_a_product_takes_every_combination_in_row_major_order(tmp_path):
    shininess, colours = [1, 10, 100], [[1, 1, 1], [1, 0, 0]]
    items = plan(tmp_path, f'[sweep.product]\n"materials.red.shininess" = {shininess}\n'
                           f'"lights.0.diffuse" = {colours}\n')
    assert [(i.changes["materials.red.shininess"], i.changes["lights.0.diffuse"]) for i in items] == \
        list(itertools.product(shininess, colours))
    assert [i.index for i in items] == list(range(6))
    assert len({i.key(tmp_path) for i in items}) == 6


def test_zipped_lists_step_together_and_multiply_with_the_product(tmp_path):
    items = plan(tmp_path, '[set]\n"render.spp" = 2\n[sweep.zip]\n"materials.red.shininess" = [1, 2, 3]\n'
                           '"objects.0.material" = ["red", "blue", "red"]\n'
                           '[sweep.product]\n"camera.fov" = [20, 30]\n')
    assert len(items) == 6
    pairs = {(i.changes["materials.red.shininess"], i.changes["objects.0.material"]) for i in items}
    assert pairs == {(1, "red"), (2, "blue"), (3, "red")}
    assert all(i.changes["render.spp"] == 2 and "render.spp" not in i.parameters for i in items)


def test_an_item_renders_the_changed_scene(tmp_path):
    items = plan(tmp_path, '[sweep.product]\n"objects.0.material" = ["blue"]\n"camera.resolution" = [[8, 4]]\n')
    scene = load_item_scene(items[0].scene, items[0].changes)
    assert (scene.camera.width, scene.camera.height) == (8, 4)
    assert scene.objects[0].mesh.materials[0].diffuse == pytest.approx((0.2, 0.2, 0.8))


def test_a_sweep_over_scene_files_renders_each(tmp_path):
    write_scene(tmp_path, SCENE.replace("[0.8, 0.2, 0.2]", "[0.1, 0.9, 0.1]"), "green.toml")
    items = plan(tmp_path, '[sweep.product]\nscene = ["scene.toml", "green.toml"]\n')
    assert [i.scene.name for i in items] == ["scene.toml", "green.toml"]
    assert [i.parameters["scene"] for i in items] == ["scene.toml", "green.toml"]
    assert items[0].key(tmp_path) != items[1].key(tmp_path)


@pytest.mark.parametrize("hemisphere", [False, True])
def test_generated_directions_are_unit_and_cover_the_sphere_evenly(hemisphere):
    pole = np.array([0.0, 0.0, -1.0])
    d = np.asarray(fibonacci_directions(400, pole, hemisphere))
    np.testing.assert_allclose(np.linalg.norm(d, axis=1), 1.0, atol=1e-9)
    heights = d @ pole
    if hemisphere:
        assert heights.min() >= 0.0
    # Archimedes: equal heights are equal areas, so heights are uniform on [-1, 1] (or [0, 1])
    low = 0.0 if hemisphere else -1.0
    counts, _ = np.histogram(heights, bins=4, range=(low, 1.0))
    assert counts.max() - counts.min() <= 1
    assert abs(d[:, :2].mean(axis=0)).max() < 0.05


def test_keyframes_interpolate_linearly_and_hold_at_the_ends():
    keyframes = [(0, [0.0, 0.0, 0.0]), (10, [10.0, 0.0, -5.0]), (20, [10.0, 10.0, -5.0])]
    assert interpolate_keyframes(keyframes, 5) == pytest.approx([5.0, 0.0, -2.5])
    assert interpolate_keyframes(keyframes, 15) == pytest.approx([10.0, 5.0, -5.0])
    assert interpolate_keyframes(keyframes, -3) == [0.0, 0.0, 0.0]
    assert interpolate_keyframes(keyframes, 99) == [10.0, 10.0, -5.0]
    assert interpolate_keyframes([(0, "red"), (4, "blue")], 3) == "red"


def test_an_orbit_keeps_the_distance_to_its_axis():
    point = orbit_point([3.0, 1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0], math.pi / 2)
    assert point == pytest.approx([1.0, 1.0, -2.0])


def test_a_turntable_circles_the_camera_once(tmp_path):
    items = plan(tmp_path, '[animation]\nframes = 8\nfps = 4\n[[animation.tracks]]\nkey = "camera.position"\n'
                           'orbit = { center = [0, 0, 0], axis = [0, 1, 0], degrees = 360 }\n'
                           '[[animation.tracks]]\nkey = "lights.0.position"\nkeyframes = [[0, [0, 0, 4]], [8, [8, 0, 4]]]\n')
    assert [i.frame for i in items] == list(range(8))
    positions = np.array([i.changes["camera.position"] for i in items])
    np.testing.assert_allclose(np.linalg.norm(positions, axis=1), 5.0)
    np.testing.assert_allclose(positions[2], [5.0, 0.0, 0.0], atol=1e-12)   # a quarter turn about +y from +z
    assert [i.changes["lights.0.position"][0] for i in items] == pytest.approx(list(range(8)))
