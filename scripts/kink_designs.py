"""Kink tests of q̄ compared offline on plant logs (reports/campaign-commissioned-514a721.md, "Sensor ramps").

Two statistics, each with T_kink = its margin x its largest value over a 60 s log on trajectory = 2
after 1 s (as `commission` sets it), on drawn plants (identify.drawn_plant) at noise x 1 and x 2:

- `model-free`: the second difference of q̄ against the mean of the 5 samples after and before it
  (the FD's kink test before commit d84f05e; margin 1.5, as it was commissioned);
- `model`: crates/fd/src/kink.rs, `commission.kink_statistic`: what the model (the drawn plant's own
  parameters, as `commission` identifies them to 0.1 %) does not explain of q̄, a slope change
  against acceleration steps (margin `commission.KINK_MARGIN`).

Then 5 s runs on the default trajectory: actuator steps (0.2-1.5 x the paper's size, both signs,
each joint) and sensor ramps over 1 s (0.1-0.75 x), onset 3.3 s. Printed per statistic, in units
of its T_kink: the largest value under an actuator step and fault-free after 1.5 s (must stay below
1), the largest on another joint than a ramp's, and how many ramp starts exceed 1 (within 5 ms
before and 15 ms after the onset).

`--nominal` instead prints the largest `model` statistic over 30 s fault-free with the FD's
nominal model, on the nominal plant and on plants with m, lc, I, Jm, Fv, Fc each off by up to
+-10 %, both trajectories, noise x 1 and x 2: what the FD's default T_kink must stay above.

    PYTHONPATH=python .venv/bin/python scripts/kink_designs.py --dist dist --seeds 3,4,5
    PYTHONPATH=python .venv/bin/python scripts/kink_designs.py --dist dist --nominal
"""

from __future__ import annotations

import argparse

import numpy as np
from fmpy import read_model_description, simulate_fmu

from manipulator_fd import commission as com
from manipulator_fd import identify as ident

PAPER_ACTUATOR = [50.0, 20.0, 10.0]  # N.m
PAPER_SENSOR = np.radians([8.0, 12.0, 11.0])
ONSET = 3.3
OUT = [f"tau[{j}]" for j in (1, 2, 3)] + [f"q_meas[{j}]" for j in (1, 2, 3)]
MARGIN = {"model-free": 1.5, "model": com.KINK_MARGIN}


def model_free(q: np.ndarray, m: int = 5) -> np.ndarray:
    """min(|d2(k) - mean d2(k+1..k+m)|, |d2(k) - mean d2(k-m..k-1)|) at each centre sample k."""
    slope = np.diff(q, axis=0)
    d2 = np.diff(slope, axis=0)
    k = np.arange(m + 1, len(d2) - m)
    after = (slope[k + 1 + m] - slope[k + 1]) / m
    before = (slope[k] - slope[k - m]) / m
    out = np.zeros_like(q)
    out[k + 1] = np.minimum(np.abs(d2[k] - after), np.abs(d2[k] - before))
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--dist", default="dist")
    ap.add_argument("--seeds", default="3,4,5")
    ap.add_argument("--nominal", action="store_true")
    args = ap.parse_args()
    plant_fmu = f"{args.dist}/ManipulatorPlant.fmu"
    start = {v.name: v.start for v in read_model_description(plant_fmu).modelVariables}

    def run(params: dict, t_end: float, noise: float) -> tuple[np.ndarray, np.ndarray]:
        p = {**params, **{f"noise_std[{i}]": noise * float(start[f"noise_std[{i}]"]) for i in (1, 2, 3)}}
        r = simulate_fmu(plant_fmu, stop_time=t_end, step_size=ident.TS, output_interval=ident.TS,
                         start_values=p, output=OUT)
        return np.column_stack([r[n] for n in OUT[:3]]), np.column_stack([r[n] for n in OUT[3:]])

    if args.nominal:
        worst = np.zeros(3)
        for spread, seeds in ((0.0, [1]), (0.1, [1, 2, 3])):
            for seed in seeds:
                plant = ident.drawn_plant(100 + seed, spread) if spread else {}
                for trajectory in (1, 2):
                    for noise in (1.0, 2.0):
                        tau, q = run({**plant, "trajectory": trajectory, "noise_seed": seed}, 30.0, noise)
                        s = com.kink_statistic(tau, q, {})[1000:].max(axis=0)
                        worst = np.maximum(worst, s)
                        print(f"+-{spread:.0%} plant {seed}, trajectory {trajectory}, noise x {noise}: {s}", flush=True)
        print(f"largest fault-free statistic with the nominal model: {worst} rad")
        return

    cases = [("fault-free", {})]
    for j in (1, 2, 3):
        for size in (0.2, 0.5, 1.0, 1.5):
            for sign in (-1, 1):
                cases.append((f"actuator {j}", {"fault_kind": 1, "fault_joint": j, "fault_time": ONSET,
                                                "fault_value": sign * size * PAPER_ACTUATOR[j - 1]}))
        for size in (0.1, 0.3, 0.5, 0.75):
            for sign in (-1, 1):
                cases.append((f"sensor ramp {j} {size}", {"fault_kind": 2, "fault_joint": j, "fault_time": ONSET,
                                                   "fault_value": sign * size * PAPER_SENSOR[j - 1],
                                                   "fault_profile": 2, "fault_ramp_time": 1.0}))
    names = ("model-free", "model")
    worst = {n: {"actuator": 0.0, "fault-free": 0.0, "other joint": 0.0} for n in names}
    ramps = {n: {} for n in names}
    k_onset, k_from = round(ONSET / ident.TS), 1500
    for seed in (int(s) for s in args.seeds.split(",")):
        plant = ident.drawn_plant(seed)

        def statistics(tau, q):
            return {"model-free": model_free(q), "model": com.kink_statistic(tau, q, plant)}

        for noise in (1.0, 2.0):
            log = statistics(*run({**plant, "trajectory": 2, "noise_seed": 1000 + seed}, 60.0, noise))
            t_kink = {n: MARGIN[n] * log[n][1000:-100].max(axis=0) for n in names}
            for kind, fault in cases:
                stats = statistics(*run({**plant, **fault, "noise_seed": 7 * seed + 1}, 5.0, noise))
                j = fault.get("fault_joint", 1) - 1
                for n in names:
                    s = stats[n][k_from:-100] / t_kink[n]
                    if kind.startswith("sensor"):
                        at = k_onset - k_from
                        found = ramps[n].setdefault(float(kind.split()[-1]), [0, 0])
                        found[0] += bool(s[at - 5:at + 15, j].max() > 1.0)
                        found[1] += 1
                        worst[n]["other joint"] = max(worst[n]["other joint"], float(np.delete(s, j, axis=1).max()))
                    else:
                        key = "actuator" if kind.startswith("actuator") else "fault-free"
                        worst[n][key] = max(worst[n][key], float(s.max()))
            print(f"plant {seed}, noise x {noise}: T_kink {t_kink['model']} (model)", flush=True)
    sizes = sorted(ramps[names[0]])
    print("| statistic | max / T_kink: actuator steps | fault-free | a ramp's other joints | ramp starts above T_kink, "
          + ", ".join(f"{x} x" for x in sizes) + " |")
    print("|---|---|---|---|---|")
    for n in names:
        w = worst[n]
        found = ", ".join(f"{ramps[n][x][0]}/{ramps[n][x][1]}" for x in sizes)
        print(f"| {n} | {w['actuator']:.2f} | {w['fault-free']:.2f} | {w['other joint']:.2f} | {found} |")


if __name__ == "__main__":
    main()
