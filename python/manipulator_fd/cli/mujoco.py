"""``manipulator-fd mujoco record|run``: an arm simulated by MuJoCo, a fault-free log written for
commissioning (record), or coupled with its FD FMU in a fault-free run and the --fault runs, one
table row per run (run) (``manipulator_fd.mujoco_plant``)."""

from __future__ import annotations

import argparse
import json
import sys

import numpy as np

from .. import mujoco_plant as mp


def parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(prog="manipulator-fd mujoco", description=mp.__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = ap.add_subparsers(dest="command", required=True)
    for name, help_ in (("record", "write a fault-free log (time, tau, q_meas at 1 kHz) for commissioning"),
                        ("run", "couple the arm with its FD FMU: a fault-free run and the --fault runs, a table")):
        p = sub.add_parser(name, help=help_)
        src = p.add_mutually_exclusive_group()
        src.add_argument("--robot", default="ur5", help="ur5 or panda (with robots/<name>.toml); default ur5")
        src.add_argument("--urdf", help="a URDF (with --side)")
        src.add_argument("--mjcf", help="an MJCF file")
        p.add_argument("--side", help="the TOML side file of --urdf (or --mjcf)")
        p.add_argument("--friction-scale", type=float, default=1.0, help="frictionloss = this x fc (default 1)")
        p.add_argument("--no-friction", action="store_true", help="no dry friction (frictionloss 0)")
        p.add_argument("--error", type=float, default=0.0, help="model error of the plant: +- this many %%")
        p.add_argument("--error-seed", type=int, default=mp.ERROR_SEED)
        p.add_argument("--noise", type=float, default=mp.NOISE_STD, help="sensor noise std [rad]")
        p.add_argument("--bits", type=int, default=mp.ENCODER_BITS, help="encoder bits per turn (0: none)")
        p.add_argument("--noise-seed", type=int, default=mp.NOISE_SEED)
        p.add_argument("--trajectory", choices=("sines", "excitation"), default="sines" if name == "run" else "excitation")
        p.add_argument("--trajectory-seed", type=int, default=mp.TRAJECTORY_SEED)
    rec = sub.choices["record"]
    rec.add_argument("--out", required=True, help="the CSV log")
    rec.add_argument("--duration", type=float, default=mp.RECORD_DURATION)
    run = sub.choices["run"]
    run.add_argument("--fd", help="the FD FMU (default dist/ManipulatorFD_<robot>.fmu)")
    run.add_argument("--fd-params", help="JSON object of FD start values (e.g. from commissioning)")
    run.add_argument("--law", type=int, choices=(1, 2), help="1 super-twisting, 2 suboptimal (default the FD's)")
    run.add_argument("--fault", action="append", default=[], metavar="KIND:J:VALUE[:TIME[:RAMP]]",
                     help="a faulty run: actuator:J:N.m or sensor:J:degrees, onset TIME (4 s), ramp RAMP s")
    run.add_argument("--no-fault-free", action="store_true", help="leave out the fault-free run")
    run.add_argument("--t-end", type=float, default=mp.T_END)
    run.add_argument("--log", help="also write the fault-free run's log here")
    return ap


def _load(args) -> mp.Arm:
    kwargs = dict(friction_scale=0.0 if args.no_friction else args.friction_scale, error=args.error / 100,
                  seed=args.error_seed)
    if args.mjcf:
        return mp.load_mjcf(args.mjcf, args.side, **kwargs)
    if args.urdf:
        return mp.load_urdf(args.urdf, args.side, **kwargs)
    return mp.load_robot(args.robot, **kwargs)


def _reference(args, arm: mp.Arm) -> mp.Reference:
    if args.trajectory == "excitation":
        return mp.excitation_reference(arm, seed=args.trajectory_seed)
    return mp.sine_reference(arm)


def _report_torques(arm: mp.Arm, ref: mp.Reference, t_end: float) -> None:
    share = mp.torque_check(arm, ref, min(t_end, mp.T_RAMP + getattr(ref, "period", 20.0)))
    print(f"{arm.name}: {arm.n} joints {arm.joints}")
    print("reference torque at perfect tracking / effort limit: " + " ".join(f"{s:.2f}" for s in share)
          + ("" if share.max() <= 1 else "  EXCEEDS THE LIMITS"))


def run(args) -> int:
    try:
        arm = _load(args)
        sensor = lambda: mp.Sensor(arm.n, args.noise, args.bits or None, args.noise_seed)  # noqa: E731
        if args.command == "record":
            ref = _reference(args, arm)
            _report_torques(arm, ref, args.duration)
            r = mp.simulate(arm, args.duration, ref, sensor=sensor())
            mp.write_log(r, args.out)
            print(f"{args.out}: {len(r.t)} samples, max tracking error {np.array2string(r.tracking_error, precision=4)} rad, "
                  f"torque clipped on {int(r.saturated.sum())} samples, {r.wall_time:.1f} s")
            return 0
        fd_fmu = args.fd or mp.default_fd(arm.name)
        fd_params = {}
        if args.fd_params:
            with open(args.fd_params) as f:
                fd_params = json.load(f)
        if args.law:
            fd_params["law"] = args.law
        faults = ([] if args.no_fault_free else [None]) + [mp.parse_fault(s) for s in args.fault]
        ref = _reference(args, arm)
        _report_torques(arm, ref, args.t_end)
        results = []
        for fault in faults:
            r = mp.simulate(arm, args.t_end, ref, fault, fd_fmu, fd_params, sensor=sensor())
            results.append(r)
            if fault is None and args.log:
                mp.write_log(r, args.log)
        print(mp.table(results))
        return 0 if all(not mp.verdict(r).false_alarm and mp.verdict(r).code == mp.verdict(r).injected
                        for r in results) else 1
    except mp.PlantError as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
