"""Where the study's work runs, and the runners of its trial tasks by kind.

:data:`RUNNERS` maps a task's ``kind`` to the function that fits and scores
it; :func:`run_task` times one, and :func:`run_tasks` runs every pending
one in parallel (joblib, or a dask cluster through its backend) and saves
each record as it comes.
"""

from __future__ import annotations

import time
import warnings
from collections.abc import Callable
from dataclasses import dataclass

import joblib
from sklearn.exceptions import ConvergenceWarning
from threadpoolctl import threadpool_limits
from tqdm.auto import tqdm

from ._compute import ComputeLog
from ._robustness import SPLIT as ROBUSTNESS
from ._robustness import run_robustness
from ._store import RecordStore
from ._trials import run_fit, run_noise

#: A task's kind -> its runner: ``runner(task) -> (rows, details)``.
RUNNERS = {
    "random": run_fit,
    "50/21": run_fit,
    "learning": run_fit,
    "noise": run_noise,
    ROBUSTNESS: run_robustness,
}


@dataclass(frozen=True)
class Workspace:
    """Where and how a study's work runs.

    Attributes
    ----------
    folder : str
        The study's ``_work`` folder (records, swarm checkpoints).
    store : RecordStore
        The finished records.
    log : ComputeLog
        Times the phases.
    n_jobs : int or None, default=None
        Parallel fits (joblib).
    progress : bool, default=False
        Progress bars and the summary.
    echo : callable, default=print
        Where the summary lines go.
    """

    folder: str
    store: RecordStore
    log: ComputeLog
    n_jobs: int | None = None
    progress: bool = False
    echo: Callable = print


def run_task(task):
    """Fit and score one trial task; returns its record (a JSON-able dict)."""
    start = time.perf_counter()
    # One BLAS thread per fit: no oversubscription under joblib, and the
    # same floating-point results whatever n_jobs is.
    with threadpool_limits(1), warnings.catch_warnings():
        warnings.simplefilter("ignore", ConvergenceWarning)
        rows, details = RUNNERS[task.kind](task)
    return {
        "key": task.key,
        "rows": rows,
        "details": details,
        "seconds": time.perf_counter() - start,
    }


def run_tasks(tasks, workspace, name="trials"):
    """Run the tasks without a record; every task's record, in task order.

    Parameters
    ----------
    tasks : list of Task
        The study's tasks.
    workspace : Workspace
        Its store, log, ``n_jobs`` and ``progress``.
    name : str, default="trials"
        The phase's name in the compute log.

    Returns
    -------
    records : list of dict
    """
    store, log = workspace.store, workspace.log
    pending = [t for t in tasks if not store.has(t.key)]
    # The longest tasks start first, so that none trails alone at the end;
    # the records are read back in the order of ``tasks``.
    pending.sort(key=lambda t: -t.priority)
    if pending:
        results = joblib.Parallel(
            n_jobs=workspace.n_jobs, return_as="generator_unordered"
        )(joblib.delayed(run_task)(t) for t in pending)
        bar = tqdm(
            results,
            total=len(pending),
            desc="trials",
            unit="fit",
            disable=not workspace.progress,
        )
        started = time.perf_counter()
        for record in bar:
            store.save(record["key"], record)
            log.tick(name, started)
        log.phase(name, time.perf_counter() - started)
    return [store.load(t.key) for t in tasks]
