"""The integrators' common result: the same image and AOV types from path, Whitted and AO."""
from __future__ import annotations

import numpy as np

from inei.integrators.ao import render_ao
from inei.integrators.path import render_path
from inei.integrators.whitted import render_whitted
from tests.integrators.room import scene


def test_all_three_integrators_return_the_same_kind_of_result(tmp_path):
    s = scene(tmp_path)
    for render in (render_path, render_whitted, render_ao):
        result = render(s, spp=2, aovs=True)
        assert result.image.shape == (24, 32, 3) and result.image.dtype == np.float32
        assert result.spp == 2 and np.all(np.isfinite(result.image))
        assert all(v.dtype == np.float32 and v.shape[:2] == (24, 32) for v in result.aovs.values())
