"""Running the tasks: a local process pool (default) or a dask.distributed cluster, results
streamed back as they finish into the table, with a tqdm progress bar (rate and time left).

A task that raises outside the simulation (a worker that died, a lost connection) is still a row:
``status = "error"`` with the exception. A local worker process that dies breaks the whole
``ProcessPoolExecutor``; the pool is given no more runs than it has processes, so the runs in
flight at that moment are the suspects: they are re-run one at a time in a pool of one process,
which finds the run that kills its worker, and the others go on in a fresh pool. On Dask, a worker
that dies takes the blame for every task queued on it (after
``distributed.scheduler.allowed-failures`` deaths they all end as ``KilledWorker``), so those are
re-run one at a time at the end and only the one that kills its worker again is an error row.

Nothing waits for ever:

- a run has ``run_timeout`` seconds from its start in a worker (the worker reports the start);
  past that it is an error row. A local pool is killed for it (nothing else stops a running call)
  and its other runs in flight run again in a fresh pool; on Dask the task is cancelled (its
  thread may run on in the worker);
- runs in flight of which none has started for ``run_timeout`` (workers that run none of them:
  stuck, or busy with other work; local processes that never come up) end as error rows, and so
  does every run still to do;
- on Dask, a cluster with no worker for ``no_worker_timeout`` (a killed worker that its nanny did
  not bring back, a scheduler that does not answer) ends every run still to do as an error row.

The messages name the limit, never a worker or a time measured, so the error rows are
deterministic. In this process (``workers = 0``, for debugging) there is no limit.
"""

from __future__ import annotations

import contextlib
import math
import multiprocessing
import os
import queue as queues
import re
import threading
import time
from collections import deque
from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait
from concurrent.futures.process import BrokenProcessPool

from tqdm import tqdm

from .task import run_scenario

#: Default per-run time limit [s]: over a thousand times a run of campaigns/default.toml (1192
#: runs in 154 s on 2 processes); set by the campaign file's [campaign] run_timeout or --run-timeout.
RUN_TIMEOUT = 600.0
#: Default time a Dask cluster may have no worker [s]: a nanny brings a killed worker back in
#: seconds; a cluster that starts its workers on demand may need more (--no-worker-timeout).
NO_WORKER_TIMEOUT = 120.0
#: How often the runners look at the clocks and at the cluster while they wait [s].
POLL = 0.5
#: Bound on one call that should return at once [s]: the futures of a broken pool failing, a
#: question to the Dask scheduler.
CALL_TIMEOUT = 30.0
#: Bound on fetching a finished Dask run's result [s]; if its worker died meanwhile, Dask computes
#: it again and the runner asks again later (the guards keep running meanwhile).
RESULT_WAIT = 5.0


def _error(text: str) -> dict:
    return {"status": "error", "error": text}


def _timed_out(limit: float, then: str) -> dict:
    return _error(f"RunTimeout: still running at the per-run time limit of {limit:g} s (run_timeout); {then}")


def _not_started(limit: float) -> str:
    return f"NotStarted: none of the runs in flight started within {limit:g} s (run_timeout)"


def _no_worker(limit: float) -> str:
    return f"NoWorker: the Dask cluster had no worker for {limit:g} s (no_worker_timeout)"


# --- local process pool ---------------------------------------------------------------------

_STARTS = None  # in a pool's worker process: the queue on which it reports the runs it starts


def _report_starts_to(starts) -> None:
    global _STARTS
    _STARTS = starts


def _run_reporting_start(sc: dict, plant, fd) -> dict:
    _STARTS.put(sc["run_id"])
    return run_scenario(sc, plant, fd)


def _read_starts(starts, started: dict) -> None:
    now = time.monotonic()
    while True:
        try:
            started[starts.get_nowait()] = now
        except queues.Empty:
            return


def _kill(pool: ProcessPoolExecutor) -> None:
    """Kill a pool's processes: nothing else stops a call that runs in one."""
    kill = getattr(pool, "kill_workers", None)  # Python 3.14; before, only the private table has them
    if kill is not None:
        kill()
        return
    for p in list((pool._processes or {}).values()):
        p.kill()


def _settle(running: dict, emit) -> list:
    """After the pool broke: emit the runs of `running` that had ended, return the others with the
    error that ended them."""
    wait(running, timeout=CALL_TIMEOUT)  # a broken pool fails its futures at once
    lost = []
    for fut, sc in running.items():
        try:
            emit(sc, fut.result(timeout=0))
        except Exception as e:  # noqa: BLE001: BrokenProcessPool, or not failed yet
            lost.append((sc, f"{type(e).__name__}: {e}"))
    running.clear()
    return lost


def _pool(queue: deque, n: int, plant, fd, emit, run_timeout: float) -> list:
    """Run the scenarios of `queue`, taken from its front, in a pool of `n` processes; emit(scenario,
    result) as each ends. At a worker process's death, returns the runs then in flight (the
    suspects) with the error, the rest stays in `queue`; [] once the queue is done."""
    ctx = multiprocessing.get_context("spawn")  # no fork of a process with threads (tqdm, Dask)
    while queue:
        starts = ctx.Queue()
        pool = ProcessPoolExecutor(max_workers=n, mp_context=ctx, initializer=_report_starts_to, initargs=(starts,))
        running = {}  # future -> scenario, at most n: each starts as soon as a process is free
        started = {}  # run id -> time.monotonic() when its process reported the start
        quiet_since = time.monotonic()  # none of the runs in flight has started since
        try:
            while queue or running:
                while queue and len(running) < n:
                    sc = queue.popleft()
                    running[pool.submit(_run_reporting_start, sc, plant, fd)] = sc
                done, _ = wait(running, timeout=POLL, return_when=FIRST_COMPLETED)
                _read_starts(starts, started)
                died = []
                for fut in done:
                    sc = running.pop(fut)
                    try:
                        emit(sc, fut.result())
                    except BrokenProcessPool as e:
                        died.append((sc, f"{type(e).__name__}: {e}"))
                if died:  # the other runs in flight end with the pool
                    return died + _settle(running, emit)
                now = time.monotonic()
                if not running or any(sc["run_id"] in started for sc in running.values()):
                    quiet_since = now
                over = [f for f, sc in running.items() if now - started.get(sc["run_id"], now) > run_timeout]
                if now - quiet_since > run_timeout:
                    _kill(pool)
                    for sc in list(running.values()) + list(queue):
                        emit(sc, _error(_not_started(run_timeout)))
                    running.clear()
                    queue.clear()
                elif over:
                    _kill(pool)
                    for fut in over:
                        emit(running.pop(fut), _timed_out(run_timeout, "its process was killed"))
                    # The others were cut short by the kill: they run again in a fresh pool.
                    queue.extendleft(reversed([sc for sc, _ in _settle(running, emit)]))
                    break
        finally:
            if running:  # leaving on an exception: do not wait for runs that may never end
                _kill(pool)
            pool.shutdown(wait=True, cancel_futures=True)
            starts.close()
    return []


def _local(todo, plant, fd, workers, emit, run_timeout):
    """Run `todo` (scenario dicts) in local processes; emit(scenario, result) as each finishes."""
    queue = deque(todo)
    while queue:
        for sc, _ in _pool(queue, workers, plant, fd, emit, run_timeout):
            # One at a time: only the run that kills its process dies again.
            for _, error in _pool(deque([sc]), 1, plant, fd, emit, run_timeout):
                emit(sc, _error(f"worker process died: {error}"))


def _serial(todo, plant, fd, emit):
    """In this process (workers = 0): for debugging."""
    for sc in todo:
        emit(sc, run_scenario(sc, plant, fd))


# --- Dask -----------------------------------------------------------------------------------


def _outcome(fut):
    """The result of a finished Dask future, an error row for its exception, or None if its result
    was lost with a worker (Dask computes it again)."""
    try:
        result = fut.result(timeout=RESULT_WAIT)
    except Exception as e:  # noqa: BLE001: KilledWorker, CommClosedError, ...
        if isinstance(e, TimeoutError) and fut.status != "error":
            return None
        text = re.sub(r"\b\w+://\S+?(?=[\s.,;]*(\s|$))", "<worker>", f"{type(e).__name__}: {e}")  # no addresses
        result = {**_error(text), "killed": type(e).__name__ == "KilledWorker"}
    fut.release()
    return result


def _threads(client) -> int:
    """The cluster's worker threads; 0 when the scheduler does not answer."""
    try:
        return sum(client.nthreads(callback_timeout=CALL_TIMEOUT).values())
    except Exception:  # noqa: BLE001: a scheduler out of reach has no worker to offer
        return 0


def _wait_dask(client, waiting: dict, settle, started: dict, run_timeout: float, no_worker_timeout: float):
    """Wait for the Dask futures `waiting` (future -> scenario); settle(scenario, result) each as
    it ends or is given up. `started`: task key -> time.monotonic() of its latest start. Returns the
    message if it gave up on the cluster, else None."""
    wake = threading.Event()
    for fut in waiting:
        fut.add_done_callback(lambda _: wake.set())
    quiet_since = time.monotonic()  # none of the runs waiting has started since
    no_worker_since = None
    next_look = 0.0
    while waiting:
        wake.wait(POLL)
        wake.clear()
        for fut in [f for f in waiting if f.done()]:
            result = _outcome(fut)
            if result is not None:
                settle(waiting.pop(fut), result)
        now = time.monotonic()
        for fut in [f for f in waiting if now - started.get(f.key, now) > run_timeout]:
            fut.cancel()
            settle(waiting.pop(fut), _timed_out(run_timeout, "its task was cancelled"))
        if not waiting or any(f.key in started for f in waiting):
            quiet_since = now
        if now < next_look:
            continue
        next_look = now + POLL
        if _threads(client):
            no_worker_since = None
        elif no_worker_since is None:
            no_worker_since = now
        if no_worker_since is not None and now - no_worker_since > no_worker_timeout:
            gave_up = _no_worker(no_worker_timeout)
        elif now - quiet_since > run_timeout:
            gave_up = _not_started(run_timeout)
        else:
            continue
        for fut, sc in waiting.items():
            fut.cancel()
            settle(sc, _error(gave_up))
        return gave_up
    return None


def _dask(todo, plant, fd, address, emit, run_timeout, no_worker_timeout):
    """Run on the dask.distributed scheduler at `address` (or a Client object). The FMUs are
    shipped to every worker, present and future, by a worker plugin (no shared file system
    needed); the workers need this package (python/ on their PYTHONPATH) and the pinned
    requirements."""
    from distributed import Client

    from .shipping import STARTED_TOPIC, FmuShipping, run_on_worker

    own = not isinstance(address, Client)
    client = Client(address) if own else address
    started = {}
    client.subscribe_topic(STARTED_TOPIC, lambda event: started.__setitem__(event[1], time.monotonic()))
    try:
        blobs = []
        for path in (plant, fd):
            with open(path, "rb") as f:
                blobs.append(f.read())
        shipping = FmuShipping(blobs)
        client.register_plugin(shipping, name="manipulator-fd-fmus-" + shipping.names[1][-12:])
        plant_name, fd_name = shipping.names

        def submit(sc, suffix=""):
            return client.submit(run_on_worker, sc, plant_name, fd_name, pure=False,
                                 key=f"manipulator-fd-run-{sc['run_id']}{suffix}")

        killed = []

        def first(sc, result):
            if result.pop("killed", False):
                killed.append(sc)  # maybe only queued on a worker that another task killed
            else:
                emit(sc, result)

        def alone(sc, result):
            result.pop("killed", None)
            emit(sc, result)

        gave_up = _wait_dask(client, {submit(sc): sc for sc in todo}, first, started, run_timeout, no_worker_timeout)
        for sc in killed:  # one at a time: only the run that kills its worker fails again
            if gave_up:
                emit(sc, _error(gave_up))
            else:
                gave_up = _wait_dask(client, {submit(sc, "-alone"): sc}, alone, started, run_timeout,
                                     no_worker_timeout)
    finally:
        with contextlib.suppress(Exception):  # a client that lost its scheduler: nothing to undo
            client.unsubscribe_topic(STARTED_TOPIC)
        if own:
            client.close()


def _check_limit(name: str, value: float) -> float:
    value = float(value)
    if not (math.isfinite(value) and value > 0):
        raise ValueError(f"{name} = {value}: a time in seconds > 0")
    return value


def execute(todo, plant, fd, emit, workers=None, scheduler=None, progress=True, desc="runs",
            run_timeout=RUN_TIMEOUT, no_worker_timeout=NO_WORKER_TIMEOUT):
    """Run every scenario of `todo`; emit(scenario, result) in the order they finish. A run ends
    as an error row after `run_timeout` s; on Dask every run still to do after `no_worker_timeout` s
    without a worker (see the module)."""
    run_timeout = _check_limit("run_timeout", run_timeout)
    no_worker_timeout = _check_limit("no_worker_timeout", no_worker_timeout)
    bar = tqdm(total=len(todo), desc=desc, unit="run", disable=not progress, smoothing=0.05, mininterval=0.5)

    def emit_and_tick(sc, result):
        emit(sc, result)
        bar.update(1)

    try:
        if scheduler is not None:
            _dask(todo, plant, fd, scheduler, emit_and_tick, run_timeout, no_worker_timeout)
        elif workers == 0:
            _serial(todo, plant, fd, emit_and_tick)
        else:
            _local(todo, plant, fd, workers or os.cpu_count() or 1, emit_and_tick, run_timeout)
    finally:
        bar.close()
