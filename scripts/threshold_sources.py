"""Where the fault-free |dtau_hat_j| peaks come from (issue 13, deliverable 4; never part of ./test).

    PYTHONPATH=python .venv/bin/python scripts/threshold_sources.py [--seeds 1 2 3] [--dist dist]
           [--duration 30] [--save out/threshold_sources.npz]

For each drawn plant (identify.drawn_plant(seed), +-20 %): record 60 s of trajectory = 2,
commission, then run the default trajectory fault-free for --duration seconds with the FD's
nominal model and with the commissioned one, both laws. Per run and joint, after t_settle:

- eta = Y(q, q', q'') (beta_plant - beta_FD), the model error torque on the true motion (the
  plant's q, qd, q'' from differentiating qd), split into gravity, inertia (B q''), the rest
  (Coriolis, friction); F*eta its filtered value (filter (12)): what the UIO's injection must
  carry fault-free besides the observer's own error.
- floor = dtau_hat - F*eta: what the model error does not explain (observer, noise, velocity
  estimate at Coulomb reversals).
- the correlation of |dtau_hat_j| with F*|g_j(q_bar)|, F*|(B(q_bar) q'')_j| (the FD's model),
  |q'_j|, and where the top 1 % of |dtau_hat_j| lie (|q'_j| there, time since start).

With --save the per-run features go to an .npz for the threshold fit.
"""

from __future__ import annotations

import argparse
import os
import tempfile

import numpy as np
from scipy.signal import lfilter

from manipulator_fd import commission as com
from manipulator_fd import identify as idf
from manipulator_fd.master import simulate

T_SETTLE = 1.0
#: Width of the velocity-reversal feature exp(-|qd_hat| / width) [rad/s].
REVERSAL_WIDTH = 0.05


def filt(x, a, b):
    """Filter (12) at 1 ms along axis 0."""
    return lfilter([b], [1.0, -a, -a, -a, -a, -a], x, axis=0)


def model_torques(p: dict, q, qd, qdd):
    """(gravity, B q'', the rest) of the model with FD parameters `p`, each (n, 3)."""
    beta = idf.base_parameters(p)
    l = idf.vec(p, "l")
    args = (l, float(p["g"]), float(p["coulomb_velocity"]))
    z = np.zeros_like(q)
    grav = idf.regressor(q, z, z, *args) @ beta
    inertia = idf.regressor(q, z, qdd, *args) @ beta - grav
    total = idf.regressor(q, qd, qdd, *args) @ beta
    return grav, inertia, total - grav - inertia


def analyse(run, fd_model: dict, plant_model: dict, a: float, b: float) -> dict:
    t = run.t
    keep = t > T_SETTLE
    q, qd, q_bar = run.stack("q"), run.stack("qd"), run.stack("q_meas")
    qdd = np.gradient(qd, t, axis=0)
    dtau = run.stack("dtau_hat")
    g_fd, b_fd, r_fd = model_torques(fd_model, q, qd, qdd)
    g_pl, b_pl, r_pl = model_torques(plant_model, q, qd, qdd)
    eta = {"gravity": g_pl - g_fd, "inertia": b_pl - b_fd, "rest": r_pl - r_fd}
    eta_f = {k: filt(v, a, b) for k, v in eta.items()}
    eta_total = sum(eta_f.values())
    # The injection carries the fault minus the model error: dtau_hat ~ dtau - F*eta.
    floor = dtau + eta_total
    g_bar, _, _ = model_torques(fd_model, q_bar, qd, qdd)
    feat = {
        "abs_dtau": np.abs(dtau),
        "g": filt(np.abs(g_bar), a, b),
        "Bqdd": filt(np.abs(b_fd), a, b),
        "qd": np.abs(qd),
        # Near a velocity reversal the Coulomb term of n_hat(q_bar, chi2) switches on the
        # observer's velocity, not the arm's.
        "rev": filt(np.exp(-np.abs(run.stack("qd_hat")) / REVERSAL_WIDTH), a, b),
    }
    out = {"t": t[keep], "dtau": dtau[keep], "floor": floor[keep], "eta_f": eta_total[keep],
           **{f"eta_{k}": v[keep] for k, v in eta_f.items()}, **{f"f_{k}": v[keep] for k, v in feat.items()}}
    return out


def report(name: str, r: dict):
    ad = np.abs(r["dtau"])
    print(f"  {name}")
    for j in range(3):
        top = ad[:, j] >= np.quantile(ad[:, j], 0.99)
        # Sign: dtau_hat ~ F*eta (the injection carries the model error).
        c = lambda x: np.corrcoef(ad[:, j], x)[0, 1]  # noqa: E731
        share = 1 - np.var(r["floor"][:, j]) / max(np.var(r["dtau"][:, j]), 1e-30)
        print(f"    joint {j + 1}: max|dtau_hat| {ad[:, j].max():6.2f}  max|F*eta| {np.abs(r['eta_f'][:, j]).max():6.2f} "
              f"(grav {np.abs(r['eta_gravity'][:, j]).max():5.2f} inert {np.abs(r['eta_inertia'][:, j]).max():5.2f} "
              f"rest {np.abs(r['eta_rest'][:, j]).max():5.2f})  max|floor| {np.abs(r['floor'][:, j]).max():5.2f}  "
              f"var explained {share:5.2f}  corr |dtau| ~ F*|g| {c(r['f_g'][:, j]):5.2f} F*|Bq''| {c(r['f_Bqdd'][:, j]):5.2f} "
              f"|q'| {c(r['f_qd'][:, j]):5.2f} rev {c(r['f_rev'][:, j]):5.2f}  top 1 %: median |q'| {np.median(r['f_qd'][top, j]):.3f} rad/s "
              f"(all {np.median(r['f_qd'][:, j]):.3f}), t {r['t'][top].min():.1f}-{r['t'][top].max():.1f} s")


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--seeds", type=int, nargs="+", default=[1, 2, 3])
    ap.add_argument("--dist", default="dist")
    ap.add_argument("--duration", type=float, default=30.0)
    ap.add_argument("--save", help="the features of every run (.npz)")
    args = ap.parse_args(argv)
    plant_fmu = os.path.join(args.dist, "ManipulatorPlant.fmu")
    fd_fmu = os.path.join(args.dist, "ManipulatorFD.fmu")
    a, b = com.fd_start(fd_fmu, "filter_a"), com.fd_start(fd_fmu, "filter_b")
    saved = {}
    with tempfile.TemporaryDirectory() as tmp:
        for seed in args.seeds:
            plant = idf.drawn_plant(seed)
            path = idf.record_excitation(plant_fmu, os.path.join(tmp, f"draw{seed}.csv"), plant)
            out, _, _ = com.commission(idf.read_log(path), fd_fmu, mode=1, headroom=1.0)
            plant_model = {**idf.nominal_model(), **plant}
            models = {"nominal": ({}, dict(idf.nominal_model())),
                      "commissioned": (out, {**idf.nominal_model(), **{k: out[k] for k in idf.MODEL_NAMES}})}
            print(f"draw {seed}")
            for mname, (fdp, fd_model) in models.items():
                for law in (1, 2):
                    run = simulate(plant_fmu, fd_fmu, args.duration, plant_params=plant,
                                   fd_params={**fdp, "law": law})
                    r = analyse(run, fd_model, plant_model, a, b)
                    report(f"{mname}, law {law}", r)
                    for k, v in r.items():
                        saved[f"{seed}/{mname}/{law}/{k}"] = v
    if args.save:
        np.savez_compressed(args.save, **saved)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
