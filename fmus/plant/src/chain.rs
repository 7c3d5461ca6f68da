//! The chain plant [`crate::ChainPlant`]: [`PlantArm`] for [`ChainParams`], the arm read from
//! the FMU's `resources/robot.urdf` (and `robot.toml`) at `fmi2Instantiate`, and the plant's
//! default parameters derived from that arm ([`defaults`]).

use std::f64::consts::PI;

use fmi2::{InstanceContext, ModelError, ModelInfo};
use robot::fmi::ChainParams;
use robot::{ChainDescription, Manipulator, SerialChain, SideJoint, Vector};

use crate::arm::{NOISE_STD, resolver_step};
use crate::fault::Fault;
use crate::{
    ChainPlantParams, ControllerKind, EXC_FREQ, EXC_HARMONICS, PlantArm, Trajectory, fourier, table,
};

/// Closed-loop bandwidth of the default PD gains \[Hz\]: about the 3-link's (3.2-4.3 Hz).
pub const BANDWIDTH: f64 = 4.0;
/// Damping ratio of the default PD gains (the 3-link's: 0.76-0.91).
pub const DAMPING: f64 = 1.0;
/// Largest default reference amplitude \[rad or m\].
pub const Q_AMP_MAX: f64 = 0.3;
/// Default reference frequencies, spread from the first joint to the last \[Hz\].
pub const Q_FREQ_SPREAD: (f64, f64) = (0.2, 0.5);
/// Default torque limit of a drive whose limit the URDF and side file do not give: the upper end
/// of the `tau_max` variable's range, so that the commanded torque is in effect not clamped.
pub const TAU_MAX_UNLIMITED: f64 = 1e5;
/// The default excitation keeps |τ| at perfect tracking within this share of `tau_max`, as the
/// 3-link's does (room for a fault on top).
pub const EXC_TORQUE_SHARE: f64 = 0.5;

/// Range of `q_offset` of a chain plant \[rad or m\]: ±2π, so that the middle of any revolute
/// joint's limits within one turn either side of zero is a start value.
const CHAIN_Q_OFFSET_MAX: f64 = 2.0 * PI;

impl<const N: usize> PlantArm<N> for ChainParams<N> {
    const Q_OFFSET_MAX: f64 = CHAIN_Q_OFFSET_MAX;

    fn info() -> ModelInfo {
        table::chain_info()
    }

    /// [`defaults`] of [`ChainParams::example`], an arm with no position limits and no side
    /// file.
    fn default_params() -> ChainPlantParams<N> {
        let robot = ChainParams::<N>::example();
        defaults(&ChainDescription {
            name: robot.name,
            joints: robot.joints,
            g: robot.g,
            coulomb_velocity: robot.coulomb_velocity,
            position_limits: vec![None; N],
            side: vec![SideJoint::default(); N],
        })
    }

    /// Read `<resource_dir>/robot.urdf` and, if present, `<resource_dir>/robot.toml`; the arm
    /// must have N moving joints and build; the plant parameters are its [`defaults`].
    fn instantiate(context: &InstanceContext) -> Result<ChainPlantParams<N>, ModelError> {
        let (_, d) =
            robot::fmi::read_robot::<N>(context.resource_dir.as_deref()).map_err(ModelError)?;
        Ok(defaults(&d))
    }

    fn joint_name(&self, i: usize) -> String {
        format!("joint {:?}", self.joints[i].name)
    }

    fn viscous(&self, i: usize) -> f64 {
        self.joints[i].fv
    }
}

/// The default plant parameters of the arm `d` (N moving joints), derived from it:
///
/// - reference offset `q_offset_i`: the side file's `q_offset`, else the middle of the URDF
///   joint's position limits, 0 for a joint without (continuous);
/// - amplitude `q_amp_i`: the side file's, else min(0.3, a quarter of the limit range) (0.3 when
///   unlimited), so that trajectory 1 stays in the middle half of the range;
/// - frequency `q_freq_i`: the side file's, else spread evenly over 0.2-0.5 Hz from the first
///   joint to the last;
/// - PD gains from the diagonal of B(q_offset) (reflected rotors included): Kp_i = B̃_i ω²,
///   Kd_i = 2 ζ ω B̃_i, ω = 2π · 4 Hz, ζ = 1 (the 3-link's hand-set gains are 3.2-4.3 Hz with
///   ζ = 0.76-0.91 by the same measure), where B̃_i = B_ii capped where joints couple strongly,
///   see [`gain_inertia`]; the velocity filter, gravity compensation and start ramp are the
///   3-link's (2 ms, on, 1 s);
/// - torque limit `tau_max_i`: the drive's (side file `tau_max`, else the URDF's effort), 1e5
///   (the variable's upper range, in effect no clamping) where it has none, and at most that;
/// - sensor: a 16-bit resolver on the motor, quantisation 2π / 2¹⁶ / kr_i (at most 0.1), noise
///   5e-6, seed 1; no built-in fault; trajectory 1;
/// - excitation (trajectory 2), see [`excitation`]: five harmonics of 0.1 Hz per joint, peak
///   |Δ_i| = q_amp_i, so that it stays within the same band as trajectory 1, scaled down
///   further if the torques at perfect tracking would exceed half of `tau_max`.
///
/// Needs the chain to build ([`ChainDescription::build`]); where it does not, B is taken as the
/// identity and the excitation is not checked against the torques (the plant's initialization
/// then reports the chain's error).
pub fn defaults<const N: usize>(d: &ChainDescription) -> ChainPlantParams<N> {
    let robot = ChainParams::<N> {
        name: d.name.clone(),
        joints: d.joints.clone(),
        g: d.g,
        coulomb_velocity: d.coulomb_velocity,
    };
    let chain = d.build::<N>().ok();
    let side = |i: usize| d.side.get(i).cloned().unwrap_or_default();
    let limits = |i: usize| d.position_limits.get(i).copied().flatten();
    let q_offset: [f64; N] = std::array::from_fn(|i| {
        side(i)
            .q_offset
            .unwrap_or_else(|| limits(i).map_or(0.0, |(lo, hi)| 0.5 * (lo + hi)))
    });
    let q_amp: [f64; N] = std::array::from_fn(|i| {
        side(i).q_amp.unwrap_or_else(|| {
            limits(i).map_or(Q_AMP_MAX, |(lo, hi)| Q_AMP_MAX.min(0.25 * (hi - lo)))
        })
    });
    let q_freq: [f64; N] = std::array::from_fn(|i| {
        side(i).q_freq.unwrap_or_else(|| {
            let (lo, hi) = Q_FREQ_SPREAD;
            if N > 1 {
                lo + (hi - lo) * i as f64 / (N - 1) as f64
            } else {
                0.5 * (lo + hi)
            }
        })
    });
    let b = chain
        .as_ref()
        .and_then(|c| gain_inertia(&c.inertia(&Vector::from(q_offset))))
        .unwrap_or_else(|| Vector::repeat(1.0));
    let w = 2.0 * PI * BANDWIDTH;
    let tau_max: [f64; N] = std::array::from_fn(|i| {
        let limit = d.joints.get(i).map_or(f64::INFINITY, |j| j.tau_max);
        limit.min(TAU_MAX_UNLIMITED)
    });
    let kr = |i: usize| d.joints.get(i).map_or(1.0, |j| j.kr);
    let (exc_a, exc_b) = excitation(&q_offset, &q_amp, &tau_max, chain.as_ref());
    ChainPlantParams {
        robot,
        internal_step: 1e-3,
        controller: ControllerKind::BuiltIn,
        ctrl_kp: std::array::from_fn(|i| b[i] * w * w),
        ctrl_kd: std::array::from_fn(|i| 2.0 * DAMPING * w * b[i]),
        ctrl_tv: 2e-3,
        ctrl_gravity: true,
        tau_max,
        q_offset,
        q_amp,
        q_freq,
        t_ramp: 1.0,
        trajectory: Trajectory::Reference,
        exc_freq: EXC_FREQ,
        exc_a,
        exc_b,
        fault: Fault::default(),
        quant_step: std::array::from_fn(|i| resolver_step(kr(i)).min(0.1)),
        noise_std: [NOISE_STD; N],
        noise_seed: 1,
    }
}

/// Largest ratio of a joint's own loop frequency to [`BANDWIDTH`] in the default gains.
pub const LOOP_RATIO_MAX: f64 = 3.0;

/// The inertia B̃_i the default gains of joint i are set for: B_ii, but at most
/// [`LOOP_RATIO_MAX`]² times the joint's apparent inertia 1 / (B⁻¹)_ii (what its drive feels
/// with the other joints free; ≤ B_ii, equal for a decoupled arm). With Kp_i = ω² B̃_i joint i's
/// own loop, sqrt(Kp_i (B⁻¹)_ii), is then at most 3ω. The cap acts where two joint axes nearly
/// align: on the Franka Panda at the middle of its limits (joints 1 and 3 collinear at q2 = 0),
/// B_ii alone gives a 35 Hz mode in q1 − q3 that the 1 kHz loop with its 2 ms velocity filter
/// does not damp, and both drives saturate. `None` if B is not positive definite.
pub fn gain_inertia<const N: usize>(b: &robot::Matrix<N>) -> Option<Vector<N>> {
    let inv = b.cholesky()?.inverse();
    let r2 = LOOP_RATIO_MAX * LOOP_RATIO_MAX;
    Some(Vector::from_fn(|i, _| b[(i, i)].min(r2 / inv[(i, i)])))
}

/// Samples per period of the excitation for its peak position.
const PEAK_SAMPLES: usize = 2000;
/// Samples per period for its peak torques.
const TORQUE_SAMPLES: usize = 500;
/// Shrink factor of the excitation per torque check, and the number of checks.
const SHRINK: (f64, usize) = (0.8, 10);

/// Coefficients (a, b) of a default excitation by a deterministic rule. Joint i's deviation
/// from q_offset is a multisine Δ_i(t) = Σ_k A_k sin(ω_f k t + φ_ik), k = 1..5, ω_f = 2π · 0.1
/// Hz, with position amplitudes A_k ∝ 1/k (equal velocity amplitudes per harmonic), Schroeder's
/// phases φ_k = −π k (k − 1) / 5 (a low peak factor) and joint i shifted by i/N of the period
/// (φ_ik = φ_k + 2π k i / N, so that the joints do not move in phase); each joint is scaled so
/// that max_t |Δ_i| = q_amp_i (on 2000 samples of the period). Then, if at perfect tracking
/// (τ = B(q) q̈ + n(q, q̇) on 500 samples of the period) some |τ_i| exceeds half of tau_max_i,
/// every Δ is scaled by 0.8, at most ten times (down to 0.11). In the series of trajectory 2,
/// a_ik = ω_f k A_ik cos φ_ik, b_ik = −ω_f k A_ik sin φ_ik.
pub fn excitation<const N: usize>(
    q_offset: &[f64; N],
    q_amp: &[f64; N],
    tau_max: &[f64; N],
    chain: Option<&SerialChain<N>>,
) -> ([[f64; EXC_HARMONICS]; N], [[f64; EXC_HARMONICS]; N]) {
    let wf = 2.0 * PI * EXC_FREQ;
    let period = 1.0 / EXC_FREQ;
    let h = EXC_HARMONICS as f64;
    let norm: f64 = (1..=EXC_HARMONICS).map(|k| 1.0 / k as f64).sum();
    let mut a = [[0.0; EXC_HARMONICS]; N];
    let mut b = [[0.0; EXC_HARMONICS]; N];
    for i in 0..N {
        for k in 0..EXC_HARMONICS {
            let kk = (k + 1) as f64;
            let amp = 1.0 / kk / norm;
            let phase = -PI * kk * (kk - 1.0) / h + 2.0 * PI * kk * i as f64 / N as f64;
            let (s, c) = robot::math::sin_cos(phase);
            a[i][k] = wf * kk * amp * c;
            b[i][k] = -wf * kk * amp * s;
        }
    }
    let mut peak = [0.0f64; N];
    for j in 0..PEAK_SAMPLES {
        let t = period * j as f64 / PEAK_SAMPLES as f64;
        let [d, _, _] = fourier(EXC_FREQ, &a, &b, t);
        for i in 0..N {
            peak[i] = peak[i].max(d[i].abs());
        }
    }
    for i in 0..N {
        let scale = if peak[i] > 0.0 {
            q_amp[i] / peak[i]
        } else {
            0.0
        };
        for k in 0..EXC_HARMONICS {
            a[i][k] *= scale;
            b[i][k] *= scale;
        }
    }
    let Some(chain) = chain else {
        return (a, b);
    };
    let offset = Vector::from(*q_offset);
    // The largest |τ_i| / tau_max_i along the excitation scaled by `alpha`.
    let worst = |alpha: f64| {
        let mut worst = 0.0f64;
        for j in 0..TORQUE_SAMPLES {
            let t = period * j as f64 / TORQUE_SAMPLES as f64;
            let [d, dd, ddd] = fourier(EXC_FREQ, &a, &b, t);
            let (q, qd, qdd) = (offset + alpha * d, alpha * dd, alpha * ddd);
            let (bq, n) = chain.inertia_and_n(&q, &qd);
            let tau = bq * qdd + n;
            for i in 0..N {
                worst = worst.max(tau[i].abs() / tau_max[i]);
            }
        }
        worst
    };
    let mut alpha = 1.0;
    for _ in 0..SHRINK.1 {
        if worst(alpha) <= EXC_TORQUE_SHARE {
            break;
        }
        alpha *= SHRINK.0;
    }
    for i in 0..N {
        for k in 0..EXC_HARMONICS {
            a[i][k] *= alpha;
            b[i][k] *= alpha;
        }
    }
    (a, b)
}
