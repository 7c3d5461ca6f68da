"""``manipulator-fd identify LOG.csv``: the 3-link's base parameters and FD parameter set from a
fault-free log, the summary printed, the set printed or written as JSON, optionally a report
(``manipulator_fd.identify``)."""

from __future__ import annotations

import argparse
import json
import sys

from .. import identify


def parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(prog="manipulator-fd identify", description=identify.__doc__.split("\n\n")[0],
                                 epilog="See the module's docstring for the model and the method.")
    ap.add_argument("log", help="fault-free CSV log: time, tau[1..3], q_meas[1..3] at 1 kHz")
    ap.add_argument("--out", help="write the FD parameters as JSON {name: value}")
    ap.add_argument("--report", metavar="DIR", help="write torque_fit.png and identification.txt there")
    ap.add_argument("--data-sheet", metavar="JSON", help="FD parameters known from the data sheet (l, kr, g, m, Jm[1], ...)"
                    " replacing the FD's defaults")
    ap.add_argument("--fd", help="the 3-link FD FMU whose start values are the nominal model (default "
                    "ManipulatorFD.fmu in $FMU_DIST or dist/)")
    ap.add_argument("--cutoff", type=float, default=identify.CUTOFF,
                    help=f"low-pass cut-off [Hz] (default {identify.CUTOFF:g})")
    return ap


def run(args) -> int:
    try:
        result = identify.identify(identify.read_log(args.log),
                                   identify.load_json(args.data_sheet) if args.data_sheet else None, cutoff=args.cutoff,
                                   fd_fmu=args.fd)
    except identify.IdentificationError as e:
        print(f"identify: {e}", file=sys.stderr)
        return 2
    print(result.summary())
    if args.report:
        for p in identify.write_report(result, args.report):
            print(f"written {p}")
    if args.out:
        with open(args.out, "w") as f:
            json.dump(result.fd_params, f, indent=2)
        print(f"written {args.out}")
    else:
        print(json.dumps(result.fd_params, indent=2))
    return 0
