"""Ambient occlusion: open floor, contact shadow, and the background as sky."""
from __future__ import annotations

import numpy as np
import pytest

from inei.integrators.ao import render_ao
from tests.integrators.room import scene


def test_ambient_occlusion(tmp_path):
    s = scene(tmp_path, width=48, height=36).with_settings(ao_distance=0.5, background=(0.3, 0.3, 0.3))
    image = render_ao(s, spp=64).image
    assert np.all(image <= 1.0) and np.all(image >= 0.0)
    open_floor = s.camera.project(np.array([[1.2, 0.0, 1.0]]))[0]  # 1.5 from the ball, inside the frame
    assert image[int(open_floor[1]), int(open_floor[0]), 0] == 1.0
    contact = s.camera.project(np.array([[0.0, 0.0, 0.45]]))[0]
    assert image[int(contact[1]), int(contact[0]), 0] < 0.7
    assert image[0, 0, 0] == pytest.approx(0.3)          # sky: the background
