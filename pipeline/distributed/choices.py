"""Where fan-out tasks can run, light enough for params loading (no Prefect, no Dask).

:mod:`pipeline.params.parallel` types ``parallel.task_runner`` with it;
:mod:`pipeline.distributed.fan_out` re-imports it.
"""

from __future__ import annotations

TASK_RUNNERS = ("local", "dask")    # each stage's own process pool | a Dask cluster (distributed)
