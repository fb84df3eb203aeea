"""inei.compile_aside: a kernel compiled in another process is loaded here from numba's cache.

Each test runs in a new interpreter with an empty cache folder (``NUMBA_CACHE_DIR``), as a
first run does; the script prints what numba's dispatcher saw, as JSON.
"""
import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[1]

PROBE = """
import json, sys
from inei import compile_aside
from tests.compile_aside_probe import polynomial
"""


def run(script: str, cache: Path) -> dict:
    """The JSON that ``script`` prints, run in a new interpreter whose numba cache is ``cache``."""
    env = dict(os.environ, NUMBA_CACHE_DIR=str(cache), PYTHONPATH=str(ROOT))
    done = subprocess.run([sys.executable, "-c", script], env=env, cwd=ROOT, capture_output=True, text=True,
                          timeout=600)
    assert done.returncode == 0, done.stderr
    return json.loads(done.stdout.strip().splitlines()[-1])


def stats(dispatcher_name: str = "polynomial") -> str:
    """Python that prints the dispatcher's cache hits and misses and this module's pending side compiles."""
    return (f"print(json.dumps({{'hits': sum({dispatcher_name}.stats.cache_hits.values()), "
            f"'misses': sum({dispatcher_name}.stats.cache_misses.values()), "
            f"'pending': len(compile_aside._started), 'value': value, 'finished': finished}}))")


@pytest.mark.parametrize("fork", [True, False], ids=["fork", "new interpreter"])
def test_the_kernel_compiled_aside_is_loaded_from_the_cache(tmp_path, fork):
    if fork and not compile_aside_forks():
        pytest.skip("fork is used on Linux only")
    result = run(PROBE + f"""
compile_aside.compile_aside((polynomial, (2.0,)), fork={fork})
started = len(compile_aside._started)
side = compile_aside._started[polynomial]
finished = side.wait()
compile_aside._started.clear()
value = polynomial(2.0)
assert started == 1
""" + stats(), tmp_path)
    assert result == {"hits": 1, "misses": 0, "pending": 0, "value": 17.0, "finished": True}



def test_several_kernels_compile_in_order_and_each_can_be_waited_for(tmp_path):
    """A wait for the first kernel returns once it is compiled; the second is waited for apart."""
    result = run(PROBE + """
from tests.compile_aside_probe import second
compile_aside.compile_aside((polynomial, (2.0,)), (second, (3.0,)))
side = compile_aside._started[polynomial]
assert compile_aside._started[second] is side
first = side.wait(polynomial)
compile_aside.finish_side_compile(polynomial)
compile_aside.finish_side_compile(second)
finished = first and side.wait() and side.finished is None     # the pipe is closed once it has ended
value = polynomial(2.0) + second(3.0)
assert sum(second.stats.cache_hits.values()) == 1
""" + stats(), tmp_path)
    assert result == {"hits": 1, "misses": 0, "pending": 0, "value": 25.0, "finished": True}


def test_an_inlined_helper_waits_for_its_side_compile_as_it_compiles(tmp_path):
    """A kernel that calls an ``@inlined`` helper being compiled aside loads the helper from the cache."""
    result = run(PROBE + """
from numba import njit
from tests.compile_aside_probe import doubled_plus_one as helper

compile_aside.compile_aside((helper, (2.0,)))
assert helper in compile_aside._started

@njit
def caller(x):
    return helper(x) + 1.0

value, finished = caller(2.0), helper not in compile_aside._started
print(json.dumps({'hits': sum(helper.stats.cache_hits.values()), 'misses': sum(helper.stats.cache_misses.values()),
                  'pending': len(compile_aside._started), 'value': value, 'finished': finished}))
""", tmp_path)
    assert result == {"hits": 1, "misses": 0, "pending": 0, "value": 6.0, "finished": True}

def test_nothing_is_started_when_the_cache_holds_the_kernel(tmp_path):
    run(PROBE + "value, finished = polynomial(2.0), None\n" + stats(), tmp_path)     # fills the cache
    result = run(PROBE + """
compile_aside.compile_aside((polynomial, (2.0,)))
pending = len(compile_aside._started)
value, finished = polynomial(2.0), None
""" + stats(), tmp_path)
    assert result["pending"] == 0 and result["hits"] == 1 and result["misses"] == 0


def test_nothing_is_started_for_a_signature_this_process_compiled(tmp_path):
    result = run(PROBE + """
value, finished = polynomial(2.0), None
compile_aside.compile_aside((polynomial, (5.0,)))
""" + stats(), tmp_path)
    assert result["pending"] == 0 and result["misses"] == 1


def test_a_killed_side_process_means_this_one_compiles_the_kernel(tmp_path):
    result = run(PROBE + """
compile_aside.compile_aside((polynomial, (2.0,)))
side = compile_aside._started[polynomial]
side.process.kill()
finished = side.wait()
compile_aside._started.clear()
value = polynomial(2.0)
""" + stats(), tmp_path)
    assert result == {"hits": 0, "misses": 1, "pending": 0, "value": 17.0, "finished": False}


def test_a_wait_that_runs_out_of_time_stops_the_side_process(tmp_path):
    result = run(PROBE + """
compile_aside.compile_aside((polynomial, (2.0,)))
side = compile_aside._started.pop(polynomial)
finished = side.wait(seconds=0.0)
assert side.process.poll() is not None      # it was killed and reaped
value = polynomial(2.0)
""" + stats(), tmp_path)
    assert result["finished"] is False and result["value"] == 17.0 and result["pending"] == 0


def test_the_wait_is_reported_as_a_compile(tmp_path):
    """The CLI's progress display says "compiling kernels" while this process waits."""
    result = run(PROBE + """
from inei._numba_cache import watching_compiles
reports = []
compile_aside.compile_aside((polynomial, (2.0,)))
with watching_compiles(lambda: reports.append("started"), lambda seconds: reports.append("finished")):
    compile_aside.finish_side_compile(polynomial)
value, finished = polynomial(2.0), reports == ["started", "finished"]
""" + stats(), tmp_path)
    assert result["finished"] is True and result["hits"] == 1


@pytest.mark.slow
@pytest.mark.parametrize("entry", ["inei.render", "LocalRenderer"])
def test_a_first_local_render_loads_the_shading_kernel_compiled_aside(tmp_path, entry):
    """On an empty cache, the shading kernel comes from the side process, and the image is the one
    a render with every kernel compiled here gives; through the API and through the LocalRenderer
    that the explorer and ``inei explain`` build themselves."""
    render = ("inei.render(scene).image" if entry == "inei.render" else
              "LocalRenderer(scene).render().image")
    result = run(f"""
import json
import numpy as np
import inei
from inei.api import apply_overrides
from inei.integrators.local import LocalRenderer
from inei.shading.kernels import _shade_worker
scene = apply_overrides(inei.load_scene("inei/examples/phong_vs_blinn.toml"), width=96, height=48)
image = {render}
np.save({str(tmp_path / "image.npy")!r}, image)
print(json.dumps({{"hits": sum(_shade_worker.stats.cache_hits.values()),
                  "misses": sum(_shade_worker.stats.cache_misses.values())}}))
""", tmp_path / "cache")
    assert result == {"hits": 1, "misses": 0}       # an empty cache, and no compile here: it came from aside
    import inei

    here = inei.render(inei.load_scene(ROOT / "inei/examples/phong_vs_blinn.toml"), width=96, height=48).image
    assert np.array_equal(np.load(tmp_path / "image.npy"), here)


@pytest.mark.slow
@pytest.mark.parametrize("scene", ["cornell", "textured spot"])
def test_a_first_path_traced_render_loads_the_helpers_compiled_aside(tmp_path, scene):
    """The trace's next-event estimation and BSDF sampling come from the side process: the types
    the path tracer gives them here are the ones the trace calls them with, with and without textures."""
    load = ('inei.load_scene("inei/examples/cornell_box.toml")' if scene == "cornell" else
            f'inei.load_scene(write_spot_scene(Path({str(tmp_path)!r})))')
    result = run(f"""
import json
from pathlib import Path
import inei
from inei.integrators.path import _next_event
from inei.materials.bsdf import sample_bsdf
from tests.integrators.textured import write_spot_scene
inei.render({load}, integrator="path", spp=1, width=16, height=16)
print(json.dumps({{d.py_func.__name__: [sum(d.stats.cache_hits.values()), sum(d.stats.cache_misses.values())]
                  for d in (_next_event, sample_bsdf)}}))
""", tmp_path / "cache")
    assert result == {"_next_event": [1, 0], "sample_bsdf": [1, 0]}

def compile_aside_forks() -> bool:
    from inei.compile_aside import FORK

    return FORK
