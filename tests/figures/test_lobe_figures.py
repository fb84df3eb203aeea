"""The lobe figures are written and valid; the highlight images show the expected shapes."""
import xml.etree.ElementTree as ET

import numpy as np
import pytest

from inei.errors import InputError
from inei.figures.lobes import highlight_images, highlight_shapes, plot_exponent_match, plot_lobes

PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"


def test_plot_lobes_png(tmp_path):
    out = plot_lobes(tmp_path / "lobes.png", shininess=(5, 50), incidence=(0, 45), n_samples=91)
    data = out.read_bytes()
    assert data.startswith(PNG_SIGNATURE) and len(data) > 10_000
    assert sorted(p.name for p in tmp_path.iterdir()) == ["lobes.png"]  # no temporary left


def test_plot_lobes_svg_is_valid(tmp_path):
    out = plot_lobes(tmp_path / "lobes.svg", shininess=(20,), incidence=(30,), blinn_match="rule", n_samples=91)
    root = ET.parse(out).getroot()
    assert root.tag.endswith("svg")
    assert len(list(root.iter())) > 50


def test_plot_lobes_unknown_format(tmp_path):
    with pytest.raises(InputError):
        plot_lobes(tmp_path / "lobes.jpg")
    assert list(tmp_path.iterdir()) == []


def _half_maximum_extent(term):
    rows, columns = np.nonzero(term >= 0.5 * term.max())
    return rows.max() - rows.min() + 1, columns.max() - columns.min() + 1


def test_highlight_images_plane():
    images = highlight_images(20.0, surface="plane", size=(90, 120))
    assert images.phong.shape == images.blinn.shape == (90, 120)
    assert images.n_blinn == 80.0  # rule by default
    # the mirror direction is seen somewhere: both peaks are near 1
    assert 0.95 < images.phong.max() <= 1.0
    assert 0.95 < images.blinn.max() <= 1.0
    # Blinn's highlight is stretched toward the viewer (taller than wide), Phong's is not
    blinn_height, blinn_width = _half_maximum_extent(images.blinn)
    phong_height, phong_width = _half_maximum_extent(images.phong)
    assert blinn_height / blinn_width > 2.0
    assert phong_height / phong_width < 1.5
    assert blinn_height / blinn_width > 2 * (phong_height / phong_width)


def test_highlight_images_sphere():
    images = highlight_images(10.0, surface="sphere", blinn_match=None, size=(60, 80))
    assert images.mask.any() and not images.mask.all()
    assert images.n_blinn == 10.0
    for term in (images.phong, images.blinn, images.diffuse):
        assert np.all(term[~images.mask] == 0.0)
        assert np.all((term >= 0.0) & (term <= 1.0))


def test_highlight_images_bad_surface():
    with pytest.raises(InputError):
        highlight_images(surface="torus")


def test_highlight_shapes_writes_png(tmp_path):
    out = highlight_shapes(tmp_path / "highlights.png", 20.0, size=(45, 60))
    assert out.read_bytes().startswith(PNG_SIGNATURE)


@pytest.mark.slow
def test_plot_exponent_match(tmp_path):
    out = plot_exponent_match(tmp_path / "match.svg", shininess=(5, 50), ratio_incidence=(0, 60),
                              ratio_shininess=(2, 20, 200))
    assert ET.parse(out).getroot().tag.endswith("svg")
    png = plot_exponent_match(tmp_path / "match.png", shininess=(10,), ratio_incidence=(30,), ratio_shininess=(10,))
    assert png.read_bytes().startswith(b"\x89PNG")
