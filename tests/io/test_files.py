"""Atomic writes and the checks that find an unwritable output before the work starts."""
import os

import pytest

from inei.errors import InputError
from inei.io.files import (NAME_MAX_BYTES, atomic_write, check_output_file, check_output_folder,
                           temporary_sibling)


@pytest.mark.parametrize("stem", ["a" * 251, "é" * 125, "figure"])
def test_temporary_names_stay_within_the_file_name_limit(tmp_path, stem):
    path = tmp_path / f"{stem}.png"
    assert len(path.name.encode()) <= NAME_MAX_BYTES
    temp = temporary_sibling(path)
    assert len(temp.name.encode()) <= NAME_MAX_BYTES
    assert temp.parent == tmp_path and temp.name.startswith(".") and temp.suffix == ".png"
    temp.write_bytes(b"x")  # the file system takes the name
    assert temp.read_bytes() == b"x"


@pytest.mark.parametrize("leaving", [KeyboardInterrupt, SystemExit, OSError])
def test_atomic_write_removes_its_temporary_file_on_every_exit(tmp_path, leaving):
    path = tmp_path / "out.png"
    path.write_bytes(b"old")
    with pytest.raises(leaving):
        with atomic_write(path) as temp:
            temp.write_bytes(b"half")
            raise leaving()
    assert path.read_bytes() == b"old"
    assert list(tmp_path.iterdir()) == [path]


def test_atomic_write_replaces_on_success(tmp_path):
    path = tmp_path / "out.png"
    with atomic_write(path) as temp:
        temp.write_bytes(b"new")
    assert path.read_bytes() == b"new" and list(tmp_path.iterdir()) == [path]


def refused(path, fragment, **kwargs):
    with pytest.raises(InputError) as caught:
        check_output_file(path, "-o", **kwargs)
    assert fragment in str(caught.value) and "\n" not in str(caught.value)
    return caught.value


def test_an_output_that_is_a_folder_is_refused(tmp_path):
    (tmp_path / "out.png").mkdir()
    refused(tmp_path / "out.png", "is a folder")


def test_an_output_under_a_file_is_refused(tmp_path):
    (tmp_path / "file").write_text("x")
    refused(tmp_path / "file" / "out.png", "which is a file")
    refused(tmp_path / "file" / "deeper" / "out.png", "under a file")


@pytest.mark.parametrize("target", ["nowhere/x.png", "self.png"])
def test_dangling_and_looping_symlinks_are_refused(tmp_path, target):
    link = tmp_path / "self.png"
    os.symlink(target, link)
    refused(link, "symbolic link to nothing")


def test_a_name_past_the_limit_is_refused(tmp_path):
    refused(tmp_path / ("a" * 300 + ".png"), "longer than 255 bytes")


def test_an_output_that_is_an_input_is_refused(tmp_path):
    scene = tmp_path / "x.png"
    scene.write_text("[camera]\n")
    refused(scene, "is the input file", inputs=[scene])
    os.link(scene, tmp_path / "hard.png")
    refused(tmp_path / "hard.png", "is the input file", inputs=[scene])
    assert scene.read_text() == "[camera]\n"
    assert check_output_file(tmp_path / "other.png", "-o", inputs=[scene]) == tmp_path / "other.png"


def test_missing_folders_are_created_and_nothing_is_left_behind(tmp_path):
    path = tmp_path / "a" / "b" / "out.png"
    check_output_file(path, "-o")
    assert path.parent.is_dir() and list(path.parent.iterdir()) == []


@pytest.mark.skipif(os.name != "posix" or os.geteuid() == 0, reason="permissions do not bind root")
def test_a_folder_that_cannot_be_written_is_refused(tmp_path):
    folder = tmp_path / "locked"
    folder.mkdir()
    folder.chmod(0o500)
    try:
        refused(folder / "out.png", "cannot write in the folder")
    finally:
        folder.chmod(0o700)


@pytest.mark.skipif(not os.path.isdir("/proc/self"), reason="needs /proc")
def test_a_folder_on_a_file_system_that_refuses_files_is_refused():
    refused("/proc/self/out.png", "cannot write in the folder")


def test_an_aov_folder_that_is_a_file_is_refused(tmp_path):
    (tmp_path / "aovs").write_text("x")
    with pytest.raises(InputError, match="is a file, not a folder"):
        check_output_folder(tmp_path / "aovs", "--aov-dir")
