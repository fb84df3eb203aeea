"""Path tracer benchmark: inei's ``render_path`` against Mitsuba 3, side by side in one run.

    python bench/bench_path.py              # everything (a few minutes on 2 cores)
    python bench/bench_path.py --quick      # fewer repeats, smaller scaling steps
    python bench/bench_path.py --json out.json
    python bench/bench_path.py --scenes glass envmap --skip scaling memory

1. The Cornell box (tests/oracles/mitsuba/scenes/cornell.toml, the McGuire OBJ) at 256×256, 64 spp,
   the same ``max_depth`` in both renderers, converted to Mitsuba by the test oracle so both
   render the very same triangles, materials and camera. Wall time of one render: *cold* is the
   first render in the process (inei: Numba compilation and the BVH; Mitsuba: scene setup and
   JIT, though DrJit also caches kernels on disk across processes), *warm* the best of the
   renders after it. Error: RMSE against a Mitsuba ``llvm_ad_rgb`` reference at
   ``REFERENCE_SPP`` spp, cached in bench/.cache/. Mitsuba runs with its default
   ``independent`` sampler (the issue's and ``mi.cornell_box()``'s setting) and with its
   low-discrepancy ``ldsampler`` and ``multijitter``; inei also runs at 4–128 spp, so
   that the time each renderer needs to reach a given error is measured, not extrapolated,
   with each of its ``sampling`` settings (``uniform``, and ``adaptive``, which shares the
   same total of samples out by each pixel's noise and cost).
   The same on two more scenes of the Mitsuba validation set at 128²: ``glass`` (a glass and a
   mirror sphere under a uniform sky, max_depth 12) and ``envmap`` (two diffuse spheres under
   the Chinese Garden HDR, max_depth 8), each against its own 4096 spp reference.
2. Samples per second as the scene grows from the box to about 1M triangles (a UV sphere in the box).
3. Peak memory (VmHWM) of a 3840×2160 render with a few spp, each in a fresh process, beside
   a process that loads the scene and renders nothing.

Threads: both renderers use every core (Numba's and DrJit's defaults). Warm times are the best
of the repeats, with the median and the process CPU time beside them: other work on a shared
machine slows wall times but hardly CPU times.
"""
from __future__ import annotations

import argparse
import json
import os
import platform
import resource
import statistics
import subprocess
import sys
import time
from dataclasses import replace
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from machine import describe  # noqa: E402  (bench/machine.py, beside this script)
from tests.oracles.mitsuba import mitsuba_oracle as oracle  # noqa: E402

SCENES_FOLDER = ROOT / "tests" / "oracles" / "mitsuba" / "scenes"
CORNELL = SCENES_FOLDER / "cornell.toml"
# The scenes of the equal-error comparison: file, resolution (their own max_depth except the box's)
EQUAL_ERROR_SCENES = {"cornell": (CORNELL, 256), "glass": (SCENES_FOLDER / "glass.toml", 128),
                      "envmap": (SCENES_FOLDER / "envmap.toml", 128)}
CACHE = ROOT / "bench" / ".cache"
RESOLUTION = 256
SPP = 64
MAX_DEPTH = 8                      # inei's setting; Mitsuba gets oracle.mitsuba_max_depth(MAX_DEPTH)
REFERENCE_SPP = 4096
REFERENCE_CHUNK = 256              # reference spp per Mitsuba render (bounds its memory)
TRIANGLE_STEPS = (0, 10_000, 100_000, 1_000_000)
SCALING_RESOLUTION = 128
SCALING_SPP = 16
MEMORY_RESOLUTION = (3840, 2160)
MEMORY_SPP = 2
SPHERE_CENTRE = (0.0, 0.35, 0.45)
SPHERE_RADIUS = 0.35
VARIANTS = ("llvm_ad_rgb", "scalar_rgb")
# Mitsuba's default sampler in both variants (as in mi.cornell_box()), then its low-discrepancy ones
MITSUBA_CONFIGURATIONS = (("llvm_ad_rgb", "independent"), ("scalar_rgb", "independent"),
                          ("llvm_ad_rgb", "ldsampler"), ("llvm_ad_rgb", "multijitter"))
# inei's extra runs for the time to reach each Mitsuba row's error; the steps near 64 spp keep the
# cheapest measured one close to the error's own (RMSE goes as about 1/sqrt(spp))
EQUAL_ERROR_SPP = (4, 8, 16, 24, 32, 40, 48, 56, 72, 80, 96, 128)
INEI_SAMPLINGS = ("uniform", "adaptive")   # the render setting ``sampling``: both are swept


# --- scenes ------------------------------------------------------------------------------------

def cornell_scene(width: int = RESOLUTION, height: int = RESOLUTION, max_depth: int = MAX_DEPTH):
    """The validation Cornell box at a given resolution and depth."""
    return validation_scene(CORNELL, width, height, max_depth)


def validation_scene(path: Path, width: int, height: int, max_depth=None):
    """A scene of the Mitsuba validation set at a given resolution (and depth, if given)."""
    from inei.api import apply_overrides, load_scene

    return apply_overrides(load_scene(path), width=width, height=height, max_depth=max_depth)


def equal_error_scene(name: str):
    path, resolution = EQUAL_ERROR_SCENES[name]
    return cornell_scene() if name == "cornell" else validation_scene(path, resolution, resolution)


def with_sphere(scene, triangles: int):
    """The scene with a white diffuse UV sphere of about ``triangles`` triangles added."""
    if triangles == 0:
        return scene
    from inei.geometry.mesh import TriangleMesh
    from inei.geometry.primitives import sphere_with_triangles
    from inei.materials import Material
    from inei.scene.build import SceneObject

    sphere = sphere_with_triangles(triangles, radius=SPHERE_RADIUS)
    matrix = np.eye(4)
    matrix[:3, 3] = SPHERE_CENTRE
    sphere = sphere.transformed(matrix)
    sphere = TriangleMesh(sphere.positions, sphere.faces, sphere.vertex_normals(), None, None,
                          [Material(diffuse=0.8, name="sphere")], "sphere")
    return replace(scene, objects=list(scene.objects) + [SceneObject(mesh=sphere, name="sphere")])


def triangle_count(scene) -> int:
    return int(sum(len(o.mesh.faces) for o in scene.objects))


# --- renderers -----------------------------------------------------------------------------------

def inei_available() -> bool:
    try:
        from inei.integrators.path import render_path  # noqa: F401
    except ImportError:
        return False
    return True


def inei_render(scene, spp: int, seed: int) -> np.ndarray:
    from inei.integrators.path import render_path

    return np.asarray(render_path(scene, spp=spp, seed=seed).image, dtype=np.float64)


def timed(function, *args, **kwargs):
    """(wall seconds, value) of one call."""
    start = time.perf_counter()
    value = function(*args, **kwargs)
    return time.perf_counter() - start, value


def time_renders(render, repeats: int) -> tuple[dict, np.ndarray]:
    """Timings of ``repeats + 1`` renders with new seeds, and the last image.

    ``cold``: wall time of the first render. ``warm``: the best wall time of the others (the
    least disturbed by other work on the machine), ``warm_median`` their median, and
    ``warm_cpu`` the best process CPU time (all threads; near load-independent).
    """
    start_cpu, start = time.process_time(), time.perf_counter()
    image = render(0)
    cold, cold_cpu = time.perf_counter() - start, time.process_time() - start_cpu
    walls, cpus = [], []
    for seed in range(1, repeats + 1):
        start_cpu, start = time.process_time(), time.perf_counter()
        image = render(seed)
        walls.append(time.perf_counter() - start)
        cpus.append(time.process_time() - start_cpu)
    return dict(cold=cold, cold_cpu=cold_cpu, warm=min(walls), warm_median=statistics.median(walls),
                warm_cpu=min(cpus)), image


def rmse(image: np.ndarray, reference: np.ndarray) -> float:
    return float(np.sqrt(np.mean((image - reference) ** 2)))


def reference_image(scene, spp: int = REFERENCE_SPP, name: str = "cornell") -> np.ndarray:
    """Mitsuba llvm_ad_rgb at ``spp``, cached by scene, resolution, depth, spp and Mitsuba version."""
    import mitsuba

    key = (f"{name}_{scene.camera.width}x{scene.camera.height}_depth{scene.settings.max_depth}"
           f"_{spp}spp_mitsuba{mitsuba.__version__}.npy")
    path = CACHE / key
    if path.exists():
        return np.load(path)
    print(f"  rendering the {spp} spp Mitsuba reference (cached afterwards in {path.relative_to(ROOT)}) ...",
          flush=True)
    mitsuba_scene = oracle.load(scene, variant="llvm_ad_rgb", spp=REFERENCE_CHUNK)
    chunks = spp // REFERENCE_CHUNK
    total = sum(mitsuba_scene.render(REFERENCE_CHUNK, seed=1000 + k) for k in range(chunks))
    reference = total / chunks
    CACHE.mkdir(parents=True, exist_ok=True)
    np.save(path, reference)
    return reference


# --- the three measurements ------------------------------------------------------------------------

def bench_equal_error(name: str, repeats: int) -> dict:
    """One scene of :data:`EQUAL_ERROR_SCENES`: every Mitsuba configuration at SPP, inei at SPP and fewer."""
    scene = equal_error_scene(name)
    reference = reference_image(scene, name=name)
    rows = {}
    for variant, sampler in MITSUBA_CONFIGURATIONS:
        load_seconds, mitsuba_scene = timed(oracle.load, scene, variant=variant, spp=SPP, sampler=sampler)
        timing, image = time_renders(lambda seed: mitsuba_scene.render(SPP, seed), repeats)
        rows[mitsuba_label(variant, sampler)] = dict(load=load_seconds, **timing, rmse=rmse(image, reference),
                                                     mean=float(image.mean()), spp=SPP)
    sweep = []
    if inei_available():
        from inei.api import apply_overrides

        for sampling in INEI_SAMPLINGS:
            sampled = apply_overrides(scene, sampling=sampling)
            timing, image = time_renders(lambda seed: inei_render(sampled, SPP, seed), repeats)
            rows[inei_label(sampling)] = dict(load=0.0, **timing, rmse=rmse(image, reference),
                                              mean=float(image.mean()), spp=SPP, sampling=sampling)
            for spp in EQUAL_ERROR_SPP:
                timing, image = time_renders(lambda seed: inei_render(sampled, spp, seed), repeats)
                sweep.append(dict(spp=spp, sampling=sampling, **timing, rmse=rmse(image, reference)))
    print(f"  {name} done", flush=True)
    return dict(name=name, resolution=scene.camera.width, spp=SPP, max_depth=scene.settings.max_depth,
                mitsuba_max_depth=oracle.mitsuba_max_depth(scene.settings.max_depth), reference_spp=REFERENCE_SPP,
                reference_mean=float(reference.mean()), triangles=triangle_count(scene), rows=rows,
                inei_spp_sweep=sweep)


def mitsuba_label(variant: str, sampler: str) -> str:
    return f"mitsuba {variant}" + ("" if sampler == "independent" else f" {sampler}")


def inei_label(sampling: str) -> str:
    return "inei render_path" + ("" if sampling == "uniform" else f" {sampling}")


def equal_error_rows(cornell: dict) -> list[dict]:
    """For each Mitsuba row: inei's cheapest measured spp whose RMSE is at most that row's, and the wall ratio."""
    runs = cornell["inei_spp_sweep"] + [dict(row) for name, row in cornell["rows"].items() if name.startswith("inei")]
    result = []
    for name, row in cornell["rows"].items():
        if not name.startswith("mitsuba"):
            continue
        good = [r for r in runs if r["rmse"] <= row["rmse"]]
        if not good:
            result.append(dict(name=name, rmse=row["rmse"], warm=row["warm"], inei=None))
            continue
        best = min(good, key=lambda r: r["warm"])
        result.append(dict(name=name, rmse=row["rmse"], warm=row["warm"], inei=best, ratio=best["warm"] / row["warm"],
                           cpu_ratio=best["warm_cpu"] / row["warm_cpu"]))
    return result


def builtin_cornell(repeats: int) -> dict:
    """Mitsuba's own ``mi.cornell_box()`` (256², 64 spp, max_depth 8): the issue's quoted figures."""
    rows = {}
    for variant in VARIANTS:
        mi = oracle.mitsuba(variant)
        scene = mi.load_dict(mi.cornell_box())
        rows[variant], _ = time_renders(lambda seed: np.asarray(mi.render(scene, spp=SPP, seed=seed)), repeats)
    return rows


def bench_scaling(steps, repeats: int) -> list[dict]:
    base = cornell_scene(SCALING_RESOLUTION, SCALING_RESOLUTION)
    samples = SCALING_RESOLUTION**2 * SCALING_SPP
    results = []
    for triangles in steps:
        scene = with_sphere(base, triangles)
        row = dict(triangles=triangle_count(scene))
        load_seconds, mitsuba_scene = timed(oracle.load, scene, variant="llvm_ad_rgb", spp=SCALING_SPP)
        timing, _ = time_renders(lambda seed: mitsuba_scene.render(SCALING_SPP, seed), repeats)
        row["mitsuba llvm_ad_rgb"] = dict(load=load_seconds, **timing, samples_per_second=samples / timing["warm"])
        if inei_available():
            timing, _ = time_renders(lambda seed: inei_render(scene, SCALING_SPP, seed), repeats)
            row["inei render_path"] = dict(**timing, samples_per_second=samples / timing["warm"])
        results.append(row)
        print(f"  {row['triangles']:>9,} triangles done", flush=True)
    return results


def memory_child(renderer: str, width: int, height: int, spp: int) -> None:
    """Run in a fresh process: render once, print peak RSS and time as JSON."""
    scene = cornell_scene(width, height)
    start = time.perf_counter()
    if renderer == "none":
        image = np.zeros((height, width, 3), np.float32)
    elif renderer == "inei":
        image = inei_render(scene, spp, 0)
    else:
        image = oracle.load(scene, variant=renderer, spp=spp).render(spp, 0)
    seconds = time.perf_counter() - start
    print(json.dumps(dict(peak_mib=peak_rss_mib(), seconds=seconds, shape=list(image.shape))))


def peak_rss_mib() -> float:
    """This process's peak resident memory (VmHWM), in MiB.

    Not ``ru_maxrss``: Linux carries a parent's peak across fork and exec into the child's.
    """
    for line in Path("/proc/self/status").read_text().splitlines():
        if line.startswith("VmHWM:"):
            return int(line.split()[1]) / 1024
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024


def bench_memory() -> dict:
    width, height = MEMORY_RESOLUTION
    results = {}
    baseline = subprocess.run([sys.executable, __file__, "--memory-child", "none", str(width), str(height), "0"],
                              capture_output=True, text=True, cwd=ROOT)
    results["scene loaded, nothing rendered"] = json.loads(baseline.stdout.strip().splitlines()[-1])
    renderers = (["inei"] if inei_available() else []) + ["llvm_ad_rgb"]
    for renderer in renderers:
        child = subprocess.run([sys.executable, __file__, "--memory-child", renderer, str(width), str(height),
                                str(MEMORY_SPP)], capture_output=True, text=True, cwd=ROOT)
        if child.returncode != 0:
            results[renderer] = dict(error=child.stderr.strip().splitlines()[-1:])
            continue
        results[renderer] = json.loads(child.stdout.strip().splitlines()[-1])
    return dict(resolution=[width, height], spp=MEMORY_SPP, rows=results)


# --- report ------------------------------------------------------------------------------------------

def print_equal_error(cornell: dict) -> None:
    print(f"\n{cornell['name']} {cornell['resolution']}², {cornell['spp']} spp, inei max_depth {cornell['max_depth']} "
          f"(Mitsuba max_depth {cornell['mitsuba_max_depth']}), {cornell['triangles']} triangles; "
          f"RMSE against Mitsuba at {cornell['reference_spp']} spp (mean {cornell['reference_mean']:.5f})")
    print(f"  {'renderer':<36}{'cold s':>9}{'warm s':>9}{'median s':>10}{'CPU s':>9}{'RMSE':>10}{'image mean':>12}")
    for name, row in cornell["rows"].items():
        print(f"  {name:<36}{row['cold']:>9.3f}{row['warm']:>9.3f}{row['warm_median']:>10.3f}{row['warm_cpu']:>9.3f}"
              f"{row['rmse']:>10.5f}{row['mean']:>12.5f}")
    llvm = cornell["rows"]["mitsuba llvm_ad_rgb"]
    print("  ratios against mitsuba llvm_ad_rgb (best warm wall time; CPU time; RMSE; wall time × MSE = time to "
          "equal error):")
    for name, row in cornell["rows"].items():
        if name == "mitsuba llvm_ad_rgb":
            continue
        efficiency = (row["warm"] * row["rmse"] ** 2) / (llvm["warm"] * llvm["rmse"] ** 2)
        print(f"    {name:<34} time {row['warm'] / llvm['warm']:.2f}×   CPU {row['warm_cpu'] / llvm['warm_cpu']:.2f}×   "
              f"RMSE {row['rmse'] / llvm['rmse']:.2f}×   "
              f"time to equal error {efficiency:.2f}×")
    print("  equal error, measured: inei's fastest run (spp from "
          f"{', '.join(sorted({str(r['spp']) for r in cornell['inei_spp_sweep']}, key=int))}, {cornell['spp']}; "
          f"sampling {' and '.join(INEI_SAMPLINGS)}) with RMSE at most each Mitsuba row's (time: wall; CPU: "
          "process CPU time):")
    for row in equal_error_rows(cornell):
        if row["inei"] is None:
            print(f"    {row['name']:<34} RMSE {row['rmse']:.5f} {row['warm']:.3f} s | inei: no run reached it")
            continue
        inei = row["inei"]
        print(f"    {row['name']:<34} RMSE {row['rmse']:.5f} {row['warm']:.3f} s | inei {inei['sampling']:<8} "
              f"{inei['spp']:>3} spp RMSE {inei['rmse']:.5f} {inei['warm']:.3f} s | time {row['ratio']:.2f}×  "
              f"CPU {row['cpu_ratio']:.2f}×")


def print_report(results: dict) -> None:
    for cornell in results["scenes"].values():
        print_equal_error(cornell)
    if "builtin" in results:
        print("  mi.cornell_box() as shipped (gaussian filter, max_depth 8): "
              + ", ".join(f"{v} cold {r['cold']:.3f} s / warm {r['warm']:.3f} s" for v, r in results["builtin"].items()))
    if results["scaling"]:
        print(f"\nSamples per second, {SCALING_RESOLUTION}², {SCALING_SPP} spp, best warm (Cornell box + a UV sphere)")
        names = [n for n in ("inei render_path", "mitsuba llvm_ad_rgb") if n in results["scaling"][0]]
        print(f"  {'triangles':>10}" + "".join(f"{n + ' Msamples/s':>32}" for n in names) + f"{'ratio':>8}")
        for row in results["scaling"]:
            rates = [row[n]["samples_per_second"] / 1e6 for n in names]
            ratio = f"{rates[0] / rates[1]:>8.2f}" if len(rates) == 2 else ""
            print(f"  {row['triangles']:>10,}" + "".join(f"{r:>32.2f}" for r in rates) + ratio)
    memory = results["memory"]
    print(f"\nPeak memory (VmHWM), {memory['resolution'][0]}×{memory['resolution'][1]}, {memory['spp']} spp, "
          "fresh process each")
    for name, row in memory["rows"].items():
        if "error" in row:
            print(f"  {name:<40} failed: {row['error']}")
        elif "seconds" in row:
            print(f"  {name:<40}{row['peak_mib']:>9.0f} MiB  ({row['seconds']:.1f} s)")
        else:
            print(f"  {name:<40}{row['peak_mib']:>9.0f} MiB")


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="1 warm repeat and a smaller largest mesh")
    parser.add_argument("--json", type=Path, help="also write the results as JSON here")
    parser.add_argument("--skip", nargs="*", default=[], choices=["scaling", "memory"])
    parser.add_argument("--scenes", nargs="*", default=list(EQUAL_ERROR_SCENES), choices=list(EQUAL_ERROR_SCENES),
                        help="scenes of the equal-error comparison (default: all)")
    parser.add_argument("--threads", type=int, help="threads for both renderers (default: every core); "
                        "1 makes timings on a busy machine far steadier")
    parser.add_argument("--memory-child", nargs=4, metavar=("RENDERER", "W", "H", "SPP"), help=argparse.SUPPRESS)
    args = parser.parse_args(argv)
    if args.memory_child:
        renderer, width, height, spp = args.memory_child
        memory_child(renderer, int(width), int(height), int(spp))
        return
    repeats = 1 if args.quick else 3
    if args.threads:
        os.environ["NUMBA_NUM_THREADS"] = str(args.threads)   # read when numba is first imported
        import drjit

        drjit.set_thread_count(args.threads)                  # DrJit's pool: llvm kernels and scalar rendering
    import mitsuba

    print(f"inei path tracer benchmark on {describe()} "
          f"({args.threads or 'all'} threads, load average {os.getloadavg()[0]:.2f}), "
          f"Python {platform.python_version()}, Mitsuba {mitsuba.__version__}; "
          f"inei render_path {'found' if inei_available() else 'NOT AVAILABLE: Mitsuba only'}", flush=True)
    results = dict(scenes={name: bench_equal_error(name, repeats) for name in args.scenes})
    if "cornell" in args.scenes:
        results["builtin"] = builtin_cornell(repeats)
    steps = TRIANGLE_STEPS[:-1] + (300_000,) if args.quick else TRIANGLE_STEPS
    results["scaling"] = [] if "scaling" in args.skip else bench_scaling(steps, repeats)
    results["memory"] = dict(resolution=list(MEMORY_RESOLUTION), spp=MEMORY_SPP, rows={}) \
        if "memory" in args.skip else bench_memory()
    results["load_average"] = os.getloadavg()[0]
    results["threads"] = args.threads
    print_report(results)
    print(f"\nload average at the end: {results['load_average']:.2f} (other work on the machine skews timings)")
    if args.json:
        args.json.write_text(json.dumps(results, indent=2))


if __name__ == "__main__":
    main()
