"""``manipulator-fd campaign CAMPAIGN.toml``: a fault-injection campaign through the coupled FMUs,
on local processes or a Dask cluster; its summary printed, with the table's and the plots' paths
(``manipulator_fd.campaign.run``)."""

from __future__ import annotations

import argparse
import os
import sys

from .. import campaign
from ..campaign.runner import NO_WORKER_TIMEOUT, RUN_TIMEOUT


def parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(prog="manipulator-fd campaign",
                                 description="Run a fault-injection campaign through the coupled FMUs.")
    ap.add_argument("campaign", help="campaign file (TOML), e.g. campaigns/default.toml")
    ap.add_argument("--out", help="output folder (default out/campaign-<file name>)")
    ap.add_argument("--dist", default="dist", help="folder of the built FMUs (default dist)")
    ap.add_argument("--workers", type=int, help="local processes (default: the number of cores; 0 = in this process)")
    ap.add_argument("--scheduler", metavar="ADDRESS", help="run on this dask.distributed scheduler, e.g. tcp://host:8786")
    ap.add_argument("--resume", action="store_true", help="keep the rows of OUT/results.csv, run only the missing run ids")
    ap.add_argument("--retry-errors", action="store_true", help="with --resume, also re-run the rows with status error")
    ap.add_argument("--run-timeout", type=float, metavar="SECONDS",
                    help="per-run time limit: a run still running after it is an error row (default: the campaign "
                         f"file's [campaign] run_timeout, else {RUN_TIMEOUT:g})")
    ap.add_argument("--no-worker-timeout", type=float, metavar="SECONDS",
                    help="with --scheduler: after this long with no worker in the cluster, every run still to do is "
                         f"an error row (default {NO_WORKER_TIMEOUT:g})")
    ap.add_argument("--no-progress", action="store_true", help="no progress bar")
    ap.add_argument("--no-plots", action="store_true")
    return ap


def run(args) -> int:
    out = args.out or os.path.join("out", "campaign-" + os.path.splitext(os.path.basename(args.campaign))[0])
    res = campaign.run(args.campaign, out, dist=args.dist, workers=args.workers, scheduler=args.scheduler,
                       resume=args.resume, retry_errors=args.retry_errors, progress=not args.no_progress,
                       make_plots=not args.no_plots, run_timeout=args.run_timeout,
                       no_worker_timeout=args.no_worker_timeout)
    with open(res.summary_path) as f:
        sys.stdout.write(f.read())
    print(f"\ntable: {res.table_path}\nsummary: {res.summary_path}" + "".join(f"\nplot: {p}" for p in res.plots))
    errors = sum(r["status"] != "ok" for r in res.rows.values())
    if errors:
        print(f"{errors} runs with status error (listed in the summary)")
    return 0
