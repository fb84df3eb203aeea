"""Running a job: plan its items, skip those already done, render the rest on a pool, keep the manifest.

The driver hands items to a pool (:mod:`inei.batch.pools`) a few at a time, collects the
rows the workers return, and rewrites the manifest as it goes. It is loss-free:

- a re-run skips an item whose manifest row has its key and whose files are all there with
  their checksums (:func:`inei.batch.manifest.is_finished`);
- every file is written atomically, by the worker that rendered it;
- an item that fails is tried again up to ``retries`` more times (bad input is not: it
  would fail the same way), then reported, while the others go on;
- Ctrl-C stops handing out items, writes the manifest of what is finished and returns
  with ``interrupted`` set; running the job again resumes.
"""
from __future__ import annotations

import concurrent.futures
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable, Optional

from ..errors import InputError
from .items import ItemInterrupted, ItemTask, render_item
from .job import Job, read_job
from .manifest import FLUSH_SECONDS, is_finished, manifest_path, read_manifest, to_table, write_manifest
from .plan import Item, _relative, check_items, plan_items

ITEMS_IN_FLIGHT_PER_WORKER = 2
WAIT_SECONDS = 0.25


@dataclass
class BatchProgress:
    """How far a job is: items done (rendered or skipped) of ``total``, failures, and seconds so far."""

    done: int
    total: int
    failed: int
    skipped: int
    seconds: float

    @property
    def items_per_second(self) -> float:
        rendered = self.done - self.skipped
        return rendered / self.seconds if self.seconds > 0 else 0.0

    @property
    def eta_seconds(self) -> Optional[float]:
        rate = self.items_per_second
        return (self.total - self.done - self.failed) / rate if rate > 0 else None


@dataclass
class BatchReport:
    """What :func:`run_job` did.

    Attributes
    ----------
    table : pyarrow.Table
        The manifest, one row per finished item (also on disk at ``manifest``).
    rendered, skipped : list of int
        Indices of items rendered now, and of items already finished.
    failed : dict of int to str
        Items that failed every try, with the last error as one line.
    attempts : dict of int to int
        Tries of each item that needed more than one.
    """

    job: Job
    items: list
    table: object
    manifest: Path
    rendered: list = field(default_factory=list)
    skipped: list = field(default_factory=list)
    failed: dict = field(default_factory=dict)
    attempts: dict = field(default_factory=dict)
    interrupted: bool = False
    seconds: float = 0.0
    contact_sheet: Optional[Path] = None
    video: Optional[Path] = None


def _task(job: Job, item: Item, output: Path) -> ItemTask:
    fps = job.spec.animation.fps if job.spec.animation else None
    return ItemTask(item.index, item.name, item.key(job.folder), str(item.scene), _relative(item.scene, job.folder),
                    item.changes, item.parameters, item.frame, fps, str(output), tuple(job.spec.formats),
                    tuple(job.spec.buffers), str(job.root))


def _error_line(error: BaseException) -> str:
    if isinstance(error, InputError):
        return error.line()
    text = str(error).strip().splitlines()
    return f"{type(error).__name__}: {text[0]}" if text else type(error).__name__


def _retryable(error: BaseException) -> bool:
    return not isinstance(error, InputError)


def run_job(job, *, output=None, workers: Optional[int] = None, scheduler: Optional[str] = None, client=None,
            yes: bool = False, manifest: Optional[str] = None, contact_sheet: bool = False, video: bool = False,
            changes: Optional[dict] = None, progress: Optional[Callable[[BatchProgress], None]] = None,
            render: Callable[[ItemTask], dict] = render_item) -> BatchReport:
    """Render every item of a job file that is not finished yet.

    Parameters
    ----------
    job : path or Job
        The job file (TOML), or one read by :func:`inei.batch.job.read_job`.
    output : path, optional
        The output folder (default: the job's ``output``, relative to the job file).
    workers : int, optional
        Local worker processes (default: one per core; 1 renders in this process).
    scheduler : str, optional
        A Dask distributed scheduler's address, ``tcp://HOST:PORT``; ``client``: a
        ``distributed.Client`` to use instead.
    yes : bool
        Allow more than :data:`inei.batch.job.MAX_ITEMS` items.
    manifest : {"parquet", "jsonl"}, optional
        The manifest's format (default: the job's).
    contact_sheet, video : bool
        Also lay the items out as a labelled grid image, or the frames into an MP4.
    changes : dict, optional
        Scene keys changed in every item after the job's ``set`` (``{"camera.resolution": [64, 64]}``).
    progress : callable, optional
        Called with a :class:`BatchProgress` as items finish.
    render : callable
        What a worker runs for an item (tests replace it).

    Returns
    -------
    BatchReport
        ``report.table`` is the manifest as a ``pyarrow.Table``.
    """
    started = time.perf_counter()
    job = job if isinstance(job, Job) else read_job(job, output)
    if output is not None:
        job.output = Path(output)
    if changes:
        job.spec = job.spec.model_copy(update={"set": dict(job.spec.set) | dict(changes)})
    if video and job.spec.animation is None:
        raise InputError(job.path, "animation", "--video needs an [animation] in the job")
    if (video or contact_sheet) and "png" not in job.spec.formats:
        raise InputError(job.path, "formats", "the contact sheet and the video are made from PNGs: add \"png\"")
    if workers is not None and (not isinstance(workers, int) or workers < 1):
        raise InputError(None, "--workers", f"must be a positive integer, got {workers!r}")
    kind = manifest or job.spec.manifest
    if kind not in ("parquet", "jsonl"):
        raise InputError(None, "--manifest", f"must be parquet or jsonl, got {kind!r}")
    items = plan_items(job, yes=yes)
    check_items(job, items)
    folder = job.output
    try:
        folder.mkdir(parents=True, exist_ok=True)
    except OSError as error:
        raise InputError(folder, "output", f"cannot create the folder: {error.strerror or error}") from None

    tasks = {item.index: _task(job, item, folder) for item in items}
    previous = {row["index"]: row for row in read_manifest(folder, kind) if "index" in row}
    rows = {index: row for index, row in previous.items()
            if index in tasks and is_finished(row, tasks[index].key, folder)}
    report = BatchReport(job, items, None, manifest_path(folder, kind), skipped=sorted(rows))
    waiting = [index for index in tasks if index not in rows]

    def report_progress():
        if progress is not None:
            progress(BatchProgress(len(rows), len(items), len(report.failed), len(report.skipped),
                                   time.perf_counter() - started))

    report_progress()
    pool = None
    in_flight: dict = {}
    last_flush = time.perf_counter()
    try:
        if waiting:
            pool = _make_pool(workers, scheduler, client, len(waiting))
        tries = {index: 0 for index in waiting}
        while waiting or in_flight:
            while waiting and len(in_flight) < ITEMS_IN_FLIGHT_PER_WORKER * pool.workers:
                index = waiting.pop(0)
                tries[index] += 1
                in_flight[pool.submit(render, tasks[index])] = index
            for future in pool.wait(set(in_flight), WAIT_SECONDS):
                index = in_flight.pop(future)
                try:
                    rows[index] = future.result()
                    report.rendered.append(index)
                except (KeyboardInterrupt, ItemInterrupted):
                    raise KeyboardInterrupt from None
                except BaseException as error:  # noqa: BLE001 - any failure of one item is that item's
                    if _retryable(error) and tries[index] <= job.spec.retries:
                        waiting.append(index)
                    else:
                        report.failed[index] = _error_line(error)
                if tries[index] > 1:
                    report.attempts[index] = tries[index]
                report_progress()
            if time.perf_counter() - last_flush > FLUSH_SECONDS:
                write_manifest(rows.values(), folder, kind)
                last_flush = time.perf_counter()
    except KeyboardInterrupt:
        report.interrupted = True
        for future in in_flight:
            future.cancel()
        if pool is not None:   # a local pool lets its running items finish: they are kept
            _harvest(in_flight, rows, report)
            pool.close()
            pool = None
            _harvest(in_flight, rows, report)
    finally:
        if pool is not None:
            pool.close()
        write_manifest(rows.values(), folder, kind)
    report.table = to_table(sorted(rows.values(), key=lambda row: row["index"]))
    if not report.interrupted:
        if contact_sheet:
            from .sheet import write_contact_sheet

            report.contact_sheet = write_contact_sheet(job, items, rows, folder)
        if video:
            from .video import write_video

            report.video = write_video(job, items, rows, folder)
    report.seconds = time.perf_counter() - started
    return report


def _harvest(in_flight: dict, rows: dict, report: BatchReport) -> None:
    """Keep the rows of items that finished while the job was stopping."""
    for future, index in list(in_flight.items()):
        try:
            done = future.done() and not future.cancelled() and future.exception() is None
        except Exception:  # noqa: BLE001 - a future of a closed client has nothing to give
            done = False
        if done:
            rows[index] = future.result()
            report.rendered.append(index)
            del in_flight[future]


def _make_pool(workers, scheduler, client, items: int):
    from .pools import make_pool

    if scheduler is None and client is None and workers is None:
        from .pools import available_cores

        workers = min(available_cores(), items)
    return make_pool(workers, scheduler, client)
