"""Identification of any serial arm's dynamic parameters from a fault-free log, for the chain FD
(`commission --fd dist/ManipulatorFD_<robot>.fmu`): the 3-link's `identify` for N joints.

1. **Base parameters** (`base_set`). τ = Y(q, q̇, q̈) π is linear in the 13 N parameters π of
   `chain_regressor` (per body m, m c, I_O; per joint I_a = kr² J_m, F_v, F_c), but only some
   combinations of them enter τ. Y is stacked over BASE_STATES random states (seeded; q uniform
   within the joint limits, ±π where there are none, q̇ and q̈ uniform in ±1), its columns
   normalized (columns that are zero at every state, parameters τ does not depend on at all,
   left out), and factored by QR with column pivoting, W P = Q R. The rank is the number of
   |R_kk| > RANK_TOL |R_11|, RANK_TOL = 1e-4. Measured: the smallest kept |R_kk| / |R_11| is
   0.45-0.46 on the UR5, the Panda, the Kinova j2s6s200 and the xArm7, the largest dropped 1e-14
   on the UR5 and the Panda; the Kinova's 1.4e-9 and the xArm7's 4e-6 (its Ia[2]) are
   combinations that are dependent but for the URDF's rounded angles (rpy 1.5708 for π/2: joint
   frames 4e-6 off square), which no log can tell apart, so dropped. The pivoted columns are the
   base set; each base parameter is its
   parameter plus the combination of the dropped ones that the QR gives (β = K π, with
   K = [1, R11⁻¹ R12] in the pivoted, scaled coordinates), and τ = Y_b β with Y_b the base
   columns of Y. UR5: 52 base parameters of 78, Panda: 62 of 91.
2. **The fit** (`identify_chain`). q̇, q̈ from q̄ and τ through the 3-link's zero-phase filter
   (`identify._filtered`: 4th-order Butterworth at `cutoff`, default 10 Hz, the half-sample
   shift of the held τ, central differences); the first `t_skip` seconds and the last 0.5 s
   dropped, the rest decimated to 100 Hz. The equation of joint j at a sample where
   |q̇_j| < STICTION_VELOCITY = 0.05 rad/s is left out of the fit: there the dry friction of a
   real drive is stiction, not a function of q̇, and the FD's F_c tanh(q̇/v_c) (saturated above
   5 v_c = 0.05 rad/s for the default v_c) would be fitted to it. Least squares scaled per joint
   and Huber-reweighted as the 3-link's (`identify._weighted_fit`). Reported: the condition
   number of the weighted, column-scaled regressor, each base parameter's std σ_k (σ² (YᵀWY)⁻¹)
   and relative std σ_k / |β̂_k|, and the torque RMS of the identified and of the URDF model on
   the log.
3. **Refusal** (`IdentificationError`), the 3-link's kind: a log whose columns do not fit, too
   short (MIN_DURATION after the skipped start and end), a joint with fewer than MIN_MOVING
   fitted samples above STICTION_VELOCITY, a condition number above COND_MAX (or a singular
   regressor), and a base parameter whose std exceeds REL_STD_MAX of its scale. The 3-link
   divides σ_k by |β̂_k|; a chain's base parameters include combinations that are 0 by symmetry
   (the UR5's products of inertia and lateral centres of mass), whose relative std is meaningless.
   So the scale of β_k is the value at which it alone would make the RMS torque of the joint it
   matters most to, over SCALE_STATES random states of the workspace (q uniform within the
   limits, q̇ in ±1, q̈ in ±2; the URDF model's torques): σ_k / scale_k is the share of that
   torque one standard deviation of β_k can leave anywhere the arm goes, not only on the log.
   The refusal names the worst parameter with its value and std, and the log's duration and
   the range each joint moved over.
4. **Back to the FD's parameters** (`physical_parameters`): the URDF's (the FD FMU's start
   values) plus the smallest correction, weighted by the parameters' own sizes, that gives the
   identified base parameters: θ = θ_u + D (K D)⁺ (β̂ − K θ_u), D = diag of a size per parameter
   (per body m, m ρ, m ρ² with ρ² = tr(I_O) / 2m; I_a the larger of its URDF value and the
   body's m ρ²; the friction values). Checked physical per body as the FD checks it (m > 0, the
   inertia about the centre of mass positive definite) and I_a ≥ 0; if not, the correction is
   shrunk toward the URDF (the largest share s of it in [0, 1] that is physical) and a note
   says by how much and what it costs in base parameters. F_v, F_c are base parameters of their
   own: a negative value within 3 σ of 0 is set to 0 (noted), else refused. J_m = I_a / kr² with
   the FMU's kr.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from scipy import linalg

from . import identify as ident
from .chain_regressor import Chain, body_from_parameters, inertia_matrix

#: Random states of the base-parameter QR, and its seed.
BASE_STATES = 200
BASE_SEED = 20260101
#: Rank tolerance of the pivoted QR: |R_kk| > RANK_TOL |R_11| of the column-normalized regressor
#: (module docs, item 1).
RANK_TOL = 1e-4
#: Random workspace states of the parameter scales (refusal), and their seed.
SCALE_STATES = 2000
SCALE_SEED = 20260102
#: Speed and acceleration ranges of those states [rad/s, rad/s² or m/s, m/s²].
SCALE_VELOCITY = 1.0
SCALE_ACCELERATION = 2.0
#: Equations of a joint below this speed are left out of the fit (stiction) [rad/s or m/s].
STICTION_VELOCITY = 0.05
#: A joint must have this many fitted samples (at FIT_RATE) above STICTION_VELOCITY.
MIN_MOVING = 200
#: Refusal bounds: condition number of the weighted, column-scaled regressor, and the std of a
#: base parameter relative to its scale (item 3 of the module docs).
COND_MAX = 1000.0
REL_STD_MAX = 0.01


@dataclass
class BaseSet:
    """The base parameters of a chain: β = K π, τ = Y[..., columns] β."""

    chain: Chain
    #: Indices in π of the base columns (the pivoted, independent ones), the order of β.
    columns: np.ndarray
    #: (b, 13 N).
    K: np.ndarray
    #: |R_kk| / |R_11| of the last kept and the first dropped pivot (rank gap).
    gap: tuple[float, float]

    @property
    def size(self) -> int:
        return len(self.columns)

    def names(self) -> list[str]:
        """Each base parameter by its leading parameter, e.g. ``Izz[2]``."""
        names = self.chain.parameter_names()
        return [names[c] for c in self.columns]

    def combination(self, k: int, digits: int = 4) -> str:
        """Base parameter k written out: ``Izz[2] + 0.425 mcz[3] + ...``."""
        names = self.chain.parameter_names()
        lead = self.columns[k]
        terms = [names[lead]]
        for c in np.nonzero(np.abs(self.K[k]) > 1e-12)[0]:
            if c != lead:
                v = self.K[k, c]
                terms.append(f"{'-' if v < 0 else '+'} {abs(v):.{digits}g} {names[c]}")
        return " ".join(terms)

    def of(self, pi: np.ndarray) -> np.ndarray:
        """β of a full parameter vector π."""
        return self.K @ np.asarray(pi, float)

    def regressor(self, q, qd, qdd) -> np.ndarray:
        """Y_b of τ = Y_b β, shape (n, N, b)."""
        return self.chain.regressor(q, qd, qdd)[..., self.columns]


def random_states(chain: Chain, count: int, seed: int, velocity: float = 1.0, acceleration: float = 1.0):
    """(q, q̇, q̈) of shape (count, N): q uniform within each joint's limits (±π without), q̇ and
    q̈ uniform in ±velocity, ±acceleration."""
    rng = np.random.default_rng(seed)
    lo = np.array([j.limits[0] if j.limits else -math.pi for j in chain.joints])
    hi = np.array([j.limits[1] if j.limits else math.pi for j in chain.joints])
    q = rng.uniform(lo, hi, (count, chain.n))
    return q, rng.uniform(-velocity, velocity, q.shape), rng.uniform(-acceleration, acceleration, q.shape)


def base_set(chain: Chain, states: int = BASE_STATES, seed: int = BASE_SEED, tol: float = RANK_TOL) -> BaseSet:
    """The base parameters of `chain` by QR with column pivoting (module docs, item 1)."""
    W = chain.regressor(*random_states(chain, states, seed)).reshape(-1, chain.n_parameters)
    norms = np.linalg.norm(W, axis=0)
    present = np.nonzero(norms > 1e-12 * norms.max())[0]
    _, R, piv = linalg.qr(W[:, present] / norms[present], mode="economic", pivoting=True)
    d = np.abs(np.diag(R)) / abs(R[0, 0])
    rank = int(np.sum(d > tol))
    ind, dep = present[piv[:rank]], present[piv[rank:]]
    coupling = linalg.solve_triangular(R[:rank, :rank], R[:rank, rank:])
    K = np.zeros((rank, chain.n_parameters))
    K[np.arange(rank), ind] = 1.0
    K[:, dep] = coupling * norms[dep][None, :] / norms[ind][:, None]
    K[np.abs(K) < 1e-12] = 0.0
    gap = (float(d[rank - 1]), float(d[rank]) if rank < len(d) else 0.0)
    return BaseSet(chain=chain, columns=ind, K=K, gap=gap)


def parameter_sizes(chain: Chain, pi: np.ndarray | None = None) -> np.ndarray:
    """A size per entry of π (module docs, item 4): per body m, m ρ, m ρ² (ρ² = tr(I_O) / 2m),
    I_a the larger of its value and the body's m ρ², F_v, F_c their values (at least 1e-9)."""
    pi = chain.parameters() if pi is None else np.asarray(pi, float)
    n = chain.n
    size = np.zeros(chain.n_parameters)
    for i in range(n):
        p = pi[10 * i:10 * i + 10]
        m = p[0]
        io = inertia_matrix(p[4:])
        rho = math.sqrt(max(np.trace(io), 0.0) / (2 * m))
        size[10 * i] = m
        size[10 * i + 1:10 * i + 4] = m * rho
        size[10 * i + 4:10 * i + 10] = m * rho**2
        size[10 * n + i] = max(pi[10 * n + i], m * rho**2)
    size[11 * n:] = np.abs(pi[11 * n:])
    return np.maximum(size, 1e-9)


def parameter_scales(base: BaseSet, states: int = SCALE_STATES, seed: int = SCALE_SEED) -> np.ndarray:
    """Per base parameter, min over joints j of RMS τ_j / RMS Y_b[j, k] over random workspace
    states (the URDF model's τ): the value at which β_k alone would make the RMS torque of the
    joint it matters most to (module docs, item 3)."""
    chain = base.chain
    q, qd, qdd = random_states(chain, states, seed, SCALE_VELOCITY, SCALE_ACCELERATION)
    Y = chain.regressor(q, qd, qdd)
    tau = np.sqrt(np.mean((Y @ chain.parameters()) ** 2, axis=0))  # (N,)
    col = np.sqrt(np.mean(Y[..., base.columns] ** 2, axis=0))  # (N, b)
    with np.errstate(divide="ignore"):
        ratio = np.where(col > 0, tau[:, None] / np.where(col > 0, col, 1.0), np.inf)
    return ratio.min(axis=0)


@dataclass
class ChainIdentification:
    """The result: base parameters with their stds, the fit, and the FD set."""

    base: BaseSet
    beta: np.ndarray
    std: np.ndarray
    #: std / the parameter's scale (the refusal measure), and std / |β̂|.
    share: np.ndarray
    rel_std: np.ndarray
    cond: float
    #: RMS torque error per joint on the log (every fitted sample, at FIT_RATE): identified, URDF.
    rms: np.ndarray
    rms_urdf: np.ndarray
    fd_params: dict
    #: The full parameter vector θ of fd_params, and the URDF's.
    theta: np.ndarray
    theta_urdf: np.ndarray
    cutoff: float
    n_samples: int
    excluded: np.ndarray
    duration: float
    t: np.ndarray = field(repr=False)
    tau_measured: np.ndarray = field(repr=False)
    tau_predicted: np.ndarray = field(repr=False)
    notes: list = field(default_factory=list)

    def summary(self) -> str:
        n = self.base.chain.n
        names = self.base.names()
        lines = [f"{self.base.chain.name}: {n} joints, {self.base.size} base parameters of {13 * n} "
                 f"(rank gap {self.base.gap[0]:.2g} / {self.base.gap[1]:.2g}); {self.n_samples} samples at "
                 f"{ident.FIT_RATE:g} Hz over {self.duration:.1f} s, low-pass {self.cutoff:g} Hz, "
                 f"{int(self.excluded.sum())} joint equations below {STICTION_VELOCITY:g} rad/s left out; "
                 f"condition number {self.cond:.3g} (weighted, column-scaled)",
                 f"{'base parameter':<14} {'value':>12} {'std':>10} {'rel. std':>9} {'std/scale':>9}"]
        for k in np.argsort(-self.share):
            lines.append(f"{names[k]:<14} {self.beta[k]:>12.5g} {self.std[k]:>10.2g} "
                         f"{min(100 * self.rel_std[k], 9999):>8.2f}% {100 * self.share[k]:>8.3f}%")
        lines.append("RMS torque error per joint, identified: " + ", ".join(f"{r:.3g}" for r in self.rms)
                     + " N.m; URDF model: " + ", ".join(f"{r:.3g}" for r in self.rms_urdf) + " N.m")
        lines += self.notes
        return "\n".join(lines)


def _motion(log: ident.Log) -> str:
    rng = np.ptp(log.q_meas, axis=0)
    return (f"the log is {log.t[-1] - log.t[0]:.1f} s long and its joints move over "
            + ", ".join(f"{r:.3g}" for r in rng) + " rad (or m)")


def identify_chain(log: ident.Log, chain: Chain, cutoff: float = ident.CUTOFF, t_skip: float = ident.T_SKIP,
                   stiction: float = STICTION_VELOCITY, base: BaseSet | None = None) -> ChainIdentification:
    """Base parameters of `chain` (the FD's nominal model, the prior) from a fault-free log of
    shape (n, N), and the FD parameter set that has them (module docs)."""
    n = chain.n
    if log.tau.shape[1] != n or log.q_meas.shape[1] != n:
        raise ident.IdentificationError(f"the log has {log.tau.shape[1]} joints; the chain {chain.name!r} has {n}")
    log = ident.check_log(log)
    duration = float(log.t[-1] - log.t[0])
    if duration - t_skip - 0.5 < ident.MIN_DURATION:
        raise ident.IdentificationError(f"log too short: {duration:.3f} s, of which {t_skip:g} s at the start and 0.5 s "
                                        f"at the end are skipped; at least {ident.MIN_DURATION:g} s must remain")
    base = base or base_set(chain)
    names = base.names()
    q, qd, qdd, tau = ident._filtered(log, cutoff)
    keep = (log.t >= log.t[0] + t_skip) & (log.t <= log.t[-1] - 0.5)
    step = int(round(1.0 / (ident.FIT_RATE * ident.TS)))
    idx = np.nonzero(keep)[0][::step]
    moving = np.abs(qd[idx]) >= stiction  # (samples, N)
    still = [j for j in range(n) if moving[:, j].sum() < MIN_MOVING]
    if still:
        raise ident.IdentificationError(
            "the log does not excite the arm: joint(s) " + ", ".join(
                f"{j + 1} ({int(moving[:, j].sum())} of {len(idx)} samples)" for j in still)
            + f" move faster than {stiction:g} rad/s in fewer than {MIN_MOVING} fitted samples; " + _motion(log)
            + "; record every joint moving (the chain plant's trajectory = 2)")
    Y = base.regressor(q[idx], qd[idx], qdd[idx])
    A, y = Y[moving], tau[idx][moving]
    joint = np.nonzero(moving)[1]
    beta, cov, cond = ident._weighted_fit(A, y, joint, driver="gelsy")
    std = np.sqrt(np.clip(np.diag(cov), 0, None))
    if not math.isfinite(cond) or cond > COND_MAX:
        raise ident.IdentificationError(f"the log does not excite the base parameters: condition number {cond:.3g} of the "
                                        f"regressor above {COND_MAX:g}; {_motion(log)}; record every joint moving over "
                                        "its range (the chain plant's trajectory = 2)")
    share = std / parameter_scales(base)
    worst = int(np.argmax(share))
    if share[worst] > REL_STD_MAX:
        weak = [f"{names[k]} = {beta[k]:.4g} +- {std[k]:.2g} ({100 * share[k]:.2g} % of its scale)"
                for k in np.argsort(-share) if share[k] > REL_STD_MAX][:5]
        raise ident.IdentificationError(
            f"the log does not excite the base parameters: the std of {len([s for s in share if s > REL_STD_MAX])} of "
            f"{base.size} is above {100 * REL_STD_MAX:g} % of its scale (the value at which it alone makes a joint's RMS "
            f"torque), the worst {weak[0]} [{base.combination(worst)}]"
            + (f"; also {'; '.join(weak[1:])}" if len(weak) > 1 else "") + f"; {_motion(log)}; "
            "record a longer log or one moving every joint more (the chain plant's trajectory = 2)")
    notes: list[str] = []
    theta_u = chain.parameters()
    theta = physical_parameters(base, beta, std, theta_u, notes)
    identified = chain.with_parameters(theta)
    fd = identified.fd_params()
    # The fit on every fitted sample (at FIT_RATE, the stiction ones too), for the RMS.
    pred = Y @ beta
    rms = np.sqrt(np.mean((tau[idx] - pred) ** 2, axis=0))
    rms_urdf = np.sqrt(np.mean((tau[idx] - Y @ base.of(theta_u)) ** 2, axis=0))
    return ChainIdentification(base=base, beta=beta, std=std, share=share, rel_std=std / np.maximum(np.abs(beta), 1e-300),
                               cond=cond, rms=rms, rms_urdf=rms_urdf, fd_params=fd, theta=theta, theta_urdf=theta_u,
                               cutoff=cutoff, n_samples=len(idx), excluded=~moving, duration=duration, t=log.t[idx],
                               tau_measured=tau[idx], tau_predicted=pred, notes=notes)


#: A body of the mapped set keeps at least this share of the URDF body's mass and of the smallest
#: eigenvalue of its inertia about the centre of mass (the 3-link's I_MIN_FRACTION).
MIN_FRACTION = ident.I_MIN_FRACTION


def _margins(chain: Chain, theta: np.ndarray, floors: np.ndarray) -> np.ndarray:
    """Per body m − floor_m and λ_min(I_c) − floor_λ, then per joint I_a: >= 0 where physical."""
    n = chain.n
    out = []
    for i in range(n):
        m, _, ic = body_from_parameters(theta[10 * i:10 * i + 10])
        out.append(m - floors[i, 0])
        out.append(np.linalg.eigvalsh(ic)[0] - floors[i, 1] if m > 0 else -1.0)
    return np.concatenate([out, theta[10 * n:11 * n]])


def _floors(chain: Chain, theta_u: np.ndarray) -> np.ndarray:
    out = np.zeros((chain.n, 2))
    for i in range(chain.n):
        m, _, ic = body_from_parameters(theta_u[10 * i:10 * i + 10])
        out[i] = MIN_FRACTION * m, MIN_FRACTION * max(np.linalg.eigvalsh(ic)[0], 0.0)
    return out


def physical_parameters(base: BaseSet, beta: np.ndarray, std: np.ndarray, theta_u: np.ndarray,
                        notes: list | None = None) -> np.ndarray:
    """The full parameters θ (13 N) nearest θ_u with K θ = β, physical (module docs, item 4)."""
    from scipy.optimize import minimize

    notes = [] if notes is None else notes
    chain, K = base.chain, base.K
    n = chain.n
    beta = np.array(beta, float)
    names = base.names()
    # Friction: base parameters of their own; the FD needs them >= 0.
    for k, c in enumerate(base.columns):
        if c >= 11 * n and beta[k] < 0:
            if beta[k] > -3 * std[k]:
                notes.append(f"{names[k]} identified as {beta[k]:.3g} +- {std[k]:.2g}, set to 0")
                beta[k] = 0.0
            else:
                raise ident.IdentificationError(f"no physically consistent parameter set: {names[k]} = {beta[k]:.4g} "
                                                f"+- {std[k]:.2g} is negative")
    D = parameter_sizes(chain, theta_u)
    KD = K * D[None, :]
    delta = D * (linalg.pinv(KD) @ (beta - K @ theta_u))
    floors = _floors(chain, theta_u)
    theta = theta_u + delta
    if np.all(_margins(chain, theta, floors) >= 0):
        return theta
    # The smallest correction is not physical: the same base parameters with a step in the null
    # space of K (which changes no torque), the smallest in the same weighted norm that is.
    null = linalg.null_space(KD)
    res = minimize(lambda z: 0.5 * z @ z, np.zeros(null.shape[1]), jac=lambda z: z, method="SLSQP",
                   constraints=[{"type": "ineq", "fun": lambda z: _margins(chain, theta + D * (null @ z), floors)}],
                   options={"maxiter": 500, "ftol": 1e-12})
    moved = theta + D * (null @ res.x)
    if np.all(_margins(chain, moved, floors) >= -1e-12):
        notes.append(f"the smallest correction of the URDF's parameters that gives the identified base parameters was not "
                     f"physical (bodies {', '.join(str(i + 1) for i in range(n) if min(_margins(chain, theta, floors)[2 * i:2 * i + 2]) < 0) or '-'}); "
                     f"a step in the parameters the log cannot see (null space of K, no change in torque) makes it physical "
                     f"(weighted size {np.linalg.norm(res.x):.3g} against the correction's {np.linalg.norm(delta / D):.3g})")
        return moved
    lo, hi = 0.0, 1.0
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if np.all(_margins(chain, theta_u + mid * delta, floors) >= 0) else (lo, mid)
    theta = theta_u + lo * delta
    off = np.abs(K @ theta - beta) / np.maximum(std, 1e-300)
    notes.append(f"no physical parameter set found with the identified base parameters ({res.message}): {100 * lo:.1f} % "
                 f"of the smallest correction of the URDF's parameters is applied, which leaves the base parameters up to "
                 f"{off.max():.3g} std off")
    return theta
