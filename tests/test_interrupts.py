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


CTYPES_CALLBACK_INTERRUPTED = """
import ctypes, signal, sys
from inei import interrupts
if sys.argv[1] == "installed":
    interrupts.install()
else:
    signal.signal(signal.SIGINT, lambda number, frame: (_ for _ in ()).throw(KeyboardInterrupt()))

@ctypes.CFUNCTYPE(ctypes.c_int, ctypes.c_void_p, ctypes.c_void_p)
def compare(a, b):          # a C callback, as numba's compiler has (llvmlite's object cache)
    signal.raise_signal(signal.SIGINT)
    return 0

values = (ctypes.c_int * 2)(2, 1)
ctypes.CDLL(None).qsort(values, 2, ctypes.sizeof(ctypes.c_int), compare)
print("requested" if interrupts.requested() else "lost")
"""


@pytest.mark.parametrize("mode", ["installed", "plain"])
def test_a_ctrl_c_swallowed_in_a_c_callback_is_not_reported_on_stderr(mode):
    """CPython prints "Exception ignored on calling ctypes callback function" with a traceback for
    the KeyboardInterrupt it could not raise; with the handler installed the flag holds it instead."""
    import subprocess
    import sys

    done = subprocess.run([sys.executable, "-c", CTYPES_CALLBACK_INTERRUPTED, mode], capture_output=True, text=True,
                          timeout=60)
    if mode == "installed":
        assert done.stdout.strip() == "requested" and done.stderr == ""
    else:   # the control: without it, CPython reports the interrupt it swallowed
        assert "Exception ignored" in done.stderr and "KeyboardInterrupt" in done.stderr
