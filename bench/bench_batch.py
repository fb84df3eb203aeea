"""Batch rendering on this machine: throughput, the per-item overhead, and a split path trace's speed-up.

Printed:

- items per second of a sweep (``--items`` local-model items of ``--size``²) with 1 worker
  (in this process) and 2 local worker processes, with and without the workers' start;
- the per-item overhead: a batch item's wall time (1 worker, kernels warm, planning and
  manifest included) against loading, rendering and saving the same scene as PNG, the work
  of ``inei render`` without its process start (target: under 5 % at 256²);
- a path trace of ``--spp`` samples split across a Dask ``LocalCluster`` of 1 and of 2
  worker processes (one kernel thread each), and the speed-up of 2 over 1.

Run: ``python bench/bench_batch.py [--items 16] [--size 256] [--spp 256]``.
"""
from __future__ import annotations

import argparse
import os
import statistics
import sys
import tempfile
import textwrap
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from inei import api  # noqa: E402
from inei.batch import render_split, run_job  # noqa: E402
from tests.batch.jobs import PATH_SCENE, SCENE  # noqa: E402

OVERHEAD_TARGET = 0.05
REPEATS = 7


def write(folder: Path, name: str, text: str) -> Path:
    path = folder / name
    path.write_text(textwrap.dedent(text))
    return path


def sweep_job(folder: Path, items: int, size: int) -> Path:
    write(folder, "scene.toml", SCENE)
    shininess = [1 + k for k in range(items)]
    return write(folder, "job.toml", f'scene = "scene.toml"\noutput = "out"\n[set]\n"camera.resolution" = [{size}, {size}]\n'
                                     f'"render.spp" = 4\n[sweep.product]\n"materials.red.shininess" = {shininess}\n')


def timed_job(folder: Path, items: int, size: int, workers: int) -> tuple[float, float]:
    """(seconds for the whole sweep with ``workers``, workers' start included; items/s from the first item on)."""
    job = sweep_job(folder, items, size)
    finished = []
    report = run_job(job, workers=workers, output=folder / f"out{workers}",
                     progress=lambda state: finished.append(time.perf_counter()) if state.done else None)
    assert not report.failed, report.failed
    steady = (items - 1) / (finished[-1] - finished[0]) if len(finished) > 1 else float("nan")
    return report.seconds, steady


def render_once(path: Path, size: int, out: Path) -> None:
    """What ``inei render SCENE --size S --spp 4 -o out.png`` does after its process has started."""
    api.render(api.apply_overrides(api.load_scene(path), width=size, height=size, spp=4)).save(out)


def per_item_overhead(folder: Path, size: int, items: int) -> tuple[float, float, float]:
    """(seconds of one load + render + save, batch seconds per item, their ratio), warm, in this process.

    The two alternate, :data:`REPEATS` times; the overhead printed is the median of the
    paired ratios, which a busy machine disturbs least.
    """
    path = write(folder, "scene.toml", SCENE)
    job = sweep_job(folder, items, size)
    render_once(path, size, folder / "warm.png")
    run_job(job, workers=1, output=folder / "warm")   # warms the batch path too
    singles, batches = [], []
    for repeat in range(REPEATS):
        started = time.perf_counter()
        for _ in range(items):
            render_once(path, size, folder / "single.png")
        singles.append((time.perf_counter() - started) / items)
        batches.append(run_job(job, workers=1, output=folder / f"timed{repeat}").seconds / items)
    ratios = [batch / single for batch, single in zip(batches, singles)]
    return statistics.median(singles), statistics.median(batches), statistics.median(ratios)


def split_seconds(folder: Path, spp: int, workers: int) -> float:
    import distributed

    os.environ["NUMBA_NUM_THREADS"] = "1"    # one kernel thread per worker process
    scene = write(folder, "path.toml", PATH_SCENE.replace("[16, 16]", "[128, 128]"))
    with distributed.LocalCluster(n_workers=workers, threads_per_worker=1, processes=True,
                                  dashboard_address=":0") as cluster:
        render_split(scene, scheduler=cluster.scheduler_address, spp=2 * workers)    # warm every worker
        started = time.perf_counter()
        render_split(scene, scheduler=cluster.scheduler_address, spp=spp)
        return time.perf_counter() - started


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--items", type=int, default=16)
    parser.add_argument("--size", type=int, default=256)
    parser.add_argument("--spp", type=int, default=256)
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as temp:
        folder = Path(temp)
        print(f"sweep of {args.items} local-model items, {args.size}², 4 spp")
        for workers in (1, 2):
            (folder / f"w{workers}").mkdir()
            seconds, steady = timed_job(folder / f"w{workers}", args.items, args.size, workers)
            print(f"  {workers} worker{'s' if workers > 1 else ' '}: {seconds:6.2f} s in all ({args.items / seconds:5.2f} "
                  f"items/s), {steady:5.2f} items/s once the first item is done")
        (folder / "overhead").mkdir()
        single, per_item, ratio = per_item_overhead(folder / "overhead", args.size, args.items)
        overhead = ratio - 1.0
        verdict = "meets" if overhead < OVERHEAD_TARGET else "misses"
        print(f"per item: load + render + save {single * 1e3:.1f} ms, batch item {per_item * 1e3:.1f} ms: "
              f"overhead {overhead * 100:+.1f} % ({verdict} the {OVERHEAD_TARGET * 100:.0f} % target)")
        print(f"split path trace, 128², {args.spp} spp, Dask LocalCluster worker processes of one thread")
        times = {}
        for workers in (1, 2):
            (folder / f"s{workers}").mkdir()
            times[workers] = split_seconds(folder / f"s{workers}", args.spp, workers)
            print(f"  {workers} worker{'s' if workers > 1 else ' '}: {times[workers]:6.2f} s")
        print(f"  speed-up 2 / 1: {times[1] / times[2]:.2f}×")


if __name__ == "__main__":
    main()
