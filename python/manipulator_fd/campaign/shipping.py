"""The FMUs to every Dask worker: a worker plugin (imported only when a campaign runs on Dask)."""

from __future__ import annotations

import hashlib

from distributed.diagnostics.plugin import WorkerPlugin

from .task import SHA_PREFIX, fmu_file


class FmuShipping(WorkerPlugin):
    """Writes the FMUs (bytes) into each worker's cache (``task.fmu_file``) when the worker starts,
    also on workers that join or are restarted later, so tasks name them by "sha256:<hex>" and
    the workers need no shared file system. (Scattered data has no lineage: it is lost with a dead
    worker, and every task that needs it with it.)"""

    idempotent = True

    def __init__(self, blobs: list[bytes]):
        self.blobs = blobs
        self.names = [SHA_PREFIX + hashlib.sha256(b).hexdigest() for b in blobs]

    def setup(self, worker):
        for b in self.blobs:
            fmu_file(b)


def ship_here():
    """Run the setup of this worker's FmuShipping plugins now (in a task)."""
    from distributed import get_worker

    worker = get_worker()
    for plugin in list(worker.plugins.values()):
        if isinstance(plugin, FmuShipping):
            plugin.setup(worker)
