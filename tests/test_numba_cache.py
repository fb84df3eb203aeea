"""inei._numba_cache: compiles are reported (a cache miss), calls of compiled functions are not."""
from numba import njit

from inei._numba_cache import watching_compiles


def test_a_compile_is_reported_once_with_its_seconds_and_a_second_call_is_not():
    @njit(cache=False)
    def twice(x):
        return 2 * x

    events = []
    with watching_compiles(lambda: events.append("started"), lambda seconds: events.append(seconds)):
        assert twice(3) == 6
        assert twice(4) == 8          # the same signature: compiled already
    assert events[0] == "started" and len(events) == 2 and events[1] > 0


def test_nested_compiles_are_one_report():
    @njit(cache=False)
    def inner(x):
        return x + 1

    @njit(cache=False)
    def outer(x):
        return inner(x) * 2

    starts = []
    with watching_compiles(lambda: starts.append(1), lambda seconds: None):
        assert outer(1) == 4
    assert starts == [1]


def test_nothing_is_reported_outside_the_block():
    @njit(cache=False)
    def square(x):
        return x * x

    events = []
    with watching_compiles(lambda: events.append("started"), lambda seconds: events.append(seconds)):
        pass
    square(2.0)
    assert events == []
