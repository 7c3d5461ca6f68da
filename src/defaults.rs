//! Default parameters of the FMU for the default plant: gains from the bounds of the unknown
//! input by the rules (8) and (11), thresholds from the fault-free calibration.
//!
//! The bounds are measured by `cargo run --release --example fd_bounds` on the default plant
//! (noise on), fault-free with masses, inertias and viscous friction off by ±10 %, and with the
//! paper's actuator faults −50, −20, −10 N·m on joints 1, 2, 3: the unknown input of (6) once the
//! observer slides, φ = B⁻¹(Δτ − η) = q̈ − f̂(τ, q̄, q̇), and its rate φ̇ (fault-free: a step
//! fault has no bounded rate; the sliding is lost for a few ms at its onset, which is what makes
//! it visible).

use crate::fd::FdParams;
use crate::fmu::N;
use robot::Vector;

/// f⁺ of (8): max |φ_j| over the scenarios above [rad/s²] (the actuator faults dominate:
/// 2.24 on joint 1 with −50 N·m, 7.09 on joint 2 with −20 N·m, 59.3 on joint 3 with −10 N·m, whose
/// link has B33 ≈ 0.2 kg·m²; fault-free with ±10 % model error: 1.40, 2.62, 6.33).
pub const F_PLUS: [f64; N] = [2.25, 7.1, 59.3];

/// f⁺ of (11): max |φ̇_j| fault-free with ±10 % model error [rad/s³] (Coulomb friction reversals
/// dominate).
pub const F_PLUS_DOT: [f64; N] = [92.1, 244.5, 1088.5];

/// Margin on the measured bounds: the gains are set for 1.5 × the largest value seen.
pub const MARGIN: f64 = 1.5;

/// ν of (8), 0 < ν < 1.
pub const NU: f64 = 0.5;

/// α* of (11): with α* = 1 the two bounds of (11) coincide at W > 2 f⁺.
pub const ALPHA_STAR: f64 = 1.0;

/// Super-twisting α of (8): α > f⁺, with the margin.
pub fn alpha() -> Vector<N> {
    Vector::<N>::from_fn(|j, _| MARGIN * F_PLUS[j])
}

/// The smallest λ that (8) allows for α and f⁺: √(2/(α − f⁺)) (α + f⁺)(1 + ν)/(1 − ν).
pub fn lambda_min(alpha: f64, f_plus: f64) -> f64 {
    (2.0 / (alpha - f_plus)).sqrt() * (alpha + f_plus) * (1.0 + NU) / (1.0 - NU)
}

/// Super-twisting λ of (8), 10 % above its bound.
pub fn lambda() -> Vector<N> {
    let a = alpha();
    Vector::<N>::from_fn(|j, _| 1.1 * lambda_min(a[j], F_PLUS[j]))
}

/// The smallest W that (11) allows: max(f⁺/α*, 4f⁺/(3 − α*)).
pub fn w_min(f_plus_dot: f64) -> f64 {
    (f_plus_dot / ALPHA_STAR).max(4.0 * f_plus_dot / (3.0 - ALPHA_STAR))
}

/// Suboptimal W = U_M of (11), with the margin.
pub fn u_m() -> Vector<N> {
    Vector::<N>::from_fn(|j, _| MARGIN * w_min(F_PLUS_DOT[j]))
}

/// The FMU's default parameter set.
pub fn params() -> FdParams<N> {
    let u_m = u_m();
    FdParams {
        alpha: alpha(),
        lambda: lambda(),
        u_m,
        alpha_star: ALPHA_STAR,
        // The suboptimal injection must reach the fault accelerations f⁺ (with margin): above
        // that it only feeds the transient (fd::params::FdParams::z_max).
        z_max: alpha(),
        ..FdParams::default()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_default_gains_satisfy_8_and_11() {
        let p = params();
        for j in 0..N {
            assert!(p.alpha[j] > F_PLUS[j], "(8): alpha > f+");
            assert!(
                p.lambda[j] > lambda_min(p.alpha[j], F_PLUS[j]),
                "(8): lambda bound"
            );
            assert!(p.u_m[j] > w_min(F_PLUS_DOT[j]), "(11): W bound");
            assert!(
                p.z_max[j] > F_PLUS[j],
                "the saturation leaves the fault reachable"
            );
        }
        assert!(p.alpha_star > 0.0 && p.alpha_star < 3.0);
        p.validate().expect("valid");
    }
}
