"""Kink tests of q̄ compared offline on plant logs (docs/campaigns.md#commissioning, "What is left").

For drawn plants (identify.drawn_plant) at noise x 1 and x 2: T_kink = 1.5 x the largest statistic
over a 60 s commissioning log on trajectory = 2 (as `commission` sets it), then 5 s runs on the
default trajectory with actuator steps (0.2-1.5 x the paper's size, both signs, each joint) and
sensor ramps over 1 s (0.3-0.75 x), onset 3.3 s. Printed per statistic, in units of its T_kink: the
largest value under an actuator step (must stay below 1), fault-free, and how many ramp starts
exceed 1.

Statistics: `current` is src/fd/kink.rs (commission.kink_statistic); `glrWb/Wa[c]` is the
least-squares estimate of a slope change at the knot, over Wb past and Wa future samples, with a
quadratic (c: cubic) and an acceleration step at the knot as nuisance.

    PYTHONPATH=python .venv/bin/python scripts/kink_designs.py --dist dist --seeds 1,2,3,4,5
"""

from __future__ import annotations

import argparse

import numpy as np
from fmpy import read_model_description, simulate_fmu

from manipulator_fd import identify as ident
from manipulator_fd.commission import KINK_M, KINK_MARGIN, kink_statistic

PAPER_ACTUATOR = [50.0, 20.0, 10.0]  # N.m
PAPER_SENSOR = np.radians([8.0, 12.0, 11.0])
ONSET = 3.3


def glr_weights(wb: int, wa: int, cubic: bool) -> np.ndarray:
    """w with κ̂ = w · q̄[k − wb ..= k + wa]: the slope change per sample at k [rad]."""
    t = np.arange(-wb, wa + 1).astype(float)
    h = np.maximum(t, 0.0)
    cols = [np.ones_like(t), t, t * t] + ([t**3] if cubic else []) + [h, h * h]
    return np.linalg.pinv(np.column_stack(cols))[len(cols) - 2]


DESIGNS: dict[str, tuple[int, int, np.ndarray] | None] = {"current": None}
for _wb, _wa, _cubic in [(50, 5, False), (50, 10, False), (30, 8, False), (50, 10, True), (50, 20, True)]:
    DESIGNS[f"glr{_wb}/{_wa}{'c' if _cubic else ''}"] = (_wb, _wa, glr_weights(_wb, _wa, _cubic))


def statistic(q: np.ndarray, name: str) -> np.ndarray:
    """The statistic at each centre sample, aligned with q (0 where the window does not fit)."""
    out = np.zeros_like(q)
    d = DESIGNS[name]
    if d is None:
        s = kink_statistic(q)
        out[KINK_M + 2:KINK_M + 2 + len(s)] = s
        return out
    wb, _, w = d
    for j in range(q.shape[1]):
        c = np.convolve(q[:, j], w[::-1], mode="valid")
        out[wb:wb + len(c), j] = np.abs(c)
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--dist", default="dist")
    ap.add_argument("--seeds", default="1,2,3,4,5")
    args = ap.parse_args()
    plant_fmu = f"{args.dist}/ManipulatorPlant.fmu"
    start = {v.name: v.start for v in read_model_description(plant_fmu).modelVariables}
    out = [f"q_meas[{j}]" for j in (1, 2, 3)]

    def run(params: dict, t_end: float, noise: float) -> np.ndarray:
        p = {**params, **{f"noise_std[{i}]": noise * float(start[f"noise_std[{i}]"]) for i in (1, 2, 3)}}
        r = simulate_fmu(plant_fmu, stop_time=t_end, step_size=ident.TS, output_interval=ident.TS,
                         start_values=p, output=out)
        return np.column_stack([r[n] for n in out])

    cases = [("fault-free", {})]
    for j in (1, 2, 3):
        for size in (0.2, 0.5, 1.0, 1.5):
            for sign in (-1, 1):
                cases.append((f"actuator {j}", {"fault_kind": 1, "fault_joint": j, "fault_time": ONSET,
                                                "fault_value": sign * size * PAPER_ACTUATOR[j - 1]}))
        for size in (0.3, 0.5, 0.75):
            for sign in (-1, 1):
                cases.append((f"sensor ramp {j}", {"fault_kind": 2, "fault_joint": j, "fault_time": ONSET,
                                                   "fault_value": sign * size * PAPER_SENSOR[j - 1],
                                                   "fault_profile": 2, "fault_ramp_time": 1.0}))
    worst = {n: {"actuator": 0.0, "fault-free": 0.0} for n in DESIGNS}
    ramps = {n: [0, 0] for n in DESIGNS}
    k_onset, k_settle = round(ONSET / ident.TS), round(1.0 / ident.TS)
    for seed in (int(s) for s in args.seeds.split(",")):
        plant = ident.drawn_plant(seed)
        for noise in (1.0, 2.0):
            log = run({**plant, "trajectory": 2, "noise_seed": 1000 + seed}, 60.0, noise)
            t_kink = {n: KINK_MARGIN * statistic(log, n)[k_settle:].max(axis=0) for n in DESIGNS}
            for kind, fault in cases:
                q = run({**plant, **fault, "noise_seed": 7 * seed + 1}, 5.0, noise)
                j = fault.get("fault_joint", 1) - 1
                for n in DESIGNS:
                    s = statistic(q, n) / t_kink[n]
                    if kind.startswith("sensor"):
                        ramps[n][0] += bool(s[k_onset - 10:k_onset + 30, j].max() > 1.0)
                        ramps[n][1] += 1
                    elif kind.startswith("actuator"):
                        worst[n]["actuator"] = max(worst[n]["actuator"], float(s[k_settle:].max()))
                    else:
                        worst[n]["fault-free"] = max(worst[n]["fault-free"], float(s[k_settle:].max()))
            print(f"plant {seed}, noise x {noise}: done", flush=True)
    print("| statistic | max / T_kink, actuator steps | fault-free | ramp starts above T_kink |")
    print("|---|---|---|---|")
    for n in DESIGNS:
        print(f"| {n} | {worst[n]['actuator']:.2f} | {worst[n]['fault-free']:.2f} | {ramps[n][0]} of {ramps[n][1]} |")


if __name__ == "__main__":
    main()
