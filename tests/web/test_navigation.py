"""Camera orbit, pan and zoom, and a light moved under the pointer."""
import numpy as np
import pytest

from inei.camera import Camera
from inei.web.navigation import orbit, pan, under_pixel, zoom

CAMERA = Camera(position=(1.0, 2.0, 6.0), look_at=(0.0, 0.5, 0.0), fov=40.0, width=200, height=100)


def distance(position, target=CAMERA.look_at) -> float:
    return float(np.linalg.norm(np.subtract(position, target)))


def test_orbit_keeps_the_distance_to_the_look_at_point():
    moved = orbit(CAMERA, 37.0, -12.0)["position"]
    assert distance(moved) == pytest.approx(distance(CAMERA.position))
    assert not np.allclose(moved, CAMERA.position)


def test_a_drag_across_the_image_turns_the_eye_once_around():
    assert orbit(CAMERA, CAMERA.width, 0.0)["position"] == pytest.approx(list(CAMERA.position))


def test_orbit_stops_short_of_the_pole():
    moved = orbit(CAMERA, 0.0, 10_000.0)["position"]
    up = np.subtract(moved, CAMERA.look_at) / distance(moved)
    assert abs(up[1]) < 0.999


def test_pan_keeps_the_point_under_the_pointer():
    keys = pan(CAMERA, 20.0, -10.0)
    moved = Camera(keys["position"], keys["look_at"], CAMERA.up, CAMERA.fov, CAMERA.width, CAMERA.height)
    x, y, _ = moved.project(np.asarray(CAMERA.look_at))
    assert (x, y) == pytest.approx((CAMERA.width / 2 + 20.0, CAMERA.height / 2 - 10.0))


def test_zoom_moves_along_the_line_of_sight():
    closer = zoom(CAMERA, 0.0, -100.0)["position"]
    assert distance(closer) < distance(CAMERA.position)
    direction = np.subtract(closer, CAMERA.look_at) / distance(closer)
    assert direction == pytest.approx(np.subtract(CAMERA.position, CAMERA.look_at) / distance(CAMERA.position))


def test_a_light_moved_under_a_pixel_keeps_its_depth():
    light = (0.5, 1.5, 1.0)
    moved = under_pixel(CAMERA, 150.0, 30.0, light)
    x, y, depth = CAMERA.project(np.asarray(moved))
    assert (x, y) == pytest.approx((150.0, 30.0))
    assert depth == pytest.approx(CAMERA.project(np.asarray(light))[2])
