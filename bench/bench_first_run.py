"""The first render in a fresh process: with an empty numba cache (compiling) and with it warm.

Each case runs ``python -m inei render SCENE -o OUT`` in a new process whose numba cache is
a new, empty temporary folder (``NUMBA_CACHE_DIR``), then runs it again with that folder
now filled. It prints the wall time and the CPU time (user + system) of each run: on a
machine shared with other work the CPU time is the steadier figure, and compiling is
mostly one thread, so on an idle machine the wall time of a cold run is close to its CPU time.

    python bench/bench_first_run.py [--cases local,path] [--repeats 1]
"""
from __future__ import annotations

import argparse
import os
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from machine import describe   # bench/machine.py, beside this script

ROOT = Path(__file__).resolve().parents[1]
EXAMPLES = ROOT / "inei" / "examples"
CASES = {    # the README's first local render, and the path-traced Cornell box at its own settings
    "local": EXAMPLES / "phong_vs_blinn.toml",
    "path": EXAMPLES / "cornell_box.toml",
}
TARGET_SECONDS = {"local": 8.0, "path": 20.0}    # an empty cache, on 2 cores


def children_cpu_seconds() -> float:
    usage = resource.getrusage(resource.RUSAGE_CHILDREN)
    return usage.ru_utime + usage.ru_stime


def timed_render(scene: Path, cache: Path, output: Path) -> tuple[float, float, str]:
    """Wall and CPU seconds of one ``inei render`` in a new process, and its last line of stderr."""
    env = dict(os.environ, NUMBA_CACHE_DIR=str(cache), PYTHONPATH=str(ROOT))
    cpu, started = children_cpu_seconds(), time.perf_counter()
    done = subprocess.run([sys.executable, "-m", "inei", "render", str(scene), "-o", str(output)],
                          env=env, capture_output=True, text=True)
    wall = time.perf_counter() - started
    if done.returncode != 0:
        raise SystemExit(f"{scene.name}: exit {done.returncode}\n{done.stderr}")
    lines = done.stderr.strip().splitlines()
    return wall, children_cpu_seconds() - cpu, lines[-1] if lines else ""


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--cases", default=",".join(CASES), help="Comma-separated: " + ", ".join(CASES))
    parser.add_argument("--repeats", type=int, default=1, help="Cold and warm runs per case.")
    arguments = parser.parse_args()
    print(f"{describe()}; load average before: {os.getloadavg()[0]:.2f}")
    print(f"{'case':<6} {'cache':<6} {'wall s':>8} {'cpu s':>8}  target (cold)   render")
    for case in arguments.cases.split(","):
        scene = CASES[case]
        for _ in range(arguments.repeats):
            with tempfile.TemporaryDirectory(prefix="inei-first-run-") as folder:
                cache, output = Path(folder) / "numba", Path(folder) / "out.png"
                cache.mkdir()
                for state in ("empty", "warm"):
                    wall, cpu, line = timed_render(scene, cache, output)
                    target = f"<= {TARGET_SECONDS[case]:.0f} s" if state == "empty" else ""
                    print(f"{case:<6} {state:<6} {wall:8.2f} {cpu:8.2f}  {target:<14}  {line}", flush=True)
    print(f"load average after: {os.getloadavg()[0]:.2f}")


if __name__ == "__main__":
    main()
