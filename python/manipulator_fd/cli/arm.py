"""``manipulator-fd arm calibrate|diagnose``: a robot FD's gains and thresholds from fault-free
runs of its chain plant, written as FD start values (calibrate), or the held-out diagnosis of
those, one line per run and the share isolated correctly (diagnose) (``manipulator_fd.arm``)."""

from __future__ import annotations

import argparse
import json
import sys

from .. import arm
from ..fmu import FmuError


def parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(prog="manipulator-fd arm", description=arm.__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = ap.add_subparsers(dest="command", required=True)
    for name in ("calibrate", "diagnose"):
        p = sub.add_parser(name)
        p.add_argument("--fd", required=True)
        p.add_argument("--plant", required=True)
        p.add_argument("--error", type=float, default=arm.LEVEL, help="model error: +- this share per body parameter")
        p.add_argument("--workers", type=int, default=1, help="processes running the coupled runs")
    cal = sub.choices["calibrate"]
    cal.add_argument("--gains", help="FD gains as JSON (cargo build-fmu design --json); default the FD FMU's own")
    cal.add_argument("--draws", type=int, default=arm.DRAWS)
    cal.add_argument("--margin", type=float, default=arm.MARGIN)
    cal.add_argument("--noise-margin", type=float, default=arm.NOISE_MARGIN,
                     help="the thresholds also hold at this factor on the sensor noise (1: the plant's noise only)")
    cal.add_argument("--write", metavar="FILE")
    dia = sub.choices["diagnose"]
    dia.add_argument("--fd-params", required=True)
    dia.add_argument("--actuator", type=float, default=arm.ACTUATOR, help="actuator steps: this share of tau_max")
    dia.add_argument("--sensor", type=float, default=arm.SENSOR_DEG, help="sensor steps [deg]")
    dia.add_argument("--ramp", type=float, default=0.0, help="also sensor ramps of this size over 1 s [deg]")
    return ap


def run(args) -> int:
    try:
        return _command(args)
    except (OSError, ValueError, KeyError, FmuError) as e:
        # A file that cannot be read, an FMU that refuses its parameters or its resources
        # (with the reason the FMU logged).
        print(f"arm {args.command}: error: {e}", file=sys.stderr)
        return 2


def _command(args) -> int:
    if args.command == "calibrate":
        out = arm.calibrate(args.plant, args.fd, arm.read_json(args.gains) if args.gains else {}, args.error, args.draws,
                            margin=args.margin, workers=args.workers, noise_margin=args.noise_margin)
        text = json.dumps(out, indent=2)
        if args.write:
            with open(args.write, "w") as f:
                f.write(text + "\n")
            print(f"written to {args.write}")
        else:
            print(text)
        return 0
    cases = arm.held_out_cases(args.plant, args.actuator, args.sensor, args.error, ramp_deg=args.ramp)
    verdicts = arm.diagnose(args.plant, args.fd, arm.read_json(args.fd_params), cases, workers=args.workers)
    good = sum(v.correct for v in verdicts)
    print(f"correct: {good} of {len(verdicts)}")
    return 0 if good == len(verdicts) else 1
