"""Threshold calibration (reading 6): threshold = margin x largest fault-free residual
after the settling time, over fault-free runs of the default plant with noise and model error.

    manipulator-fd calibrate [--dist DIR] [--margin M] [--write FILE] [--actuator-observer 1|2]

(``thresholds``; ``manipulator-fd calibrate --help`` lists the options; ``python -m
manipulator_fd.calibrate`` is the same.)

The fault-free set (`fault_free_set`, also the acceptance set of tests/python/test_fd.py): the
nominal plant with noise seeds 1..3, and five plants whose masses m, inertias I, rotor inertias
Jm and viscous frictions Fv are each off by an independent uniform draw in [-10 %, +10 %]
(numpy default_rng(2024), noise seeds 10..14). Each runs 10 s with the FD's default parameters
and the law under test; the residual signals |dtau_hat_j| (13) and |rho_k^(i)|, k != i
(19)-(20), are taken after t_settle = 1 s. They do not depend on the thresholds, so one
calibration run per law gives the maxima; the thresholds printed last are margin x the larger
of the two laws' maxima, the one set the FMU uses for both (crates/fd/src/defaults.rs).

``--actuator-observer 2`` runs the same set with the generalized-momentum observer making Δτ̂
(``actuator_observer`` = 2): T_tau is then that observer's (the written JSON also holds
``actuator_observer`` = 2); T_q comes from the GOS, which does not depend on the actuator observer.
The FMU's default T_tau is one vector, the UIO's: set the momentum observer's when you run it.

Why no coherent +-10 % plant: all masses, inertias, rotor inertias and viscous frictions +10 %
(or -10 %) together give a fault-free max |dtau_hat_1| of 43-47 N.m with the default parameters
(super-twisting 47.2 / 45.0, suboptimal 40.0 / 39.4 N.m for +10 / -10 %), mostly the gravity
error of the nominal model: as large as the paper's -50 N.m actuator-1 fault. A threshold above
it (1.25 x 47 = 59 N.m) would never detect that fault, so no fixed threshold on |dtau_hat| (13)
can serve both: a limit of fixed thresholds on (13) with a +-10 % model error, stated in
crates/fd/src/defaults.rs, not a case a calibration can cover. Independent draws (the errors of an
identification are not all of one sign) give 18-34 N.m.
"""

from __future__ import annotations

import numpy as np

from .identify import nominal_model
from .master import simulate
from .thresholds import MARGIN, T_SETTLE, residual_maxima, scaled  # noqa: F401
from .scenarios import LAWS

#: Plant parameters the model error acts on (all of them vectors of 3).
ERROR_PARAMS = ("m", "I", "Jm", "Fv")
#: Number of random model-error plants.
N_DRAWS = 5


def model_error(factors: dict[str, list[float]]) -> dict:
    """Plant parameters with each default (the FD's nominal model, which is the plant's,
    `identify.nominal_model`) multiplied by its factor."""
    nominal = nominal_model()
    return {f"{name}[{i + 1}]": nominal[f"{name}[{i + 1}]"] * f for name, fs in factors.items()
            for i, f in enumerate(fs)}


def fault_free_set(seed: int = 2024, draws: int = N_DRAWS) -> list[tuple[str, dict]]:
    """(name, plant parameters) of the fault-free runs: nominal with three noise seeds, then
    `draws` plants with independent uniform model errors in +-10 % (see the module docs)."""
    rng = np.random.default_rng(seed)
    cases = [(f"nominal, noise seed {s}", {"noise_seed": s}) for s in (1, 2, 3)]
    for k in range(draws):
        f = {p: list(1 + rng.uniform(-0.1, 0.1, 3)) for p in ERROR_PARAMS}
        cases.append((f"random model error #{k + 1}", {**model_error(f), "noise_seed": 10 + k}))
    return cases


def fd_params(law: str, actuator_observer: int = 1) -> dict:
    """The FD's parameters of a calibration run (``actuator_observer`` only when not the UIO)."""
    return {"law": LAWS[law], **({"actuator_observer": actuator_observer} if actuator_observer != 1 else {})}


def calibrate(plant: str, fd: str, law: str, t_end: float = 10.0, t_settle: float = T_SETTLE, verbose=True,
              actuator_observer: int = 1):
    """Fault-free maxima (dtau_hat [N.m], rho [rad/s2]) of one law over `fault_free_set()`, with
    the actuator observer `actuator_observer` (1 UIO, 2 generalized momentum)."""
    tau_max, rho_max = np.zeros(3), np.zeros(3)
    for name, params in fault_free_set():
        run = simulate(plant, fd, t_end, plant_params=params, fd_params=fd_params(law, actuator_observer))
        tau, rho = residual_maxima(run, t_settle)
        tau_max, rho_max = np.maximum(tau_max, tau), np.maximum(rho_max, rho)
        if verbose:
            print(f"  {law:<15} {name:<28} max|dtau_hat| = {np.array2string(tau, precision=2)}  max|rho| = {np.array2string(rho, precision=3)}")
    return tau_max, rho_max


def thresholds(plant: str, fd: str, margin: float = MARGIN, verbose: bool = False, actuator_observer: int = 1) -> dict:
    """The thresholds the FD FMU's defaults must hold: margin x the larger of the two laws'
    fault-free maxima, per law and for both (``{"T_tau": [...], "T_q": [...], "per_law": {...}}``);
    with `actuator_observer` 2 those of the momentum observer (and ``"actuator_observer": 2``)."""
    if actuator_observer not in (1, 2):
        raise ValueError(f"actuator_observer = {actuator_observer!r}: 1 (UIO) or 2 (generalized momentum)")
    per_law = {law: calibrate(plant, fd, law, verbose=verbose, actuator_observer=actuator_observer) for law in LAWS}
    tau = np.maximum(*[r[0] for r in per_law.values()])
    rho = np.maximum(*[r[1] for r in per_law.values()])
    limits = scaled(tau, rho, margin)
    return {
        **({"actuator_observer": actuator_observer} if actuator_observer != 1 else {}),
        "margin": margin,
        "T_tau": [limits[f"T_tau[{j}]"] for j in (1, 2, 3)],
        "T_q": [limits[f"T_q[{j}]"] for j in (1, 2, 3)],
        "per_law": {law: {"max_dtau_hat": list(t), "max_rho": list(r)} for law, (t, r) in per_law.items()},
    }


if __name__ == "__main__":
    import sys

    from manipulator_fd.cli import main
    raise SystemExit(main(["calibrate", *sys.argv[1:]]))
