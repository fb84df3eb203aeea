"""inei.io.examples: the packaged example scenes are listed, self-contained, and copied out whole."""
import tomllib

import pytest

from inei import api
from inei.errors import InputError
from inei.io.examples import EXAMPLES_DIR, copy_examples, example_files, list_examples
from tests.paths import EXAMPLES


def referenced_files(table):
    """Every ``mesh`` and ``path`` value in a parsed scene file (objects and lights)."""
    for entry in table.get("objects", []) + table.get("lights", []):
        for key in ("mesh", "path"):
            if key in entry:
                yield entry[key]


def test_the_package_examples_are_the_repository_examples():
    assert EXAMPLES_DIR.resolve() == EXAMPLES.resolve()


def test_every_example_is_listed_with_its_title():
    listed = list_examples()
    assert [example.name for example in listed] == sorted(path.name for path in EXAMPLES.glob("*.toml"))
    assert all(example.title for example in listed)
    cornell = next(example for example in listed if example.name == "cornell_box.toml")
    assert cornell.title == "The Cornell box" and "\n" not in cornell.description


def test_examples_read_only_files_inside_their_folder():
    folder = EXAMPLES.resolve()
    for path in EXAMPLES.glob("*.toml"):
        for name in referenced_files(tomllib.loads(path.read_text(encoding="utf-8"))):
            target = (path.parent / name).resolve()
            assert target.is_relative_to(folder) and target.is_file(), (path.name, name)


def test_a_copy_holds_every_example_and_asset_and_its_scenes_load(tmp_path):
    written = copy_examples(tmp_path / "copy")
    assert sorted(path.relative_to(tmp_path / "copy") for path in written) == sorted(example_files())
    assert (tmp_path / "copy" / "assets" / "SOURCES.md").is_file()
    for name in ("cornell_box.toml", "sky_light.toml", "phong_vs_blinn.toml"):
        scene = api.load_scene(tmp_path / "copy" / name)
        assert scene.objects


def test_a_copy_over_existing_files_is_refused_unless_forced(tmp_path):
    destination = tmp_path / "copy"
    destination.mkdir()
    (destination / "teapot.toml").write_text("mine")
    with pytest.raises(InputError, match="already exists"):
        copy_examples(destination)
    assert (destination / "teapot.toml").read_text() == "mine"
    assert not (destination / "cornell_box.toml").exists()     # nothing copied
    copy_examples(destination, overwrite=True)
    assert (destination / "teapot.toml").read_bytes() == (EXAMPLES / "teapot.toml").read_bytes()


def test_a_copy_onto_a_file_is_refused(tmp_path):
    (tmp_path / "file").write_text("")
    with pytest.raises(InputError, match="not a folder"):
        copy_examples(tmp_path / "file")
