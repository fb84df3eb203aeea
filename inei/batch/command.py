"""``inei batch JOB.toml``: a progress bar over the items, then a summary; the work is :func:`inei.batch.run_job`."""
from __future__ import annotations

from pathlib import Path
from typing import Optional

from rich.console import Console
from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn

from .run import BatchProgress, run_job

EXIT_FAILED, EXIT_INTERRUPTED = 1, 130


def _rate(progress: BatchProgress) -> str:
    eta = progress.eta_seconds
    eta_text = f"ETA {eta:.0f} s" if eta is not None else "ETA -"
    return f"{progress.failed} failed  {progress.items_per_second:.2f} items/s  {eta_text}"


def batch_command(job: Path, *, output: Optional[Path] = None, workers: Optional[int] = None,
                  scheduler: Optional[str] = None, yes: bool = False, manifest: Optional[str] = None,
                  contact_sheet: bool = False, video: bool = False, console: Optional[Console] = None) -> int:
    """Run a job with a progress bar on ``console`` (stderr); returns the exit status (1 if an item failed, 130 if stopped)."""
    console = console or Console(stderr=True)
    columns = (TextColumn("{task.description}"), BarColumn(), MofNCompleteColumn(), TextColumn("{task.fields[rate]}"),
               TimeElapsedColumn())
    bar = Progress(*columns, console=console, transient=True)
    task = bar.add_task(f"batch {job.name}", total=None, rate="")

    def progress(state: BatchProgress):
        if not bar.live.is_started:   # shown once the job is checked: errors before it stay one line
            bar.start()
        bar.update(task, completed=state.done, total=state.total, rate=_rate(state))

    try:
        report = run_job(job, output=output, workers=workers, scheduler=scheduler, yes=yes, manifest=manifest,
                         contact_sheet=contact_sheet, video=video, progress=progress)
    finally:
        if bar.live.is_started:
            bar.stop()
    say = lambda text: console.print(text, markup=False, highlight=False, soft_wrap=True)  # noqa: E731
    for index, problem in sorted(report.failed.items()):
        say(f"inei: {report.items[index].name}: {problem}")
    rate = len(report.rendered) / report.seconds if report.seconds > 0 else 0.0
    say(f"wrote {report.manifest} ({len(report.rendered)} rendered, {len(report.skipped)} already done, "
        f"{len(report.failed)} failed, {report.seconds:.1f} s, {rate:.2f} items/s)")
    for extra in (report.contact_sheet, report.video):
        if extra is not None:
            say(f"wrote {extra}")
    if report.interrupted:
        say("inei: batch: interrupted; run it again to resume")
        return EXIT_INTERRUPTED
    return EXIT_FAILED if report.failed else 0
