"""The Dask side of a campaign (imported only when a campaign runs on Dask): the worker plugin that
puts the FMUs on every worker, and the task that runs a scenario there."""

from __future__ import annotations

import os

from distributed import get_worker
from distributed.diagnostics.plugin import WorkerPlugin

from .fmucache import cache_path, content_name, store
from .task import run_scenario

#: The event topic on which a task tells the client that it started (the runner's per-run time
#: limit counts from there, not from the submission, which may be long before on a busy cluster).
STARTED_TOPIC = "manipulator-fd-run-started"


class FmuShipping(WorkerPlugin):
    """Writes the FMUs (bytes) into each worker's cache (``fmucache``) when the worker starts, also
    on workers that join or are restarted later, so tasks name them by "sha256:<hex>" and the
    workers need no shared file system. (Scattered data has no lineage: it is lost with a dead
    worker, and every task that needs it with it.)"""

    idempotent = True

    def __init__(self, blobs: list[bytes]):
        self.blobs = blobs
        self.names = [content_name(b) for b in blobs]

    def setup(self, worker):
        for b in self.blobs:
            store(b)


def ship_here():
    """Run the setup of this worker's FmuShipping plugins now (in a task)."""
    worker = get_worker()
    for plugin in list(worker.plugins.values()):
        if isinstance(plugin, FmuShipping):
            plugin.setup(worker)


def run_on_worker(sc: dict, plant: str, fd: str) -> dict:
    """``task.run_scenario`` on a Dask worker, with the FMUs named by content. Tells the client that
    the run started, and ships the FMUs first if this task came before the plugin's setup
    finished."""
    worker = get_worker()
    worker.log_event(STARTED_TOPIC, worker.get_current_task())
    if not all(os.path.exists(cache_path(name)) for name in (plant, fd)):
        ship_here()
    return run_scenario(sc, plant, fd)
