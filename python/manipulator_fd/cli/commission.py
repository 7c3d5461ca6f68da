"""``manipulator-fd commission LOG.csv --out FILE``: an FD's model and thresholds from a
fault-free log (the 3-link FD, or a chain FD of ``cargo build-fmu --robot``), written as FD start
values; with --plant the log is recorded first (``manipulator_fd.commission``)."""

from __future__ import annotations

import argparse
import json
import os
import sys

from .. import commission as com
from .. import identify as ident
from ..chain_regressor import ChainError, is_chain_fmu


def parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(prog="manipulator-fd commission", description=com.__doc__.split("\n\n")[0],
                                 epilog="See the module's docstring for the steps.")
    ap.add_argument("log", help="fault-free CSV log: exactly the columns time, tau[1..N], q_meas[1..N] at 1 kHz, N the FD "
                    "FMU's (3 for ManipulatorFD.fmu); written first with --plant")
    ap.add_argument("--out", required=True, help="the FD start values (JSON): identified model and thresholds")
    ap.add_argument("--law", type=int, choices=(1, 2), help="1 super-twisting, 2 suboptimal (default: thresholds for both)")
    ap.add_argument("--actuator-observer", type=int, choices=(1, 2), default=1,
                    help="1 the paper's UIO (default), 2 the generalized-momentum observer: T_tau of that observer")
    ap.add_argument("--margin", type=float, default=com.MARGIN,
                    help=f"threshold = margin x fault-free maximum (default {com.MARGIN})")
    ap.add_argument("--threshold-mode", type=int, choices=(1, 2), default=1,
                    help="1 fixed T_tau (default), 2 thresholds that follow the configuration, fitted")
    ap.add_argument("--headroom", type=float,
                    help=f"extra factor on T_tau (default {com.FIXED_HEADROOM:g} in mode 1, "
                         f"{com.CONFIGURATION_HEADROOM:g} in mode 2)")
    ap.add_argument("--noise-margin", type=float, default=com.NOISE_MARGIN,
                    help=f"thresholds hold up to this x the log's sensor noise (default {com.NOISE_MARGIN:g}; "
                         "1: the log alone)")
    ap.add_argument("--fixed-t-q", action="store_true",
                    help="a chain FD: T_q fixed at margin x the largest |rho| (default: T_q fitted with its allowance "
                         "c_q_rev at velocity reversals, which grows with the joint's acceleration)")
    ap.add_argument("--paper-sampling", action="store_true",
                    help="leave both laws' refinements off (st_extrapolate_q, st_chatter_cutoff, so_chatter_cutoff; SAMPLING)")
    ap.add_argument("--fd", default=os.path.join("dist", "ManipulatorFD.fmu"),
                    help="the FD FMU to calibrate: the 3-link's, or a chain FD of cargo build-fmu --robot (its URDF the prior)")
    ap.add_argument("--gains", metavar="JSON", help="FD start values used in the replays and written out (a chain FD: "
                    "the observer gains of cargo build-fmu design --json)")
    ap.add_argument("--data-sheet", metavar="JSON", help="FD parameters known from the data sheet (see identify)")
    ap.add_argument("--report", metavar="DIR", help="the identification's report (torque_fit.png, identification.txt)")
    ap.add_argument("--plant", metavar="FMU", help="record LOG.csv first: this plant on trajectory = 2")
    ap.add_argument("--plant-params", metavar="JSON", help="plant start values for the recording (the robot)")
    ap.add_argument("--duration", type=float, default=com.DURATION,
                    help=f"recording length [s] (default {com.DURATION:g})")
    ap.add_argument("--noise-scale", type=float, default=1.0, help="x the plant's sensor noise for the recording")
    return ap


def run(args) -> int:
    for flag, path in (("--fd", args.fd), ("--plant", args.plant)):
        problem = com.unreadable_fmu(path) if path else None
        if problem:
            print(f"commission: {flag} {path}: {problem}", file=sys.stderr)
            return 2
    try:
        if args.plant:
            ident.record_excitation(args.plant, args.log, ident.load_json(args.plant_params) if args.plant_params else None,
                                    args.duration, args.noise_scale)
            print(f"recorded {args.duration:g} s of trajectory = 2 to {args.log}")
        log = com.read_fd_log(args.log, args.fd)
        sheet = ident.load_json(args.data_sheet) if args.data_sheet else None
        gains = ident.load_json(args.gains) if args.gains else None
        if is_chain_fmu(args.fd):
            out, result, _ = com.commission_chain(log, args.fd, args.law, args.margin, sheet, verbose=True,
                                                  mode=args.threshold_mode, actuator_observer=args.actuator_observer,
                                                  noise_margin=args.noise_margin, st_sampling=not args.paper_sampling,
                                                  headroom=args.headroom, gains=gains, q_reversal=not args.fixed_t_q)
        else:
            if gains:
                parser().error("--gains is for a chain FD FMU (the 3-link FD's gains are its defaults)")
            out, result, _ = com.commission(log, args.fd, args.law, args.margin, sheet, verbose=True,
                                            mode=args.threshold_mode, actuator_observer=args.actuator_observer,
                                            noise_margin=args.noise_margin, st_sampling=not args.paper_sampling,
                                            headroom=args.headroom)
    except (ident.IdentificationError, ChainError) as e:
        print(f"commission: {e}", file=sys.stderr)
        return 2
    if args.report:
        for p in ident.write_report(result, args.report):
            print(f"written {p}")
    with open(args.out, "w") as f:
        json.dump(out, f, indent=2)
    print(f"written {args.out}")
    return 0
