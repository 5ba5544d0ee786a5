"""Parameter sweeps: one MCA over many parameter sets, on any Executor.

``sweep`` maps :func:`score_one` over parameter sets with a
``concurrent.futures.Executor``: a process pool (spawned workers) by default, or, unchanged,
a Dask cluster's ``distributed.Client(...).get_executor()``. Each task builds
its diagram, runs it with the compiled engine and returns the Table III
metrics, so only small objects cross process boundaries.
"""
from __future__ import annotations

import multiprocessing
import os
from concurrent.futures import Executor, ProcessPoolExecutor

from hexmca.compare import run
from hexmca.metrics import score
from hexmca.scenario.io import Scenario


def score_one(args) -> dict:
    """(name, scenario, kwargs) -> metrics dict (see :func:`hexmca.metrics.score`)."""
    name, scenario, kwargs = args
    return score(run(name, scenario, **kwargs))


def sweep(name: str, param_sets: list[dict], scenario: Scenario, executor: Executor | None = None,
          progress=None) -> list[dict]:
    """Metrics for each keyword set in ``param_sets`` (e.g. ``{"params": ClassicalParams(...)}``)."""
    tasks = [(name, scenario, kw) for kw in param_sets]
    own = executor is None
    if own:
        # "spawn": forking a multi-threaded process (a Jupyter kernel, a GUI)
        # can deadlock its workers; spawned workers import hexmca afresh
        executor = ProcessPoolExecutor(max_workers=min(len(tasks), os.cpu_count() or 1) or 1,
                                       mp_context=multiprocessing.get_context("spawn"))
    try:
        out = []
        for k, res in enumerate(executor.map(score_one, tasks), 1):
            out.append(res)
            if progress:
                progress(k, len(tasks))
        return out
    finally:
        if own:
            executor.shutdown()
