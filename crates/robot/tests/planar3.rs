//! Checks of the closed-form Planar3 dynamics against independent constructions: the geometric
//! Jacobians for B, forward kinematics for U, finite differences for g, Ḃ and the Christoffel
//! symbols, and energy conservation of the unforced frictionless arm.

use std::f64::consts::PI;

use nalgebra::{Matrix3, SymmetricEigen, Vector2, Vector3};
use robot::{Manipulator, Matrix, ParamError, Planar3, Planar3Params, Requirement, Vector, math};

#[path = "common/splitmix.rs"]
mod splitmix;
use splitmix::SplitMix64;

/// A random state: any configuration, joint speeds up to 3 rad/s.
fn state(rng: &mut SplitMix64) -> (Vector<3>, Vector<3>) {
    (rng.vector(-PI, PI), rng.vector(-3.0, 3.0))
}

const SAMPLES: usize = 1000;

fn max_abs(m: &Matrix<3>) -> f64 {
    m.iter().fold(0.0, |a, x| a.max(x.abs()))
}

fn unit(k: usize) -> Vector<3> {
    let mut e = Vector3::zeros();
    e[k] = 1.0;
    e
}

/// Joint positions and centres of mass in the plane, summed link by link (written here
/// independently of the crate's lumped coefficients).
fn kinematics(p: &Planar3Params, q: &Vector<3>) -> ([Vector2<f64>; 3], [Vector2<f64>; 3]) {
    let mut joints = [Vector2::zeros(); 3];
    let mut coms = [Vector2::zeros(); 3];
    let mut origin = Vector2::zeros();
    let mut theta = 0.0;
    for i in 0..3 {
        theta += q[i];
        let dir = Vector2::new(math::cos(theta), math::sin(theta));
        joints[i] = origin;
        coms[i] = origin + p.lc[i] * dir;
        origin += p.l[i] * dir;
    }
    (joints, coms)
}

/// B = Σ m_i J_P,iᵀ J_P,i + I_i J_O,iᵀ J_O,i + diag(kr² J_m), with the geometric Jacobian
/// columns J_P,i[:, j] = z × (p_c,i − p_j) for j ≤ i and J_O,i[j] = 1 for j ≤ i.
fn inertia_by_jacobians(p: &Planar3Params, q: &Vector<3>) -> Matrix<3> {
    let (joints, coms) = kinematics(p, q);
    let mut b = Matrix3::zeros();
    for (i, com) in coms.iter().enumerate() {
        let mut jp = nalgebra::Matrix2x3::zeros();
        let mut jo = nalgebra::RowVector3::zeros();
        for (j, joint) in joints.iter().enumerate().take(i + 1) {
            let r = com - joint;
            jp.set_column(j, &Vector2::new(-r.y, r.x));
            jo[j] = 1.0;
        }
        b += p.m[i] * jp.transpose() * jp + p.inertia[i] * jo.transpose() * jo;
    }
    for i in 0..3 {
        b[(i, i)] += p.kr[i] * p.kr[i] * p.jm[i];
    }
    b
}

/// Central-difference step for the derivative checks, near the optimum (ε/|f'''|)^(1/3) ≈ 6e-6
/// for O(1) angles.
///
/// Error of a central difference of B along a direction v (a unit vector, or q̇): rounding
/// ε |B| / δ plus truncation δ² |v|³ |B'''| / 6. With |B| ≤ 55 kg m², |B'''| ~ p2 + p23 + p3 ≈ 9
/// and |v| ≤ 3 rad/s that is ≈ 1.2e-9 + 4e-9 kg m²/s, i.e. ≲ 1e-10 of the natural unit
/// max|B| · max(1, |v|) used to normalise below (the rounding part does not shrink with |q̇|, so
/// the check is not relative to |Ḃ| itself, which vanishes at some states). Tolerance 1e-7 of
/// that unit: three orders above the estimate, far below any modelling error (a wrong
/// coefficient or sign in C is ≳ 1e-2 of the unit at a generic state).
const FD_STEP: f64 = 1e-5;
const FD_REL_TOL: f64 = 1e-7;

/// The unit FD errors of B along q̇ scale with, see [`FD_STEP`].
fn fd_unit(b: &Matrix<3>, qd: &Vector<3>) -> f64 {
    max_abs(b) * qd.amax().max(1.0)
}

/// ∂B/∂q_k by central differences.
fn d_inertia_fd(arm: &Planar3, q: &Vector<3>, k: usize) -> Matrix<3> {
    let e = unit(k) * FD_STEP;
    (arm.inertia(&(q + e)) - arm.inertia(&(q - e))) / (2.0 * FD_STEP)
}

#[test]
fn default_parameters_are_valid() {
    let p = Planar3Params::default();
    assert_eq!(p.validate(), Ok(()));
    let arm = Planar3::new(p.clone()).unwrap();
    assert_eq!(arm.params(), &p);
    assert_eq!(Planar3::default(), arm);
}

#[test]
fn inertia_is_symmetric_positive_definite_and_matches_jacobians() {
    let arm = Planar3::default();
    let mut rng = SplitMix64(1);
    let (mut min_eig, mut max_eig, mut max_rel_err) = (f64::INFINITY, 0.0f64, 0.0f64);
    for _ in 0..SAMPLES {
        let (q, _) = state(&mut rng);
        let b = arm.inertia(&q);
        assert_eq!(b, b.transpose(), "B not symmetric at q = {q:?}");
        assert!(b.cholesky().is_some(), "Cholesky failed at q = {q:?}");
        let eig = SymmetricEigen::new(b).eigenvalues;
        min_eig = min_eig.min(eig.min());
        max_eig = max_eig.max(eig.max());
        let reference = inertia_by_jacobians(arm.params(), &q);
        max_rel_err = max_rel_err.max(max_abs(&(b - reference)) / max_abs(&reference));
    }
    println!("B eigenvalues over {SAMPLES} states: [{min_eig:.4}, {max_eig:.4}] kg m²");
    println!("B vs geometric Jacobians: max relative error {max_rel_err:.2e}");
    assert!(min_eig > 0.0);
    // Both are a handful of rounded products and sums: agreement to a few ulps of |B|.
    assert!(max_rel_err < 1e-13, "{max_rel_err:e}");
}

#[test]
fn gravity_is_gradient_of_potential_energy() {
    let arm = Planar3::default();
    let p = arm.params();
    let mut rng = SplitMix64(2);
    let (mut max_rel_g, mut max_rel_u) = (0.0f64, 0.0f64);
    for _ in 0..SAMPLES {
        let (q, _) = state(&mut rng);
        // U against the forward kinematics: Σ m_i g y_c,i.
        let (_, coms) = kinematics(p, &q);
        let u_ref: f64 = (0..3).map(|i| p.m[i] * p.g * coms[i].y).sum();
        let u_scale = p.g
            * (0..3)
                .map(|i| p.m[i] * p.l.iter().sum::<f64>())
                .sum::<f64>();
        max_rel_u = max_rel_u.max((arm.potential_energy(&q) - u_ref).abs() / u_scale);
        // g against ∂U/∂q.
        let g = arm.gravity(&q);
        let g_fd = Vector3::from_fn(|k, _| {
            let e = unit(k) * FD_STEP;
            (arm.potential_energy(&(q + e)) - arm.potential_energy(&(q - e))) / (2.0 * FD_STEP)
        });
        let g_scale = arm.gravity(&Vector3::zeros()).amax();
        max_rel_g = max_rel_g.max((g - g_fd).amax() / g_scale);
    }
    println!("U vs kinematics: {max_rel_u:.2e}; g vs FD gradient of U: {max_rel_g:.2e} (relative)");
    assert!(max_rel_u < 1e-14, "{max_rel_u:e}");
    assert!(max_rel_g < FD_REL_TOL, "{max_rel_g:e}");
}

#[test]
fn bdot_minus_2c_is_skew_symmetric() {
    let arm = Planar3::default();
    let mut rng = SplitMix64(3);
    let mut worst = 0.0f64;
    for _ in 0..SAMPLES {
        let (q, qd) = state(&mut rng);
        // Ḃ = dB(q + s q̇)/ds at s = 0, by central differences along q̇.
        let bdot =
            (arm.inertia(&(q + qd * FD_STEP)) - arm.inertia(&(q - qd * FD_STEP))) / (2.0 * FD_STEP);
        let c = arm.coriolis(&q, &qd);
        let n = bdot - 2.0 * c;
        let scale = fd_unit(&arm.inertia(&q), &qd);
        worst = worst.max(max_abs(&(n + n.transpose())) / scale);
    }
    println!("max |N + Nᵀ| / (max|B| max(1, |q̇|)), N = Ḃ − 2C: {worst:.2e}");
    assert!(worst < FD_REL_TOL, "{worst:e}");
}

#[test]
fn coriolis_matches_christoffel_symbols_of_finite_difference_inertia() {
    let arm = Planar3::default();
    let mut rng = SplitMix64(4);
    let mut worst = 0.0f64;
    for _ in 0..SAMPLES {
        let (q, qd) = state(&mut rng);
        let d = [0, 1, 2].map(|k| d_inertia_fd(&arm, &q, k));
        // c_ij = Σ_k ½ (∂B_ij/∂q_k + ∂B_ik/∂q_j − ∂B_jk/∂q_i) q̇_k, term by term.
        let c_ref = Matrix3::from_fn(|i, j| {
            (0..3)
                .map(|k| 0.5 * (d[k][(i, j)] + d[j][(i, k)] - d[i][(j, k)]) * qd[k])
                .sum::<f64>()
        });
        let c = arm.coriolis(&q, &qd);
        worst = worst.max(max_abs(&(c - c_ref)) / fd_unit(&arm.inertia(&q), &qd));
        // ∂B/∂q1 = 0: a planar arm's inertia does not depend on the base angle.
        assert!(max_abs(&d[0]) < 1e-8, "{:?}", d[0]);
    }
    println!("C vs Christoffel symbols of FD ∂B/∂q: max relative error {worst:.2e}");
    assert!(worst < FD_REL_TOL, "{worst:e}");
}

#[test]
fn combined_and_separate_evaluations_agree() {
    let arm = Planar3::default();
    let p = arm.params();
    let mut rng = SplitMix64(5);
    for _ in 0..SAMPLES {
        let (q, qd) = state(&mut rng);
        let friction = Vector3::from_fn(|i, _| {
            p.fv[i] * qd[i] + p.fc[i] * math::tanh(qd[i] / p.coulomb_velocity)
        });
        assert_eq!(arm.friction(&qd), friction);
        let n_ref = arm.coriolis(&q, &qd) * qd + arm.gravity(&q) + arm.friction(&qd);
        let (b, n) = arm.inertia_and_n(&q, &qd);
        assert_eq!(b, arm.inertia(&q));
        assert_eq!(n, arm.n(&q, &qd));
        assert!(
            (n - n_ref).amax() <= 1e-12 * n_ref.amax(),
            "{n:?} vs {n_ref:?}"
        );
        let e = 0.5 * qd.dot(&(b * qd));
        assert!((arm.kinetic_energy(&q, &qd) - e).abs() <= 1e-14 * e);
    }
}

/// Cᵀq̇ in closed form equals the Christoffel matrix's transpose times q̇, and the momentum
/// observer's β = g + friction − Cᵀq̇ gives ṗ = τ − β: along a motion, d(B q̇)/dt by central
/// differences equals B q̈ + Ḃ q̇ = τ − n + (C + Cᵀ) q̇.
#[test]
fn coriolis_transpose_and_beta_agree_with_the_matrix() {
    let arm = Planar3::default();
    let mut rng = SplitMix64(7);
    for _ in 0..SAMPLES {
        let (q, qd) = state(&mut rng);
        let c = arm.coriolis(&q, &qd);
        let ct = arm.coriolis_transpose_qd(&q, &qd);
        let ct_ref = c.transpose() * qd;
        assert!(
            (ct - ct_ref).amax() <= 1e-12 * ct_ref.amax().max(1.0),
            "{ct:?} vs {ct_ref:?}"
        );
        let (b, beta) = arm.inertia_and_beta(&q, &qd);
        assert_eq!(b, arm.inertia(&q));
        let beta_ref = arm.gravity(&q) + arm.friction(&qd) - ct_ref;
        assert!((beta - beta_ref).amax() <= 1e-12 * beta_ref.amax());
        // ṗ = Ḃ q̇ + B q̈ with q̈ = 0: Ḃ q̇ = (C + Cᵀ) q̇ by central differences of B along q̇.
        let h = 1e-6;
        let bdot_qd = (arm.inertia(&(q + qd * h)) - arm.inertia(&(q - qd * h))) * qd / (2.0 * h);
        let bdot_ref = c * qd + ct;
        assert!((bdot_qd - bdot_ref).amax() <= 1e-6 * bdot_ref.amax().max(1.0));
    }
}

#[test]
fn forward_dynamics_inverts_the_model() {
    let arm = Planar3::default();
    let mut rng = SplitMix64(6);
    let mut worst = 0.0f64;
    for _ in 0..SAMPLES {
        let (q, qd) = state(&mut rng);
        let qdd = rng.vector(-50.0, 50.0);
        let (b, n) = arm.inertia_and_n(&q, &qd);
        let tau = b * qdd + n;
        let back = arm.forward_dynamics(&q, &qd, &tau);
        worst = worst.max((back - qdd).amax() / qdd.amax());
    }
    println!("forward_dynamics round trip: max relative error {worst:.2e}");
    // cond(B) ≲ 3e2 here (eigenvalues printed by the inertia test), so the solve loses at most
    // ~cond · ε ≈ 1e-13 relative; 1e-11 leaves margin for |τ| ≫ |B q̈| cancellation.
    assert!(worst < 1e-11, "{worst:e}");
}

/// Classical RK4 step of χ̇ = (q̇, f̂(χ, τ = 0)).
fn rk4_step(arm: &Planar3, q: &mut Vector<3>, qd: &mut Vector<3>, h: f64) {
    let tau = Vector3::zeros();
    let f = |q: &Vector<3>, qd: &Vector<3>| (*qd, arm.forward_dynamics(q, qd, &tau));
    let (k1q, k1v) = f(q, qd);
    let (k2q, k2v) = f(&(*q + 0.5 * h * k1q), &(*qd + 0.5 * h * k1v));
    let (k3q, k3v) = f(&(*q + 0.5 * h * k2q), &(*qd + 0.5 * h * k2v));
    let (k4q, k4v) = f(&(*q + h * k3q), &(*qd + h * k3v));
    *q += h / 6.0 * (k1q + 2.0 * k2q + 2.0 * k3q + k4q);
    *qd += h / 6.0 * (k1v + 2.0 * k2v + 2.0 * k3v + k4v);
}

/// Largest |E(t) − E(0)| / max(|E(0)|, T(0)) over 2 s of the unforced frictionless arm.
fn energy_drift(h: f64) -> f64 {
    let params = Planar3Params {
        fv: [0.0; 3],
        fc: [0.0; 3],
        ..Planar3Params::default()
    };
    let arm = Planar3::new(params).unwrap();
    let mut q = Vector3::new(0.3, -0.5, 0.8);
    let mut qd = Vector3::new(0.5, -0.3, 1.0);
    let energy =
        |q: &Vector<3>, qd: &Vector<3>| arm.kinetic_energy(q, qd) + arm.potential_energy(q);
    let e0 = energy(&q, &qd);
    let scale = e0.abs().max(arm.kinetic_energy(&q, &qd));
    let steps = (2.0 / h).round() as usize;
    let mut worst = 0.0f64;
    for _ in 0..steps {
        rk4_step(&arm, &mut q, &mut qd, h);
        worst = worst.max((energy(&q, &qd) - e0).abs() / scale);
    }
    worst
}

#[test]
fn unforced_frictionless_arm_conserves_energy() {
    let drift = energy_drift(1e-3);
    let drift_coarse = energy_drift(4e-3);
    println!(
        "RK4 relative energy drift over 2 s: {drift:.2e} at h = 1 ms, {drift_coarse:.2e} at h = 4 ms \
         (ratio {:.0}, h⁴ predicts 256)",
        drift_coarse / drift
    );
    assert!(drift < ENERGY_DRIFT_BOUND, "{drift:e}");
    // The error is the integrator's, not the model's: it shrinks like RK4's O(h⁴).
    assert!(
        drift_coarse / drift > 50.0,
        "ratio {}",
        drift_coarse / drift
    );
}

/// Bound on the relative energy drift of RK4 at h = 1 ms over 2 s (scale max(|E(0)|, T(0))).
///
/// RK4's global error is O(h⁴): with the fastest motion here (link 3, B33 ≈ 0.2 kg m², joint
/// speeds of a few rad/s) h ω ~ 1e-2, the energy error per step ~ (h ω)⁵ / 5! ≈ 1e-12 of the
/// exchanged energy, accumulating to ~1e-10 over 2000 steps at most; rounding adds only
/// ~√2000 · ε ≈ 1e-14. Measured: 1.7e-11 at h = 1 ms and 4.2e-9 at h = 4 ms (ratio 251 against
/// 4⁴ = 256, so the drift is truncation, not a model inconsistency). The bound is about 12× the
/// measured value; a model error that breaks conservation (e.g. a C not derived from B) drifts
/// by orders of magnitude more and does not shrink like h⁴.
const ENERGY_DRIFT_BOUND: f64 = 2e-10;

#[test]
fn validate_names_the_offending_parameter() {
    let mut p = Planar3Params::default();
    p.m[1] = -1.0;
    let err = p.validate().unwrap_err();
    assert_eq!(
        err,
        ParamError {
            name: "m",
            joint: Some(2),
            value: -1.0,
            requirement: Requirement::Positive,
        }
    );
    assert_eq!(err.to_string(), "parameter m[2] = -1: must be > 0");
    assert_eq!(Planar3::new(p).unwrap_err(), err);

    let mut p = Planar3Params::default();
    p.lc[2] = 0.25;
    assert_eq!(
        p.validate().unwrap_err().to_string(),
        "parameter lc[3] = 0.25: must be <= l[3] = 0.2"
    );

    let mut p = Planar3Params::default();
    p.fv[0] = f64::NAN;
    assert_eq!(
        p.validate().unwrap_err().to_string(),
        "parameter fv[1] = NaN: must be finite"
    );

    let p = Planar3Params {
        coulomb_velocity: 0.0,
        ..Planar3Params::default()
    };
    assert_eq!(
        p.validate().unwrap_err().to_string(),
        "parameter coulomb_velocity = 0: must be > 0"
    );

    let p = Planar3Params {
        g: -9.81,
        ..Planar3Params::default()
    };
    let err: Box<dyn std::error::Error> = Box::new(p.validate().unwrap_err());
    assert_eq!(err.to_string(), "parameter g = -9.81: must be >= 0");

    // Boundaries are accepted: centre of mass at either end, no rotor, no friction, no gravity.
    let p = Planar3Params {
        lc: [0.0, 0.66, 0.1],
        jm: [0.0; 3],
        fv: [0.0; 3],
        fc: [0.0; 3],
        g: 0.0,
        ..Planar3Params::default()
    };
    assert_eq!(p.validate(), Ok(()));
}

#[test]
fn gravity_torques_stay_within_torque_limits() {
    let arm = Planar3::default();
    let limits = [1825.0, 528.0, 71.0];
    // g_i is a positive combination of cos θ_i, cos θ_i+1, …: largest with the arm horizontal.
    let g0 = arm.gravity(&Vector3::zeros());
    println!(
        "gravity torques, arm horizontal (q = 0): {:.2} N m",
        g0.transpose()
    );
    for i in 0..3 {
        println!(
            "  joint {}: |g| = {:7.2} N m, limit {:6.0} N m ({:4.1} %)",
            i + 1,
            g0[i],
            limits[i],
            100.0 * g0[i] / limits[i]
        );
        assert!(g0[i] > 0.0 && g0[i] < limits[i]);
    }
    // That q = 0 is the worst case, checked over random configurations.
    let mut rng = SplitMix64(7);
    for _ in 0..SAMPLES {
        let g = arm.gravity(&rng.vector(-PI, PI));
        for i in 0..3 {
            assert!(g[i].abs() <= g0[i] * (1.0 + 1e-15), "{g:?}");
        }
    }
}
