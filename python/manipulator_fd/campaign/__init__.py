"""Fault-injection campaigns: Monte-Carlo studies of detection, isolation, false alarms and delay
of ManipulatorFD.fmu coupled with ManipulatorPlant.fmu.

    manipulator-fd campaign CAMPAIGN.toml [--out DIR] [--workers N] [--scheduler ADDRESS] [--resume]

(``run``; ``manipulator-fd campaign --help`` lists the options; ``python -m manipulator_fd.campaign``
is the same.)

- ``spec``: the campaign file (TOML) -> a deterministic list of scenarios with stable run ids;
- ``task``: one scenario through ``master.simulate`` and ``metrics.evaluate`` -> its row;
- ``runner``: a local process pool (default, one process per core) or a dask.distributed
  cluster (``--scheduler``), rows streamed back as they finish, progress bar with time left; a
  run past its time limit, and on Dask a cluster left with no worker, end as error rows;
- ``table``: results.csv, one row per run, appended as rows arrive and rewritten sorted by run id
  at the end, so the same campaign gives the same bytes locally and on a cluster;
- ``report``: summary.md and the PNG plots from the table;
- ``shipping``: the Dask worker plugin that puts the FMUs on every worker, and the Dask task;
- ``fmucache``: the FMUs named by content in a worker's cache (``shipping`` stores, ``task`` opens).
"""

from __future__ import annotations

import hashlib
import json
import os
import shutil
import tempfile
import time
from dataclasses import dataclass

from . import report, table
from .runner import NO_WORKER_TIMEOUT, RUN_TIMEOUT, execute
from .spec import Campaign, CampaignError, expand, load  # noqa: F401


#: The SHA-256 of the FMUs a table was computed with, beside it in the output folder.
FMUS_FILE = "fmus.json"
#: Folder in the output folder of the commissioned FD parameters of the campaign's plants
#: (``task.commissioned``; emptied by a run that does not resume).
COMMISSION_DIR = "commissioning"


@dataclass
class Result:
    campaign: Campaign
    #: The rows of the final table by run id (formatted strings).
    rows: dict
    #: Run ids executed by this call (the others came from the existing table with --resume).
    executed: list
    table_path: str
    summary_path: str
    plots: list
    seconds: float


def run(path_or_campaign, out: str, dist: str = "dist", workers: int | None = None, scheduler=None,
        resume: bool = False, retry_errors: bool = False, progress: bool = True, make_plots: bool = True,
        run_timeout: float | None = None, no_worker_timeout: float | None = None) -> Result:
    """Run a campaign file (or an expanded Campaign) into `out`: results.csv, fmus.json,
    summary.md, plots. The FMUs of `dist` are copied first and the tasks run those copies.

    With `resume`, the rows already in out/results.csv are kept and only the missing run ids run
    (also the error rows with `retry_errors`); rows of run ids no longer in the campaign are dropped.
    `scheduler`: a Dask scheduler address (or a distributed.Client). `run_timeout`: the per-run
    time limit [s] (default: the campaign's, else ``runner.RUN_TIMEOUT``); `no_worker_timeout`: how
    long a Dask cluster may have no worker [s] (default ``runner.NO_WORKER_TIMEOUT``)."""
    t0 = time.time()
    campaign = load(path_or_campaign) if isinstance(path_or_campaign, (str, os.PathLike)) else path_or_campaign
    if run_timeout is None:
        run_timeout = campaign.run_timeout if campaign.run_timeout is not None else RUN_TIMEOUT
    limits = {"run_timeout": run_timeout,
              "no_worker_timeout": NO_WORKER_TIMEOUT if no_worker_timeout is None else no_worker_timeout}
    os.makedirs(out, exist_ok=True)
    snapshot = tempfile.mkdtemp(prefix="campaign_fmus_")
    try:
        return _run(campaign, out, dist, snapshot, workers, scheduler, resume, retry_errors, progress, make_plots,
                    limits, t0)
    finally:
        shutil.rmtree(snapshot, ignore_errors=True)


def snapshot_fmus(dist: str, folder: str) -> tuple[str, str, dict]:
    """Copy the two FMUs into `folder` (a rebuild of dist/ during the campaign cannot mix two
    builds in one table) and return their paths and SHA-256 digests."""
    paths, digests = [], {}
    for name in ("ManipulatorPlant.fmu", "ManipulatorFD.fmu"):
        src = os.path.join(dist, name)
        if not os.path.isfile(src):
            raise FileNotFoundError(f"{src} not found: run cargo build-fmu first")
        with open(src, "rb") as f:
            data = f.read()
        dst = os.path.join(folder, name)
        with open(dst, "wb") as f:
            f.write(data)
        paths.append(dst)
        digests[name] = hashlib.sha256(data).hexdigest()
    return paths[0], paths[1], digests


def _commission_dir(out: str, resume: bool) -> str:
    folder = os.path.join(out, COMMISSION_DIR)
    if not resume:
        shutil.rmtree(folder, ignore_errors=True)
    os.makedirs(folder, exist_ok=True)
    return folder


def _commission_order(todo: list, folder: str, lag: int) -> list:
    """The commissioned scenarios told where the commissionings are kept, and every scenario whose
    plant an earlier one commissions (its other law) queued `lag` first runs later (`lag` = the
    processes): the pool would run the laws of a plant at the same time otherwise, and both would
    commission it; not at the end, so that a campaign cut short has both laws of most plants."""
    from .task import CACHE_DIR_KEY, commission_key

    firsts, followers, index = [], [], {}
    for sc in todo:
        if not sc.get("commission"):
            firsts.append(sc)
            followers.append([])
            continue
        sc = {**sc, CACHE_DIR_KEY: folder}
        key = commission_key(sc)
        if key in index:
            followers[index[key]].append(sc)
        else:
            index[key] = len(firsts)
            firsts.append(sc)
            followers.append([])
    out = []
    for i, sc in enumerate(firsts):
        out.append(sc)
        if i >= lag:
            out += followers[i - lag]
    for f in followers[max(len(firsts) - lag, 0):]:
        out += f
    return out


def _run(campaign, out, dist, snapshot, workers, scheduler, resume, retry_errors, progress, make_plots, limits,
         t0) -> Result:
    plant, fd, digests = snapshot_fmus(dist, snapshot)
    table_path = os.path.join(out, table.FILENAME)
    fmus_path = os.path.join(out, FMUS_FILE)
    wanted = {sc["run_id"]: sc for sc in campaign.scenarios}
    rows = {}
    if resume:
        if os.path.exists(fmus_path):
            with open(fmus_path) as f:
                before = json.load(f)
            if before != digests:
                raise CampaignError(f"--resume: the FMUs in {dist} are not the ones {table_path} was computed with "
                                    f"({fmus_path}); run without --resume")
        rows = {rid: r for rid, r in table.read(table_path).items() if rid in wanted}
        if retry_errors:
            rows = {rid: r for rid, r in rows.items() if r["status"] == "ok"}
    with open(fmus_path, "w") as f:
        json.dump(digests, f, indent=1, sort_keys=True)
    todo = _commission_order([sc for rid, sc in wanted.items() if rid not in rows], _commission_dir(out, resume),
                             max(workers or os.cpu_count() or 1, 1))
    executed = []
    appender = table.Appender(table_path, fresh=not resume)

    def emit(sc, result):
        row = table.make_row(sc, result)
        rows[sc["run_id"]] = row
        executed.append(sc["run_id"])
        appender.append(row)

    try:
        execute(todo, plant, fd, emit, workers=workers, scheduler=scheduler, progress=progress, desc=campaign.name,
                **limits)
    finally:
        appender.close()
        table.write_sorted(table_path, rows)
    seconds = time.time() - t0
    recs = report.parse(rows)
    text = report.summary(recs, campaign.name)
    kept = len(rows) - len(executed)
    how = f"{scheduler if isinstance(scheduler, str) else 'a Dask cluster'}" if scheduler is not None else \
        f"{workers if workers is not None else os.cpu_count()} local processes"
    text = text.replace("\n\n", f"\n\nRan {len(executed)} runs ({kept} kept from the existing table) in "
                        f"{seconds:.0f} s on {how}; {campaign.merged} duplicate scenarios merged. FMUs (SHA-256): "
                        + ", ".join(f"{n} {d[:16]}" for n, d in digests.items()) + ".\n\n", 1)
    summary_path = os.path.join(out, "summary.md")
    with open(summary_path, "w") as f:
        f.write(text)
    paths = []
    if make_plots:
        from .task import start_values
        s = start_values(fd)
        # Commissioned runs have thresholds of their own: no single T_tau line to draw then.
        nominal = not any(r.get("commissioned") for r in recs)
        paths = report.plots(recs, out, {"T_tau": [s[f"T_tau[{j}]"] for j in (1, 2, 3)]} if nominal else None)
    return Result(campaign, rows, executed, table_path, summary_path, paths, seconds)
