"""Commissioning: identify the arm from a fault-free log, then calibrate the FD's thresholds on it.

    manipulator-fd commission LOG.csv --out fd_params.json [--law 1|2] [--margin M]
           [--actuator-observer 1|2]
    manipulator-fd commission LOG.csv --out fd_params.json --plant dist/ManipulatorPlant.fmu
           [--plant-params P.json] [--duration S] [--noise-scale k]
    manipulator-fd commission LOG.csv --fd dist/ManipulatorFD_<robot>.fmu --out fd_params.json
           [--gains GAINS.json]

(``read_fd_log``, ``commission``, ``commission_chain``; ``manipulator-fd commission --help`` lists
the options; ``python -m manipulator_fd.commission`` is the same.)

LOG.csv must have exactly the columns time, tau[1..N], q_meas[1..N] (any order), N the FD FMU's
number of tau[j] inputs, every value finite (`read_fd_log`: refused naming the FMU's N and the
offending or missing columns, a bad value by line, row and column). ManipulatorFD.fmu (N = 3)
is commissioned as below; a chain FD of `cargo build-fmu --robot` by `commission_chain`: its
robot (resources/robot.urdf, robot.toml) as the prior, the base parameters identified by
`chain_identify`, mapped to its m, com, I, Jm, Fv, Fc, then the thresholds of steps 2-3 for its
N joints, T_kink from the FD's own kink statistic (docs/calibration.md, "Commissioning any
serial arm").

1. Identification of the base parameters from LOG.csv (``manipulator_fd.identify``), mapped to the
   FD's own parameter names.
2. Replay of the log's τ and q̄ into ManipulatorFD.fmu (``--fd``) with the identified model: the FD
   needs no plant; with ``--noise-margin k`` > 1 (default 2), also a replay with white noise added
   to q̄ so that its sensor noise is k × the log's (thresholds that still hold when the noise grows,
   at a price in small faults: reports/commissioned-targets-ef6c2b8.md). The
   thresholds are ``margin`` × the largest fault-free residual after t_settle over both replays
   (``thresholds.residual_maxima``: |Δτ̂_j| for T_tau, |ρ_k^(i)|, k ≠ i, for T_q), as the defaults
   are calibrated (docs/calibration.md), T_tau also × FIXED_HEADROOM (10 minutes of use reach
   higher than the log).
3. ``--out``: one JSON object of FD start values, the identified model and T_tau[1..3], T_q[1..3],
   and T_kink[1..3] = 3 × the largest kink statistic of q̄ in the log with the identified model
   (crates/fd/src/kink.rs: what the model and the sensor noise leave of q̄ sets how slow a ramp can be
   told from them).
   With ``--law``, the thresholds of that law and ``law`` itself; without, the larger of the two
   laws' thresholds, one file that serves both (as the FMU's defaults do).

``--actuator-observer 2``: the replays run the FD with ``actuator_observer`` = 2 (the
generalized-momentum observer makes Δτ̂), so T_tau (and mode 2's coefficients) are that observer's;
the output also holds ``actuator_observer`` = 2. T_q and T_kink come from the GOS and q̄ as with the
UIO (the GOS does not depend on the actuator observer). The FMU's default T_tau is one vector for
both observers: set the ones of the observer you run.

The super-twisting UIO runs with ``st_extrapolate_q``, ``st_chatter_cutoff`` and ``st_velocity_cutoff``
(ST_SAMPLING), the suboptimal UIO with ``so_chatter_cutoff`` (SO_SAMPLING), in the replays and in the output;
``--paper-sampling`` leaves them off (the FD's defaults).

``--threshold-mode 1`` (the default): fixed T_tau = margin x FIXED_HEADROOM x the largest
|dtau_hat_j| of the replays (``--headroom`` sets the factor).

``--threshold-mode 2``: thresholds that follow the configuration (the FD's ``threshold_mode`` 2,
T_tau_eff = T_tau + F*(c_g |g(q_bar)| + c_b |B(q_bar) v'| + T_rev exp(-|v|/v_rev))). The replay
records the filtered features (the FD's own T_tau_eff with one unit coefficient at a time) and
``configuration_fit`` finds per joint the T_tau, c_g, c_b, T_rev >= 0 of the smallest mean
threshold that bounds margin x CONFIGURATION_HEADROOM x |dtau_hat| at every sample after
t_settle, of every law fitted (a linear programme, SciPy's HiGHS). The output then also holds threshold_mode, c_g, c_b, T_rev.

With ``--plant``, LOG.csv is first recorded: the plant alone (FMPy) on its excitation trajectory
(``trajectory = 2``) for ``--duration`` seconds with the parameters of ``--plant-params`` (a JSON
object of plant start values: the robot to commission) and its sensor noise × ``--noise-scale``.
"""

from __future__ import annotations

import math
import os
import sys

import numpy as np
from fmpy import read_model_description

from . import identify as ident
from .thresholds import (CONFIGURATION_HEADROOM, FIXED_HEADROOM, KINK_FLOOR, KINK_MARGIN, KINK_PROBE,  # noqa: F401
                         LOAD_COEFFICIENTS, MARGIN, NOISE_MARGIN, SLIDING_SHARE, T_PROBE, T_Q_HEADROOM, configuration_fit,
                         fixed_part,
                         kink_maxima, residual_maxima, reversal_fit, rho_per_sample, scaled, t_kink)
from .master import joints, replay
from .scenarios import LAWS

#: The kink test's window (crates/fd/src/kink.rs): WB samples before the centre, WA after, acceleration
#: steps within +-D samples of it, and the share RHO_MIN of the slope change's fit that no
#: acceleration step may reach.
KINK_WB, KINK_WA, KINK_D, KINK_RHO_MIN = 40, 25, 3, 0.8


def model_acceleration(tau: np.ndarray, q_meas: np.ndarray, fd_params: dict) -> np.ndarray:
    """f̂(q̄, q̄̇, τ) = B⁻¹(q̄)(τ − n(q̄, q̄̇)) of the FD's model at every sample, q̄̇ the central
    difference (NaN at the first and last sample), as crates/fd/src/kink.rs evaluates it."""
    p = {**ident.nominal_model(), **fd_params}
    beta = ident.base_parameters(p)
    l, g, vc = ident.vec(p, "l"), p["g"], p["coulomb_velocity"]
    q = np.asarray(q_meas, float)
    qd = np.full_like(q, np.nan)
    qd[1:-1] = (q[2:] - q[:-2]) / (2 * ident.TS)
    z = np.zeros_like(q)
    n = ident.regressor(q, qd, z, l, g, vc) @ beta
    g0 = ident.regressor(q, z, z, l, g, vc) @ beta
    b = np.stack([ident.regressor(q, z, np.tile(np.eye(3)[i], (len(q), 1)), l, g, vc) @ beta - g0
                  for i in range(3)], axis=2)
    return np.linalg.solve(b, (np.asarray(tau, float) - n)[..., None])[..., 0]


def _kink_basis():
    t = np.arange(-KINK_WB, KINK_WA + 1.0)
    w = len(t)
    nuisance, _ = np.linalg.qr(np.column_stack([np.ones(w), t / w, (t / w) ** 2]))

    def residual(x):
        return x - nuisance @ (nuisance.T @ x)

    h = residual(np.maximum(t, 0.0))
    accel = np.stack([residual(np.maximum(t - d, 0.0) ** 2) for d in range(-KINK_D, KINK_D + 1)])
    return nuisance, h, accel / np.linalg.norm(accel, axis=1, keepdims=True)


def kink_statistic(tau: np.ndarray, q_meas: np.ndarray, fd_params: dict) -> np.ndarray:
    """|ĉ_j| of crates/fd/src/kink.rs at every centre sample where ρ_j > KINK_RHO_MIN (0 elsewhere and
    where the window does not fit), shape (n, 3): q̄ less the double sum of the model's f̂, a
    slope change at the centre against acceleration steps around it, with a quadratic nuisance."""
    from numpy.lib.stride_tricks import sliding_window_view

    q = np.asarray(q_meas, float)
    a = model_acceleration(tau, q, fd_params)
    ts = ident.TS
    a[0] = a[-1] = 0.0
    # The double sum from sample 0 (x(k+1) = x(k) + Ts v(k) + Ts²/2 a(k)); it differs from the
    # window's own by a line in t, which the nuisance removes.
    v = np.vstack([np.zeros((1, 3)), np.cumsum(a, axis=0)[:-1] * ts])
    x = np.vstack([np.zeros((1, 3)), np.cumsum(ts * v[:-1] + 0.5 * ts * ts * a[:-1], axis=0)])
    r = q - x
    nuisance, h, accel = _kink_basis()
    out = np.zeros_like(q)
    w = KINK_WB + KINK_WA + 1
    for j in range(3):
        win = sliding_window_view(r[1:-1, j], w)  # the first window starts at sample 1
        e0 = win - (win @ nuisance) @ nuisance.T
        s = (e0 @ h) ** 2 / (h @ h)
        fit = ((e0 @ accel.T) ** 2).max(axis=1)
        rho = np.where(s > 0, 1 - fit / np.where(s > 0, s, 1.0), 0.0)
        c = (e0 @ h) / (h @ h)
        centre = 1 + KINK_WB + np.arange(len(win))
        out[centre, j] = np.where(rho > KINK_RHO_MIN, np.abs(c), 0.0)
    return out


def kink_thresholds(log: ident.Log, t_settle: float, fd_params: dict, margin: float = KINK_MARGIN,
                    noise_margin: float = 1.0) -> dict:
    """{"T_kink[j]": margin x the largest kink statistic of q_meas_j after t_settle with the FD's
    model `fd_params` (the FD raises no q_kink before), at least KINK_FLOOR}, over the log and,
    with `noise_margin` > 1, `noisier(log, noise_margin)`: since the first kink of a run opens an
    episode (crates/fd/src/latch/evidence.rs), a kink of the noise alone is a false alarm, and T_kink
    must hold at the noise the residual thresholds hold at (NOISE_MARGIN). Set on the log alone, T_kink let
    one of 20 runs of 600 s at noise x 2 on drawn plant 36 latch sensor 3 (super-twisting, 263.5 s,
    no residual raised)."""
    logs = [log] + ([noisier(log, noise_margin)] if noise_margin > 1.0 else [])
    n0 = int(round(t_settle / ident.TS))
    s = np.max([kink_statistic(lg.tau, lg.q_meas, fd_params)[n0:].max(axis=0) for lg in logs], axis=0)
    return {f"T_kink[{j + 1}]": float(max(margin * s[j], KINK_FLOOR)) for j in range(3)}


#: Seed of the added noise (the thresholds are a deterministic function of the log).
NOISE_SEED = 20261218
#: The super-twisting UIO's sampling refinements that `commission` turns on (FD parameters; law 1
#: only, the suboptimal law is unchanged by them): q_meas extrapolated between samples along qd_hat,
#: and a 30 Hz Butterworth on B z2 before the filter (12). On drawn +-20 % plants 6-8 they took the
#: super-twisting Delta tau_hat error on 0.2 x steps of joints 1, 2 from 3.7-15 % to 0.3-1.2 %; its
#: fault-free floor on joint 1 is 1.2-2.0 N.m over 600 s on plants 11-20, against 6-9 N.m before
#: (reports/st-refinements-c684ed4.md); ``--paper-sampling`` leaves them off. And n_hat at qd_hat plus z1 low-passed at
#: 0.5 Hz (st_velocity_cutoff): with q_meas held, a large fault biases qd_hat by the mean of z1, and n_hat's
#: Coulomb term at that velocity took 5 % off Delta tau_hat of a joint-3 step at rest; on tuning plants 1-5
#: the super-twisting error on the actuator steps went from at most 4.8 % to 0.5 % (at 0.2 Hz). The bias
#: follows the motion: on a MuJoCo Z1 (scripts/heldout_targets.py --seed 7000) 0.2 Hz lagged its 0.2-0.45 Hz
#: sines and left up to 6.5 % on 5 % steps, 0.5 Hz 2.1 % (reports/st-bias-6b071b0.md).
ST_SAMPLING = {"st_extrapolate_q": True, "st_chatter_cutoff": 30.0, "st_velocity_cutoff": 0.5}
#: The suboptimal UIO's refinement that `commission` turns on (law 2 only): a 15 Hz Butterworth on
#: B z2 before the filter (12). With q_meas held over the sample, the suboptimal z2 wanders on the
#: sensor noise near every velocity reversal (no sawtooth of qd Ts there to dither its switching).
#: On drawn plants 1-5 (the tuning draws) it took the law's fault-free max |dtau_hat_1| over 120 s
#: from 3.4-4.0 to 1.7-2.1 N.m at noise x 2, and from 2.5-2.9 to 1.6-2.1 N.m at noise x 1
#: (30 Hz: 2.8-3.4 and 2.1-2.3); it adds a group delay of 15 ms to the 156 ms of (12)
#: (reports/so-prefilter-3814250.md).
SO_SAMPLING = {"so_chatter_cutoff": 15.0}
#: Both laws' refinements: what the replays run with and the output holds.
SAMPLING = {**ST_SAMPLING, **SO_SAMPLING}
#: What `commission_chain` adds to ST_SAMPLING: the super-twisting UIO's Coulomb term at the
#: differentiator's velocity (the FD's st_coulomb_v_hat). On the chain Z1 (seed 14200) the
#: super-twisting Δτ̂ of 5 %-of-effort steps on joints 5 and 6 was 8.4 % and 5.4 % off over
#: the last second, where the joint dwelt near zero velocity; with it, at most 1.7 % over all
#: twelve steps (scripts/friction_refinements.py). The 3-link's commissioning keeps its held-out figures.
CHAIN_ST = {"st_coulomb_v_hat": True}


def sensor_noise(q_meas: np.ndarray) -> np.ndarray:
    """Per joint, the std of the white sensor noise of q_meas at 1 kHz: the third difference of
    white noise has variance 20 sigma^2, and the arm's own motion adds nothing measurable to it at
    1 kHz (its third difference is the jerk times Ts^3)."""
    return np.diff(np.asarray(q_meas, float), n=3, axis=0).std(axis=0) / np.sqrt(20.0)


def noisier(log: ident.Log, factor: float, seed: int = NOISE_SEED) -> ident.Log:
    """`log` with white noise added to q_meas so that its noise std is `factor` x the log's."""
    sigma = sensor_noise(log.q_meas) * np.sqrt(max(factor * factor - 1.0, 0.0))
    extra = np.random.default_rng(seed).standard_normal(log.q_meas.shape) * sigma
    return ident.Log(t=log.t, tau=log.tau, q_meas=log.q_meas + extra)


#: Default length of the recorded excitation [s].
DURATION = ident.EXCITATION_DURATION


def fd_start(fd_fmu: str, name: str) -> float:
    md = read_model_description(fd_fmu)
    return float(next(v.start for v in md.modelVariables if v.name == name))




def _unit(name: str, n: int = 3) -> dict:
    """FD start values (n joints) that make T_tau_eff - T_tau the filtered feature of coefficient
    `name`."""
    joints = range(1, n + 1)
    return {"threshold_mode": 2, **{f"T_tau[{i}]": T_PROBE for i in joints},
            **{f"{c}[{i}]": float(c == name) for c in LOAD_COEFFICIENTS for i in joints}}


def thresholds(fd_fmu: str, log: ident.Log, fd_params: dict, laws, margin: float = MARGIN, mode: int = 1,
               noise_margin: float = NOISE_MARGIN, headroom: float | None = None, probe_kink: bool = False,
               q_reversal: bool = False):
    """{law name: (max |dtau_hat|, max |rho|)} of the FD with `fd_params` replaying `log` (and, with
    `noise_margin` > 1, `noisier(log, noise_margin)`), and the thresholds over `laws` and both
    replays ({"T_tau[1]": ..., "T_q[3]": ...}, one per joint of the FD): T_q margin × the maxima of
    |rho|; with `mode` 1, T_tau margin × headroom × the maxima of |dtau_hat|; with `mode` 2, T_tau
    and the coefficients of threshold mode 2 from `configuration_fit` at margin × headroom.
    `headroom` None: the mode's own, FIXED_HEADROOM or CONFIGURATION_HEADROOM. `probe_kink`: the
    replays also run with T_kink = KINK_PROBE, so that the FD's kink_slope output carries the kink
    statistic of every sample (as `arm calibrate` reads it), and T_kink[j] = KINK_MARGIN x its
    largest |kink_slope_j| after t_settle over them, at least KINK_FLOOR, is added (the residuals
    do not depend on T_kink). `q_reversal`: T_q and c_q_rev from `reversal_fit` at margin x T_Q_HEADROOM per law (the
    replays carry the feature in T_q_eff, the residuals do not depend on T_q), the larger of
    each over the laws, instead of T_q = margin x max |rho|."""
    if headroom is None:
        headroom = CONFIGURATION_HEADROOM if mode == 2 else FIXED_HEADROOM
    n = joints(fd_fmu)
    t_settle = float(fd_params.get("t_settle", fd_start(fd_fmu, "t_settle")))
    logs = [log] + ([noisier(log, noise_margin)] if noise_margin > 1.0 else [])
    probe = {f"T_kink[{j}]": KINK_PROBE for j in range(1, n + 1)} if probe_kink else {}
    # The allowance needs the second-order differentiator's acceleration.
    q_reversal = q_reversal and int(fd_params.get("diff_order", fd_start(fd_fmu, "diff_order"))) == 2
    if q_reversal:
        probe.update({f"T_q[{j}]": T_PROBE for j in range(1, n + 1)})
        probe.update({f"c_q_rev[{j}]": 1.0 for j in range(1, n + 1)})
    maxima, dtau, feats, kink = {}, [], [], np.zeros(n)
    q_fits = []
    for law in laws:
        q_rho, q_feat = [], []
        for lg in logs:
            first = _unit(LOAD_COEFFICIENTS[0], n) if mode == 2 else {}
            run = replay(fd_fmu, lg.tau, lg.q_meas, {**fd_params, **first, **probe, "law": LAWS[law]})
            m = residual_maxima(run, t_settle)
            if mode == 1:
                m = (fixed_part(run, t_settle, [float(fd_params.get(f"T_tau[{j}]", fd_start(fd_fmu, f"T_tau[{j}]")))
                                                for j in range(1, n + 1)]), m[1])
            maxima[law] = m if law not in maxima else tuple(np.maximum(a, b) for a, b in zip(maxima[law], m))
            if probe_kink:
                kink = np.maximum(kink, kink_maxima(run, t_settle))
            if q_reversal:
                after = run.t > t_settle
                q_rho.append(rho_per_sample(run, after))
                q_feat.append(run.stack("T_q_eff")[after] - T_PROBE)
            if mode == 2:
                after = run.t > t_settle
                f = [run.stack("T_tau_eff")[after] - T_PROBE]
                for name in LOAD_COEFFICIENTS[1:]:
                    again = replay(fd_fmu, lg.tau, lg.q_meas, {**fd_params, **_unit(name, n), "law": LAWS[law]})
                    f.append(again.stack("T_tau_eff")[after] - T_PROBE)
                dtau.append(run.stack("dtau_hat")[after])
                feats.append(np.stack(f, axis=2))
        if q_reversal:
            q_fits.append(reversal_fit(np.vstack(q_rho), np.vstack(q_feat), margin * T_Q_HEADROOM))
    tau = np.max([m[0] for m in maxima.values()], axis=0)
    rho = np.max([m[1] for m in maxima.values()], axis=0)
    out = scaled(tau, rho, margin, headroom)
    if q_reversal:
        # A threshold at least each law's fitted one at every sample serves both laws.
        fit = np.max(q_fits, axis=0)
        for i in range(n):
            out[f"T_q[{i + 1}]"] = float(fit[i, 0])
            out[f"c_q_rev[{i + 1}]"] = float(fit[i, 1])
    if probe_kink:
        out.update(t_kink(kink))
    if mode == 2:
        fit = configuration_fit(np.vstack(dtau), np.vstack(feats), margin * headroom)
        out["threshold_mode"] = 2
        for i in range(n):
            out[f"T_tau[{i + 1}]"] = float(fit[i, 0])
            for k, name in enumerate(LOAD_COEFFICIENTS):
                out[f"{name}[{i + 1}]"] = float(fit[i, 1 + k])
    return maxima, out


def commission(log: ident.Log, fd_fmu: str, law: int | None = None, margin: float = MARGIN,
               data_sheet: dict | None = None, verbose: bool = False, mode: int = 1, actuator_observer: int = 1,
               noise_margin: float = NOISE_MARGIN, st_sampling: bool = True,
               headroom: float | None = None, so_sampling: bool = True):
    """(FD start values: the identified model and the thresholds, the Identification, the residual
    maxima per law). `law` 1 or 2: its thresholds and ``law`` in the output; None: both laws'
    larger. `mode` 1 (the default): fixed T_tau; 2 the thresholds of threshold mode 2
    (`thresholds`). `actuator_observer` 2: the thresholds of the momentum observer, and
    ``actuator_observer`` in the output. The residual thresholds hold up to `noise_margin` x the
    log's sensor noise (`thresholds`), and so does T_kink (`kink_thresholds`). `st_sampling`: the
    replays and the output use both laws' refinements SAMPLING; `so_sampling` False leaves the
    suboptimal one (SO_SAMPLING) out. `headroom`: the extra factor on the thresholds (None: the
    mode's own, FIXED_HEADROOM or CONFIGURATION_HEADROOM)."""
    if actuator_observer not in (1, 2):
        raise ValueError(f"actuator_observer = {actuator_observer!r}: 1 (UIO) or 2 (generalized momentum)")
    result = ident.identify(log, data_sheet, fd_fmu=fd_fmu)
    if verbose:
        print(result.summary())
    laws = [name for name, code in LAWS.items() if law is None or code == law]
    observer = {} if actuator_observer == 1 else {"actuator_observer": actuator_observer}
    sampling = {**ST_SAMPLING, **(SO_SAMPLING if so_sampling else {})} if st_sampling else {}
    maxima, limits = thresholds(fd_fmu, log, {**result.fd_params, **observer, **sampling}, laws, margin, mode,
                                noise_margin, headroom)
    t_settle = float(result.fd_params.get("t_settle", fd_start(fd_fmu, "t_settle")))
    out = {**result.fd_params, **limits, **kink_thresholds(log, t_settle, result.fd_params, noise_margin=noise_margin), **observer, **sampling}
    if law is not None:
        out["law"] = int(law)
    if verbose:
        fmt = lambda v, p: np.array2string(np.asarray(v), precision=p, floatmode="fixed")  # noqa: E731
        if observer:
            print("actuator observer 2 (generalized momentum): T_tau of its Δτ̂; T_q of the GOS")
        for name, (tau, rho) in maxima.items():
            print(f"{name:<15} fault-free max |dtau_hat| = {fmt(tau, 3)} N.m   max |rho| = {fmt(rho, 4)} rad/s2 "
                  f"(after t_settle, replaying the log" + (f" and with its noise x {noise_margin:g})" if noise_margin > 1 else ")"))
        h = headroom if headroom is not None else (CONFIGURATION_HEADROOM if mode == 2 else FIXED_HEADROOM)
        print(f"T_tau (x {margin} x headroom {h:g}) = {fmt([limits[f'T_tau[{i}]'] for i in (1, 2, 3)], 3)} N.m   "
              f"T_q (x {margin}) = {fmt([limits[f'T_q[{i}]'] for i in (1, 2, 3)], 4)} rad/s2"
              + ("" if law is not None else "   (the larger of the two laws)"))
        if mode == 2:
            for name in LOAD_COEFFICIENTS:
                print(f"threshold mode 2: {name} = {fmt([limits[f'{name}[{i}]'] for i in (1, 2, 3)], 4)}")
    return out, result, maxima


# -- the log against the FD FMU ------------------------------------------------------------------


def _column_list(names) -> str:
    """Column names with runs tau[1], ..., tau[k] written tau[1..k]."""
    import re

    out, i, names = [], 0, list(names)
    while i < len(names):
        m = re.fullmatch(r"(\w+)\[(\d+)\]", names[i])
        if m:
            j, k = i, int(m.group(2))
            while j + 1 < len(names) and names[j + 1] == f"{m.group(1)}[{k + j + 1 - i}]":
                j += 1
            if j > i + 1:
                out.append(f"{m.group(1)}[{k}..{k + j - i}]")
                i = j + 1
                continue
        out.append(names[i])
        i += 1
    return ", ".join(out)


def read_fd_log(path: str, fd_fmu: str) -> ident.Log:
    """The log at `path` for the FD FMU `fd_fmu` of N joints (its number of tau[j] inputs): its
    columns must be exactly time, tau[1..N], q_meas[1..N] (any order), every value a finite number.
    Refused otherwise (IdentificationError) with the FMU's N and the offending or missing columns
    named, a value by its line, row and column. The sampling and the length are then checked as
    by `identify.check_log`."""
    import csv

    n = joints(fd_fmu)
    want = ident.log_columns(n)
    fmu = os.path.basename(fd_fmu)
    try:
        f = open(path, newline="")
    except OSError as e:
        raise ident.IdentificationError(f"{path}: cannot read the log ({e.strerror})") from None
    with f:
        reader = csv.reader(f)
        header = [h.strip() for h in next(reader, [])]
        missing = [c for c in want if c not in header]
        extra = [c for c in header if c not in want]
        twice = sorted({c for c in header if header.count(c) > 1})
        if missing or extra or twice:
            what = "; ".join(x for x in (f"missing {_column_list(missing)}" if missing else "",
                                          f"unexpected {_column_list(extra)}" if extra else "",
                                          f"repeated {', '.join(twice)}" if twice else "") if x)
            raise ident.IdentificationError(
                f"{path}: the log's columns do not fit {fmu}, whose N = {n} joints need exactly the columns "
                f"{_column_list(want)}: {what}; the log has {_column_list(header) or 'no header'}")
        idx = [header.index(c) for c in want]
        rows = []
        for line, row in enumerate(reader, start=2):
            try:
                values = [float(row[i]) for i in idx]
            except (ValueError, IndexError):
                bad = next(c for c, i in zip(want, idx) if i >= len(row) or not _is_float(row[i]))
                raise ident.IdentificationError(f"{path}, line {line} (data row {line - 1}): not a number in column {bad}"
                                                f" ({row[header.index(bad)] if header.index(bad) < len(row) else 'missing'!r})") from None
            if not all(map(math.isfinite, values)):
                col = want[next(k for k, v in enumerate(values) if not math.isfinite(v))]
                raise ident.IdentificationError(
                    f"{path}, line {line} (data row {line - 1}): non-finite value {values[want.index(col)]} in column {col}: "
                    "commissioning needs a complete fault-free log")
            rows.append(values)
    data = np.array(rows, dtype=float).reshape(-1, len(want))
    return ident.check_log(ident.Log(t=data[:, 0], tau=data[:, 1:n + 1], q_meas=data[:, n + 1:]), path)


def _is_float(text: str) -> bool:
    try:
        float(text)
    except ValueError:
        return False
    return True


# -- any serial arm: the chain FD -----------------------------------------------------------------


def commission_chain(log: ident.Log, fd_fmu: str, law: int | None = None, margin: float = MARGIN,
                     data_sheet: dict | None = None, verbose: bool = False, mode: int = 1, actuator_observer: int = 1,
                     noise_margin: float = NOISE_MARGIN, st_sampling: bool = True, headroom: float | None = None,
                     so_sampling: bool = True, gains: dict | None = None, q_reversal: bool = True):
    """`commission` for a chain FD FMU (`cargo build-fmu --robot`, N joints): the model by
    `chain_identify.identify_chain` (the FMU's own robot, resources/robot.urdf and robot.toml, as
    the prior; `data_sheet` FD start values replace its values), then the thresholds from the log
    replayed through the FD with it (`thresholds`, both laws unless `law`, at the log's noise and
    `noise_margin` x it) and T_kink from the FD's own kink statistic over the same replays
    (`probe_kink`). `gains`: FD start values (the observer gains of `cargo build-fmu design --json`; default the FD FMU's own) used in
    the replays and written out. Returns (FD start values, ChainIdentification, residual maxima
    per law). `q_reversal` (default): T_q with its reversal allowance c_q_rev (`thresholds`); False:
    T_q fixed at margin x max |rho|."""
    from .chain_identify import identify_chain
    from .chain_regressor import read_fmu_chain

    if actuator_observer not in (1, 2):
        raise ValueError(f"actuator_observer = {actuator_observer!r}: 1 (UIO) or 2 (generalized momentum)")
    chain = read_fmu_chain(fd_fmu)
    if data_sheet:
        chain = chain.with_fd_params(data_sheet)
    result = identify_chain(log, chain)
    if verbose:
        print(result.summary())
    laws = [name for name, code in LAWS.items() if law is None or code == law]
    observer = {} if actuator_observer == 1 else {"actuator_observer": actuator_observer}
    sampling = {**ST_SAMPLING, **CHAIN_ST, **(SO_SAMPLING if so_sampling else {})} if st_sampling else {}
    extra = dict(gains or {})
    maxima, limits = thresholds(fd_fmu, log, {**extra, **result.fd_params, **observer, **sampling}, laws, margin, mode,
                                noise_margin, headroom, probe_kink=True, q_reversal=q_reversal)
    out = {**extra, **result.fd_params, **limits, **observer, **sampling}
    if law is not None:
        out["law"] = int(law)
    if verbose:
        n = chain.n
        fmt = lambda v, p: np.array2string(np.asarray(v), precision=p, floatmode="maxprec")  # noqa: E731
        for name, (tau, rho) in maxima.items():
            print(f"{name:<15} fault-free max |dtau_hat| = {fmt(tau, 3)} N.m   max |rho| = {fmt(rho, 4)} rad/s2")
        h = headroom if headroom is not None else (CONFIGURATION_HEADROOM if mode == 2 else FIXED_HEADROOM)
        t_q = f"fitted with c_q_rev at x {margin} x headroom {T_Q_HEADROOM:g}, rad/s2" if q_reversal else f"x {margin}, rad/s2"
        rows = (("T_tau", f"x {margin} x headroom {h:g}, N.m"), ("T_q", t_q))
        rows += (("c_q_rev", "per rad/s2 of |v'|"),) if q_reversal else ()
        for key, label in rows + (("T_kink", f"x {KINK_MARGIN:g}, rad"),):
            print(f"{key} ({label}) = {fmt([limits[f'{key}[{i}]'] for i in range(1, n + 1)], 4)}")
    return out, result, maxima


def unreadable_fmu(path: str) -> str | None:
    """Why the FMU `path` cannot be read (a missing file, not an FMU), or None."""
    if not os.path.isfile(path):
        return "no such FMU (build it with cargo build-fmu)"
    try:
        read_model_description(path)
    except Exception as e:  # noqa: BLE001 - FMPy raises several kinds for a file that is no FMU
        return f"not an FMU FMPy can read ({type(e).__name__}: {e})"
    return None


if __name__ == "__main__":
    from manipulator_fd.cli import main
    raise SystemExit(main(["commission", *sys.argv[1:]]))
