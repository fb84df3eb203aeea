"""Jobs on a real Dask distributed cluster started by the tests, and on the local process pool."""
from __future__ import annotations

import os
import signal

import distributed
import pytest

from inei.batch import run_job  # noqa: E402
from inei.batch.manifest import file_sha256  # noqa: E402
from inei.io.images import read_image  # noqa: E402

from tests.batch.jobs import SIZE, write_job  # noqa: E402
from tests.batch.slow import slow_render_item  # noqa: E402

SWEEP = '[sweep.product]\n"materials.red.shininess" = [2, 20, 200]\n"camera.fov" = [20, 30]\n'


def assert_every_item_once_and_intact(report, folder, count):
    indices = report.table.column("index").to_pylist()
    assert indices == list(range(count))
    for row in report.table.to_pylist():
        path = folder / row["png_path"]
        assert file_sha256(path) == row["png_sha256"]
        assert read_image(path).shape == (SIZE, SIZE, 3)
    assert sorted(p.name for p in folder.glob("item_*.png")) == [f"item_{i:05d}.png" for i in range(count)]


@pytest.fixture(scope="module")
def threads_cluster():
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=False, dashboard_address=":0") as cluster:
        yield cluster


def test_a_job_runs_unchanged_on_a_scheduler_address(tmp_path, threads_cluster):
    job = write_job(tmp_path, SWEEP)
    report = run_job(job, scheduler=threads_cluster.scheduler_address)
    assert not report.failed and sorted(report.rendered) == list(range(6))
    assert_every_item_once_and_intact(report, tmp_path / "out", 6)
    again = run_job(job, scheduler=threads_cluster.scheduler_address)
    assert again.rendered == [] and again.skipped == list(range(6))


@pytest.mark.slow
def test_killing_a_worker_mid_job_loses_and_duplicates_nothing(tmp_path):
    job = write_job(tmp_path, SWEEP)
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=":0") as cluster, \
            distributed.Client(cluster) as client:
        pids = list(client.run(os.getpid).values())
        killed = []

        def kill_after_first(progress):
            if progress.done - progress.skipped >= 1 and not killed:
                os.kill(pids[0], signal.SIGKILL)
                killed.append(pids[0])

        report = run_job(job, client=client, progress=kill_after_first, render=slow_render_item)
    assert killed and not report.failed
    assert_every_item_once_and_intact(report, tmp_path / "out", 6)


@pytest.mark.slow
def test_the_local_process_pool_renders_what_this_process_renders(tmp_path):
    pooled, inline = tmp_path / "pooled", tmp_path / "inline"
    for folder, workers in ((pooled, 2), (inline, 1)):
        folder.mkdir()
        report = run_job(write_job(folder, SWEEP), workers=workers)
        assert not report.failed
    for name in (f"item_{i:05d}.png" for i in range(6)):
        assert file_sha256(pooled / "out" / name) == file_sha256(inline / "out" / name)
