"""Bad job files get one line naming the field, before anything is rendered."""
from __future__ import annotations

import pytest

from inei.batch import job as job_module
from inei.batch.job import read_job
from inei.batch.plan import check_items, plan_items
from inei.errors import InputError

from tests.batch.jobs import write_job


def problem(tmp_path, body: str) -> InputError:
    path = write_job(tmp_path, body)
    with pytest.raises(InputError) as caught:
        job = read_job(path)
        check_items(job, plan_items(job))
    line = caught.value.line()
    assert "\n" not in line and line.startswith(str(path))
    return caught.value


def test_an_unknown_key_is_named(tmp_path):
    error = problem(tmp_path, "colour = 1\n")
    assert (error.field, error.problem) == ("colour", "unknown key")


def test_an_empty_sweep_is_refused(tmp_path):
    error = problem(tmp_path, '[sweep.product]\n"materials.red.shininess" = []\n')
    assert error.field == "sweep.product" and "no values" in error.problem
    error = problem(tmp_path, "[sweep]\n")
    assert error.field == "sweep" and "empty" in error.problem


def test_a_sweep_over_a_missing_table_or_an_unknown_key_names_the_job_field(tmp_path):
    error = problem(tmp_path, '[sweep.product]\n"materials.green.shininess" = [1, 2]\n')
    assert error.field == "sweep.product.materials.green.shininess"
    assert "no materials.green" in error.problem
    error = problem(tmp_path, '[sweep.product]\n"materials.red.shine" = [1, 2]\n')
    assert (error.field, error.problem.split(" (")[0]) == ("sweep.product.materials.red.shine", "unknown key")
    error = problem(tmp_path, '[sweep.zip]\n"lights.3.position" = [[1, 1, 1]]\n')
    assert error.field == "sweep.zip.lights.3.position" and "has 1" in error.problem


def test_a_bad_value_names_the_job_field(tmp_path):
    error = problem(tmp_path, '[set]\n"materials.red.shininess" = "shiny"\n')
    assert error.field == "set.materials.red.shininess"


def test_zipped_lists_of_different_lengths_are_refused(tmp_path):
    error = problem(tmp_path, '[sweep.zip]\n"materials.red.shininess" = [1, 2]\n"render.spp" = [1, 2, 3]\n')
    assert error.field == "sweep.zip" and "one length" in error.problem


def test_a_product_over_the_bound_needs_yes(tmp_path, monkeypatch):
    monkeypatch.setattr(job_module, "MAX_ITEMS", 5)
    monkeypatch.setattr("inei.batch.plan.MAX_ITEMS", 5)
    body = '[sweep.product]\n"materials.red.shininess" = [1, 2, 3]\n"render.spp" = [1, 2]\n'
    error = problem(tmp_path, body)
    assert error.field == "sweep" and "6 items" in error.problem and "--yes" in error.problem
    job = read_job(tmp_path / "job.toml")
    assert len(plan_items(job, yes=True)) == 6


def test_a_missing_scene_file_is_one_line(tmp_path):
    path = write_job(tmp_path, "")
    path.write_text('scene = "nowhere.toml"\n')
    with pytest.raises(InputError) as caught:
        job = read_job(path)
        check_items(job, plan_items(job))
    assert caught.value.field == "scene" and "nowhere.toml" in caught.value.problem


def test_a_scene_error_from_several_keys_names_one_of_them(tmp_path):
    error = problem(tmp_path, '[sweep.product]\n"objects.0.mesh" = ["ball.obj"]\n')
    assert error.field == "sweep.product.objects.0.mesh" and "exactly one of" in error.problem


# --- confinement: a job's scenes and what they name lie inside its root ----------------------

def test_a_scene_outside_the_job_root_is_refused(tmp_path):
    jobs = tmp_path / "jobs"
    jobs.mkdir()
    write_job(tmp_path, "")                                  # scene.toml beside the folder, not in it
    path = jobs / "job.toml"
    path.write_text('scene = "../scene.toml"\noutput = "out"\n')
    with pytest.raises(InputError, match="resolves outside the allowed folder"):
        job = read_job(path)
        check_items(job, plan_items(job))
    path.write_text('scene = "../scene.toml"\nroot = ".."\noutput = "out"\n')   # a root that holds it
    job = read_job(path)
    check_items(job, plan_items(job))


def test_a_mesh_the_scene_names_outside_the_root_is_refused(tmp_path):
    from inei.batch.scenes import load_item_scene

    inside = tmp_path / "inside"
    inside.mkdir()
    (tmp_path / "secret.obj").write_text("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n")
    scene = inside / "scene.toml"
    scene.write_text('[[lights]]\ntype = "point"\n\n[[objects]]\nmesh = "../secret.obj"\n')
    assert load_item_scene(scene) is not None                         # the command line's own files
    with pytest.raises(InputError, match="resolves outside the allowed folder"):
        load_item_scene(scene, root=inside)


def test_a_job_file_is_read_within_the_scene_files_limits(tmp_path):
    import os

    fifo = tmp_path / "job.toml"
    os.mkfifo(fifo)
    with pytest.raises(InputError, match="not a regular file"):
        read_job(fifo)
    deep = tmp_path / "deep.toml"
    deep.write_text('scene = "x.toml"\nset = ' + "[" * 5000 + "]" * 5000 + "\n")
    with pytest.raises(InputError, match="nest deeper"):
        read_job(deep)
