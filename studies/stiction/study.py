"""The stiction study: the UR5's FD FMU on MuJoCo with dry friction (frictionloss = fc), its
false alarms, and which FD parameters (no Rust change) make a residual that survives them.

    PYTHONPATH=python .venv/bin/python studies/stiction/study.py     # from the repository root

Needs dist/ManipulatorFD_ur5.fmu and studies/stiction/ur5_fd.json (calibrate_ur5.py). Runs one
simulation at a time; every run is cached in STUDY_CACHE (default /tmp/stiction_cache), so a
second call only prints. Writes the tables to studies/stiction/tables.md and the recommended FD
start values to studies/stiction/ur5_fd_stiction.json.

Thresholds do not change the observers (checked: Δτ̂ and ρ are bit-identical with other T_tau,
T_rev, T_kink), and with c_g = c_b = 0 the filtered reversal allowance is linear in T_rev: one
run with T_rev[j] = 1 N·m and T_kink = 1e-9 per (v_rev, law, seed) gives, offline and exactly
(checked against the FMU's r_tau and r_q), the residuals for every T_rev = k·F_c, T_q and
T_kink. The kink statistic depends on q̄ and τ only (not on the law nor on the FD's
thresholds); kink_emul.py ports it to try other models f̂ (reproduces the FMU's kink_slope).
The candidates are then run with their real parameters (codes from the FMU's latch).
"""

from __future__ import annotations

import json
import math
import sys
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))

import kink_emul as ke  # noqa: E402
import sim  # noqa: E402
from manipulator_fd import mujoco_plant as mp  # noqa: E402

N = 6
J = range(1, N + 1)
LAWS = {1: "ST", 2: "SO"}
CAL = json.loads((HERE / "ur5_fd.json").read_text())
ARM = sim.arm()
FC = ARM.fc.copy()
T_TAU = np.array([CAL[f"T_tau[{j}]"] for j in J])
T_Q = np.array([CAL[f"T_q[{j}]"] for j in J])
T_KINK = np.array([CAL[f"T_kink[{j}]"] for j in J])
V_REVS = (0.02, 0.05, 0.1, 0.2)
KS = (1.0, 1.5, 2.0, 3.0)
SETTLE = 1.0
SETTLE_SAMPLES = 1000
#: Onsets while the joint moves (velocity peaks of the side file's sines) [s].
MOVING = {1: 5.0, 2: 5.714, 3: 6.0, 4: 5.556, 5: 5.0, 6: 5.0}
OUT: list[str] = []


def emit(text: str = "") -> None:
    print(text, flush=True)
    OUT.append(text)


def vec(name: str, values) -> dict:
    return {f"{name}[{j}]": float(v) for j, v in zip(J, values)}


def probe(v_rev: float) -> dict:
    """threshold_mode 2, c_g = c_b = 0, T_rev = 1 N·m, T_kink = 1e-9 (the statistic everywhere)."""
    return {**CAL, "threshold_mode": 2, **vec("c_g", [0] * N), **vec("c_b", [0] * N), **vec("T_rev", [1] * N),
            "v_rev": v_rev, **vec("T_kink", [1e-9] * N)}


def run(params: dict, law: int, t_end: float, seed: int, fault=None, **kw) -> dict:
    return sim.run({**params, "law": law}, t_end, seed, fault, **kw)


def stuck(r: dict) -> np.ndarray:
    """A joint sticks where MuJoCo's friction-loss constraint is inside its band (|f| < fc)."""
    return np.abs(r["friction"]) < 0.999 * FC


def breakaways(st: np.ndarray) -> np.ndarray:
    out = np.zeros_like(st)
    out[1:] = st[:-1] & ~st[1:]
    return out


def since_breakaway(st: np.ndarray) -> np.ndarray:
    """Per sample and joint: samples since the last break-away (inf before the first)."""
    ba = breakaways(st)
    out = np.full(st.shape, np.inf)
    for j in range(st.shape[1]):
        last = -np.inf
        for k in range(st.shape[0]):
            if ba[k, j]:
                last = k
            out[k, j] = k - last
    return out


def r_q_offline(rho: np.ndarray, t_q: np.ndarray) -> np.ndarray:
    """Table I's r_q from the filtered injections rho[k, i, j] = ρ_j^(i) (crates/fd/src/residuals.rs)."""
    act = np.zeros((rho.shape[0], N), int)
    for i in range(N):
        o = [k for k in range(N) if k != i]
        ab = np.abs(rho[:, i, o])
        act[:, i] = np.where((ab > t_q[o]).any(1), 1, np.where((ab < t_q[o]).all(1), 0, 2))
    return np.column_stack([(act[:, i] == 0) & np.all([act[:, k] == 1 for k in range(N) if k != i], axis=0)
                            for i in range(N)])


def fmt(x, spec=".2f"):
    return "–" if x is None else format(x, spec)


def arr(x, spec=".2f"):
    return " ".join(format(v, spec) for v in x)


# -- step 2: the FD as calibrated, on MuJoCo with dry friction -------------------------------------


def step2():
    emit("## Step 2: fault-free, the calibrated FD (ur5_fd.json), frictionloss = fc, 20 s")
    emit()
    emit("| law | noise seed | code at the end | first code [s] | its cause | r_τ samples per joint | r_q samples | kink samples per joint |")
    emit("|---|---|---|---|---|---|---|---|")
    base = {}
    for law in LAWS:
        for seed in (1, 2):
            r = base[law, seed] = run(CAL, law, 20.0, seed)
            a = r["t"] > SETTLE
            code = r["fault"]
            first = np.argmax(code != 0) if (code != 0).any() else None
            cause = "–"
            if first is not None:
                k = np.nonzero(r["q_kink"][first - 2:first + 1].any(0))[0]
                cause = f"q_kink[{k[0] + 1}]" if k.size else "residuals"
            emit(f"| {LAWS[law]} | {seed} | {code[-1]} | {fmt(None if first is None else r['t'][first], '.3f')} | {cause} "
                 f"| {arr((r['r_tau'] & a[:, None]).sum(0), 'd')} | {arr((r['r_q'] & a[:, None]).sum(0), 'd')} "
                 f"| {arr((r['q_kink'] & a[:, None]).sum(0), 'd')} |")
    emit()
    emit("Code 7 = sensor 1. T_τ = " + arr(T_TAU) + " N·m; F_c = " + arr(FC, ".1f") + " N·m; T_kink = "
         + arr(T_KINK * 1e6, ".1f") + " µrad.")
    emit()

    # |Δτ̂| in stiction / after break-away / sliding, per joint, against F_c and T_tau.
    emit("### |Δτ̂_j| by phase (max over noise seeds 1, 2), N·m and (÷ F_c)")
    emit()
    emit("Stuck: MuJoCo's friction constraint inside its band (|f_j| < 0.999 fc_j); the other rows: "
         "sliding, by the time since the joint's last break-away (a sliding sample before the next stick "
         "counts in its window).")
    emit()
    emit("| law | phase | " + " | ".join(f"joint {j}" for j in J) + " |")
    emit("|---|---|" + "---|" * N)
    for law in LAWS:
        windows = (("0–50 ms after break-away", 0, 50), ("50–100 ms", 50, 100), ("100–200 ms", 100, 200),
                   ("200–500 ms", 200, 500), ("sliding, later", 500, np.inf))
        rows = {"stuck": np.zeros(N), **{w[0]: np.zeros(N) for w in windows}}
        share = np.zeros(N)
        for seed in (1, 2):
            r = base[law, seed]
            a = (r["t"] > SETTLE)[:, None]
            st = stuck(r)
            sb = since_breakaway(st)
            d = np.abs(r["dtau_hat"])
            rows["stuck"] = np.maximum(rows["stuck"], np.where(st & a, d, 0).max(0))
            for name, lo, hi in windows:
                rows[name] = np.maximum(rows[name], np.where(~st & (sb >= lo) & (sb < hi) & a, d, 0).max(0))
            share += st[a[:, 0]].mean(0) / 2
        for phase, m in rows.items():
            emit(f"| {LAWS[law]} | {phase} | " + " | ".join(f"{x:.2f} ({x / f:.2f})" for x, f in zip(m, FC)) + " |")
    emit(f"| | T_τ (÷ F_c) | " + " | ".join(f"{x:.2f} ({x / f:.2f})" for x, f in zip(T_TAU, FC)) + " |")
    emit(f"| | share of time stuck | " + " | ".join(f"{x:.3f}" for x in share) + " |")
    emit()

    # Controls: what is friction and what is sensor noise.
    emit("### Controls: max |Δτ̂_j| / T_τ,j after 1 s (seed 1)")
    emit()
    emit("MuJoCo's sensor noise is 2e-5 rad; the calibration (project plant) ran at 5e-6 and 1e-5 rad.")
    emit()
    emit("| law | plant | FD F_c | noise [rad] | " + " | ".join(f"j{j}" for j in J) + " | max kink statistic [µrad] |")
    emit("|---|---|---|---|" + "---|" * N + "---|")
    zero_fc = vec("Fc", [0] * N)
    kprobe = {**CAL, **vec("T_kink", [1e-9] * N)}
    for law, fs, fdfc, noise in ((1, 1.0, True, 2e-5), (1, 0.0, False, 2e-5), (1, 0.0, False, 1e-5), (1, 0.0, False, 5e-6),
                                 (1, 1.0, True, 5e-6), (2, 1.0, True, 2e-5), (2, 0.0, False, 2e-5)):
        r = run({**kprobe, **({} if fdfc else zero_fc)}, law, 20.0, 1, friction_scale=fs, noise_std=noise)
        a = r["t"] > SETTLE
        emit(f"| {LAWS[law]} | {'frictionloss = fc' if fs else 'no friction'} | {'fc' if fdfc else '0'} | {noise:g} | "
             + " | ".join(f"{x:.2f}" for x in np.abs(r["dtau_hat"][a]).max(0) / T_TAU)
             + f" | {arr(np.abs(r['kink_slope'][a]).max(0) * 1e6, '.1f')} |")
    emit()
    emit("The FD's own defaults (no start values set: the 3-link arm's gains and thresholds, T_τ = "
         "40.94 14.2 1.09 40.94 14.2 1.09 N·m), frictionloss = fc, seed 1: max |Δτ̂_j| after 1 s [N·m] and the code:")
    emit()
    emit("| law | " + " | ".join(f"j{j}" for j in J) + " | code at the end |")
    emit("|---|" + "---|" * N + "---|")
    for law in LAWS:
        r = run({}, law, 20.0, 1)
        a = r["t"] > SETTLE
        emit(f"| {LAWS[law]} | " + " | ".join(f"{x:.2f}" for x in np.abs(r["dtau_hat"][a]).max(0)) + f" | {r['fault'][-1]} |")
    emit()

    # Where the ST residuals rise: velocity, observer velocity, delay after break-away.
    emit("### Where r_τ rises (ST, seeds 1, 2; SO raised none)")
    emit()
    emit("| joint | samples | of them stuck | |q̇_j| true [rad/s] | UIO q̇̂_j (qd_hat) [rad/s] | after the joint's break-away [ms] | |Δτ̂_j| ÷ F_c |")
    emit("|---|---|---|---|---|---|---|")
    ex = {j: [] for j in range(N)}
    for seed in (1, 2):
        r = base[1, seed]
        a = r["t"] > SETTLE
        stk = stuck(r)
        sb = since_breakaway(stk)
        for k, j in zip(*np.nonzero(r["r_tau"] & a[:, None])):
            ex[j].append((abs(r["qd"][k, j]), r["qd_hat"][k, j] * np.sign(r["qd"][k, j]), sb[k, j],
                          abs(r["dtau_hat"][k, j]) / FC[j], stk[k, j]))
    for j in range(N):
        if not ex[j]:
            emit(f"| {j + 1} | 0 | | | | | |")
            continue
        e = np.array(ex[j])
        emit(f"| {j + 1} | {len(e)} | {int(e[:, 4].sum())} | {e[:, 0].min():.3f}–{e[:, 0].max():.3f} | {e[:, 1].min():.3f}–{e[:, 1].max():.3f} "
             f"| {e[:, 2].min():.0f}–{e[:, 2].max():.0f} | {e[:, 3].min():.2f}–{e[:, 3].max():.2f} |")
    emit()
    emit("q̇̂ is signed along the true velocity (a value below |q̇| is the observer lagging).")
    emit()

    emit("### What the kinks are (seeds 1, 2; the same for both laws)")
    emit()
    emit("| seed | joint | centre [s] | centre − break-away [ms] | |q̇_j| at the centre [rad/s] | slope ÷ T_kink |")
    emit("|---|---|---|---|---|---|")
    for seed in (1, 2):
        r = base[2, seed]
        st = stuck(r)
        sb = since_breakaway(st)
        for k, j in zip(*np.nonzero(r["q_kink"] & (r["t"] > SETTLE)[:, None])):
            c = k - 1 - ke.WA  # the recorded sample k is the FD's output after sample k - 1
            emit(f"| {seed} | {j + 1} | {r['t'][c]:.3f} | {sb[c, j]:.0f} | {abs(r['qd'][c, j]):.4f} "
                 f"| {abs(r['kink_slope'][k, j]) / T_KINK[j]:.2f} |")
    emit()
    # r_q: which pattern.
    r = base[1, 2]
    a = r["t"] > SETTLE
    sb = since_breakaway(stuck(r))
    ks = np.nonzero(r["r_q"] & a[:, None])
    if ks[0].size:
        emit(f"r_q (ST, seed 2): r_q[{ks[1][0] + 1}] on {ks[0].size} samples at "
             + ", ".join(f"{r['t'][k]:.3f} s ({sb[k, j]:.0f} ms after joint {j + 1}'s break-away)" for k, j in zip(*ks)) + ".")
        emit()


# -- step 3 (a): the reversal allowance ----------------------------------------------------------------


def step3a():
    emit("## Step 3a: threshold_mode = 2, c_g = c_b = 0, T_rev = k·F_c (offline from one run per v_rev)")
    emit()
    emit("Fault-free, 20 s, noise seeds 1 and 2: r_τ samples per joint after 1 s (summed over both seeds), "
         "and the largest |Δτ̂_j| / T_τ,eff,j. SO raised none at k = 0 either.")
    emit()
    emit("| v_rev [rad/s] | k | ST r_τ samples | ST max ratio | ST remaining at |q̇| [rad/s] | SO r_τ samples | SO max ratio |")
    emit("|---|---|---|---|---|---|---|")
    for v in V_REVS:
        for k in (0.0,) + KS:
            cells = []
            for law in LAWS:
                tot, ratio, where = np.zeros(N, int), 0.0, []
                for seed in (1, 2):
                    r = run(probe(v), law, 20.0, seed)
                    a = r["t"] > SETTLE
                    teff = T_TAU + k * FC * (r["T_tau_eff"] - T_TAU)
                    ex = (np.abs(r["dtau_hat"]) > teff) & a[:, None]
                    tot += ex.sum(0)
                    ratio = max(ratio, (np.abs(r["dtau_hat"][a]) / teff[a]).max())
                    where += [f"j{j + 1} {abs(r['qd'][i, j]):.2f}" for i, j in zip(*np.nonzero(ex))]
                cells.append((tot, ratio, where))
            (st, sr, sw), (so, sor, _) = cells
            emit(f"| {v:g} | {k:g} | {arr(st, 'd')} | {sr:.2f} | {', '.join(sw) if 0 < len(sw) <= 4 else ('–' if not sw else 'many')} "
                 f"| {arr(so, 'd')} | {sor:.2f} |")
    emit()
    emit("The filtered allowance itself, F * exp(−|v̂_j| / v_rev), its largest value after 1 s per joint "
         "(ST, seed 1; × T_rev):")
    emit()
    emit("| v_rev | " + " | ".join(f"j{j}" for j in J) + " |")
    emit("|---|" + "---|" * N)
    for v in V_REVS:
        r = run(probe(v), 1, 20.0, 1)
        a = r["t"] > SETTLE
        emit(f"| {v:g} | " + " | ".join(f"{x:.2f}" for x in (r["T_tau_eff"][a] - T_TAU).max(0)) + " |")
    emit()


# -- step 3 (b): the kink threshold, and the kink test's model ------------------------------------------


def kink_data():
    """Fault-free (q̄, τ) on MuJoCo: seeds 1, 2 (20 s) and 3, 4 (60 s); the project plant (20 s);
    sensor ramps of 2° over 1 s on each joint while it moves."""
    ff = [run(probe(0.05), 2, 20.0, s) for s in (1, 2)] + [run(probe(0.2), 2, 60.0, s) for s in (3, 4)]
    from manipulator_fd.master import simulate
    path = sim.CACHE / "project_plant_20s_seed3.npz"
    if not path.exists():
        pr = simulate(str(sim.REPO / "dist/ManipulatorPlant_ur5.fmu"), str(sim.FD_FMU), 20.0,
                      plant_params={"noise_seed": 3}, fd_params={**CAL, **vec("T_kink", [1e-9] * N), "law": 2})
        np.savez(path, q=np.column_stack([pr[f"q_meas[{j}]"] for j in J]),
                 tau=np.column_stack([pr[f"tau[{j}]"] for j in J]))
    with np.load(path) as z:
        plant = {"q_meas": z["q"], "tau": z["tau"], "t": np.arange(len(z["q"])) * mp.TS}
    ramps = {j: run(probe(0.05), 2, MOVING[j] + 2.0, 1,
                    mp.Fault("sensor", j, math.radians(2.0 if j % 2 else -2.0), MOVING[j], 1.0)) for j in J}
    return ff, plant, ramps


def step3b(ff, plant, ramps):
    emit("## Step 3b: the kink statistic (rad per sample) at break-away, in noise, and at a sensor ramp")
    emit()
    emit("Fault-free MuJoCo: noise seeds 1, 2 (20 s) and 3, 4 (60 s). Near a break-away: the centre "
         "within −10…+25 ms of one. Ramp: 2° over 1 s starting while the joint moves (onset "
         + ", ".join(f"j{j} {t:g} s" for j, t in MOVING.items()) + "), the statistic within 100 ms of its start.")
    emit()
    near_max, far_max = np.zeros(N), np.zeros(N)
    for r in ff:
        a = r["t"] > SETTLE
        ba = breakaways(stuck(r))
        near = np.zeros_like(ba)
        for j in range(N):
            for i in np.nonzero(ba[:, j])[0]:
                # recorded sample k = centre + WA + 1
                near[max(i - 10 + ke.WA + 1, 0):i + 25 + ke.WA + 1, j] = True
        s = np.where(a[:, None], np.abs(r["kink_slope"]), 0)
        near_max = np.maximum(near_max, np.where(near, s, 0).max(0))
        far_max = np.maximum(far_max, np.where(~near, s, 0).max(0))
    ramp = np.array([np.abs(r["kink_slope"][(r["t"] >= MOVING[j]) & (r["t"] < MOVING[j] + 0.1), j - 1]).max()
                     for j, r in ramps.items()])
    need = 1.5 * np.maximum(near_max, far_max)
    emit("| | " + " | ".join(f"j{j}" for j in J) + " |")
    emit("|---|" + "---|" * N)
    for name, x in (("T_kink calibrated", T_KINK), ("fault-free, near a break-away", near_max),
                    ("fault-free, elsewhere", far_max), ("ramp start", ramp),
                    ("T_kink for no fault-free kink (1.5 × the largest)", need)):
        emit(f"| {name} [µrad] | " + " | ".join(f"{v * 1e6:.1f}" for v in x) + " |")
    emit(f"| ramp ÷ that T_kink | " + " | ".join(f"{v:.2f}" for v in ramp / need) + " |")
    emit()
    return need


def emulated(name: str, model, r: dict, tag: str) -> np.ndarray:
    """The kink statistic of `model` on run `r`, indexed as the FMU's recorded kink_slope (the
    FMU's output after a sample is recorded with the next one); cached under `tag`."""
    path = sim.CACHE / f"emul_{name}_{tag}_{len(r['t'])}.npy"
    if path.exists():
        return np.load(path)
    e = ke.statistic(r["q_meas"], r["tau"], model)
    out = np.zeros_like(e)
    out[1:] = e[:-1]
    np.save(path, out)
    return out


def centre_velocity(q: np.ndarray) -> np.ndarray:
    """|q̄̇| at each recorded sample's kink centre (k − 1 − WA), from q̄ over ±3 samples."""
    n = len(q)
    v = np.zeros_like(q)
    c = np.arange(n) - 1 - ke.WA
    ok = (c - 3 >= 0) & (c + 3 < n)
    v[ok] = (q[c[ok] + 3] - q[c[ok] - 3]) / (6 * ke.TS)
    return np.abs(v)


def step4_kink_model(ff, plant, ramps):
    emit("## Step 4 evidence: the kink test's model f̂ and a velocity gate (kink_emul.py, offline)")
    emit()
    emit("The port reproduces the FMU's kink_slope (below). Max statistic per joint [µrad] over the "
         "fault-free runs of step 3b (MuJoCo, noise 2e-5 rad), over a 20 s fault-free run of the project's "
         "plant (ManipulatorPlant_ur5.fmu: tanh friction, noise 5e-6 rad, seed 3), and at the start of the "
         "ramps of step 3b (all started while the joint moved). Gate: no kink at a centre where "
         "|q̄̇_j| < v_gate (q̄ differenced over ±3 samples).")
    emit()
    check = emulated("tanh0.01", ke.Model(ARM, ke.tanh_friction(ARM)), ff[0], "ff0")
    err = np.abs(ff[0]["kink_slope"][1100:] - check[1100:]).max()
    emit(f"(Check, noise seed 1, 20 s: max |FMU − port| = {err:.1e} rad.)")
    emit()
    emit("| f̂'s friction | v_gate [rad/s] | MuJoCo fault-free | project plant fault-free | ramp start | min over joints of ramp ÷ MuJoCo fault-free | ÷ project plant |")
    emit("|---|---|---|---|---|---|---|")
    variants = {"F_c tanh(q̇ / 0.01) (the FD)": ("tanh0.01", ke.Model(ARM, ke.tanh_friction(ARM))),
                "F_c tanh(q̇ / 0.05)": ("tanh0.05", ke.Model(ARM, ke.tanh_friction(ARM, 0.05))),
                "stick-aware (Karnopp, v_stick 0.02)": ("karnopp0.02", ke.KarnoppModel(ARM, 0.02)),
                "none (F_v q̇ only)": ("none", ke.Model(ARM, ke.no_friction(ARM)))}
    for label, (name, model) in variants.items():
        e_ff = [emulated(name, model, r, f"ff{i}") for i, r in enumerate(ff)]
        e_pl = emulated(name, model, plant, "plant")
        e_rp = {j: emulated(name, model, r, f"ramp{j}") for j, r in ramps.items()}
        for gate in (0.0, 0.05):
            mx = np.max([np.where((centre_velocity(r["q_meas"]) >= gate) & (r["t"] > SETTLE)[:, None], np.abs(e), 0).max(0)
                         for r, e in zip(ff, e_ff)], axis=0)
            pm = np.where(centre_velocity(plant["q_meas"]) >= gate, np.abs(e_pl), 0)[SETTLE_SAMPLES:].max(0)
            rs = np.array([np.where(centre_velocity(r["q_meas"]) >= gate, np.abs(e_rp[j]), 0)
                           [(r["t"] >= MOVING[j]) & (r["t"] < MOVING[j] + 0.1), j - 1].max() for j, r in ramps.items()])
            emit(f"| {label} | {gate:g} | {arr(mx * 1e6, '.1f')} | {arr(pm * 1e6, '.1f')} | {arr(rs * 1e6, '.1f')} "
                 f"| {(rs / mx).min():.2f} | {(rs / pm).min():.2f} |")
    emit()
    emit("Sensor ramps that start at a reversal of their joint (onset 5.0 s: joints 2 and 3 reverse there), "
         "the statistic within 100 ms of the start [µrad]:")
    emit()
    probe2 = {**CAL, **vec("T_kink", [1e-9] * N)}
    rev = {j: run(probe2, 2, 8.0, 1, mp.Fault("sensor", j, math.radians(2.0 if j % 2 else -2.0), 5.0, 1.0)) for j in (2, 3)}
    emit("| f̂'s friction | v_gate | joint 2 | joint 3 |")
    emit("|---|---|---|---|")
    for label, (name, model) in variants.items():
        if name not in ("tanh0.01", "none"):
            continue
        for gate in (0.0, 0.05):
            vals = []
            for j, r in rev.items():
                e = emulated(name, model, r, f"rev{j}")
                w = (r["t"] >= 5.0) & (r["t"] < 5.1)
                vals.append(np.where(centre_velocity(r["q_meas"]) >= gate, np.abs(e), 0)[w, j - 1].max())
            emit(f"| {label} | {gate:g} | {vals[0] * 1e6:.1f} | {vals[1] * 1e6:.1f} |")
    emit()


# -- step 3 (c): other settable parameters -------------------------------------------------------------


def step3c():
    emit("## Step 3c: other settable parameters (seed 1, 20 s)")
    emit()
    emit("max |Δτ̂_j| / T_τ,j (fixed thresholds) and ÷ F_c, and the largest kink statistic ÷ calibrated T_kink.")
    emit()
    emit("| FD change | law | max |Δτ̂| / T_τ | max |Δτ̂| / F_c | kink ÷ T_kink |")
    emit("|---|---|---|---|---|")
    for name, extra in (("none", {}), ("coulomb_velocity 0.05", {"coulomb_velocity": 0.05}),
                        ("coulomb_velocity 0.1", {"coulomb_velocity": 0.1}), ("Fc = 0", vec("Fc", [0] * N))):
        for law in LAWS:
            r = run({**probe(0.05), **extra}, law, 20.0, 1)
            a = r["t"] > SETTLE
            m = np.abs(r["dtau_hat"][a]).max(0)
            emit(f"| {name} | {LAWS[law]} | {arr(m / T_TAU)} | {arr(m / FC)} | {arr(np.abs(r['kink_slope'][a]).max(0) / T_KINK)} |")
    emit()
    emit("T_q: r_q samples (Table I, offline) over the fault-free runs with T_q scaled (ST; SO raised none):")
    emit()
    emit("| T_q × | seeds 1, 2 (20 s) | seeds 3, 4 (60 s) |")
    emit("|---|---|---|")
    for s in (1.0, 1.05, 1.1, 1.25):
        a20 = sum(int(r_q_offline(r["rho"], s * T_Q)[r["t"] > SETTLE].sum()) for r in (run(probe(0.05), 1, 20.0, k) for k in (1, 2)))
        a60 = sum(int(r_q_offline(r["rho"], s * T_Q)[r["t"] > SETTLE].sum()) for r in (run(probe(0.2), 1, 60.0, k) for k in (3, 4)))
        emit(f"| {s:g} | {a20} | {a60} |")
    emit()


# -- candidates with their real parameters -----------------------------------------------------------


def candidates(t_kink_need: np.ndarray) -> dict:
    allowance = {"threshold_mode": 2, **vec("c_g", [0] * N), **vec("c_b", [0] * N), **vec("T_rev", FC), "v_rev": 0.2}
    kink = vec("T_kink", np.maximum(T_KINK, t_kink_need))
    tq = vec("T_q", 1.25 * T_Q)
    return {"calibrated (step 1)": dict(CAL),
            "(a) T_rev = F_c, v_rev 0.2": {**CAL, **allowance},
            "(b) T_kink raised": {**CAL, **kink},
            "(a) + (b) + T_q × 1.25": {**CAL, **allowance, **kink, **tq},
            "(a) + (b) + T_q × 1.25 + T_τ4 × 1.25": {**CAL, **allowance, **kink, **tq, "T_tau[4]": 1.25 * T_TAU[3]},
            "as above with v_rev 0.05": {**CAL, **allowance, "v_rev": 0.05, **kink, **tq, "T_tau[4]": 1.25 * T_TAU[3]}}


FAULTS = [mp.Fault("actuator", 1, 0.05 * 150, MOVING[1]), mp.Fault("actuator", 3, -0.05 * 150, MOVING[3]),
          mp.Fault("actuator", 6, 0.05 * 28, MOVING[6]), mp.Fault("sensor", 2, math.radians(2), MOVING[2]),
          mp.Fault("sensor", 5, math.radians(-2), MOVING[5]),
          mp.Fault("actuator", 1, 0.05 * 150, 6.25),  # at a reversal of joint 1
          mp.Fault("sensor", 2, math.radians(-2), MOVING[2], 1.0), mp.Fault("sensor", 5, math.radians(2), MOVING[5], 1.0)]


def outcome(r: dict, fault) -> tuple:
    t, code = r["t"], r["fault"]
    onset = math.inf if fault is None else fault.time
    before = (t > SETTLE) & (t < onset)
    flags = (r["r_tau"] | r["r_q"])[before].any() or (code[before] != 0).any()
    want = 0 if fault is None else fault.code(N)
    right = np.nonzero((code == want) & (t >= onset))[0] if fault is not None else []
    after = None if fault is None or not len(right) else 1e3 * (t[right[0]] - onset)
    return int(code[-1]), after, bool(flags), int((code[before] != 0).any())


def need_kink(cands: dict) -> np.ndarray:
    return np.array([cands["(b) T_kink raised"][f"T_kink[{j}]"] for j in J])


def validate(cands: dict):
    emit("## Candidates with their real parameters")
    emit()
    emit("Fault-free: noise seeds 5 and 6 (held out: no threshold was chosen on them), 60 s. "
         "A flag: any r_τ or r_q sample after 1 s; a code: the latched fault.")
    emit()
    emit("T_kink raised (b): " + arr(np.maximum(T_KINK, need_kink(cands)) * 1e6, ".1f") + " µrad (step 3b). "
         "T_rev = F_c = " + arr(FC, ".0f") + " N·m.")
    emit()
    emit("| candidate | law | r_τ + r_q samples (seed 5; 6) | kink samples | codes latched (seed 5; 6) |")
    emit("|---|---|---|---|---|")
    for name, params in cands.items():
        for law in LAWS:
            cells = []
            for seed in (5, 6):
                r = run(params, law, 60.0, seed)
                a = r["t"] > SETTLE
                cells.append((int((r["r_tau"] | r["r_q"])[a].sum()), int(r["q_kink"][a].sum()),
                              sorted(set(int(c) for c in np.unique(r["fault"]) if c != 0))))
            emit(f"| {name} | {LAWS[law]} | {cells[0][0]}; {cells[1][0]} | {cells[0][1]}; {cells[1][1]} "
                 f"| {cells[0][2] or 0}; {cells[1][2] or 0} |")
    emit()
    emit("Faults (noise seed 1, each run to 3 s after its onset): the code at the end (wanted), the time "
         "from the onset to the first sample with the right code, and whether anything was raised before the "
         "onset (flag / code). Actuator steps of 5 % of the effort (150 and 28 N·m), sensor steps of 2°, "
         "sensor ramps of 2° over 1 s; onsets at the joint's velocity peak except the one marked.")
    emit()
    heads = [f"{f.describe()} at {f.time:g} s" + (" (reversal)" if f.time == 6.25 else "") for f in FAULTS]
    emit("| candidate | law | " + " | ".join(heads) + " |")
    emit("|---|---|" + "---|" * len(FAULTS))
    for name, params in cands.items():
        for law in LAWS:
            cells = []
            for f in FAULTS:
                code, after, flag, coded = outcome(run(params, law, f.time + 3.0, 1, f), f)
                cells.append(f"{code} ({f.code(N)}) {fmt(after, '.0f')} ms" + (" F" if flag else "") + (" C" if coded else ""))
            emit(f"| {name} | {LAWS[law]} | " + " | ".join(cells) + " |")
    emit()
    emit("F: a residual raised before the onset; C: a code latched before the onset.")
    emit()


def main():
    step2()
    step3a()
    ff, plant, ramps = kink_data()
    need = step3b(ff, plant, ramps)
    step3c()
    cands = candidates(need)
    validate(cands)
    step4_kink_model(ff, plant, ramps)
    # The recommended start values (the last candidate), for `--fd-params`.
    (HERE / "ur5_fd_stiction.json").write_text(json.dumps(cands["as above with v_rev 0.05"], indent=2) + "\n")
    (HERE / "tables.md").write_text("\n".join(OUT) + "\n")


if __name__ == "__main__":
    main()
