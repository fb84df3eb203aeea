"""Hostile and careless input, fuzzed (issue 13's quality bar): every case is refused cleanly or renders.

Each test draws a stated number of cases from one category of :mod:`tests.fuzz.strategies`,
runs them in the warm worker of :mod:`tests.fuzz.oracle` and asserts the classes of
:func:`tests.fuzz.oracle.defects` for every one: one line, exit status 2 or a successful
render with finite pixels, no output file left on refusal, no traceback, no hang and
bounded memory. The draws are derandomised, so a run in CI tries the same cases every time;
a failure lists every defective case with its reproduction. ``scripts/fuzz.py`` runs the
same categories with thousands of cases and prints issue 13's table.

A few cases need a real process: the traceback box and Ctrl-C are the console script's own.
"""
import os
import signal
import subprocess
import sys
import time

import pytest
from hypothesis import HealthCheck, Phase, given, settings

from tests.fuzz import strategies
from tests.fuzz.oracle import Worker, defects, describe
from tests.paths import ROOT

pytestmark = pytest.mark.slow

CASES_PER_CATEGORY = {"generated scenes": 60, "mutated examples": 80, "mutated meshes": 70, "resource abuse": 50}


@pytest.fixture(scope="module")
def worker(tmp_path_factory):
    with Worker(tmp_path_factory.mktemp("fuzz")) as running:
        yield running


def run_drawn_cases(worker, strategy, max_examples):
    """Run ``max_examples`` cases drawn from ``strategy`` (the same ones every run); their outcomes."""
    outcomes = []

    @settings(max_examples=max_examples, derandomize=True, deadline=None, database=None,
              phases=[Phase.explicit, Phase.generate], suppress_health_check=list(HealthCheck))
    @given(strategy)
    def run(case):
        outcomes.append(worker.run(case))

    run()
    return outcomes


def assert_refused_cleanly_or_rendered(outcomes):
    defective = [outcome for outcome in outcomes if defects(outcome)]
    assert not defective, f"{len(defective)} of {len(outcomes)} cases defective:\n" + "\n".join(
        describe(outcome) for outcome in defective)


def test_scenes_generated_from_the_schema_are_refused_cleanly_or_rendered(worker):
    outcomes = run_drawn_cases(worker, strategies.generated_scenes(), CASES_PER_CATEGORY["generated scenes"])
    assert_refused_cleanly_or_rendered(outcomes)


def test_mutated_examples_are_refused_cleanly_or_rendered(worker):
    outcomes = run_drawn_cases(worker, strategies.mutated_examples(), CASES_PER_CATEGORY["mutated examples"])
    assert_refused_cleanly_or_rendered(outcomes)


def test_mutated_meshes_and_maps_are_refused_cleanly_or_rendered(worker):
    outcomes = run_drawn_cases(worker, strategies.mutated_meshes(), CASES_PER_CATEGORY["mutated meshes"])
    assert_refused_cleanly_or_rendered(outcomes)


def test_command_line_values_and_api_overrides_are_refused_cleanly_or_rendered(worker):
    outcomes = run_drawn_cases(worker, strategies.command_line_values() | strategies.api_overrides(),
                               CASES_PER_CATEGORY["resource abuse"])
    assert_refused_cleanly_or_rendered(outcomes)


@pytest.mark.parametrize("case", strategies.output_path_cases() + strategies.scene_file_cases(),
                         ids=lambda case: case.description)
def test_output_paths_and_special_scene_files_are_refused_cleanly_or_rendered(worker, case):
    assert_refused_cleanly_or_rendered([worker.run(case)])


def test_the_oracle_finds_a_traceback_a_hang_and_a_file_left_behind(worker, tmp_path):
    """The checks can fail: a defective entry point is caught on each count."""
    from tests.fuzz.oracle import Case, Outcome

    case = Case("self-test", "a defective case")
    assert defects(Outcome(case, None, "", ("ValueError", "boom"), None, 0.1))[0].startswith("traceback")
    assert defects(Outcome(case, None, "", None, None, 10, timed_out=True))[0].startswith("hang")
    assert defects(Outcome(case, 2, "inei: x: y\n", None, None, 0.1, left=(".o.1.tmp.png",)))
    assert defects(Outcome(case, 2, "inei: x\n  more\n", None, None, 0.1))[0].startswith("refusal not one line")
    assert defects(Outcome(case, 0, "", None, False, 0.1))[0].startswith("non-finite")
    assert not defects(Outcome(case, 2, "inei: scene.toml: camera.fov: must be > 0\n", None, None, 0.1))


# True processes: what the console script itself prints.

def run_inei(tmp_path, *args, interrupt_after=None, timeout=120):
    env = dict(os.environ, PYTHONPATH=os.pathsep.join([str(ROOT), os.environ.get("PYTHONPATH", "")]))
    process = subprocess.Popen([sys.executable, "-m", "inei", *map(str, args)], cwd=tmp_path, env=env,
                               stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    if interrupt_after is not None:
        time.sleep(interrupt_after)
        process.send_signal(signal.SIGINT)
    try:
        _, err = process.communicate(timeout=timeout)
    except subprocess.TimeoutExpired:
        process.kill()
        _, err = process.communicate()
    return process.returncode, err


def test_deep_nesting_in_a_real_process_is_one_line_and_status_2(tmp_path):
    scene = tmp_path / "scene.toml"
    scene.write_text("[camera]\nresolution = " + "[" * strategies.NESTING_DEPTH + "]" * strategies.NESTING_DEPTH + "\n")
    status, err = run_inei(tmp_path, "render", scene, "-o", tmp_path / "out.png")
    assert status == 2 and len(err.strip().splitlines()) == 1, err[-2000:]
    assert not (tmp_path / "out.png").exists()


def test_ctrl_c_a_second_in_is_one_line_and_status_130(tmp_path):
    """Ctrl-C during start-up or during the render: one line, exit status 130, no temporary file."""
    scene = tmp_path / "scene.toml"
    scene.write_bytes(strategies.SMALL_SCENE)
    status, err = run_inei(tmp_path, "render", scene, "-o", tmp_path / "out.png", "--integrator", "path",
                           "--spp", "4096", "--size", "64x64", interrupt_after=1.0)
    messages = [line for line in err.strip().splitlines() if not line.startswith("wrote ")]
    # 130, or death by SIGINT, which a shell reports as 130 too: when the KeyboardInterrupt passed
    # through code that a C extension ran while it was imported, CPython ends the process with
    # SIGINT at exit even though inei handled the interrupt (its "unhandled KeyboardInterrupt" note)
    assert status in (130, -signal.SIGINT) and len(messages) <= 1, err[-2000:]
    assert not [p.name for p in tmp_path.iterdir() if ".tmp" in p.name]
