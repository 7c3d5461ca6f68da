"""Running the tasks: a local process pool (default) or a dask.distributed cluster, results
streamed back as they finish into the table, with a tqdm progress bar (rate and time left).

A task that raises outside the simulation (a worker that died, a lost connection) is still a row:
``status = "error"`` with the exception. On Dask, a worker that dies takes the blame for every
task queued on it (after ``distributed.scheduler.allowed-failures`` deaths they all end as
``KilledWorker``), so those are re-run one at a time at the end and only the one that kills its
worker again is an error row. A local worker process that dies breaks the whole
``ProcessPoolExecutor``; the runs that were queued in it at that moment (the first
2 x workers + 1 unfinished ones in submission order, since the pool hands out work in that order)
are re-run one at a time in a pool of one process, which finds the run that kills its worker,
the others go back to a fresh pool.
"""

from __future__ import annotations

import multiprocessing
import os
import re
from concurrent.futures import ProcessPoolExecutor, as_completed
from concurrent.futures.process import BrokenProcessPool

from tqdm import tqdm

from .task import run_scenario


def _local(todo, plant, fd, workers, emit):
    """Run `todo` (scenario dicts) in local processes; emit(scenario, result) as each finishes."""
    ctx = multiprocessing.get_context("spawn")  # no fork of a process with threads (tqdm, Dask)
    queue = list(todo)
    while queue:
        with ProcessPoolExecutor(max_workers=workers, mp_context=ctx) as pool:
            futures = {pool.submit(run_scenario, sc, plant, fd): i for i, sc in enumerate(queue)}
            done = set()
            for fut in as_completed(futures):
                i = futures[fut]
                try:
                    result = fut.result()
                except BrokenProcessPool:
                    continue
                done.add(i)
                emit(queue[i], result)
        unfinished = [sc for i, sc in enumerate(queue) if i not in done]
        n = 2 * workers + 1
        suspects, rest = unfinished[:n], unfinished[n:]
        for sc in suspects:
            with ProcessPoolExecutor(max_workers=1, mp_context=ctx) as pool:
                try:
                    emit(sc, pool.submit(run_scenario, sc, plant, fd).result())
                except BrokenProcessPool as e:
                    emit(sc, {"status": "error", "error": f"worker process died: {type(e).__name__}: {e}"})
        queue = rest


def _serial(todo, plant, fd, emit):
    """In this process (workers = 0): for debugging."""
    for sc in todo:
        emit(sc, run_scenario(sc, plant, fd))


def _dask(todo, plant, fd, address, emit):
    """Run on the dask.distributed scheduler at `address` (or a Client object). The FMUs are
    shipped to every worker, present and future, by a worker plugin (no shared file system
    needed); the workers need this package (python/ on their PYTHONPATH) and the pinned
    requirements."""
    from distributed import Client
    from distributed import as_completed as dask_completed

    from .shipping import FmuShipping

    own = not isinstance(address, Client)
    client = Client(address) if own else address
    try:
        blobs = []
        for path in (plant, fd):
            with open(path, "rb") as f:
                blobs.append(f.read())
        shipping = FmuShipping(blobs)
        client.register_plugin(shipping, name="manipulator-fd-fmus-" + shipping.names[1][-12:])
        plant_name, fd_name = shipping.names
        def outcome(fut):
            try:
                return fut.result()
            except Exception as e:  # noqa: BLE001: KilledWorker, CommClosedError, ...
                text = re.sub(r"\b\w+://\S+?(?=[\s.,;]*(\s|$))", "<worker>", f"{type(e).__name__}: {e}")  # no addresses
                return {"status": "error", "error": text, "killed": type(e).__name__ == "KilledWorker"}
            finally:
                fut.release()

        futures = {}
        for sc in todo:
            fut = client.submit(run_scenario, sc, plant_name, fd_name, pure=False,
                                key=f"manipulator-fd-run-{sc['run_id']}")
            futures[fut] = sc
        killed = []
        for fut in dask_completed(list(futures)):
            sc = futures.pop(fut)
            result = outcome(fut)
            if result.pop("killed", False):
                killed.append(sc)  # maybe only queued on a worker that another task killed
            else:
                emit(sc, result)
        for sc in killed:  # one at a time: only the run that kills its worker fails again
            result = outcome(client.submit(run_scenario, sc, plant_name, fd_name, pure=False,
                                           key=f"manipulator-fd-run-{sc['run_id']}-alone"))
            result.pop("killed", None)
            emit(sc, result)
    finally:
        if own:
            client.close()


def execute(todo, plant, fd, emit, workers=None, scheduler=None, progress=True, desc="runs"):
    """Run every scenario of `todo`; emit(scenario, result) in the order they finish."""
    bar = tqdm(total=len(todo), desc=desc, unit="run", disable=not progress, smoothing=0.05, mininterval=0.5)

    def emit_and_tick(sc, result):
        emit(sc, result)
        bar.update(1)

    try:
        if scheduler is not None:
            _dask(todo, plant, fd, scheduler, emit_and_tick)
        elif workers == 0:
            _serial(todo, plant, fd, emit_and_tick)
        else:
            _local(todo, plant, fd, workers or os.cpu_count() or 1, emit_and_tick)
    finally:
        bar.close()
