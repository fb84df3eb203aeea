"""Where a first render's compile time goes: numba's compile events per function.

Renders a scene in this process with an empty numba cache (a new temporary
``NUMBA_CACHE_DIR``) and prints, for the functions that took longest, the CPU seconds spent
compiling each one itself (its callees' compiles subtracted), how often it was compiled
(more than once means several signatures) and its first signature. ``bench_first_run.py``
gives the whole process's time; this says which kernels make it.

    python bench/first_run_compiles.py [SCENE] [--top 25]
"""
from __future__ import annotations

import argparse
import os
import sys
import tempfile
import time
from collections import defaultdict
from pathlib import Path

os.environ["NUMBA_CACHE_DIR"] = tempfile.mkdtemp(prefix="inei-compiles-")  # before numba reads it
from numba.core import event  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
DEFAULT_SCENE = ROOT / "inei" / "examples" / "phong_vs_blinn.toml"


class CompileTimes(event.Listener):
    """A ``numba:compile`` listener: exclusive CPU seconds and signatures per compiled function."""

    def __init__(self):
        self.stack: list[list] = []          # [name, CPU at start, CPU of the callees' compiles]
        self.seconds: dict[str, float] = defaultdict(float)
        self.signatures: dict[str, list] = defaultdict(list)

    def on_start(self, event):
        function = event.data["dispatcher"].py_func
        name = f"{function.__module__}.{function.__qualname__}"
        self.stack.append([name, time.process_time(), 0.0])
        self.signatures[name].append(event.data["args"])

    def on_end(self, event):
        name, started, callees = self.stack.pop()
        total = time.process_time() - started
        if self.stack:
            self.stack[-1][2] += total
        self.seconds[name] += total - callees


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("scene", nargs="?", default=str(DEFAULT_SCENE))
    parser.add_argument("--top", type=int, default=25, help="How many functions to list.")
    arguments = parser.parse_args()
    sys.path.insert(0, str(ROOT))
    import inei

    times = CompileTimes()
    event.register("numba:compile", times)
    scene = inei.load_scene(arguments.scene)
    started = time.process_time()
    inei.render(scene)
    print(f"render with an empty cache: {time.process_time() - started:.2f} CPU s, "
          f"of which compiling {sum(times.seconds.values()):.2f} s")
    print(f"{'CPU s':>7} {'times':>5}  function  (first signature)")
    for name, seconds in sorted(times.seconds.items(), key=lambda item: -item[1])[:arguments.top]:
        signature = str(times.signatures[name][0])
        print(f"{seconds:7.2f} {len(times.signatures[name]):5d}  {name}  {signature[:100]}")


if __name__ == "__main__":
    main()
