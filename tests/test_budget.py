import pytest

from inei.budget import format_bytes, limit_bytes, memory_limit, parse_size, physical_memory_bytes, require
from inei.errors import InputError


def test_default_limit_is_a_fraction_of_physical_memory():
    assert 0 < limit_bytes() < physical_memory_bytes()


def test_limit_applies_inside_the_block_only():
    before = limit_bytes()
    with memory_limit(1000):
        assert limit_bytes() == 1000
        with pytest.raises(InputError, match=r"an image would take 1\.0 KiB, over the memory limit of 1000 B"):
            require(1024, "an image", "scene.toml", "camera.width")
        require(1000, "an image")
    assert limit_bytes() == before


def test_nan_and_inf_estimates_are_refused():
    for size in (float("nan"), float("inf")):
        with pytest.raises(InputError):
            require(size, "a mesh")


@pytest.mark.parametrize("text, size", [("512MiB", 512 * 2**20), ("2GB", 2 * 10**9), ("1.5g", int(1.5 * 2**30)),
                                        ("1000", 1000), (" 3 KiB ", 3072)])
def test_parse_size(text, size):
    assert parse_size(text) == size


@pytest.mark.parametrize("text", ["", "lots", "-1GB", "2 parsecs", "0"])
def test_parse_size_refuses_non_sizes(text):
    with pytest.raises(InputError, match="--max-memory"):
        parse_size(text)


def test_format_bytes():
    assert format_bytes(512) == "512 B"
    assert format_bytes(3 * 2**30) == "3.0 GiB"
