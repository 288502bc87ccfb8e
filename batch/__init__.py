"""batch stage: many ``asmplan run`` jobs, on a local process pool or a Dask cluster.

- :func:`collect_jobs`: files, folders of assemblies and job CSVs (per-row
  options) into :class:`JobSpec` s, each with an id from its content and options.
- :func:`run_batch`: run them (skipping those an earlier batch finished), one
  run folder per job, ``summary.csv`` and ``summary.parquet``.
- :func:`sweep`: every combination of DFA merge candidates as a redesigned
  variant, all run, ranked by levels, assembly time and tool changes.

Nothing heavy is imported here: dask, pyarrow and the pipeline load when used.
"""

from .jobs import JobSpec, collect_jobs, make_job
from .runner import BatchResult, run_batch
from .sweep import SweepResult, sweep
from .work import run_job

__all__ = ["BatchResult", "JobSpec", "SweepResult", "collect_jobs", "make_job", "run_batch", "run_job", "sweep"]
