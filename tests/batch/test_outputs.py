"""The contact sheet and the video, and every example job, run at a small size."""
from __future__ import annotations

import numpy as np
import pytest
from PIL import Image

from inei.batch import run_job
from inei.batch.job import read_job
from inei.batch.plan import plan_items
from inei.batch.sheet import contact_sheet
from inei.batch.video import write_frames

from tests.batch.jobs import SIZE, write_job
from tests.paths import EXAMPLES

EXAMPLE_SIZE = [16, 16]


def test_a_two_axis_sweep_is_a_grid_of_its_images_with_their_values(tmp_path):
    job = read_job(write_job(tmp_path, '[sweep.product]\n"materials.red.shininess" = [2, 20]\n'
                                       '"lights.0.color" = [[1, 0, 0], [0, 1, 0], [0, 0, 1]]\n'))
    items = plan_items(job)
    images = [np.full((SIZE, SIZE, 3), 40 * k, np.uint8) for k in range(len(items))]
    sheet, layout, labels = contact_sheet(job, items, images)
    assert (layout.columns, layout.rows) == (3, 2)
    assert sheet.size == layout.size and sheet.size[0] > 3 * SIZE and sheet.size[1] > 2 * SIZE
    assert labels[4] == ["shininess = 20", "color = [0, 1, 0]"]
    pixels = np.asarray(sheet)
    for position, image in enumerate(images):   # each item's image is in its cell, in order
        x, y = layout.origin(position)
        x += (layout.cell[0] - SIZE) // 2
        np.testing.assert_array_equal(pixels[y:y + SIZE, x:x + SIZE], image)


def test_a_contact_sheet_from_a_job(tmp_path):
    job = write_job(tmp_path, '[sweep.product]\n"camera.fov" = [20, 30, 40]\n')
    report = run_job(job, workers=1, contact_sheet=True)
    sheet = Image.open(report.contact_sheet)
    assert sheet.size[0] >= 3 * SIZE and sheet.mode == "RGB"


def test_an_animation_becomes_a_readable_video_of_its_frames(tmp_path):
    import imageio_ffmpeg

    job = write_job(tmp_path, '[animation]\nframes = 6\nfps = 3\n[[animation.tracks]]\nkey = "lights.0.position"\n'
                              'keyframes = [[0, [-4, 0, 4]], [5, [4, 0, 4]]]\n')
    report = run_job(job, workers=1, video=True)
    reader = imageio_ffmpeg.read_frames(str(report.video))
    meta = next(reader)
    frames = [np.frombuffer(frame, np.uint8).reshape(meta["size"][1], meta["size"][0], 3) for frame in reader]
    assert len(frames) == 6 and tuple(meta["size"]) == (SIZE, SIZE) and meta["fps"] == 3
    # The light moves from left to right: so does the lit side of the sphere
    left, right = (frame[:, : SIZE // 2].mean() - frame[:, SIZE // 2:].mean() for frame in (frames[0], frames[-1]))
    assert left > 0 > right


def test_writing_frames_of_an_odd_size(tmp_path):
    import imageio_ffmpeg

    frames = [np.full((10, 14, 3), 30 * k, np.uint8) for k in range(4)]
    path = write_frames(tmp_path / "odd.mp4", frames, fps=2)
    reader = imageio_ffmpeg.read_frames(str(path))
    next(reader)
    assert len(list(reader)) == 4 and list(tmp_path.glob(".*tmp*")) == []


@pytest.mark.parametrize("name", sorted(p.name for p in (EXAMPLES / "jobs").glob("*.toml")))
def test_every_example_job_runs_at_a_small_size(tmp_path, name):
    job = read_job(EXAMPLES / "jobs" / name, output=tmp_path)
    count = len(plan_items(job))
    report = run_job(job, workers=1, changes={"camera.resolution": EXAMPLE_SIZE})
    assert not report.failed and report.table.num_rows == count
