"""Opening input files: regular files only, size limits, confinement to a root, short quotes."""
import os
from pathlib import Path

import pytest

from inei.budget import memory_limit
from inei.errors import InputError
from inei.io.inputs import MAX_QUOTED, check_input_file, quoted, read_input_bytes, resolve_inside

needs_fifo = pytest.mark.skipif(not hasattr(os, "mkfifo"), reason="no FIFOs here")


def problem(call, *args, **options) -> InputError:
    with pytest.raises(InputError) as info:
        call(*args, **options)
    assert "\n" not in str(info.value)
    return info.value


def test_reads_a_regular_file(tmp_path):
    path = tmp_path / "a.txt"
    path.write_bytes(b"hello")
    assert read_input_bytes(path, "scene") == b"hello"
    assert read_input_bytes(path, "scene", max_bytes=5) == b"hello"
    assert check_input_file(path, "image") == path


@needs_fifo
@pytest.mark.parametrize("reader", [read_input_bytes, check_input_file])
def test_a_fifo_is_refused_without_waiting_for_a_writer(tmp_path, reader):
    fifo = tmp_path / "scene.toml"
    os.mkfifo(fifo)
    error = problem(reader, fifo, "scene")
    assert (error.file, error.field, error.problem) == (str(fifo), "scene", "not a regular file")


@pytest.mark.skipif(not Path("/dev/zero").exists(), reason="no /dev/zero")
def test_a_character_device_is_refused():
    assert problem(read_input_bytes, "/dev/zero", "scene").problem == "not a regular file"


def test_a_folder_is_refused(tmp_path):
    assert problem(read_input_bytes, tmp_path, "mesh").problem == "not a regular file"


def test_a_missing_file(tmp_path):
    assert problem(read_input_bytes, tmp_path / "absent", "mesh").problem == "file not found"


def test_a_sparse_file_past_the_stated_maximum_is_refused_before_reading(tmp_path):
    path = tmp_path / "huge.toml"
    with open(path, "wb") as file:
        file.truncate(2 * 10**9)  # sparse: takes no disk space
    error = problem(read_input_bytes, path, "scene", max_bytes=16 * 2**20)
    assert "over the limit of 16.0 MiB" in error.problem and "1.9 GiB" in error.problem


def test_a_file_past_the_memory_budget_is_refused(tmp_path):
    path = tmp_path / "big.obj"
    path.write_bytes(b"v 0 0 0\n" * 1000)
    with memory_limit(10_000):
        error = problem(read_input_bytes, path, "mesh", expansion=2)
        assert "over the memory limit" in error.problem
        problem(check_input_file, path, "mesh", expansion=2)
    with memory_limit(100_000):
        assert len(read_input_bytes(path, "mesh", expansion=2)) == 8000


@pytest.mark.skipif(not Path("/proc/self/status").exists(), reason="no /proc")
def test_a_file_that_says_it_is_empty_still_reads_at_most_the_limit():
    assert os.stat("/proc/self/status").st_size == 0
    assert problem(read_input_bytes, "/proc/self/status", "scene", max_bytes=10).problem.startswith(
        "file is larger than the limit")


# --- confinement ------------------------------------------------------------------------

def test_no_root_confines_nothing(tmp_path):
    assert resolve_inside(None, "../../etc/passwd") == Path("../../etc/passwd")


def test_inside_the_root(tmp_path):
    (tmp_path / "meshes").mkdir()
    assert resolve_inside(tmp_path, tmp_path / "meshes" / ".." / "a.obj") == Path(os.path.realpath(tmp_path)) / "a.obj"
    assert resolve_inside(tmp_path, tmp_path) == Path(os.path.realpath(tmp_path))


@pytest.mark.parametrize("reference", ["../outside.obj", "meshes/../../outside.obj", "/etc/passwd"])
def test_dot_dot_and_absolute_paths_out_of_the_root_are_refused(tmp_path, reference):
    root = tmp_path / "root"
    root.mkdir()
    error = problem(resolve_inside, root, root / reference, "scene.toml", "objects[0].mesh", written=reference)
    assert error.line() == f"scene.toml: objects[0].mesh: {reference!r} resolves outside the allowed folder"


def test_a_sibling_folder_sharing_the_prefix_is_outside(tmp_path):
    (tmp_path / "root").mkdir()
    (tmp_path / "root-other").mkdir()
    problem(resolve_inside, tmp_path / "root", tmp_path / "root-other" / "a.obj")


def test_a_symlink_out_of_the_root_is_refused(tmp_path):
    root = tmp_path / "root"
    root.mkdir()
    (tmp_path / "secret.obj").write_text("v 0 0 0\n")
    (root / "link.obj").symlink_to(tmp_path / "secret.obj")
    error = problem(resolve_inside, root, root / "link.obj", written="link.obj")
    assert "secret" not in error.line()


# --- quotes -----------------------------------------------------------------------------

def test_quotes_are_cut_to_the_limit():
    assert quoted("short") == "'short'"
    long = "x" * 100
    assert len(quoted(long)) == MAX_QUOTED + 2 and quoted(long).endswith("…'")
    assert quoted("a/" * 30 + "wood.png", keep_end=True).endswith("wood.png'")
