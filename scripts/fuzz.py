"""The long fuzzing run of issue 13: thousands of hostile and careless cases, and the table of what came of them.

    python scripts/fuzz.py --cases 3000

draws the cases from the strategies of the test suite (``tests/fuzz/strategies.py``), shared
among the four categories as in the issue, runs them in the oracle's warm worker
(``tests/fuzz/oracle.py``) and prints, per category, how many were refused cleanly or rendered
and how many were defective; then each defect class with its count and a reproduction (the
shortest case that shows it, shrunk to a single mutation where one suffices). ``--seed`` picks
another reproducible draw; the test suite runs a few hundred cases of the same kinds.
"""
from __future__ import annotations

import argparse
import os
import signal
import subprocess
import sys
import tempfile
import time
from collections import defaultdict
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from hypothesis import HealthCheck, Phase, given, settings  # noqa: E402

from tests.fuzz import oracle, strategies  # noqa: E402
from tests.paths import ROOT  # noqa: E402


REPRODUCTIONS = 3  # shown per defect class (a class such as "hang" may have several causes)
CATEGORIES = {  # share of the cases, and the strategy that draws them
    "mutated scene files (from examples/)": (0.45, strategies.mutated_examples),
    "scenes generated from the schema": (0.15, strategies.generated_scenes),
    "mutated OBJ, MTL, PLY, HDR and EXR files (from the assets)": (0.30, strategies.mutated_meshes),
    "resource abuse, output paths, API overrides": (0.10, strategies.resource_abuse),
}


def draw_cases(strategy, count: int, seed: int) -> list[oracle.Case]:
    cases = []

    @settings(max_examples=count, derandomize=seed == 0, database=None, deadline=None,
              phases=[Phase.generate], suppress_health_check=list(HealthCheck))
    @given(strategy)
    def collect(case):
        cases.append(case)

    if seed:
        from hypothesis import seed as hypothesis_seed
        collect = hypothesis_seed(seed)(collect)
    collect()
    return cases


SIGNAL_CASES = [  # (what, signals sent as (seconds after start, signal), integrator, spp, size)
    ("Ctrl-C during start-up", [(0.3, signal.SIGINT)], "local", 1, "8x8"),
    ("Ctrl-C during a path trace", [(6.0, signal.SIGINT)], "path", 100000, "64x64"),
    ("SIGTERM during a path trace", [(6.0, signal.SIGTERM)], "path", 100000, "64x64"),
    ("Ctrl-C then SIGTERM 1.5 s later", [(6.0, signal.SIGINT), (7.5, signal.SIGTERM)], "path", 100000, "64x64"),
    ("Ctrl-C during a local render", [(6.0, signal.SIGINT)], "local", 64, "512x512"),
]


def signal_outcomes(base: Path) -> list[oracle.Outcome]:
    """Signals need the console script itself: each case is a real process, judged by the same checks.

    Ctrl-C must end with one line and exit status 130, also when the partial image was written;
    SIGTERM leaves no temporary file behind and ends with one line and exit status 143.
    """
    outcomes = []
    for number, (what, signals, integrator, spp, size) in enumerate(SIGNAL_CASES):
        folder = base / f"signal-{number}"
        folder.mkdir()
        (folder / strategies.SCENE).write_bytes(strategies.SMALL_SCENE)
        args = strategies.render_args(strategies.SCENE, "out.exr", "--integrator", integrator, "--spp", str(spp),
                                      "--size", size)
        env = dict(os.environ, PYTHONPATH=os.pathsep.join([str(ROOT), os.environ.get("PYTHONPATH", "")]))
        started = time.perf_counter()
        process = subprocess.Popen([sys.executable, "-m", "inei", *args], cwd=folder, env=env,
                                   stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
        for at, signum in signals:
            time.sleep(max(at - (time.perf_counter() - started), 0))
            process.send_signal(signum)
        try:
            _, err = process.communicate(timeout=60)
            timed_out = False
        except subprocess.TimeoutExpired:
            process.kill()
            _, err = process.communicate()
            timed_out = True
        code = process.returncode
        # Ctrl-C: one line and 130 (also when SIGTERM follows too late to matter); SIGTERM: 143.
        interrupted = signals[-1][1] == signal.SIGINT or (
            any(signum == signal.SIGINT for _, signum in signals) and code == oracle.INTERRUPTED)
        case = oracle.Case("signals", f"inei {' '.join(args)}, {what}", files={strategies.SCENE: strategies.SMALL_SCENE},
                           args=args, output="out.exr", expected_exit=oracle.INTERRUPTED if interrupted else None)
        left = tuple(sorted(p.name for p in folder.iterdir() if p.name != strategies.SCENE))
        if not interrupted:  # a SIGTERM that came after the image was written leaves it; only temporaries count
            left = tuple(name for name in left if oracle.TEMP_MARK in name)
        if code in (-signal.SIGTERM, 128 + signal.SIGTERM):
            code, err = oracle.REFUSED, err or "terminated"  # killed as asked: only what it left behind counts
        outcome = oracle.Outcome(case, code, err, None, None, time.perf_counter() - started, timed_out=timed_out,
                                 left=left, output_exists=(folder / "out.exr").is_file())
        outcomes.append(outcome)
    return outcomes


def shrink(worker: oracle.Worker, case: oracle.Case, found: str) -> oracle.Case:
    """A simpler case with the same defect class, if one of its single mutations shows it."""
    for simpler in sorted(case.simpler(), key=lambda c: len(c.description)):
        if found in oracle.defects(worker.run(simpler)):
            return simpler
    return case


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--cases", type=int, default=3000, help="cases in all (default 3000)")
    parser.add_argument("--seed", type=int, default=0, help="0: the derandomised draw of the test suite's kind")
    parser.add_argument("--case-seconds", type=float, default=oracle.CASE_SECONDS, help="alarm per case")
    parser.add_argument("--no-signals", action="store_true", help="leave out the real-process signal cases")
    args = parser.parse_args(argv)

    started = time.perf_counter()
    rows, by_class = [], defaultdict(list)
    with tempfile.TemporaryDirectory(prefix="inei-fuzz-") as base, oracle.Worker(Path(base), args.case_seconds) as worker:
        for category, (share, strategy) in CATEGORIES.items():
            cases = draw_cases(strategy(), max(1, round(share * args.cases)), args.seed)
            clean = defective = 0
            for case in cases:
                outcome = worker.run(case)
                found = oracle.defects(outcome)
                clean += not found
                defective += bool(found)
                for kind in found:
                    by_class[kind].append(outcome)
            rows.append((category, len(cases), clean, defective))
            print(f"... {category}: {len(cases)} cases, {time.perf_counter() - started:.0f} s", file=sys.stderr,
                  flush=True)
        if not args.no_signals:
            outcomes = signal_outcomes(Path(base))
            for outcome in outcomes:
                for kind in oracle.defects(outcome):
                    by_class[kind].append(outcome)
            defective = sum(bool(oracle.defects(o)) for o in outcomes)
            rows.append(("signals (real processes)", len(outcomes), len(outcomes) - defective, defective))

        print("| category | cases | refused cleanly or rendered | defects |")
        print("|---|---|---|---|")
        for category, count, clean, defective in rows:
            print(f"| {category} | {count:,} | {clean:,} | {defective:,} |")
        total = sum(r[1] for r in rows), sum(r[2] for r in rows), sum(r[3] for r in rows)
        print(f"| all | {total[0]:,} | {total[1]:,} | {total[2]:,} |")
        print(f"\n{len(by_class)} defect classes ({time.perf_counter() - started:.0f} s):\n")
        for kind, outcomes in sorted(by_class.items(), key=lambda item: -len(item[1])):
            categories = ", ".join(sorted({o.case.category for o in outcomes}))
            print(f"- {kind}  [{len(outcomes)} cases; {categories}]")
            distinct = {o.case.description: o for o in outcomes}.values()
            for outcome in sorted(distinct, key=lambda o: len(o.case.description))[:REPRODUCTIONS]:
                example = shrink(worker, outcome.case, kind)
                print(f"    reproduction: {example.description[:600]}")
                print(f"      stderr: {outcome.stderr.strip()[-300:]!r}")


if __name__ == "__main__":
    main()
