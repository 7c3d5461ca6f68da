//! Parameters of the whole FD block and their validation.

#![forbid(unsafe_code)]

use std::fmt;

use robot::Vector;
use serde::{Deserialize, Serialize};

use super::differentiator::DiffOrder;
use super::filter::{FilterCoefficients, TS};
use super::gos::LocalFeedback;
use super::laws::{Law, LawGains};
use super::residuals::{LoadCoefficients, ThresholdMode};

/// What produces the actuator fault estimate Δτ̂ and r_τ. As an integer parameter: 1 or 2
/// ([`TryFrom<i32>`]). The GOS bank (sensor faults) runs with [`FdParams::law`] either way.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum ActuatorObserver {
    /// The paper's unknown-input observer (4) with [`FdParams::law`]; Δτ̂ = F * B(q̄) z2 (14).
    #[default]
    Uio,
    /// The generalized-momentum observer ([`super::momentum`]); Δτ̂ = r, or F * r with
    /// [`FdParams::momentum_filter`].
    Momentum,
}

impl TryFrom<i32> for ActuatorObserver {
    type Error = i32;
    fn try_from(v: i32) -> Result<Self, i32> {
        match v {
            1 => Ok(ActuatorObserver::Uio),
            2 => Ok(ActuatorObserver::Momentum),
            other => Err(other),
        }
    }
}

impl From<ActuatorObserver> for i32 {
    fn from(o: ActuatorObserver) -> i32 {
        match o {
            ActuatorObserver::Uio => 1,
            ActuatorObserver::Momentum => 2,
        }
    }
}

/// Parameters of the FD block. Vectors are per joint (index j = the paper's joint j + 1).
///
/// There is no `Default`: the gains and thresholds belong to a plant, so a set is either the
/// FMU's calibrated one for the default arm ([`crate::defaults::params`]) or written out in full.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct FdParams<const N: usize> {
    /// Input law of all sliding-mode observers, UIO and GOS.
    pub law: Law,
    /// What estimates the actuator faults: the paper's UIO or the generalized-momentum
    /// observer (baseline).
    pub actuator_observer: ActuatorObserver,
    /// Gains K_O,j > 0 of the momentum observer, ṙ = K_O (Δτ − r) \[1/s\].
    pub k_o: Vector<N>,
    /// With the momentum observer: Δτ̂ = F * r through the filter (12) instead of r (r is
    /// already a first-order filter of Δτ; (12) adds its lag).
    pub momentum_filter: bool,
    /// Super-twisting UIO (law 1 only; beyond the paper): between two samples the UIO compares
    /// χ̂1 with q̄ extrapolated along χ̂2 of the sample's start, q̄(t_k) + χ̂2(t_k) (t − t_k),
    /// instead of the held q̄(t_k). Held, e1 carries a sawtooth of q̇ Ts per sample, so the
    /// share of internal steps with sign e1 > 0, and with it the sample mean of z2 = α sign e1,
    /// follows the velocity instead of the unknown input: a slow error of Δτ̂ that peaks at the
    /// reversals (docs/calibration.md).
    pub st_extrapolate_q: bool,
    /// Super-twisting UIO (law 1 only; beyond the paper): cut-off f_c of the
    /// [`ChatterFilter`](super::filter::ChatterFilter) on B(q̄) z2 before the filter (12)
    /// \[Hz\]; 0 = none. In [0, 500).
    pub st_chatter_cutoff: f64,
    /// Super-twisting UIO (law 1 only; beyond the paper): cut-off f_v of a first-order low-pass
    /// z̄1 of z1 \[Hz\]; n̂ of (3) is then evaluated at χ̂2 + z̄1 instead of χ̂2. 0 = χ̂2 (the
    /// paper). In [0, 500). With q̄ held over the sample, z2 = α sign e1 can hold a large
    /// B⁻¹Δτ only by a lopsided duty cycle of sign e1, and then z1 = λ √|e1| sign e1 has a
    /// mean: χ̂1 moves at χ̂2 + z1, so on average χ̂2 = q̇ − z̄1, and n̂'s friction at χ̂2 is
    /// read at a velocity the arm does not have (docs/calibration.md#the-super-twisting-bias).
    pub st_velocity_cutoff: f64,
    /// Super-twisting UIO (law 1 only; beyond the paper): n̂'s Coulomb term at the
    /// differentiator's velocity v̂ instead of χ̂2 (+ z̄1). z̄1 takes the mean of the duty-cycle
    /// bias of χ̂2 out, but where a joint dwells near zero velocity, a few hundredths of rad/s
    /// of what is left flip F_c tanh(·/v_c) (v_c = 0.01 rad/s) across the stick band, for as
    /// long as the dwell: v̂ carries no bias of the UIO's injection. The suboptimal χ̂2 has no
    /// such bias and keeps its own, less noisy, velocity.
    pub st_coulomb_v_hat: bool,
    /// Suboptimal UIO (law 2 only; beyond the paper): cut-off f_c of the same
    /// [`ChatterFilter`](super::filter::ChatterFilter) on B(q̄) z2 before the filter (12)
    /// \[Hz\]; 0 = none. In [0, 500). The suboptimal z2 is continuous, but with q̄ held over
    /// the sample its ż2 = ±W switches on the sampled noise, and near a velocity reversal (no
    /// sawtooth of q̇ Ts to dither the switching) B z2 wanders by tens of N·m at 20–50 Hz, which
    /// (12) passes at a few per cent (docs/calibration.md#the-suboptimal-pre-filter).
    pub so_chatter_cutoff: f64,
    /// Internal integration step h of the observers and the differentiator \[s\]. Must divide the
    /// filter sample Ts = 1 ms into an integer number of steps.
    pub h: f64,
    /// Super-twisting λ_j of (7), (17).
    pub lambda: Vector<N>,
    /// Super-twisting α_j of (7), (17) \[rad/s²\]: must exceed the bound of the unknown input
    /// B⁻¹(Δτ − η) (8) for Δτ̂ to follow the fault rather than saturate at B α.
    pub alpha: Vector<N>,
    /// Suboptimal W_j = U_M,j of (10), (16) \[rad/s³\].
    pub u_m: Vector<N>,
    /// Suboptimal α* of (11), in (0, 3).
    pub alpha_star: f64,
    /// β > 0 of the suboptimal sliding variable σ'' = e2 + β e1 \[1/s\].
    pub beta: f64,
    /// Saturation z_max,j > 0 of the suboptimal injections z2_j, ρ_j \[rad/s²\] (see
    /// [`LawGains::z_max`]). It must exceed the largest fault acceleration to identify, and
    /// keep β z_max well below W = U_M.
    pub z_max: Vector<N>,
    /// Kp > 0 of the GOS local feedback (18) \[1/s²\].
    pub kp: f64,
    /// Kd > 0 of the GOS local feedback (18) \[1/s\].
    pub kd: f64,
    /// Order of the Levant differentiator of q̄ (see
    /// [`Differentiator`](super::differentiator::Differentiator) for why 2 is the default).
    pub diff_order: DiffOrder,
    /// Bound L of the differentiator: |q̈| ≤ L for the first order \[rad/s²\], |q⃛| ≤ L for the
    /// second \[rad/s³\].
    pub diff_l: f64,
    /// Filter (12) a.
    pub filter_a: f64,
    /// Filter (12) b.
    pub filter_b: f64,
    /// Actuator thresholds T_τ,j of (13), (21) \[N m\].
    pub t_tau: Vector<N>,
    /// How the actuator thresholds are set: fixed T_τ, or T_τ plus the filtered model-error
    /// bound of [`super::residuals::configuration_load`] (output `T_tau_eff`).
    pub threshold_mode: ThresholdMode,
    /// c_g,j ≥ 0, relative uncertainty of the gravity torque ĝ_j(q̄) in the threshold \[1\]
    /// (threshold mode 2).
    pub c_g: Vector<N>,
    /// c_b,j ≥ 0, relative uncertainty of the inertial torque (B̂(q̄) v̇)_j in the threshold, v̇
    /// the second-order differentiator's acceleration \[1\] (threshold mode 2).
    pub c_b: Vector<N>,
    /// T_rev,j ≥ 0, threshold allowance at a velocity reversal of joint j, weighted by
    /// exp(−|v̂_j| / v_rev) \[N m\] (threshold mode 2).
    pub t_rev: Vector<N>,
    /// v_rev > 0, the velocity width of the reversal allowance \[rad/s\].
    pub v_rev: f64,
    /// Sensor (GOS) thresholds T_q,k of (19)-(20) \[rad/s²\].
    pub t_q: Vector<N>,
    /// Beyond the paper: c_q,k ≥ 0, the allowance of T_q,k at a velocity reversal of joint k
    /// per unit of its acceleration, c_q,k |v̇̂_k| exp(−|v̂_k| / v_rev) filtered by (12) like ρ̃
    /// ([`super::residuals::reversal_allowance`], output `T_q_eff`), v̇̂ the second-order
    /// differentiator's acceleration \[s²/s², 1\]; 0: T_q,k fixed, as in the paper.
    pub c_q_rev: Vector<N>,
    /// Jump thresholds of q̄ \[rad\]: |q̄_j(k) − q̄_j(k−1) − χ̂2_j Ts| above T_jump,j over one
    /// sample is a step of sensor j (the arm cannot move that far in 1 ms beyond what the UIO
    /// predicts); it resolves the residuals of its window to sensor j ([`super::latch`]).
    pub t_jump: Vector<N>,
    /// Kink thresholds of q̄ \[rad\]: a change of q̄_j's slope, per sample, that the commanded
    /// torque does not explain and no acceleration step fits ([`super::kink`]) above T_kink,j
    /// is the start or end of a sensor ramp (an actuator fault steps the acceleration, not the
    /// slope); in an episode it resolves the residuals to sensor j like a jump, but opens no
    /// episode ([`super::latch`]).
    pub t_kink: Vector<N>,
    /// Beyond the paper, for joints with dry friction: no kink of q̄_j is reported where q̄_j's
    /// velocity is below v_stick anywhere in the kink test's window, and the kink test's model takes its
    /// Coulomb term at the differentiator's velocity v̂ instead of q̄'s central difference (a
    /// joint that sticks and breaks away kinks; tanh(q̄̇/v_c) of a noisy q̄̇ flips within the
    /// stick band) \[rad/s\]; 0: off, the test as the FD has it.
    pub v_stick: f64,
    /// Residuals are held at 0 for this long after the start (the observers start from an
    /// error and the filter from rest) \[s\].
    pub t_settle: f64,
    /// The least evidence (samples resolved to one row of Table II) that latches a row at the
    /// end of an isolation window, and the least number of flagged samples that latches
    /// "unknown" \[s\] ([`super::latch`]).
    pub t_confirm: f64,
    /// Length of the isolation window opened by the first flag of an episode \[s\].
    pub t_window: f64,
    /// In an episode without a jump of q̄, the pattern of sensor j counts for sensor j for this
    /// long from the episode's first flag and for actuator j after it; r_τ_j raised without
    /// interruption for longer than this also makes r_τ = r_q = e_j actuator j \[s\]
    /// ([`super::latch`], rule 1).
    pub t_persist: f64,
    /// Net evidence a refining row (sensor j → actuator j, actuator → several actuators,
    /// unknown → any row) needs to replace the latched one \[s\].
    pub t_replace: f64,
    /// A kink of q̄_j marks an episode whose first flag comes up to this long after it
    /// \[s\]: a ramp of a light link's sensor raises its residuals only once the offset has
    /// grown, long after the ramp's start ([`super::latch`], rule 1).
    pub t_kink_memory: f64,
    /// Faults occur on actuators only: the r_q are ignored and several r_τ at once mean several
    /// simultaneous actuator faults (Section VII).
    pub actuator_faults_only: bool,
}

/// A parameter value that [`FdParams::validate`] rejects.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FdParamError {
    /// The parameter's field name in [`FdParams`].
    pub name: &'static str,
    /// The component (0-based) for a per-joint parameter.
    pub index: Option<usize>,
    /// The rejected value.
    pub value: f64,
    /// What the value must satisfy.
    pub requirement: &'static str,
}

impl fmt::Display for FdParamError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self.index {
            Some(j) => write!(f, "FD parameter {}[{}] = {}", self.name, j, self.value)?,
            None => write!(f, "FD parameter {} = {}", self.name, self.value)?,
        }
        write!(f, ": {}", self.requirement)
    }
}

impl std::error::Error for FdParamError {}

fn check(
    ok: bool,
    name: &'static str,
    index: Option<usize>,
    value: f64,
    requirement: &'static str,
) -> Result<(), FdParamError> {
    if ok {
        Ok(())
    } else {
        Err(FdParamError {
            name,
            index,
            value,
            requirement,
        })
    }
}

fn positive(name: &'static str, index: Option<usize>, v: f64) -> Result<(), FdParamError> {
    check(
        v.is_finite() && v > 0.0,
        name,
        index,
        v,
        "must be finite and > 0",
    )
}

fn non_negative(name: &'static str, index: Option<usize>, v: f64) -> Result<(), FdParamError> {
    check(
        v.is_finite() && v >= 0.0,
        name,
        index,
        v,
        "must be finite and >= 0",
    )
}

impl<const N: usize> FdParams<N> {
    /// Check every parameter; the error names the first bad one, its index and value.
    pub fn validate(&self) -> Result<(), FdParamError> {
        check(
            (1..=64).contains(&N),
            "N",
            None,
            N as f64,
            "the number of joints must be in 1..=64",
        )?;
        positive("h", None, self.h)?;
        check(
            self.h <= TS * (1.0 + 1e-9) && self.substeps_unchecked().is_some(),
            "h",
            None,
            self.h,
            "must divide the filter sample Ts = 1 ms into an integer number of steps",
        )?;
        for j in 0..N {
            positive("lambda", Some(j), self.lambda[j])?;
            positive("alpha", Some(j), self.alpha[j])?;
            positive("u_m", Some(j), self.u_m[j])?;
            positive("z_max", Some(j), self.z_max[j])?;
            positive("t_tau", Some(j), self.t_tau[j])?;
            positive("t_q", Some(j), self.t_q[j])?;
            positive("t_jump", Some(j), self.t_jump[j])?;
            positive("t_kink", Some(j), self.t_kink[j])?;
            positive("k_o", Some(j), self.k_o[j])?;
            non_negative("c_g", Some(j), self.c_g[j])?;
            non_negative("c_b", Some(j), self.c_b[j])?;
            non_negative("t_rev", Some(j), self.t_rev[j])?;
            non_negative("c_q_rev", Some(j), self.c_q_rev[j])?;
            check(
                self.c_q_rev[j] == 0.0 || self.diff_order == DiffOrder::Second,
                "c_q_rev",
                Some(j),
                self.c_q_rev[j],
                "must be 0 with diff_order = 1 (no acceleration estimate)",
            )?;
            // The first-order differentiator estimates no acceleration (its z2 stays 0).
            check(
                self.c_b[j] == 0.0 || self.diff_order == DiffOrder::Second,
                "c_b",
                Some(j),
                self.c_b[j],
                "must be 0 with diff_order = 1 (no acceleration estimate)",
            )?;
        }
        positive("v_rev", None, self.v_rev)?;
        for (name, cutoff) in [
            ("st_chatter_cutoff", self.st_chatter_cutoff),
            ("so_chatter_cutoff", self.so_chatter_cutoff),
            ("st_velocity_cutoff", self.st_velocity_cutoff),
        ] {
            check(
                (0.0..0.5 / TS).contains(&cutoff),
                name,
                None,
                cutoff,
                "must be in [0, 500) Hz (below the Nyquist frequency of the 1 ms sample)",
            )?;
        }
        check(
            self.alpha_star.is_finite() && self.alpha_star > 0.0 && self.alpha_star < 3.0,
            "alpha_star",
            None,
            self.alpha_star,
            "must be in (0, 3) (11)",
        )?;
        positive("beta", None, self.beta)?;
        // Component i of GOS observer i follows q̄_i only through (18): without stiffness or
        // damping it runs (marginally) open loop on the model and drifts on its error.
        check(
            self.kp.is_finite() && self.kp > 0.0,
            "kp",
            None,
            self.kp,
            "must be finite and > 0 (local feedback (18))",
        )?;
        check(
            self.kd.is_finite() && self.kd > 0.0,
            "kd",
            None,
            self.kd,
            "must be finite and > 0 (local feedback (18))",
        )?;
        positive("diff_l", None, self.diff_l)?;
        check(
            self.filter_a.is_finite() && self.filter().is_stable(),
            "filter_a",
            None,
            self.filter_a,
            "must satisfy |a| < 0.2 (filter (12) stable)",
        )?;
        check(
            self.filter_b.is_finite() && self.filter_b != 0.0,
            "filter_b",
            None,
            self.filter_b,
            "must be finite and non-zero",
        )?;
        non_negative("t_settle", None, self.t_settle)?;
        non_negative("t_confirm", None, self.t_confirm)?;
        positive("t_window", None, self.t_window)?;
        non_negative("t_persist", None, self.t_persist)?;
        non_negative("t_replace", None, self.t_replace)?;
        non_negative("v_stick", None, self.v_stick)?;
        non_negative("t_kink_memory", None, self.t_kink_memory)?;
        Ok(())
    }

    /// Ts / h if it is an integer (to 1e-9 relative).
    fn substeps_unchecked(&self) -> Option<u32> {
        let m = (TS / self.h).round();
        ((1.0..=1e6).contains(&m) && (m * self.h - TS).abs() <= 1e-9 * TS).then_some(m as u32)
    }

    /// Number of internal steps h per filter sample Ts (1 if the parameters are invalid).
    pub fn substeps(&self) -> u32 {
        self.substeps_unchecked().unwrap_or(1)
    }

    /// The gains of the laws.
    pub fn law_gains(&self) -> LawGains<N> {
        LawGains {
            lambda: self.lambda,
            alpha: self.alpha,
            u_m: self.u_m,
            alpha_star: self.alpha_star,
            beta: self.beta,
            z_max: self.z_max,
        }
    }

    /// The coefficients of the configuration-dependent thresholds.
    pub fn load_coefficients(&self) -> LoadCoefficients<'_, N> {
        LoadCoefficients {
            c_g: &self.c_g,
            c_b: &self.c_b,
            t_rev: &self.t_rev,
            v_rev: self.v_rev,
        }
    }

    /// Whether T_q follows the reversal allowance (some c_q,k > 0).
    pub fn q_allowance(&self) -> bool {
        self.c_q_rev.iter().any(|&c| c > 0.0)
    }

    /// The GOS local feedback (18).
    pub fn local_feedback(&self) -> LocalFeedback {
        LocalFeedback {
            kp: self.kp,
            kd: self.kd,
        }
    }

    /// Whether the UIO sees q̄ extrapolated between samples: `st_extrapolate_q` with law 1.
    pub fn extrapolates_q(&self) -> bool {
        self.st_extrapolate_q && self.law == Law::SuperTwisting
    }

    /// Whether the UIO's n̂ takes its Coulomb term at v̂: `st_coulomb_v_hat` with law 1.
    pub fn coulomb_at_v_hat(&self) -> bool {
        self.st_coulomb_v_hat && self.law == Law::SuperTwisting
    }

    /// The cut-off of the UIO's z1 low-pass in effect \[Hz\]: `st_velocity_cutoff` with law 1,
    /// 0 (n̂ at χ̂2) with law 2, whose z1 is 0.
    pub fn velocity_cutoff(&self) -> f64 {
        match self.law {
            Law::SuperTwisting => self.st_velocity_cutoff,
            Law::Suboptimal => 0.0,
        }
    }

    /// The cut-off of the UIO's chatter pre-filter in effect \[Hz\]: `st_chatter_cutoff` with
    /// law 1, `so_chatter_cutoff` with law 2.
    pub fn chatter_cutoff(&self) -> f64 {
        match self.law {
            Law::SuperTwisting => self.st_chatter_cutoff,
            Law::Suboptimal => self.so_chatter_cutoff,
        }
    }

    /// The filter (12) coefficients.
    pub fn filter(&self) -> FilterCoefficients {
        FilterCoefficients {
            a: self.filter_a,
            b: self.filter_b,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::defaults;

    #[test]
    fn the_fmu_defaults_are_valid() {
        let p = defaults::params();
        assert_eq!(p.validate(), Ok(()));
        assert_eq!(p.substeps(), 4);
    }

    #[test]
    fn substeps_must_divide_the_sample() {
        let mut p = defaults::params();
        for (h, m) in [(1e-3, 1), (5e-4, 2), (2.5e-4, 4), (1e-4, 10), (1e-5, 100)] {
            p.h = h;
            assert_eq!(p.validate(), Ok(()), "h = {h}");
            assert_eq!(p.substeps(), m);
        }
        for h in [3e-4, 2e-3, 0.0, -1e-3, f64::NAN, f64::INFINITY, 7e-4] {
            p.h = h;
            let e = p.validate().unwrap_err();
            assert_eq!(e.name, "h", "h = {h}");
        }
    }

    #[test]
    fn errors_name_parameter_index_and_value() {
        let mut p = defaults::params();
        p.alpha[2] = -1.0;
        let e = p.validate().unwrap_err();
        assert_eq!((e.name, e.index, e.value), ("alpha", Some(2), -1.0));
        assert_eq!(
            e.to_string(),
            "FD parameter alpha[2] = -1: must be finite and > 0"
        );

        type Spoil = fn(&mut FdParams<3>);
        let cases: [(Spoil, &str); 30] = [
            (|p| p.c_g[0] = -0.1, "c_g"),
            (|p| p.c_b[2] = f64::NAN, "c_b"),
            (|p| p.t_rev[1] = f64::INFINITY, "t_rev"),
            (|p| p.v_rev = 0.0, "v_rev"),
            (|p| p.c_q_rev[2] = -1.0, "c_q_rev"),
            (|p| p.c_q_rev[0] = f64::NAN, "c_q_rev"),
            (|p| p.st_chatter_cutoff = 500.0, "st_chatter_cutoff"),
            (|p| p.st_chatter_cutoff = -1.0, "st_chatter_cutoff"),
            (|p| p.so_chatter_cutoff = f64::NAN, "so_chatter_cutoff"),
            (|p| p.so_chatter_cutoff = 600.0, "so_chatter_cutoff"),
            (
                |p| p.st_velocity_cutoff = f64::INFINITY,
                "st_velocity_cutoff",
            ),
            (|p| p.st_velocity_cutoff = -0.5, "st_velocity_cutoff"),
            (
                |p| {
                    p.diff_order = DiffOrder::First;
                    p.c_b[1] = 0.1;
                },
                "c_b",
            ),
            (|p| p.lambda[0] = 0.0, "lambda"),
            (|p| p.u_m[1] = f64::NAN, "u_m"),
            (|p| p.t_tau[1] = 0.0, "t_tau"),
            (|p| p.t_q[0] = -0.1, "t_q"),
            (|p| p.alpha_star = 3.0, "alpha_star"),
            (|p| p.beta = 0.0, "beta"),
            (|p| p.kp = -1.0, "kp"),
            (|p| p.kp = 0.0, "kp"),
            (|p| p.kd = 0.0, "kd"),
            (|p| p.kd = f64::INFINITY, "kd"),
            (|p| p.diff_l = 0.0, "diff_l"),
            (|p| p.filter_a = 0.2, "filter_a"),
            (|p| p.filter_b = 0.0, "filter_b"),
            (|p| p.t_confirm = -0.01, "t_confirm"),
            (|p| p.t_window = 0.0, "t_window"),
            (|p| p.t_persist = f64::NAN, "t_persist"),
            (|p| p.t_replace = -1.0, "t_replace"),
        ];
        for (spoil, name) in cases {
            let mut p = defaults::params();
            spoil(&mut p);
            assert_eq!(p.validate().unwrap_err().name, name);
        }
        let p = FdParams::<3> {
            kd: 0.0,
            ..defaults::params()
        };
        assert_eq!(
            p.validate().unwrap_err().to_string(),
            "FD parameter kd = 0: must be finite and > 0 (local feedback (18))"
        );
        let p = FdParams::<3> {
            t_settle: 0.0,
            t_confirm: 0.0,
            t_persist: 0.0,
            t_replace: 0.0,
            ..defaults::params()
        };
        assert_eq!(p.validate(), Ok(()), "zero times are allowed");
    }
}
