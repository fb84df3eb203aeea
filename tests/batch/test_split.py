"""A path trace split into sample ranges on a Dask cluster equals the single-process render to float rounding."""
from __future__ import annotations

import distributed
import numpy as np
import pytest

from inei import api  # noqa: E402
from inei.batch.split import render_split, sample_ranges  # noqa: E402
from inei.errors import InputError  # noqa: E402

from tests.batch.jobs import PATH_SCENE, SCENE, write_scene  # noqa: E402

FLOAT32_ROUNDING = 4 * np.finfo(np.float32).eps    # the parts' means are float32: a few ulps


def test_sample_ranges_cover_every_sample_once():
    for spp, parts in ((12, 5), (3, 8), (4096, 7), (1, 1)):
        ranges = sample_ranges(spp, parts)
        samples = [s for first, count in ranges for s in range(first, first + count)]
        assert samples == list(range(spp)) and len(ranges) == min(spp, parts)


@pytest.fixture(scope="module")
def cluster():
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=False, dashboard_address=":0") as cluster:
        yield cluster


def test_split_render_equals_the_single_process_render(tmp_path, cluster):
    scene = api.load_scene(write_scene(tmp_path, PATH_SCENE))
    single = api.render(scene, aovs=True)
    split = render_split(scene, scheduler=cluster.scheduler_address, parts=5, aovs=True)
    assert split.spp == single.spp == 12
    assert single.image.max() > 0.1
    np.testing.assert_allclose(split.image, single.image, rtol=FLOAT32_ROUNDING, atol=1e-7)
    for name, buffer in single.aovs.items():
        np.testing.assert_allclose(split.aovs[name], buffer, rtol=FLOAT32_ROUNDING, atol=1e-6, err_msg=name)
    # A range is not the whole: the merge is not a copy of one part
    part = api.render(scene, spp=4, first_sample=4)
    assert not np.allclose(part.image, single.image, rtol=1e-3)


def test_a_split_local_render_is_refused(tmp_path, cluster):
    with pytest.raises(InputError) as caught:
        render_split(api.load_scene(write_scene(tmp_path, SCENE)), scheduler=cluster.scheduler_address)
    assert caught.value.field == "integrator"


def test_a_split_adaptive_render_is_refused(tmp_path, cluster):
    scene = api.apply_overrides(api.load_scene(write_scene(tmp_path, SCENE)), integrator="path", sampling="adaptive")
    with pytest.raises(InputError) as caught:
        render_split(scene, scheduler=cluster.scheduler_address)
    assert caught.value.field == "sampling"
