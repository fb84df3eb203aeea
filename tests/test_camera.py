"""The orthographic camera: its rays, its projection, and the rasteriser against ray casting."""
import numpy as np

from inei.camera import Camera
from inei.geometry import primitives
from inei.geometry.visibility import primary_hits


def orthographic(**changes):
    options = dict(position=(0.3, 0.2, 4.0), look_at=(0.3, 0.2, 0.0), width=40, height=30,
                   projection="orthographic", view_height=3.0)
    options.update(changes)
    return Camera(**options)


def test_rays_are_parallel_and_start_on_the_image_plane():
    camera = orthographic()
    directions = camera.ray_directions()
    origins = camera.ray_origins()
    assert np.allclose(directions, (0, 0, -1))
    assert np.allclose(origins[..., 2], 4.0)
    width = origins[0, 0, -1, 0] - origins[0, 0, 0, 0]
    height = origins[0, 0, 0, 1] - origins[0, -1, 0, 1]
    assert np.isclose(width, 3.0 * 40 / 30 * (39 / 40)) and np.isclose(height, 3.0 * 29 / 30)


def test_project_inverts_the_rays():
    camera = orthographic()
    points = camera.ray_origins()[0] + 2.5 * camera.ray_directions()[0]
    projected = camera.project(points)
    xs, ys = np.meshgrid(np.arange(40) + 0.5, np.arange(30) + 0.5)
    assert np.allclose(projected[..., 0], xs) and np.allclose(projected[..., 1], ys)
    assert np.allclose(projected[..., 2], 2.5)


def test_the_rasteriser_sees_what_rays_see():
    mesh = primitives.sphere(radius=1.0)
    camera = orthographic(position=(0.4, 1.5, 3.5), look_at=(0.0, 0.0, 0.0), width=48, height=36)
    offsets = ((0.5, 0.5), (0.25, 0.75))
    raster = primary_hits(mesh.positions, mesh.faces, camera, offsets, method="raster")
    rays = primary_hits(mesh.positions, mesh.faces, camera, offsets, method="embree")
    agree = raster.face_id == rays.face_id
    assert agree.mean() > 0.99 and (raster.face_id >= 0).mean() > 0.2
    both = agree & (raster.face_id >= 0)
    assert np.allclose(raster.t[both], rays.t[both], atol=1e-4)
