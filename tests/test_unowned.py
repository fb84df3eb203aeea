"""inei.unowned: views without reference counts see (and write) their owners' data."""
from typing import NamedTuple

import numpy as np
from numba import njit

from inei.unowned import unowned, unowned_fields


class Inner(NamedTuple):
    values: np.ndarray


class Bundle(NamedTuple):
    counts: np.ndarray
    scale: float
    inner: Inner


@njit(cache=False)
def _through_views(bundle, out):
    views = unowned_fields(bundle)
    target = unowned(out)
    for i in range(target.shape[0]):
        target[i] = views.counts[i] * views.scale + views.inner.values[i]
    return views.inner.values.shape[0]


def test_views_of_a_bundle_and_of_an_array_read_and_write_the_owners():
    counts, values = np.arange(5, dtype=np.int64), np.linspace(0.0, 1.0, 5)
    out = np.zeros(5)
    assert _through_views(Bundle(counts, 2.0, Inner(values)), out) == 5
    np.testing.assert_array_equal(out, counts * 2.0 + values)
