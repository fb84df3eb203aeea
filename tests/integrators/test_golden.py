"""The local model's renders of the examples against stored golden images."""
import numpy as np
import pytest

from inei.io.images import read_image

from tests.integrators.golden import GOLDEN, GOLDEN_DIR, render_golden

# float32 kernels: the same machine code gives the same bits; another CPU may round differently.
GOLDEN_TOLERANCE = 1e-4


@pytest.mark.parametrize("name", sorted(GOLDEN))
def test_golden_image(name):
    expected = read_image(GOLDEN_DIR / f"{name}.exr")
    actual = render_golden(name)
    assert actual.shape == expected.shape
    np.testing.assert_allclose(actual, expected, atol=GOLDEN_TOLERANCE)
