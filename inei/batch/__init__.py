"""Batch rendering: sweeps, animations and relighting datasets from one job file, here or on a Dask cluster.

>>> from inei.batch import run_job
>>> report = run_job("examples/jobs/shininess_sweep.toml")     # doctest: +SKIP
>>> report.table.to_pandas()                                     # doctest: +SKIP

Built on :mod:`inei.api` only. The modules, in the order of the data flow:
:mod:`~inei.batch.job` (the job file), :mod:`~inei.batch.scenes` (scene variants),
:mod:`~inei.batch.plan` (items), :mod:`~inei.batch.items` (one item on a worker),
:mod:`~inei.batch.pools` (where items run), :mod:`~inei.batch.run` (the driver),
:mod:`~inei.batch.manifest`, :mod:`~inei.batch.sheet`, :mod:`~inei.batch.video`, and
:mod:`~inei.batch.split` (one path trace across a cluster).
"""
from .job import Job, read_job
from .run import BatchProgress, BatchReport, run_job
from .split import render_split

__all__ = ["BatchProgress", "BatchReport", "Job", "read_job", "render_split", "run_job"]
