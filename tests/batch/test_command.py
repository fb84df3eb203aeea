"""``inei batch`` and ``inei render --scheduler`` as a user runs them."""
from __future__ import annotations

import numpy as np
import pytest
from typer.testing import CliRunner

from inei import api
from inei.cli import app
from inei.io.images import read_image

from tests.batch.jobs import PATH_SCENE, write_job, write_scene


def run(*args):
    return CliRunner().invoke(app, [str(a) for a in args])


def test_batch_renders_a_job_then_skips_it(tmp_path):
    job = write_job(tmp_path, '[sweep.product]\n"camera.fov" = [20, 30]\n')
    result = run("batch", job, "--workers", "1", "--contact-sheet", "--manifest", "jsonl")
    assert result.exit_code == 0, result.output
    assert "2 rendered, 0 already done, 0 failed" in result.output
    assert (tmp_path / "out" / "manifest.jsonl").is_file() and (tmp_path / "out" / "contact_sheet.png").is_file()
    result = run("batch", job, "--workers", "1", "--manifest", "jsonl")
    assert result.exit_code == 0 and "0 rendered, 2 already done" in result.output


def test_batch_bad_job_is_one_line_and_status_2(tmp_path):
    job = write_job(tmp_path, '[sweep.product]\n"materials.nothing.shininess" = [1]\n')
    result = run("batch", job)
    assert result.exit_code == 2
    assert result.output.strip().splitlines() == [
        f"inei: {job}: sweep.product.materials.nothing.shininess: the scene has no materials.nothing"]


def test_batch_options_are_checked(tmp_path):
    job = write_job(tmp_path, '[sweep.product]\n"camera.fov" = [20, 30]\n')
    for option, value in (("--workers", "0"), ("--manifest", "csv")):
        result = run("batch", job, option, value)
        assert result.exit_code == 2 and result.output.startswith(f"inei: {option}: "), result.output
    result = run("batch", job, "--video")
    assert result.exit_code == 2 and "animation" in result.output


def test_batch_reports_a_failed_item_and_exits_1(tmp_path):
    job = write_job(tmp_path, '[sweep.product]\n"objects.0.material" = ["red", "green"]\n')
    result = run("batch", job, "-o", tmp_path / "elsewhere", "--workers", "1")
    assert result.exit_code == 1
    assert "inei: item_00001:" in result.output and "1 rendered" in result.output
    assert (tmp_path / "elsewhere" / "item_00000.png").is_file()


def test_render_with_a_scheduler_splits_the_samples(tmp_path):
    import distributed

    scene = write_scene(tmp_path, PATH_SCENE)
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=False, dashboard_address=":0") as cluster:
        result = run("render", scene, "-o", tmp_path / "split.exr", "--spp", "6", "--scheduler",
                     cluster.scheduler_address)
    assert result.exit_code == 0, result.output
    expected = api.render(api.load_scene(scene), spp=6).image
    np.testing.assert_allclose(read_image(tmp_path / "split.exr"), expected, rtol=1e-6, atol=1e-7)


@pytest.mark.slow
def test_ctrl_c_stops_a_local_pool_cleanly_and_a_rerun_resumes(tmp_path):
    import os
    import signal
    import subprocess
    import sys
    import time

    import pyarrow.parquet as pq

    from tests.paths import ROOT

    count = 400     # enough that a quiet machine cannot finish them all before the Ctrl-C lands
    job = write_job(tmp_path, f'[set]\n"camera.resolution" = [64, 64]\n[sweep.product]\n'
                              f'"materials.red.shininess" = {list(range(1, count + 1))}\n')
    environment = dict(os.environ, PYTHONPATH=str(ROOT))
    command = [sys.executable, "-m", "inei", "batch", str(job), "--workers", "2"]
    process = subprocess.Popen(command, env=environment, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
                               preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))
    manifest = tmp_path / "out" / "manifest.parquet"
    deadline = time.monotonic() + 120
    while not manifest.exists() and process.poll() is None and time.monotonic() < deadline:
        time.sleep(0.1)
    process.send_signal(signal.SIGINT)
    output, _ = process.communicate(timeout=120)
    assert process.returncode == 130, output
    assert "interrupted; run it again to resume" in output
    finished = pq.read_table(manifest).column("index").to_pylist()
    assert 0 < len(finished) < count
    result = subprocess.run(command, env=environment, capture_output=True, text=True, timeout=300)
    assert result.returncode == 0, result.stderr
    assert f"{count - len(finished)} rendered, {len(finished)} already done" in result.stderr
    assert pq.read_table(manifest).column("index").to_pylist() == list(range(count))
