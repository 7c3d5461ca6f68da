"""An independent NumPy implementation of the FD block of Fig. 1 of the paper (ManipulatorFD).

Written from the paper (Sections III-V) and the FD FMU's documentation (fmus/fd/src/fmu_doc.md: the
readings of the paper and the discretisation), not from the Rust code. It serves as the oracle of
tests/python/test_oracle.py and as the baseline of scripts/bench.

The model (3): f(tau, q, qd) = B(q)^-1 (tau - n(q, qd)), n = C(q, qd) qd + g(q) + F_v qd
+ F_c tanh(qd / v_c), for the 3-link planar arm in a vertical plane (gravity along -y, q1
absolute from the horizontal, q2, q3 relative). B is built from the link Jacobians,
B = sum_i m_i J_P,i^T J_P,i + I_i J_O,i^T J_O,i + diag(kr^2 Jm); C q_dot from the Christoffel
symbols of the first kind of B, with dB/dq_k from the second derivatives of the link positions;
g = dU/dq. Nothing here shares a formula with crates/robot (which expands B in cosines).

Discrete-time choices (fmus/fd/src/fmu_doc.md's documented discretisation):

* every observer, the differentiator and the suboptimal integrators use explicit Euler on the
  internal step h, with tau and q_bar held over the 1 ms sample, Ts / h steps per sample;
* the laws are evaluated at the start of each step from the errors at that instant; the
  suboptimal z2 (rho) applied over a step is the integrator's value at its start;
* the velocity of q_bar comes from a Levant differentiator (order 1 or 2), whose output used in
  a step is z1 at the start of that step;
* the peak detector takes sigma''_M = sigma_{k-1} when the sampled sigma'' changes direction
  (a plateau neither turns nor hides a turn), starting from sigma''(0) = 0 (the observers start
  at chi1 = q_bar(0), chi2 = 0 and the differentiator at z1 = 0, so e1 = e2 = 0 at t = 0); it
  samples sigma'' once per 1 ms sample, at the sample's first step (when q_bar is new), while
  the switching function uses sigma'' at every step;
* the suboptimal injection is saturated at +-z_max;
* the filter (12) is y[k] = b x[k] + a (y[k-1] + ... + y[k-5]) at Ts = 1 ms, fed with the mean
  over the sample's steps of B(q_bar) z2 (for (14)) and of rho^(i) (for (19)-(20));
* residuals are 0 until t_settle (the first ceil(t_settle / Ts) - 1 samples), then
  r_tau,i = |dtau_hat_i| > T_tau_eff,i and r_q,i = Table I's column i with (19)-(20);
* T_tau_eff = T_tau (threshold_mode 1) or T_tau + F*(c_g |g(q_bar)| + c_b |B(q_bar) a_hat| +
  T_rev exp(-|v_hat| / v_rev)) (threshold_mode 2), the bound's mean over the sample's steps
  filtered by (12) like dtau_hat, with a_hat the differentiator's z2 after the step and v_hat the
  velocity the step used.

The GOS observers use the model at their own estimate (15), their own component i with the
local PD (18), rho_i^(i) = Kp e_i + Kd e_dot_i, and the chosen law on the others (16)/(17):
super-twisting on the position error e_j, suboptimal on sigma = e_dot_j + beta e_j integrating
rho_dot (readings 4, 5). e_dot = v_hat - chi2 with v_hat from the differentiator.

With actuator_observer = 2 the generalized-momentum observer of De Luca and Mattone (beyond the
paper, the contract of issue 14) takes the UIO's place, written from the contract,
not from the Rust code: p = B(q) qd, r = K_O [p - p(0) - int (tau + C^T qd - g - F(qd) + r) ds],
r' = K_O (dtau - r) for the exact model. C^T(q, qd) qd is built from the same dB/dq as C qd:
(C^T qd)_j = 1/2 qd^T (dB/dq_j) qd. On each internal step, with v_hat the differentiator's
velocity of the step: p = B(q_bar) v_hat, beta = g(q_bar) + F(v_hat) - C^T(q_bar, v_hat) v_hat;
the first step stores p, beta, tau and leaves r = 0; every later one takes u = (p - p_prev) / h
- tau_prev + (beta + beta_prev) / 2 (tau zero-order held: the tau of a step acts over the coming
one; beta by the trapezoid) and r <- a r + (1 - a) u, a = exp(-K_O h). dtau_hat is the sample's
mean of r (r after each step), through the filter (12) when momentum_filter is true; (13) and
threshold mode 2 as above (B(q_bar), g(q_bar)). The UIO does not run: q_hat = q_bar, qd_hat =
v_hat of the last step. The GOS is unchanged.

The super-twisting refinements (law 1, UIO only; beyond the paper, fmus/fd/src/fmu_doc.md): with
st_extrapolate_q the UIO's position error at step s of a sample is q_bar + chi2_0 s h - chi1, where
chi2_0 is the UIO's chi2 at the sample's first step (the model stays evaluated at q_bar); with
st_chatter_cutoff = f_c > 0 the sample mean of B(q_bar) z2 goes through a second-order
Butterworth low-pass at f_c (SciPy's design at fs = 1 kHz, direct form) before the filter (12);
with st_velocity_cutoff = f_v > 0 the UIO's model is evaluated at chi2 + z1_bar instead of chi2,
z1_bar the UIO's z1 through a first-order low-pass z1_bar <- z1_bar + (1 - exp(-2 pi f_v h))
(z1 - z1_bar), updated on each step after the model was evaluated with the previous z1_bar,
from t_settle on (0 before).
With law 2 all three are ignored, and so_chatter_cutoff = f_c > 0 puts the same low-pass there (the
suboptimal refinement; law 1 ignores it).
With st_coulomb_v_hat (law 1, UIO only) the UIO's Coulomb term is F_c tanh(v_hat / v_c) of the
step's v_hat, the rest of its model at chi2 (+ z1_bar). With c_q_rev > 0 (any law) the GOS
thresholds are T_q_eff = T_q + F*(c_q_rev |a_hat| exp(-|v_hat| / v_rev)), the allowance's mean
over the sample's steps filtered by (12), a_hat the differentiator's z2 after the step.

The four model evaluations of a step (UIO at (q_bar, chi2) or the momentum observer at
(q_bar, v_hat), GOS i at (chi1^(i), chi2^(i))) are done as one batch of shape (4, 3).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.signal import butter

TS = 1e-3
N = 3

SUPER_TWISTING = 1
SUBOPTIMAL = 2


@dataclass
class Params:
    """The FD parameters, under their FMU variable names (vectors as arrays of 3)."""

    law: int
    internal_step: float
    l: np.ndarray
    lc: np.ndarray
    m: np.ndarray
    I: np.ndarray  # noqa: E741 (the FMU's name)
    Jm: np.ndarray
    kr: np.ndarray
    Fv: np.ndarray
    Fc: np.ndarray
    coulomb_velocity: float
    g: float
    lambda_: np.ndarray
    alpha: np.ndarray
    U_M: np.ndarray
    alpha_star: float
    beta: float
    z_max: np.ndarray
    Kp: float
    Kd: float
    diff_order: int
    diff_L: float
    filter_a: float
    filter_b: float
    T_tau: np.ndarray
    T_q: np.ndarray
    t_settle: float
    threshold_mode: int
    c_g: np.ndarray
    c_b: np.ndarray
    T_rev: np.ndarray
    v_rev: float
    actuator_observer: int
    K_O: np.ndarray
    momentum_filter: bool
    st_extrapolate_q: bool
    st_chatter_cutoff: float
    so_chatter_cutoff: float
    st_velocity_cutoff: float
    st_coulomb_v_hat: bool
    c_q_rev: np.ndarray

    VECTORS = ("l", "lc", "m", "I", "Jm", "kr", "Fv", "Fc", "lambda", "alpha", "U_M", "z_max", "T_tau", "T_q", "c_g", "c_b",
               "T_rev", "K_O", "c_q_rev")
    SCALARS = ("internal_step", "coulomb_velocity", "g", "alpha_star", "beta", "Kp", "Kd", "diff_L",
               "filter_a", "filter_b", "t_settle", "v_rev", "st_chatter_cutoff", "so_chatter_cutoff",
               "st_velocity_cutoff")
    INTEGERS = ("law", "diff_order", "threshold_mode", "actuator_observer")
    BOOLEANS = ("momentum_filter", "st_extrapolate_q", "st_coulomb_v_hat")

    @classmethod
    def from_values(cls, values: dict) -> "Params":
        """From a name -> value map with the FMU's variable names (`l[1]`, `lambda[2]`, ...)."""
        kw = {}
        for name in cls.VECTORS:
            kw["lambda_" if name == "lambda" else name] = np.array(
                [float(values[f"{name}[{i}]"]) for i in range(1, N + 1)])
        for name in cls.SCALARS:
            kw[name] = float(values[name])
        for name in cls.INTEGERS:
            kw[name] = int(values[name])
        for name in cls.BOOLEANS:
            # A modelDescription start value is the string "true" / "false".
            value = values[name]
            kw[name] = value.strip() == "true" if isinstance(value, str) else bool(value)
        return cls(**kw)

    @classmethod
    def from_model_description(cls, md, overrides: dict | None = None) -> "Params":
        """The FMU's defaults: the start values of its modelDescription, then `overrides`."""
        values = {v.name: v.start for v in md.modelVariables if v.start is not None}
        values.update(overrides or {})
        return cls.from_values(values)


class Arm:
    """The nominal model n_hat, B of (3) for a batch of configurations (shape (k, 3))."""

    def __init__(self, p: Params):
        self.l, self.lc, self.mass, self.inertia = p.l, p.lc, p.m, p.I
        self.rotor = p.kr ** 2 * p.Jm
        self.fv, self.fc, self.vc, self.grav = p.Fv, p.Fc, p.coulomb_velocity, p.g
        # lower[j, i] = 1 if joint j moves link i (j <= i): theta = q @ lower.
        self.lower = np.triu(np.ones((N, N)))

    def _links(self, q):
        """Absolute angles theta_i = q_1 + ... + q_i and their cos, sin; shapes (k, 3)."""
        theta = q @ self.lower
        return np.cos(theta), np.sin(theta)

    def jacobians(self, c, s):
        """Position Jacobians of the link centres of mass, J[b, i, x, j] = d p_ci,x / d q_j."""
        k = c.shape[0]
        J = np.zeros((k, N, 2, N))
        for i in range(N):
            # p_ci = sum_{m < i} l_m u(theta_m) + lc_i u(theta_i), u = (cos, sin); d u(theta_m) /
            # d q_j = (-sin, cos)(theta_m) for j <= m.
            for m in range(i + 1):
                r = self.lc[i] if m == i else self.l[m]
                dx, dy = -r * s[:, m], r * c[:, m]
                for j in range(m + 1):
                    J[:, i, 0, j] += dx
                    J[:, i, 1, j] += dy
        return J

    def inertia_matrix(self, q):
        c, s = self._links(q)
        return self._inertia(self.jacobians(c, s))

    def _inertia(self, J):
        B = np.einsum("i,bixj,bixk->bjk", self.mass, J, J)
        # J_O,i = [1 (j <= i), 0 (j > i)] (planar: every joint up to i turns link i).
        JO = self.lower.T  # JO[i, j] = 1 if j <= i
        B += np.einsum("i,ij,ik->jk", self.inertia, JO, JO)[None]
        B += np.diag(self.rotor)[None]
        return B

    def d_inertia(self, q):
        """dB/dq_k, shape (batch, k, 3, 3)."""
        c, s = self._links(q)
        return self._d_inertia(c, s, self.jacobians(c, s))

    def _d_inertia(self, c, s, J):
        k = c.shape[0]
        # Second derivatives of p_ci: d^2 u(theta_m) / dq_j dq_n = -(cos, sin)(theta_m) for
        # j, n <= m.
        H = np.zeros((k, N, 2, N, N))  # H[b, i, x, j, n]
        for i in range(N):
            for m in range(i + 1):
                r = self.lc[i] if m == i else self.l[m]
                hx, hy = -r * c[:, m], -r * s[:, m]
                for j in range(m + 1):
                    for n in range(m + 1):
                        H[:, i, 0, j, n] += hx
                        H[:, i, 1, j, n] += hy
        # d(J^T J)/dq_n = H_n^T J + J^T H_n; the rotational and rotor parts are constant.
        dB = np.einsum("i,bixjn,bixk->bnjk", self.mass, H, J)
        return dB + np.swapaxes(dB, 2, 3)

    def coriolis_times_qd(self, q, qd):
        return self._c_qd(self.d_inertia(q), qd)

    @staticmethod
    def _c_qd(dB, qd):
        """C(q, qd) qd: (C qd)_i = sum_jk (dB_ij/dq_k - 1/2 dB_jk/dq_i) qd_j qd_k."""
        # dB[b, k, i, j] = dB_ij / dq_k
        term1 = np.einsum("bkij,bj,bk->bi", dB, qd, qd)
        term2 = np.einsum("bijk,bj,bk->bi", dB, qd, qd)
        return term1 - 0.5 * term2

    def coriolis_transpose_times_qd(self, q, qd):
        return self._ct_qd(self.d_inertia(q), qd)

    @staticmethod
    def _ct_qd(dB, qd):
        """C(q, qd)^T qd with C of the Christoffel symbols: (C^T qd)_j = sum_ik c_ijk qd_i qd_k,
        c_ijk = 1/2 (dB_ij/dq_k + dB_ik/dq_j - dB_jk/dq_i); the first and last terms cancel by
        the symmetry of B, leaving 1/2 qd^T (dB/dq_j) qd = dT/dq_j, T = 1/2 qd^T B qd."""
        # dB[b, j, i, k] = dB_ik / dq_j
        return 0.5 * np.einsum("bjik,bi,bk->bj", dB, qd, qd)

    def gravity(self, q):
        c, s = self._links(q)
        return self._gravity(self.jacobians(c, s))

    def _gravity(self, J):
        """g(q) = dU/dq with U = sum_i m_i g y_ci."""
        return self.grav * np.einsum("i,bij->bj", self.mass, J[:, :, 1, :])

    def evaluate(self, q, qd):
        """(B, C qd, C^T qd, g) at a batch of (q, qd), from one evaluation of the Jacobians."""
        c, s = self._links(q)
        J = self.jacobians(c, s)
        dB = self._d_inertia(c, s, J)
        return self._inertia(J), self._c_qd(dB, qd), self._ct_qd(dB, qd), self._gravity(J)

    def friction(self, qd):
        return self.fv * qd + self.fc * np.tanh(qd / self.vc)

    def n(self, q, qd):
        return self.coriolis_times_qd(q, qd) + self.gravity(q) + self.friction(qd)


def sign(x):
    return np.sign(x)  # sign(0) = 0


class Differentiator:
    """Levant's robust exact differentiator of q_bar (first or second order), explicit Euler."""

    def __init__(self, order: int, L: float, q0):
        self.order, self.L = order, L
        self.z0 = np.array(q0, dtype=float)
        self.z1 = np.zeros(N)
        self.z2 = np.zeros(N)

    def step(self, q_bar, h):
        """One step on the sample q_bar; returns z1 at the start of the step (the estimate of q_dot)."""
        v_hat = self.z1.copy()
        L = self.L
        if self.order == 1:
            e = self.z0 - q_bar
            v0 = self.z1 - 1.5 * np.sqrt(L) * np.sqrt(np.abs(e)) * sign(e)
            self.z0 = self.z0 + h * v0
            self.z1 = self.z1 - h * 1.1 * L * sign(e)
        else:
            e0 = self.z0 - q_bar
            v0 = self.z1 - 2.0 * np.cbrt(L) * np.cbrt(np.abs(e0)) ** 2 * sign(e0)
            e1 = self.z1 - v0
            v1 = self.z2 - 1.5 * np.sqrt(L) * np.sqrt(np.abs(e1)) * sign(e1)
            e2 = self.z2 - v1
            self.z0 = self.z0 + h * v0
            self.z1 = self.z1 + h * v1
            self.z2 = self.z2 - h * 1.1 * L * sign(e2)
        return v_hat


class MomentumObserver:
    """De Luca & Mattone's generalized-momentum observer on the measured position (contract of
    issue 14): p = B(q) qd, r = K_O [p - p(0) - int (tau + C^T qd - g - F(qd) + r) ds], so that
    r' = K_O (dtau - r) with the exact model, since p' = B qdd + (C + C^T) qd = tau + dtau - beta,
    beta = g + F - C^T qd.

    Discretised on the internal step h as the contract fixes it: with v_hat the step's velocity,
    p = B(q_bar) v_hat and beta = beta(q_bar, v_hat). tau is zero-order held: the tau given to a
    step acts over the coming step, so the increment of p over the step just ended was driven by
    the previous step's tau; beta by the trapezoid: u = (p - p_prev) / h - tau_prev + (beta +
    beta_prev) / 2. Then the exact zero-order-hold solution of r' = K_O (u - r) over h:
    r <- a r + (1 - a) u, a = exp(-K_O h). The first step only stores p, beta, tau (r stays 0).
    """

    def __init__(self, arm: "Arm", K_O, h: float):
        self.arm, self.h = arm, h
        self.a = np.exp(-np.asarray(K_O, dtype=float) * h)
        self.r = np.zeros(N)
        self.p_prev = self.beta_prev = self.tau_prev = None

    def step(self, tau, v_hat, B, ct_qd, g):
        """One step h on the model at (q_bar, v_hat): B(q_bar), C^T(q_bar, v_hat) v_hat, g(q_bar);
        returns r after the step."""
        p = B @ v_hat
        beta = g + self.arm.friction(v_hat) - ct_qd
        if self.p_prev is not None:
            u = (p - self.p_prev) / self.h - self.tau_prev + 0.5 * (beta + self.beta_prev)
            self.r = self.a * self.r + (1.0 - self.a) * u
        self.p_prev, self.beta_prev, self.tau_prev = p, beta, np.array(tau, dtype=float)
        return self.r


class FilterBank:
    """The filter (12) on an array signal: y[k] = b x[k] + a (y[k-1] + ... + y[k-5])."""

    def __init__(self, a, b, shape):
        self.a, self.b = a, b
        self.past = [np.zeros(shape) for _ in range(5)]  # newest first

    def step(self, x):
        y1, y2, y3, y4, y5 = self.past
        y = self.b * x + self.a * ((((y1 + y2) + y3) + y4) + y5)
        self.past = [y, y1, y2, y3, y4]
        return y

    @property
    def output(self):
        return self.past[0]


class Butterworth2:
    """Second-order Butterworth low-pass at `cutoff` Hz on a vector signal at 1 kHz (direct form)."""

    def __init__(self, cutoff: float):
        self.b, self.a = butter(2, cutoff, fs=1.0 / TS)
        self.x = [np.zeros(N), np.zeros(N)]
        self.y = [np.zeros(N), np.zeros(N)]

    def step(self, x):
        (b0, b1, b2), (_, a1, a2) = self.b, self.a
        y = b0 * x + b1 * self.x[0] + b2 * self.x[1] - a1 * self.y[0] - a2 * self.y[1]
        self.x = [x, self.x[0]]
        self.y = [y, self.y[0]]
        return y


class NumpyFD:
    """The FD block: UIO (4), GOS bank (15)-(18), filters (12), residuals (13), (19)-(21).

    Observers are stacked as rows of (4, 3) arrays: row 0 the actuator UIO, row 1 + i GOS observer
    i. Component i of GOS observer i (the `local` mask) runs the local PD (18), every other entry
    the law. With actuator_observer = 2 the generalized-momentum observer replaces the UIO: row 0
    is never advanced (nor is its law's state), q_hat = q_bar and qd_hat = v_hat of the last step,
    and dtau_hat is the sample's mean of r, filtered by (12) with momentum_filter.
    """

    def __init__(self, p: Params, q0):
        self.p = p
        self.arm = Arm(p)
        self.h = p.internal_step
        self.m = int(round(TS / self.h))
        q0 = np.asarray(q0, dtype=float)
        self.uio = p.actuator_observer == 1
        if p.actuator_observer not in (1, 2):
            raise ValueError(f"actuator_observer {p.actuator_observer}")
        # The observers that run: rows 0..3 with the UIO, rows 1..3 (the GOS) without it.
        self.rows = slice(0 if self.uio else 1, N + 1)
        self.momentum = None if self.uio else MomentumObserver(self.arm, p.K_O, self.h)
        self.q_bar = q0.copy()
        self.v_hat = np.zeros(N)
        self.sum_r = np.zeros(N)
        self.dtau = np.zeros(N)
        self.chi1 = np.tile(q0, (N + 1, 1))
        self.chi2 = np.zeros((N + 1, N))
        self.diff = Differentiator(p.diff_order, p.diff_L, q0)
        self.local = np.zeros((N + 1, N), dtype=bool)
        self.local[1:] = np.eye(N, dtype=bool)
        self.law_mask = ~self.local
        self.law_mask[0] = self.uio
        # Suboptimal state per entry: integrator, sigma''_M, previous sigma, direction (+1, -1, 0).
        self.z2_int = np.zeros((N + 1, N))
        self.sigma_m = np.zeros((N + 1, N))
        self.sigma_prev = np.zeros((N + 1, N))
        self.direction = np.zeros((N + 1, N))
        self.filter_dtau = FilterBank(p.filter_a, p.filter_b, (N,))
        self.filter_rho = FilterBank(p.filter_a, p.filter_b, (N, N))  # [i, k]: observer i, component k
        self.filter_load = FilterBank(p.filter_a, p.filter_b, (N,))
        self.sum_load = np.zeros(N)
        self.t_tau_eff = np.array(p.T_tau, dtype=float)
        # c_q_rev: T_q's reversal allowance, its per-sample mean filtered by (12).
        self.q_allowance = bool(np.any(np.asarray(p.c_q_rev) > 0))
        self.filter_q_load = FilterBank(p.filter_a, p.filter_b, (N,))
        self.sum_q_load = np.zeros(N)
        self.t_q_eff = np.array(p.T_q, dtype=float)
        self.sum_bz2 = np.zeros(N)
        self.sum_rho = np.zeros((N, N))
        st = p.law == SUPER_TWISTING and self.uio
        self.extrapolate = st and p.st_extrapolate_q
        cutoff = p.st_chatter_cutoff if p.law == SUPER_TWISTING else p.so_chatter_cutoff
        self.chatter = Butterworth2(cutoff) if self.uio and cutoff > 0 else None
        self.chi2_0 = np.zeros(N)
        # st_velocity_cutoff: z1_bar, z1 of the UIO through a first-order low-pass (exact for z1
        # held over h); the UIO's model is evaluated at chi2 + z1_bar.
        f_v = p.st_velocity_cutoff if st else 0.0
        # st_coulomb_v_hat: the UIO's Coulomb term at the differentiator's v_hat.
        self.coulomb_v_hat = st and p.st_coulomb_v_hat
        self.z1_gain = 1.0 - np.exp(-2.0 * np.pi * f_v * self.h) if f_v > 0 else 0.0
        self.z1_bar = np.zeros(N)
        self.steps_in_sample = 0
        self.samples = 0
        self.settle_samples = int(np.ceil(p.t_settle / TS - 1e-6))
        self.r_tau = np.zeros(N, dtype=bool)
        self.r_q = np.zeros(N, dtype=bool)

    # -- laws ------------------------------------------------------------------------------------
    def _law(self, e, e_dot):
        """(z1, z2) of every entry from the errors (the local entries are overwritten by (18))."""
        p, h = self.p, self.h
        if p.law == SUPER_TWISTING:
            s = sign(e)
            return p.lambda_ * np.sqrt(np.abs(e)) * s, p.alpha * s
        sigma = e_dot + p.beta * e
        keep = self.law_mask
        if self.steps_in_sample == 0:
            # Peak detector on sigma'' sampled at the sample's first step.
            up, down = sigma > self.sigma_prev, sigma < self.sigma_prev
            turned = (up & (self.direction < 0)) | (down & (self.direction > 0))
            sigma_m = np.where(turned, self.sigma_prev, self.sigma_m)
            direction = np.where(up, 1.0, np.where(down, -1.0, self.direction))
            self.sigma_m = np.where(keep, sigma_m, self.sigma_m)
            self.direction = np.where(keep, direction, self.direction)
            self.sigma_prev = np.where(keep, sigma, self.sigma_prev)
        sigma_m = self.sigma_m
        s = sigma - 0.5 * sigma_m
        delta = np.where(s * (sigma_m - sigma) > 0.0, p.alpha_star, 1.0)
        z2 = self.z2_int.copy()
        z2_next = np.clip(self.z2_int + h * delta * p.U_M * sign(s), -p.z_max, p.z_max)
        self.z2_int = np.where(keep, z2_next, self.z2_int)
        return np.zeros_like(e), z2

    # -- one internal step -----------------------------------------------------------------------
    def step(self, tau, q_bar):
        """One internal step h with tau, q_bar held; completes a sample every Ts / h steps."""
        p, h = self.p, self.h
        tau = np.asarray(tau, dtype=float)
        q_bar = np.asarray(q_bar, dtype=float)
        v_hat = self.diff.step(q_bar, h)
        e = q_bar - self.chi1
        if self.extrapolate:
            if self.steps_in_sample == 0:
                self.chi2_0 = self.chi2[0].copy()
            e[0] = q_bar + self.chi2_0 * (self.steps_in_sample * h) - self.chi1[0]
        e_dot = v_hat - self.chi2
        z1, z2 = self._law(e, e_dot)
        z1 = np.where(self.local, 0.0, z1)
        z2 = np.where(self.local, p.Kp * e + p.Kd * e_dot, z2)
        # Model: the UIO at the measured position, each GOS observer at its own estimate.
        # Row 0 is the model at (q_bar, chi2) for the UIO, at (q_bar, v_hat) for the momentum
        # observer.
        rows = self.rows
        q_eval = self.chi1.copy()
        q_eval[0] = q_bar
        qd_eval = self.chi2.copy()
        if not self.uio:
            qd_eval[0] = v_hat
        else:
            qd_eval[0] = self.chi2[0] + self.z1_bar
            if self.samples >= self.settle_samples:
                self.z1_bar = self.z1_bar + (z1[0] - self.z1_bar) * self.z1_gain
        B, c_qd, ct_qd, g = self.arm.evaluate(q_eval, qd_eval)
        friction = self.arm.friction(qd_eval)
        if self.coulomb_v_hat:
            friction[0] = self.arm.fv * qd_eval[0] + self.arm.fc * np.tanh(v_hat / self.arm.vc)
        rhs = tau[None, :] - (c_qd + g + friction)[rows]
        f_hat = np.linalg.solve(B[rows], rhs[..., None])[..., 0]
        self.chi1[rows] = self.chi1[rows] + h * (self.chi2[rows] + z1[rows])
        self.chi2[rows] = self.chi2[rows] + h * (f_hat + z2[rows])
        self.sum_rho += z2[1:]
        if self.uio:
            self.sum_bz2 += B[0] @ z2[0]
        else:
            self.sum_r += self.momentum.step(tau, v_hat, B[0], ct_qd[0], g[0])
        self.q_bar, self.v_hat = q_bar, v_hat
        if p.threshold_mode == 2:
            g = g[0]
            inertial = B[0] @ self.diff.z2
            self.sum_load += (p.c_g * np.abs(g) + p.c_b * np.abs(inertial)
                              + p.T_rev * np.exp(-np.abs(v_hat) / p.v_rev))
        if self.q_allowance:
            self.sum_q_load += p.c_q_rev * np.abs(self.diff.z2) * np.exp(-np.abs(v_hat) / p.v_rev)
        self.steps_in_sample += 1
        if self.steps_in_sample == self.m:
            self._complete_sample()

    def _complete_sample(self):
        p = self.p
        if self.uio:
            bz2 = self.sum_bz2 / self.m
            self.dtau = self.filter_dtau.step(self.chatter.step(bz2) if self.chatter else bz2)
        elif p.momentum_filter:
            self.dtau = self.filter_dtau.step(self.sum_r / self.m)
        else:
            self.dtau = self.sum_r / self.m
        dtau = self.dtau
        rho = self.filter_rho.step(self.sum_rho / self.m)
        self.sum_bz2 = np.zeros(N)
        self.sum_r = np.zeros(N)
        self.sum_rho = np.zeros((N, N))
        if p.threshold_mode == 2:
            self.t_tau_eff = p.T_tau + self.filter_load.step(self.sum_load / self.m)
        self.sum_load = np.zeros(N)
        if self.q_allowance:
            self.t_q_eff = p.T_q + self.filter_q_load.step(self.sum_q_load / self.m)
        self.sum_q_load = np.zeros(N)
        self.steps_in_sample = 0
        self.samples += 1
        if self.samples >= self.settle_samples:
            self.r_tau = np.abs(dtau) > self.t_tau_eff
            mag = np.abs(rho)  # [i, k]
            off = ~np.eye(N, dtype=bool)
            active = np.any((mag > self.t_q_eff) & off, axis=1)  # (19)
            quiet = np.all((mag < self.t_q_eff) | ~off, axis=1)  # (20)
            self.r_q = np.array([quiet[i] and all(active[j] for j in range(N) if j != i)
                                 for i in range(N)])
        else:
            self.r_tau = np.zeros(N, dtype=bool)
            self.r_q = np.zeros(N, dtype=bool)

    def sample(self, tau, q_bar):
        """One 1 ms sample: Ts / h internal steps with tau, q_bar held."""
        for _ in range(self.m):
            self.step(tau, q_bar)

    # -- outputs under the FMU's names -----------------------------------------------------------
    @property
    def dtau_hat(self):
        return self.dtau

    @property
    def rho_filtered(self):
        """[i, k] = filtered rho_k^(i): the FMU's `rho[i+1,k+1]`."""
        return self.filter_rho.output

    @property
    def q_hat(self):
        return self.chi1[0] if self.uio else self.q_bar

    @property
    def qd_hat(self):
        return self.chi2[0] if self.uio else self.v_hat

    def outputs(self) -> dict:
        out = {}
        for i in range(N):
            out[f"dtau_hat[{i + 1}]"] = self.dtau_hat[i]
            out[f"q_hat[{i + 1}]"] = self.q_hat[i]
            out[f"qd_hat[{i + 1}]"] = self.qd_hat[i]
            out[f"r_tau[{i + 1}]"] = bool(self.r_tau[i])
            out[f"r_q[{i + 1}]"] = bool(self.r_q[i])
            out[f"T_tau_eff[{i + 1}]"] = self.t_tau_eff[i]
            out[f"T_q_eff[{i + 1}]"] = self.t_q_eff[i]
            for k in range(N):
                out[f"rho[{i + 1},{k + 1}]"] = self.rho_filtered[i, k]
        return out
