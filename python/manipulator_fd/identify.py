"""Identification of the arm's dynamic parameters from a fault-free log (commissioning, step 1).

    manipulator-fd identify LOG.csv [--out fd_params.json] [--report DIR] [--data-sheet P.json]

(``read_log``, ``identify``, ``write_report``; ``manipulator-fd identify --help`` lists the options;
``python -m manipulator_fd.identify`` is the same.)

LOG.csv: columns ``time``, ``tau[1]..tau[3]`` (the commanded torques) and ``q_meas[1]..q_meas[3]``
(the measured positions) at 1 kHz, as ``fmpy simulate --output-file`` writes them for
ManipulatorPlant.fmu (best with ``trajectory = 2``, its excitation); other columns are ignored.

Model: the planar 3R of the FD (crates/robot/src/planar3.rs), B(q) q̈ + C(q, q̇) q̇ + g(q) + Fv q̇
+ Fc tanh(q̇ / coulomb_velocity) = τ. With the link lengths l, gear ratios kr, gravity g and the
Coulomb smoothing velocity known from the data sheet it is linear in 14 base parameters,
τ = Y(q, q̇, q̈) β (BASE):

    K1 + r1   K1 = I1 + m1 lc1² + (m2 + m3) l1²,  r_i = kr_i² Jm_i   (only their sum enters B11)
    K2        I2 + m2 lc2² + m3 l2²
    K3        I3 + m3 lc3²
    r2, r3    reflected rotor inertias of joints 2, 3
    s1        m1 lc1 + (m2 + m3) l1   (first moments: gravity and, with l, the cosine terms of B)
    s2        m2 lc2 + m3 l2
    s3        m3 lc3
    Fv1..3, Fc1..3

B = [K1+r1 + K2 + K3 + 2(l1 s2 c2 + l1 s3 c23 + l2 s3 c3), ...], g = g (s1 cos θ1 + s2 cos θ2 + s3 cos θ3,
s2 cos θ2 + s3 cos θ3, s3 cos θ3): every other combination of m, lc, I, Jm is invisible in τ.

Method: q̇, q̈ by central differences of q̄ after a zero-phase 4th-order Butterworth low-pass
(``cutoff``, default 10 Hz; filtfilt has no lag), and τ through the same filter, so that both
sides of τ = Y β see the same linear filter. τ[k] is held over [t_k, t_k+1) by the 1 kHz
controller, so the torque the arm felt around t_k is taken as the mean of τ[k-1] and τ[k]. Why
10 Hz: at a velocity reversal the Coulomb term switches over ±coulomb_velocity within 10-20 ms,
and below 10 Hz the filtered τ and the tanh of the filtered q̇ disagree there; above, the noise of
q̈ grows (RMS fit error on joint 1 of a ±20 % plant, trajectory = 2: 0.69, 0.33, 0.34 N·m at 5, 10,
20 Hz). The first ``t_skip`` seconds (the start ramp and the filter's edge) and the
last 0.5 s are dropped, the rest decimated to 100 Hz (less correlated residuals). Least squares
on the rows scaled per joint by the residual std of a first fit (joint 1's torques are 100 times
joint 3's), then iteratively reweighted with Huber's weights (k = 1.345 robust std) so that the
samples at velocity reversals, where the tanh of a filtered q̇ is least accurate, weigh less.
Reported: the condition number of the weighted, column-scaled regressor, the standard deviation of
every base parameter (σ² (YᵀWY)⁻¹ from the weighted residual) and the RMS fit error per joint.
Refused (IdentificationError, exit code 2): missing columns, non-finite values, a sampling other
than uniform 1 kHz, less than MIN_DURATION (10) seconds, and non-exciting data: a condition number
above COND_MAX = 100 (measured on a ±20 % plant: trajectory = 2 3.3, trajectory = 1 6.5, joints 2
and 3 at rest 123, the arm at rest 9e5), or a base parameter whose standard deviation exceeds
REL_STD_MAX = 5 % of its value (trajectory = 2: at most 0.1 %).

Output: a physically consistent set of the FD FMU's own parameters with the same base parameters
(so the same B, C, g, friction): l, kr, g, coulomb_velocity from the data sheet; Jm1 from the data
sheet and I1 taking the rest of K1 + r1; Jm2, Jm3 from r2, r3; the masses from the data sheet where
that keeps lc_i in (0, l_i] and I_i at least 1 % of K_i, else the nearest (heavier) masses that do
(a heavier link with the same first moment has a smaller m lc², leaving more of K to I). A JSON
object ``{FD parameter name: value}``, usable unchanged as FD start values.
"""

from __future__ import annotations

import csv
import json
import math
import os
import sys
from dataclasses import dataclass, field

import numpy as np
from scipy import linalg, signal

from .fmu import dist_dir, start_values

#: Sampling period the FD (and this identification) expect [s].
TS = 1e-3
#: Names of the base parameters, the order of β.
BASE = ["K1+r1", "K2", "K3", "r2", "r3", "s1", "s2", "s3", "Fv1", "Fv2", "Fv3", "Fc1", "Fc2", "Fc3"]
BASE_UNITS = ["kg.m2"] * 5 + ["kg.m"] * 3 + ["N.m.s/rad"] * 3 + ["N.m"] * 3
#: The log's columns the identification reads.
COLUMNS = ["time"] + [f"tau[{i}]" for i in (1, 2, 3)] + [f"q_meas[{i}]" for i in (1, 2, 3)]
#: Shortest log accepted [s] (one period of the default excitation after the skipped start).
MIN_DURATION = 10.0
#: Default start skipped [s]: the plant's 1 s start ramp and the filter's edge.
T_SKIP = 1.5
#: Default length of a recorded excitation [s]: six periods of the plant's trajectory = 2.
EXCITATION_DURATION = 60.0
#: Default low-pass cut-off [Hz].
CUTOFF = 10.0
#: Fitted rate [Hz] after the filter.
FIT_RATE = 100.0
#: Refusal bounds: condition number of the weighted, column-scaled regressor, and the standard
#: deviation of a base parameter relative to its value.
COND_MAX = 100.0
REL_STD_MAX = 0.05
#: Smallest link inertia left to I_i when choosing the masses, as a fraction of K_i.
I_MIN_FRACTION = 0.01

#: The FD parameters the output sets (every parameter of its robot model).
MODEL_NAMES = [f"{n}[{i}]" for n in ("l", "lc", "m", "I", "Jm", "kr", "Fv", "Fc") for i in (1, 2, 3)] + [
    "coulomb_velocity", "g"]


def nominal_model(fd_fmu: str | None = None) -> dict[str, float]:
    """The data sheet: the 3-link FD FMU's start values of MODEL_NAMES, its nominal model (default
    ManipulatorFD.fmu of `fmu.dist_dir()`), read from the FMU, not copied. Known: l, kr, g,
    coulomb_velocity; m, Jm1 preferred where consistent; lc, I, Jm2, Jm3, Fv, Fc identified."""
    path = fd_fmu or str(dist_dir() / "ManipulatorFD.fmu")
    try:
        starts = start_values(path)
    except (OSError, ValueError) as e:
        raise IdentificationError(f"{path}: cannot read the FD's nominal model ({e}); build it with cargo build-fmu") \
            from None
    missing = [n for n in MODEL_NAMES if n not in starts]
    if missing:
        raise IdentificationError(f"{path}: not the 3-link FD (no {', '.join(missing[:3])})")
    return {n: starts[n] for n in MODEL_NAMES}


class IdentificationError(ValueError):
    """The log cannot give a trustworthy model; the message names the problem."""


def vec(values: dict, name: str) -> np.ndarray:
    """``vec(p, "m")`` is ``[p["m[1]"], p["m[2]"], p["m[3]"]]`` as an array."""
    return np.array([float(values[f"{name}[{i}]"]) for i in (1, 2, 3)])


# -- the model, linear in the base parameters ----------------------------------------------------


def base_parameters(p: dict) -> np.ndarray:
    """β (BASE) of a physical parameter set given by FD names."""
    l, lc, m, inertia, jm, kr = (vec(p, n) for n in ("l", "lc", "m", "I", "Jm", "kr"))
    r = kr**2 * jm
    k1 = inertia[0] + m[0] * lc[0] ** 2 + (m[1] + m[2]) * l[0] ** 2
    k2 = inertia[1] + m[1] * lc[1] ** 2 + m[2] * l[1] ** 2
    k3 = inertia[2] + m[2] * lc[2] ** 2
    s = [m[0] * lc[0] + (m[1] + m[2]) * l[0], m[1] * lc[1] + m[2] * l[1], m[2] * lc[2]]
    return np.array([k1 + r[0], k2, k3, r[1], r[2], *s, *vec(p, "Fv"), *vec(p, "Fc")])


def _coriolis(h2, h23, h3, qd):
    """C(q, q̇) q̇ of B's cosine terms with coefficients (h2, h23, h3) = (p2 sin q2, p23 sin(q2 + q3),
    p3 sin q3), the Christoffel symbols of B = ... + p2 cos q2 (...) (crates/robot/src/planar3.rs)."""
    a, b, c = qd[:, 0], qd[:, 1], qd[:, 2]
    u = (-(2 * (h2 + h23) * a + (h2 + h23) * b + h23 * c), -(h2 + h23) * a, -h23 * a)
    v = (-(2 * (h23 + h3) * a + (h23 + 2 * h3) * b + (h23 + h3) * c),
         -((h23 + 2 * h3) * a + 2 * h3 * b + h3 * c), -((h23 + h3) * a + h3 * b))
    qu = a * u[0] + b * u[1] + c * u[2]
    qv = a * v[0] + b * v[1] + c * v[2]
    return np.stack([u[0] * b + v[0] * c, u[1] * b + v[1] * c - 0.5 * qu, u[2] * b + v[2] * c - 0.5 * qv], axis=1)


def regressor(q, qd, qdd, l, g, coulomb_velocity) -> np.ndarray:
    """Y of τ = Y β for samples q, q̇, q̈ of shape (n, 3): shape (n, 3, 14), columns as BASE."""
    q, qd, qdd = (np.atleast_2d(np.asarray(x, dtype=float)) for x in (q, qd, qdd))
    n = q.shape[0]
    z = np.zeros(n)
    x1, x2, x3 = qdd[:, 0], qdd[:, 1], qdd[:, 2]
    q23 = q[:, 1] + q[:, 2]
    c2, c3, c23 = np.cos(q[:, 1]), np.cos(q[:, 2]), np.cos(q23)
    ct = np.cos(np.cumsum(q, axis=1))  # cos θ_i, θ_i = q1 + ... + q_i
    Y = np.zeros((n, 3, len(BASE)))
    # Constant parts of B: K1 + r1 in B11; K2 in B11, B12, B22; K3 in every entry; r2, r3 on the
    # diagonal.
    Y[:, :, 0] = np.stack([x1, z, z], 1)
    Y[:, :, 1] = np.stack([x1 + x2, x1 + x2, z], 1)
    Y[:, :, 2] = np.stack([x1 + x2 + x3] * 3, 1)
    Y[:, :, 3] = np.stack([z, x2, z], 1)
    Y[:, :, 4] = np.stack([z, z, x3], 1)
    Y[:, :, 5] = g * np.stack([ct[:, 0], z, z], 1)
    # s2 through p2 = l1 s2 (cos q2 in B11 twice, B12 once) and gravity.
    in2 = np.stack([2 * c2 * x1 + c2 * x2, c2 * x1, z], 1)
    Y[:, :, 6] = l[0] * (in2 + _coriolis(np.sin(q[:, 1]), z, z, qd)) + g * np.stack([ct[:, 1], ct[:, 1], z], 1)
    # s3 through p23 = l1 s3 (cos(q2 + q3)) and p3 = l2 s3 (cos q3), and gravity.
    in23 = np.stack([2 * c23 * x1 + c23 * (x2 + x3), c23 * x1, c23 * x1], 1)
    in3 = np.stack([2 * c3 * (x1 + x2) + c3 * x3, 2 * c3 * (x1 + x2) + c3 * x3, c3 * (x1 + x2)], 1)
    Y[:, :, 7] = (l[0] * (in23 + _coriolis(z, np.sin(q23), z, qd)) + l[1] * (in3 + _coriolis(z, z, np.sin(q[:, 2]), qd))
                  + g * np.stack([ct[:, 2]] * 3, 1))
    for i in range(3):
        Y[:, i, 8 + i] = qd[:, i]
        Y[:, i, 11 + i] = np.tanh(qd[:, i] / coulomb_velocity)
    return Y


# -- the log --------------------------------------------------------------------------------------


@dataclass
class Log:
    """A fault-free log at 1 kHz: time [s], tau (n, 3) [N.m], q_meas (n, 3) [rad]."""

    t: np.ndarray
    tau: np.ndarray
    q_meas: np.ndarray


def read_log(path: str) -> Log:
    """The columns COLUMNS of a CSV log (quoted or bare header names), checked by check_log."""
    try:
        f = open(path, newline="")
    except OSError as e:
        raise IdentificationError(f"{path}: cannot read the log ({e.strerror})") from None
    with f:
        reader = csv.reader(f)
        header = [h.strip() for h in next(reader, [])]
        missing = [c for c in COLUMNS if c not in header]
        if missing:
            raise IdentificationError(f"{path}: missing column(s) {', '.join(missing)} (needs {', '.join(COLUMNS)})")
        idx = [header.index(c) for c in COLUMNS]
        rows = []
        for line, row in enumerate(reader, start=2):
            try:
                rows.append([float(row[i]) for i in idx])
            except (ValueError, IndexError):
                raise IdentificationError(f"{path}, line {line}: not a number in the columns {', '.join(COLUMNS)}") from None
    data = np.array(rows, dtype=float).reshape(-1, len(COLUMNS))
    return check_log(Log(t=data[:, 0], tau=data[:, 1:4], q_meas=data[:, 4:7]), path)


def check_log(log: Log, what: str = "log") -> Log:
    """Refuse non-finite values, a sampling other than uniform 1 kHz, and a log too short."""
    for name, x in (("time", log.t[:, None]), ("tau", log.tau), ("q_meas", log.q_meas)):
        bad = ~np.isfinite(x)
        if bad.any():
            k, j = np.argwhere(bad)[0]
            col = name if name == "time" else f"{name}[{j + 1}]"
            at = f"t = {log.t[k]:g} s" if np.isfinite(log.t[k]) else f"row {k + 1}"
            raise IdentificationError(f"{what}: non-finite value {x[k, j]} in column {col} at {at} "
                                      f"({int(bad.sum())} in all): the identification needs a complete fault-free log")
    duration = float(log.t[-1] - log.t[0]) if log.t.size else 0.0
    if log.t.size < 2 or duration < MIN_DURATION:
        raise IdentificationError(f"{what}: too short, {duration:.3f} s; at least {MIN_DURATION:g} s of fault-free data are "
                                  "needed (60 s of the plant's trajectory = 2 recommended)")
    dt = np.diff(log.t)
    if np.abs(dt - TS).max() > 1e-6:
        k = int(np.argmax(np.abs(dt - TS)))
        raise IdentificationError(f"{what}: the sampling is not uniform 1 kHz: time step {dt[k]:.6g} s at t = {log.t[k]:g} s "
                                  f"(median {np.median(dt):.6g} s); record at 1 ms (fmpy simulate --output-interval 1e-3)")
    return log


# -- the fit --------------------------------------------------------------------------------------


@dataclass
class Identification:
    """The result: base parameters with their standard deviations, the fit, and the FD set."""

    base: np.ndarray
    std: np.ndarray
    cond: float
    rms: np.ndarray
    fd_params: dict
    cutoff: float
    n_samples: int
    t: np.ndarray = field(repr=False)
    tau_measured: np.ndarray = field(repr=False)
    tau_predicted: np.ndarray = field(repr=False)
    notes: list = field(default_factory=list)

    def summary(self) -> str:
        lines = [f"{self.n_samples} samples at {FIT_RATE:g} Hz, low-pass {self.cutoff:g} Hz; "
                 f"condition number {self.cond:.2f} (weighted, column-scaled)",
                 f"{'base parameter':<14} {'value':>12} {'std':>11} {'rel. std':>9}"]
        for name, unit, b, s in zip(BASE, BASE_UNITS, self.base, self.std):
            lines.append(f"{name:<14} {b:>12.5g} {s:>11.2g} {100 * s / abs(b):>8.3f}%  {unit}")
        lines.append("RMS fit error per joint: " + ", ".join(f"{r:.3g}" for r in self.rms) + " N.m")
        lines += self.notes
        return "\n".join(lines)


def _filtered(log: Log, cutoff: float):
    """Zero-phase low-pass of q̄ and τ, and q̇, q̈ by central differences of the filtered q̄."""
    sos = signal.butter(4, cutoff, fs=1.0 / TS, output="sos")
    q = signal.sosfiltfilt(sos, log.q_meas, axis=0)
    # τ[k] is held over [t_k, t_k+1) (zero-order hold of the 1 kHz controller): the torque the arm
    # felt around t_k is the mean of τ[k-1] and τ[k]. Unshifted, the half-sample lag biases Fv1 by
    # about -0.6 % (the gravity torque's rate correlates with q̇).
    held = np.vstack([log.tau[:1], 0.5 * (log.tau[1:] + log.tau[:-1])])
    tau = signal.sosfiltfilt(sos, held, axis=0)
    qd = np.gradient(q, TS, axis=0)
    qdd = np.gradient(qd, TS, axis=0)
    return q, qd, qdd, tau


def _weighted_fit(A, y, joint, driver=None):
    """Per-joint scaled, Huber-reweighted least squares of y = A β (`joint`: the joint 0..N-1 of
    each row). Returns β, its covariance and the condition number of the weighted, column-scaled
    A. `driver`: scipy.linalg.lstsq's lapack_driver (None: its default, gelsd)."""
    beta, *_ = linalg.lstsq(A, y, lapack_driver=driver)
    sigma = np.array([np.std((y - A @ beta)[joint == j]) for j in range(int(joint.max()) + 1)])
    if not np.all(sigma > 0):
        raise IdentificationError("the torques are fitted exactly: not a measured log")
    scale = 1.0 / sigma[joint]
    w = np.ones_like(y)
    for _ in range(30):
        sw = scale * np.sqrt(w)
        beta_new, *_ = linalg.lstsq(A * sw[:, None], y * sw, lapack_driver=driver)
        r = (y - A @ beta_new) * scale
        s = 1.4826 * np.median(np.abs(r - np.median(r)))  # robust std of the scaled residual
        k = 1.345 * s
        w = np.minimum(1.0, k / np.maximum(np.abs(r), 1e-300))
        done = np.allclose(beta_new, beta, rtol=1e-9, atol=0)
        beta = beta_new
        if done:
            break
    Aw = A * (scale * np.sqrt(w))[:, None]
    rw = (y - A @ beta) * scale * np.sqrt(w)
    dof = max(len(y) - A.shape[1], 1)
    cov = (rw @ rw / dof) * linalg.pinv(Aw.T @ Aw)
    norms = np.linalg.norm(Aw, axis=0)
    cond = float(np.linalg.cond(Aw / np.where(norms > 0, norms, 1.0))) if np.all(norms > 0) else math.inf
    return beta, cov, cond


def identify(log: Log, data_sheet: dict | None = None, cutoff: float = CUTOFF, t_skip: float = T_SKIP,
             fd_fmu: str | None = None) -> Identification:
    """Base parameters from a fault-free log and the FD parameter set that has them; `data_sheet`
    replaces values of the nominal model of `fd_fmu` (`nominal_model`)."""
    sheet = {**nominal_model(fd_fmu), **(data_sheet or {})}
    log = check_log(log)
    if log.t[-1] - log.t[0] - t_skip - 0.5 < MIN_DURATION:
        raise IdentificationError(f"log too short: {log.t[-1] - log.t[0]:.3f} s, of which {t_skip:g} s at the start and 0.5 s "
                                  f"at the end are skipped; at least {MIN_DURATION:g} s must remain")
    l, g, vc = vec(sheet, "l"), float(sheet["g"]), float(sheet["coulomb_velocity"])
    q, qd, qdd, tau = _filtered(log, cutoff)
    keep = (log.t >= log.t[0] + t_skip) & (log.t <= log.t[-1] - 0.5)
    step = int(round(1.0 / (FIT_RATE * TS)))
    fit_idx = np.nonzero(keep)[0][::step]
    Y = regressor(q[fit_idx], qd[fit_idx], qdd[fit_idx], l, g, vc)
    A = Y.reshape(-1, len(BASE))
    y = tau[fit_idx].reshape(-1)
    joint = np.tile(np.arange(3), len(fit_idx))
    beta, cov, cond = _weighted_fit(A, y, joint)
    std = np.sqrt(np.clip(np.diag(cov), 0, None))
    if not math.isfinite(cond) or cond > COND_MAX:
        raise IdentificationError(f"the log does not excite the base parameters: condition number {cond:.3g} of the regressor "
                                  f"above {COND_MAX:g}; record the plant's trajectory = 2 (or move every joint over its range)")
    rel = std / np.maximum(np.abs(beta), 1e-300)
    weak = [f"{BASE[k]} = {beta[k]:.4g} +- {std[k]:.2g} ({100 * rel[k]:.1f} %)" for k in np.nonzero(rel > REL_STD_MAX)[0]]
    if weak:
        raise IdentificationError("the log does not excite the base parameters: standard deviation above "
                                  f"{100 * REL_STD_MAX:g} % of the value for {'; '.join(weak)}; record the plant's trajectory = 2")
    notes: list[str] = []
    fd = physical_set(beta, std, sheet, notes)
    # The fit over every kept sample at 1 kHz, for the RMS and the report.
    Yk = regressor(q[keep], qd[keep], qdd[keep], l, g, vc)
    pred = Yk @ beta
    rms = np.sqrt(np.mean((tau[keep] - pred) ** 2, axis=0))
    return Identification(base=beta, std=std, cond=cond, rms=rms, fd_params=fd, cutoff=cutoff, n_samples=len(fit_idx),
                          t=log.t[keep], tau_measured=tau[keep], tau_predicted=pred, notes=notes)


# -- back to a physical parameter set ------------------------------------------------------------


def _nonnegative(name: str, value: float, std: float, notes: list) -> float:
    """A parameter that must be >= 0: a negative value within 3 std of 0 is set to 0 (noted)."""
    if value >= 0:
        return value
    if value > -3 * std:
        notes.append(f"{name} identified as {value:.3g} +- {std:.2g}, set to 0")
        return 0.0
    raise IdentificationError(f"no physically consistent parameter set: {name} = {value:.4g} +- {std:.2g} is negative")


def _link(i: int, moment: float, k: float, l: float, m_sheet: float) -> tuple[float, float, float]:
    """(m, lc, I) of link i with first moment m lc = `moment` and K = I + m lc² = `k`: the data
    sheet's mass if it keeps lc in (0, l] and I >= I_MIN_FRACTION K, else the smallest mass above
    it that does (lc = moment / m, m lc² = moment² / m decrease with m)."""
    if moment <= 0:
        raise IdentificationError(f"no physically consistent parameter set: the first moment m{i} lc{i} = {moment:.4g} kg.m of "
                                  f"link {i} is not positive")
    if k <= 0:
        raise IdentificationError(f"no physically consistent parameter set: K{i} = I{i} + m{i} lc{i}^2 = {k:.4g} kg.m2 of link "
                                  f"{i} is not positive")
    m_min = max(moment / l, moment**2 / ((1 - I_MIN_FRACTION) * k))
    m = max(m_sheet, m_min)
    if m > 1e4:
        raise IdentificationError(f"no physically consistent parameter set: link {i} would need a mass of {m:.3g} kg")
    lc = moment / m
    return m, lc, k - m * lc**2


def physical_set(beta: np.ndarray, std: np.ndarray, sheet: dict, notes: list | None = None) -> dict:
    """FD parameters (MODEL_NAMES) with base parameters β, l, kr, g, coulomb_velocity of the data
    sheet; links from the tip (link 3's mass enters links 2 and 1) to the base."""
    notes = [] if notes is None else notes
    l, kr, m_sheet = vec(sheet, "l"), vec(sheet, "kr"), vec(sheet, "m")
    k1r1, k2, k3, r2, r3, s1, s2, s3 = beta[:8]
    r2 = _nonnegative("r2", r2, std[3], notes)
    r3 = _nonnegative("r3", r3, std[4], notes)
    m3, lc3, i3 = _link(3, s3, k3, l[2], m_sheet[2])
    m2, lc2, i2 = _link(2, s2 - m3 * l[1], k2 - m3 * l[1] ** 2, l[1], m_sheet[1])
    # K1 and r1 = kr1² Jm1 enter B(q) only as their sum (joint 1 carries the whole arm's inertia
    # about the same axis): Jm1 of the data sheet splits it, unless that leaves link 1 less than
    # the smallest K1 consistent with its data-sheet mass; then r1 takes the rest, which
    # changes nothing in the FD's dynamics.
    jm1 = float(sheet["Jm[1]"])
    s1_link = s1 - (m2 + m3) * l[0]
    k1_link = k1r1 - kr[0] ** 2 * jm1 - (m2 + m3) * l[0] ** 2
    k1_min = s1_link**2 / ((1 - I_MIN_FRACTION) * m_sheet[0]) if s1_link > 0 else 0.0
    r1_rest = k1r1 - (m2 + m3) * l[0] ** 2 - k1_min
    if k1_link < k1_min and r1_rest > 0:
        notes.append(f"Jm[1] = {r1_rest / kr[0] ** 2:.4g} kg.m2 instead of the data sheet's {jm1:g} (K1 + kr1^2 Jm1 is "
                     f"identified as a sum; the data sheet's Jm1 left link 1 no consistent K1)")
        jm1, k1_link = r1_rest / kr[0] ** 2, k1_min
    m1, lc1, i1 = _link(1, s1_link, k1_link, l[0], m_sheet[0])
    for i, (m, ms) in enumerate(((m1, m_sheet[0]), (m2, m_sheet[1]), (m3, m_sheet[2]))):
        if m != ms:
            notes.append(f"m[{i + 1}] = {m:.4g} kg instead of the data sheet's {ms:g} kg (lc <= l and I > 0 need it)")
    out = {}
    for name, values in (("l", l), ("lc", (lc1, lc2, lc3)), ("m", (m1, m2, m3)), ("I", (i1, i2, i3)),
                         ("Jm", (jm1, r2 / kr[1] ** 2, r3 / kr[2] ** 2)), ("kr", kr),
                         ("Fv", [_nonnegative(f"Fv{i + 1}", beta[8 + i], std[8 + i], notes) for i in range(3)]),
                         ("Fc", [_nonnegative(f"Fc{i + 1}", beta[11 + i], std[11 + i], notes) for i in range(3)])):
        for i in range(3):
            out[f"{name}[{i + 1}]"] = float(values[i])
    out["coulomb_velocity"] = float(sheet["coulomb_velocity"])
    out["g"] = float(sheet["g"])
    return out


# -- logs to identify from ------------------------------------------------------------------------


#: Plant parameters a drawn plant changes, and the spread of the draw.
DRAWN = ("m", "lc", "I", "Jm", "Fv", "Fc")
SPREAD = 0.2


def drawn_plant(seed: int, spread: float = SPREAD, fd_fmu: str | None = None) -> dict:
    """Plant start values whose m, lc, I, Jm, Fv, Fc are each the FD's nominal value
    (`nominal_model(fd_fmu)`) times an independent uniform draw in [1 - spread, 1 + spread]
    (numpy default_rng(seed))."""
    rng = np.random.default_rng(seed)
    nominal = nominal_model(fd_fmu)
    return {f"{name}[{i}]": nominal[f"{name}[{i}]"] * float(rng.uniform(1 - spread, 1 + spread))
            for name in DRAWN for i in (1, 2, 3)}


def log_columns(n: int = 3) -> list[str]:
    """The columns of a log of n joints: time, tau[1..n], q_meas[1..n] (COLUMNS for n = 3)."""
    return ["time"] + [f"tau[{i}]" for i in range(1, n + 1)] + [f"q_meas[{i}]" for i in range(1, n + 1)]


def record_excitation(plant_fmu: str, path: str, plant_params: dict | None = None, duration: float = EXCITATION_DURATION,
                      noise_scale: float = 1.0) -> str:
    """Run the plant alone on trajectory = 2 and write time, tau[1..N], q_meas[1..N] at 1 kHz to
    the CSV `path` (the format of ``fmpy simulate --output-file``); N is the plant's (3 for
    ManipulatorPlant.fmu, the arm's for a chain plant)."""
    from fmpy import read_model_description, simulate_fmu
    from fmpy.util import write_csv

    params = dict(plant_params or {})
    md = read_model_description(plant_fmu)
    start = {v.name: v.start for v in md.modelVariables}
    n = 0
    while f"tau[{n + 1}]" in start:
        n += 1
    for i in range(1, n + 1):
        name = f"noise_std[{i}]"
        params[name] = noise_scale * float(params.get(name, start[name]))
    params["trajectory"] = 2
    result = simulate_fmu(plant_fmu, stop_time=duration, step_size=TS, output_interval=TS,
                          start_values=params, output=log_columns(n)[1:])
    write_csv(path, result)
    return path


# -- report ---------------------------------------------------------------------------------------


def write_report(ident: Identification, directory: str) -> list[str]:
    """DIR/torque_fit.png (measured vs predicted τ per joint, with the RMS) and
    DIR/identification.txt (the summary). Returns the paths."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    os.makedirs(directory, exist_ok=True)
    n = ident.tau_measured.shape[1]  # 3, or a chain's N (chain_identify.ChainIdentification)
    fig, axes = plt.subplots(n, 1, figsize=(9, max(8.0, 2.2 * n)), sharex=True)
    for j, ax in enumerate(axes):
        ax.plot(ident.t, ident.tau_measured[:, j], "k", lw=1.0, label="measured (filtered)")
        ax.plot(ident.t, ident.tau_predicted[:, j], "C1--", lw=0.9, label=r"predicted $Y\hat\beta$")
        ax.set_ylabel(f"tau[{j + 1}] [N m]")
        ax.set_title(f"joint {j + 1}: RMS error {ident.rms[j]:.3g} N m", fontsize=9)
        ax.grid(alpha=0.3)
        # The error is two orders below the torque: its own axis.
        ax2 = ax.twinx()
        ax2.plot(ident.t, ident.tau_measured[:, j] - ident.tau_predicted[:, j], "C3", lw=0.5, label="error (right axis)")
        ax2.set_ylabel("error [N m]", color="C3")
        ax2.tick_params(axis="y", colors="C3")
        if j == 0:
            lines = ax.get_lines() + ax2.get_lines()
            ax.legend(lines, [x.get_label() for x in lines], loc="upper right", fontsize=8)
    axes[-1].set_xlabel("t [s]")
    fig.suptitle(f"Identification: condition number {ident.cond:.2f}, low-pass {ident.cutoff:g} Hz")
    fig.tight_layout()
    png = os.path.join(directory, "torque_fit.png")
    fig.savefig(png, dpi=110)
    plt.close(fig)
    txt = os.path.join(directory, "identification.txt")
    with open(txt, "w") as f:
        f.write(ident.summary() + "\n")
    return [png, txt]


def load_json(path: str) -> dict:
    with open(path) as f:
        return json.load(f)


if __name__ == "__main__":
    from manipulator_fd.cli import main
    raise SystemExit(main(["identify", *sys.argv[1:]]))
