"""A Ctrl-C that a C callback swallowed still stops the render and the command."""
import signal

import pytest

from inei import interrupts


@pytest.fixture
def handler():
    previous = signal.getsignal(signal.SIGINT)
    interrupts.install()
    yield
    signal.signal(signal.SIGINT, previous)
    interrupts.clear()


def test_sigint_raises_and_sets_the_flag(handler):
    with pytest.raises(KeyboardInterrupt):
        signal.raise_signal(signal.SIGINT)
    assert interrupts.requested()
    interrupts.clear()
    assert not interrupts.requested()


def test_a_swallowed_ctrl_c_still_stops_a_progressive_render(handler):
    import inei
    from tests.paths import EXAMPLES

    def swallow(done, total):     # what a ctypes callback does with the KeyboardInterrupt
        try:
            signal.raise_signal(signal.SIGINT)
        except KeyboardInterrupt:
            pass

    scene = inei.load_scene(EXAMPLES / "cornell_box.toml")
    result = inei.render(scene, integrator="path", spp=64, width=8, height=8, progress=swallow)
    assert result.interrupted and result.spp < 64
