"""An item renderer that takes a moment, importable by Dask's worker processes: a kill lands mid-job."""
from __future__ import annotations

import time

from inei.batch.items import render_item

SECONDS = 0.4


def slow_render_item(task):
    time.sleep(SECONDS)
    return render_item(task)
