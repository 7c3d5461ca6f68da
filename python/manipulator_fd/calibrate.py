"""Threshold calibration (DESIGN reading 6): threshold = margin x largest fault-free residual
after the settling time, over fault-free runs of the default plant with noise and model error.

    python -m manipulator_fd.calibrate [--dist dist] [--margin 1.25]

The fault-free set: the nominal plant and noise seeds 1..3; masses, inertias, rotor inertias and
viscous friction all +10 % and all -10 %; three plants with each of those parameters off by an
independent uniform draw in [-10 %, +10 %] (seeded). Each runs 10 s; the residual signals
|dtau_hat_j| (13) and |rho_k^(i)|, k != i (19)-(20), are taken after t_settle.
"""

from __future__ import annotations

import argparse
import os

import numpy as np

from .master import simulate
from .scenarios import LAWS

#: Plant parameters the model error acts on (all of them vectors of 3).
ERROR_PARAMS = ("m", "I", "Jm", "Fv")
DEFAULT_ROBOT = {"m": [30.0, 20.0, 5.0], "I": [30 * 0.65**2 / 12, 20 * 0.66**2 / 12, 5 * 0.2**2 / 12],
                 "Jm": [4e-4, 4e-4, 1e-4], "Fv": [30.0, 10.0, 1.0]}


def model_error(factors: dict[str, list[float]]) -> dict:
    """Plant parameters with each default multiplied by its factor."""
    out = {}
    for name, fs in factors.items():
        for i, f in enumerate(fs):
            out[f"{name}[{i + 1}]"] = DEFAULT_ROBOT[name][i] * f
    return out


def fault_free_set(seed: int = 2024) -> list[tuple[str, dict]]:
    rng = np.random.default_rng(seed)
    cases = [(f"nominal, noise seed {s}", {"noise_seed": s}) for s in (1, 2, 3)]
    for sign in (+1, -1):
        cases.append((f"model error {sign * 10:+d} %", model_error({p: [1 + sign * 0.1] * 3 for p in ERROR_PARAMS})))
    for k in range(3):
        f = {p: list(1 + rng.uniform(-0.1, 0.1, 3)) for p in ERROR_PARAMS}
        cases.append((f"random model error #{k + 1}", {**model_error(f), "noise_seed": 10 + k}))
    return cases


def residual_maxima(run, t_settle: float) -> tuple[np.ndarray, np.ndarray]:
    """max |dtau_hat_j| and max over i != k of |rho_k^(i)| per component k, after t_settle."""
    after = run.t > t_settle
    tau = np.array([np.abs(run[f"dtau_hat[{j}]"][after]).max() for j in (1, 2, 3)])
    rho = np.array([max(np.abs(run[f"rho[{i},{k}]"][after]).max() for i in (1, 2, 3) if i != k) for k in (1, 2, 3)])
    return tau, rho


def calibrate(plant: str, fd: str, law: str, t_end: float = 10.0, t_settle: float = 1.0, verbose=True):
    tau_max, rho_max = np.zeros(3), np.zeros(3)
    for name, params in fault_free_set():
        run = simulate(plant, fd, t_end, plant_params=params, fd_params={"law": LAWS[law]})
        tau, rho = residual_maxima(run, t_settle)
        tau_max, rho_max = np.maximum(tau_max, tau), np.maximum(rho_max, rho)
        if verbose:
            print(f"  {law:<15} {name:<28} max|dtau_hat| = {np.array2string(tau, precision=2)}  max|rho| = {np.array2string(rho, precision=3)}")
    return tau_max, rho_max


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--dist", default="dist")
    ap.add_argument("--margin", type=float, default=1.25)
    args = ap.parse_args(argv)
    plant = os.path.join(args.dist, "ManipulatorPlant.fmu")
    fd = os.path.join(args.dist, "ManipulatorFD.fmu")
    results = {}
    for law in LAWS:
        results[law] = calibrate(plant, fd, law)
    print()
    for law, (tau, rho) in results.items():
        print(f"{law:<15} T_tau = {np.array2string(args.margin * tau, precision=3)} N.m   T_q = {np.array2string(args.margin * rho, precision=3)} rad/s2")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
