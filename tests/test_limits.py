"""The stated ranges and the last guard of every image (inei.limits)."""
from __future__ import annotations

import numpy as np
import pytest

from inei.errors import InputError
from inei.limits import MAX_COLOUR, MAX_PIXEL_VALUE, bounded_number, bounded_rgb, finite_image


def test_bounded_rgb_takes_a_grey_or_a_triple():
    assert bounded_rgb(0.5, "c") == (0.5, 0.5, 0.5)
    assert bounded_rgb([0, 1, MAX_COLOUR], "c") == (0.0, 1.0, MAX_COLOUR)


@pytest.mark.parametrize("value, problem", [(-1, ">= 0"), (MAX_COLOUR * 2, "<= "), (float("nan"), "finite"),
                                            ((1, float("inf"), 1), "finite"), ("red", "number"), ((1, 2), "number")])
def test_bounded_rgb_refuses_with_the_field(value, problem):
    with pytest.raises(InputError) as error:
        bounded_rgb(value, "diffuse")
    assert error.value.field == "diffuse" and problem in error.value.problem


@pytest.mark.parametrize("value", [float("nan"), float("inf"), -0.5, 2.5, "x"])
def test_bounded_number_refuses_outside_its_range(value):
    with pytest.raises(InputError):
        bounded_number(value, "ior", 0.0, 2.0)
    with pytest.raises(InputError):
        bounded_number(0.0, "ior", 0.0, 2.0, open_low=True)


def test_finite_image_replaces_nan_and_clamps_infinities():
    image = np.array([[np.nan, np.inf, -np.inf, 2e30, 0.25]], np.float32)
    assert np.array_equal(finite_image(image), np.array([[0.0, MAX_PIXEL_VALUE, -MAX_PIXEL_VALUE, MAX_PIXEL_VALUE,
                                                          0.25]], np.float32))


def test_finite_image_leaves_a_finite_image_alone():
    image = np.linspace(-1, 1, 12, dtype=np.float32).reshape(2, 2, 3)
    assert np.array_equal(finite_image(image.copy()), image)
