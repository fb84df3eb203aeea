"""Running jobs in this process: the manifest and its checksums, resuming, retries and Ctrl-C."""
from __future__ import annotations

import json

import numpy as np
import pyarrow.parquet as pq
import pytest

from inei.batch import run_job
from inei.batch.items import render_item
from inei.batch.manifest import file_sha256
from inei.io.images import read_image

from tests.batch.jobs import SIZE, write_job

SWEEP = '[sweep.product]\n"materials.red.shininess" = [2, 20, 200]\n"lights.0.color" = [[1, 1, 1], [0, 0, 1]]\n'


class Recorder:
    """Renders items for real and records which; can fail chosen items a given number of times."""

    def __init__(self, failures=None, interrupt_at=None):
        self.calls, self.failures, self.interrupt_at = [], dict(failures or {}), interrupt_at

    def __call__(self, task):
        self.calls.append(task.index)
        if task.index == self.interrupt_at:
            raise KeyboardInterrupt
        if self.failures.get(task.index, 0) > 0:
            self.failures[task.index] -= 1
            raise RuntimeError(f"flaky item {task.index}\nsecond line")
        return render_item(task)


def test_manifest_has_a_row_per_item_with_parameters_metadata_and_checksums(tmp_path):
    job = write_job(tmp_path, 'formats = ["png", "exr"]\nbuffers = ["normal", "depth", "mask"]\n' + SWEEP)
    report = run_job(job, workers=1)
    assert sorted(report.rendered) == list(range(6)) and not report.failed
    table = pq.read_table(tmp_path / "out" / "manifest.parquet")
    assert table.equals(report.table)
    rows = table.to_pylist()
    assert [row["index"] for row in rows] == list(range(6))
    assert [(row["materials.red.shininess"], row["lights.0.color"]) for row in rows][:2] == \
        [(2, [1.0, 1.0, 1.0]), (2, [0.0, 0.0, 1.0])]
    for row in rows:
        for name in ("png", "exr", "normal", "depth", "mask"):
            path = tmp_path / "out" / row[f"{name}_path"]
            assert file_sha256(path) == row[f"{name}_sha256"]
        assert (row["width"], row["height"]) == (SIZE, SIZE) and row["render_seconds"] > 0
        assert row["camera.fx"] == pytest.approx(SIZE / 2 / np.tan(np.radians(15)))
        np.testing.assert_allclose(np.reshape(row["camera.to_world"], (4, 4))[:3, 3], [0, 0, 5])
        assert row["light0.type"] == "point" and row["light0.position"] == [2.0, 2.0, 4.0]
    mask = read_image(tmp_path / "out" / rows[0]["mask_path"])[..., 0]
    normal = read_image(tmp_path / "out" / rows[0]["normal_path"])
    assert mask[SIZE // 2, SIZE // 2] == 1.0 and mask[0, 0] == 0.0
    np.testing.assert_allclose(normal[SIZE // 2, SIZE // 2], [0, 0, 1], atol=0.15)   # the sphere faces the camera
    blue_light = read_image(tmp_path / "out" / rows[1]["exr_path"])
    assert blue_light[..., 0].max() == 0.0 and blue_light[..., 2].max() > 0.0


def test_json_lines_manifest(tmp_path):
    job = write_job(tmp_path, 'manifest = "jsonl"\n[sweep.product]\n"camera.fov" = [20, 40]\n')
    report = run_job(job, workers=1)
    lines = (tmp_path / "out" / "manifest.jsonl").read_text().splitlines()
    assert [json.loads(line)["camera.fov"] for line in lines] == [20, 40] == report.table.column("camera.fov").to_pylist()


def test_a_rerun_skips_finished_items_and_redoes_missing_or_damaged_ones(tmp_path):
    job = write_job(tmp_path, SWEEP)
    first = Recorder()
    run_job(job, workers=1, render=first)
    assert sorted(first.calls) == list(range(6))
    again = Recorder()
    report = run_job(job, workers=1, render=again)
    assert again.calls == [] and report.skipped == list(range(6)) and report.table.num_rows == 6
    (tmp_path / "out" / "item_00001.png").unlink()
    damaged = tmp_path / "out" / "item_00004.png"
    damaged.write_bytes(damaged.read_bytes()[:-10] + b"0123456789")
    third = Recorder()
    report = run_job(job, workers=1, render=third)
    assert sorted(third.calls) == [1, 4] and sorted(report.skipped) == [0, 2, 3, 5]
    # A changed job renders only its new items
    job.write_text(job.read_text().replace("[2, 20, 200]", "[2, 20, 200, 500]"))
    fourth = Recorder()
    run_job(job, workers=1, render=fourth)
    assert sorted(fourth.calls) == [6, 7]


def test_a_failing_item_is_retried_and_reported_while_the_others_go_on(tmp_path):
    job = write_job(tmp_path, "retries = 2\n" + SWEEP)
    recorder = Recorder(failures={1: 1, 3: 99})
    report = run_job(job, workers=1, render=recorder)
    assert recorder.calls.count(1) == 2 and recorder.calls.count(3) == 3     # 1 + retries tries at most
    assert list(report.failed) == [3] and report.failed[3] == "RuntimeError: flaky item 3"
    assert report.attempts == {1: 2, 3: 3}
    assert sorted(report.rendered) == [0, 1, 2, 4, 5]
    assert report.table.column("index").to_pylist() == [0, 1, 2, 4, 5]


def test_bad_input_in_an_item_is_reported_without_retrying(tmp_path):
    job = write_job(tmp_path, '[sweep.product]\n"objects.0.material" = ["red", "green", "blue"]\n')
    recorder = Recorder()
    report = run_job(job, workers=1, render=recorder)
    assert recorder.calls.count(1) == 1 and list(report.failed) == [1]
    assert "green" in report.failed[1] and "\n" not in report.failed[1]
    assert sorted(report.rendered) == [0, 2]


def test_ctrl_c_stops_keeps_what_is_finished_and_a_rerun_renders_nothing_twice(tmp_path):
    job = write_job(tmp_path, SWEEP)
    stopped = Recorder(interrupt_at=3)
    report = run_job(job, workers=1, render=stopped)
    assert report.interrupted
    finished = report.table.column("index").to_pylist()
    assert finished == sorted(finished) and 3 not in finished and set(finished) == set(stopped.calls) - {3}
    assert list((tmp_path / "out").glob(".*tmp*")) == []
    resumed = Recorder()
    report = run_job(job, workers=1, render=resumed)
    assert not report.interrupted and set(resumed.calls) == set(range(6)) - set(finished)
    assert report.table.column("index").to_pylist() == list(range(6))
