"""Image readers and writers: encodings, round trips, and atomic writes."""
import struct
import zlib

import numpy as np
import pytest
from PIL import Image

from inei.errors import InputError
from inei.image import srgb_encode
from inei.io import images
from inei.io.files import atomic_write
from inei.io.images import read_image, write_exr, write_png


def stored_pixels(path):
    return np.asarray(Image.open(path))


# --- encodings ---------------------------------------------------------------------------

def test_srgb_encoding_of_half_is_188(tmp_path):
    write_png(tmp_path / "half.png", np.full((2, 3, 3), 0.5), encoding="srgb")
    np.testing.assert_array_equal(stored_pixels(tmp_path / "half.png"), 188)


def test_clamp_encoding_of_half_is_128(tmp_path):
    write_png(tmp_path / "half.png", np.full((2, 3, 3), 0.5), encoding="clamp")
    np.testing.assert_array_equal(stored_pixels(tmp_path / "half.png"), 128)


# --- round trips -------------------------------------------------------------------------

def test_png_clamp_round_trip(tmp_path):
    levels = np.arange(256, dtype=np.float64).reshape(16, 16, 1).repeat(3, axis=2) / 255
    write_png(tmp_path / "levels.png", levels, encoding="clamp")
    back = read_image(tmp_path / "levels.png")
    assert back.dtype == np.float32 and back.shape == (16, 16, 3)
    np.testing.assert_allclose(back, levels, atol=1e-7)


def test_png_srgb_round_trip(tmp_path):
    rng = np.random.default_rng(1)
    linear = rng.random((8, 9, 3))
    write_png(tmp_path / "srgb.png", linear, encoding="srgb")
    back = read_image(tmp_path / "srgb.png", srgb=True)
    # one 8-bit step of the encoded value, seen in linear
    np.testing.assert_allclose(back, linear, atol=0.01)
    raw = read_image(tmp_path / "srgb.png")  # as stored / 255
    np.testing.assert_allclose(raw, srgb_encode(linear), atol=0.5 / 255 + 1e-6)


def test_png_grey_and_alpha(tmp_path):
    write_png(tmp_path / "grey.png", np.full((3, 4), 0.25), encoding="clamp")
    assert stored_pixels(tmp_path / "grey.png").shape == (3, 4)
    np.testing.assert_allclose(read_image(tmp_path / "grey.png"), 64 / 255, atol=1e-7)
    rgba = np.zeros((2, 2, 4))
    rgba[..., 0] = 1.0
    rgba[..., 3] = 0.5
    write_png(tmp_path / "rgba.png", rgba, encoding="srgb")
    assert stored_pixels(tmp_path / "rgba.png")[0, 0].tolist() == [255, 0, 0, 128]  # alpha not encoded
    np.testing.assert_array_equal(read_image(tmp_path / "rgba.png")[0, 0], [1.0, 0.0, 0.0])


def test_exr_round_trip_is_exact(tmp_path):
    rng = np.random.default_rng(2)
    rgb = (rng.random((5, 7, 3)) * 10.0).astype(np.float32)  # HDR values survive
    depth = rng.random((5, 7)).astype(np.float32)
    normal = rng.random((5, 7, 3)).astype(np.float32)
    write_exr(tmp_path / "image.exr", rgb, channels={"depth": depth, "normal": normal})
    back = read_image(tmp_path / "image.exr")
    assert back.dtype == np.float32
    np.testing.assert_array_equal(back, rgb)

    import OpenEXR

    layers = OpenEXR.File(str(tmp_path / "image.exr"), separate_channels=True).channels()
    np.testing.assert_array_equal(layers["depth"].pixels, depth)
    np.testing.assert_array_equal(layers["normal.G"].pixels, normal[..., 1])


def test_exr_bad_shapes(tmp_path):
    with pytest.raises(ValueError):
        write_exr(tmp_path / "a.exr", np.zeros((4, 4)))
    with pytest.raises(ValueError):
        write_exr(tmp_path / "a.exr", np.zeros((4, 4, 3)), channels={"depth": np.zeros((3, 4))})
    with pytest.raises(ValueError):
        write_exr(tmp_path / "a.exr", np.zeros((4, 4, 3)), channels={"R": np.zeros((4, 4))})
    assert list(tmp_path.iterdir()) == []


def test_npy(tmp_path):
    rgb = np.arange(24, dtype=np.float64).reshape(2, 4, 3)
    np.save(tmp_path / "a.npy", rgb)
    np.testing.assert_array_equal(read_image(tmp_path / "a.npy"), rgb.astype(np.float32))
    np.save(tmp_path / "grey.npy", np.ones((2, 2)))
    assert read_image(tmp_path / "grey.npy").shape == (2, 2, 3)
    np.save(tmp_path / "bad.npy", np.ones((2, 2, 5)))
    with pytest.raises(InputError):
        read_image(tmp_path / "bad.npy")


# --- 16-bit PNG (Pillow keeps only 8 bits of these) --------------------------------------

def _paeth(a, b, c):
    p = a + b - c
    pa, pb, pc = abs(p - a), abs(p - b), abs(p - c)
    if pa <= pb and pa <= pc:
        return a
    return b if pb <= pc else c


def _filter_row(kind, row, previous, bpp):
    """Reference PNG filter (the encoder side), byte by byte."""
    out = bytearray()
    for i, x in enumerate(row):
        a = row[i - bpp] if i >= bpp else 0
        b = previous[i]
        c = previous[i - bpp] if i >= bpp else 0
        predictor = (0, a, b, (a + b) // 2, _paeth(a, b, c))[kind]
        out.append((x - predictor) % 256)
    return bytes([kind]) + bytes(out)


def _write_png16(path, values, colour_type):
    height, width = values.shape[:2]
    channels = values.shape[2]
    bpp = 2 * channels
    raw, previous = b"", bytes(width * bpp)
    for y in range(height):
        row = values[y].astype(">u2").tobytes()
        raw += _filter_row(y % 5, row, previous, bpp)  # every filter type is used
        previous = row

    def chunk(kind, data):
        return struct.pack(">I", len(data)) + kind + data + struct.pack(">I", zlib.crc32(kind + data))

    header = struct.pack(">IIBBBBB", width, height, 16, colour_type, 0, 0, 0)
    path.write_bytes(b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", header) + chunk(b"IDAT", zlib.compress(raw))
                     + chunk(b"IEND", b""))


@pytest.mark.parametrize("colour_type,channels", [(2, 3), (6, 4), (0, 1), (4, 2)])
def test_png16_all_filters(tmp_path, colour_type, channels):
    rng = np.random.default_rng(colour_type)
    values = rng.integers(0, 65536, size=(10, 7, channels), dtype=np.uint32)
    values[0, 0] = 65535
    _write_png16(tmp_path / "deep.png", values, colour_type)
    back = read_image(tmp_path / "deep.png")
    expected = values[..., :3] if channels >= 3 else np.repeat(values[..., :1], 3, axis=2)
    np.testing.assert_allclose(back, expected / 65535.0, rtol=1e-6)
    assert back[0, 0, 0] == 1.0


# --- errors ------------------------------------------------------------------------------

def test_unknown_suffix_and_missing_file(tmp_path):
    with pytest.raises(InputError) as caught:
        read_image(tmp_path / "image.tga")
    assert caught.value.field == "image" and "unknown image format" in caught.value.problem
    with pytest.raises(InputError) as caught:
        read_image(tmp_path / "absent.png")
    assert "not found" in caught.value.problem


def test_corrupt_files(tmp_path):
    (tmp_path / "bad.png").write_bytes(b"not a png at all, really not" * 2)
    (tmp_path / "bad.exr").write_bytes(b"nope")
    for name in ("bad.png", "bad.exr"):
        with pytest.raises(InputError):
            read_image(tmp_path / name)


# --- atomic writes -----------------------------------------------------------------------

def test_atomic_write_leaves_nothing_when_the_write_fails(tmp_path):
    target = tmp_path / "out.png"
    with pytest.raises(RuntimeError):
        with atomic_write(target) as temp:
            assert temp.parent == tmp_path and temp.suffix == ".png" and not temp.exists()
            temp.write_bytes(b"half a file")
            raise RuntimeError("writer crashed")
    assert list(tmp_path.iterdir()) == []


def test_atomic_write_keeps_the_old_file_when_the_write_fails(tmp_path):
    target = tmp_path / "out.txt"
    target.write_text("old")
    with pytest.raises(RuntimeError):
        with atomic_write(target) as temp:
            temp.write_text("new, partial")
            raise RuntimeError
    assert target.read_text() == "old"
    assert list(tmp_path.iterdir()) == [target]
    with atomic_write(target) as temp:
        temp.write_text("new")
    assert target.read_text() == "new" and list(tmp_path.iterdir()) == [target]


def test_write_png_failure_leaves_no_file(tmp_path, monkeypatch):
    def broken_save(self, fp, format=None, **params):
        with open(fp, "wb") as file:
            file.write(b"\x89PNG partial")
        raise OSError("disk full")

    monkeypatch.setattr(Image.Image, "save", broken_save)
    with pytest.raises(OSError):
        write_png(tmp_path / "a.png", np.zeros((2, 2, 3)))
    assert list(tmp_path.iterdir()) == []


def test_write_exr_failure_leaves_no_file(tmp_path, monkeypatch):
    import OpenEXR

    class BrokenFile:
        def __init__(self, *args):
            pass

        def write(self, path):
            open(path, "wb").write(b"partial")
            raise OSError("disk full")

    monkeypatch.setattr(OpenEXR, "File", BrokenFile)
    with pytest.raises(OSError):
        write_exr(tmp_path / "a.exr", np.zeros((2, 2, 3)))
    assert list(tmp_path.iterdir()) == []


def test_readers_registry_names_suffixes():
    assert {".png", ".exr", ".npy"} <= set(images.READERS)


# --- corrupt and hostile files --------------------------------------------------------------

def corrupted_exrs(tmp_path):
    """An EXR cut short, one with its pixel data overwritten, and one with a broken header."""
    good = tmp_path / "good.exr"
    write_exr(good, np.ones((64, 64, 3), np.float32))
    data = good.read_bytes()
    cases = {"cut": data[:len(data) // 2], "pixels": data[:-200] + b"\xff" * 200,
             "header": data[:20] + b"\xff\xfe" * 10 + data[40:]}
    for name, content in cases.items():
        (tmp_path / f"{name}.exr").write_bytes(content)
    return [tmp_path / f"{name}.exr" for name in cases]


def test_a_corrupt_exr_gives_one_line_and_prints_nothing(tmp_path, capfd):
    for path in corrupted_exrs(tmp_path):
        with pytest.raises(InputError) as info:
            read_image(path)
        assert "\n" not in str(info.value) and str(info.value).count(str(path)) == 1
        assert "OpenEXR" in info.value.problem
    out, err = capfd.readouterr()
    assert out == "" and err == ""


def test_an_exr_past_the_memory_budget_is_refused_from_its_header(tmp_path):
    from inei.budget import memory_limit

    path = tmp_path / "big.exr"
    write_exr(path, np.ones((32, 32, 3), np.float32))
    with memory_limit(1000), pytest.raises(InputError, match="32 x 32 OpenEXR image would take"):
        read_image(path)


def test_a_decompression_bomb_is_one_line(tmp_path, monkeypatch):
    path = tmp_path / "bomb.png"
    Image.new("RGB", (64, 64)).save(path)
    monkeypatch.setattr(Image, "MAX_IMAGE_PIXELS", 100)  # Pillow refuses at twice this
    with pytest.raises(InputError, match="decompression-bomb"):
        read_image(path)


def test_a_file_that_is_not_an_image_is_not_quoted(tmp_path):
    path = tmp_path / "passwd.jpg"
    path.write_text("root:x:0:0:secret:/root:/bin/bash\n")
    with pytest.raises(InputError) as info:
        read_image(path)
    assert "secret" not in str(info.value)


def test_a_16_bit_png_past_the_budget_is_refused_before_inflating(tmp_path):
    from inei.budget import memory_limit

    path = tmp_path / "deep.png"
    Image.fromarray(np.zeros((32, 32), np.uint16)).save(path)
    header = path.read_bytes()
    assert header[24] == 16, "the test needs a 16-bit PNG"
    with memory_limit(1000), pytest.raises(InputError, match="would take"):
        read_image(path)
