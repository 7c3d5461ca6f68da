//! What the unit tests share: tiny manipulators and a plant integrator (independent of
//! `robot::Planar3`), and residual patterns written as bit masks.

#![forbid(unsafe_code)]

use nalgebra::Matrix3;
use robot::{Manipulator, Matrix, Vector};
use serde::{Deserialize, Serialize};

/// Number of joints of the residual patterns of the isolation and latch tests.
pub const N: usize = 3;

/// The residual vector of a bit mask, entry k = bit k (`0b010` is e_2 of the paper).
pub fn bits(mask: u8) -> [bool; N] {
    std::array::from_fn(|k| mask & (1 << k) != 0)
}

/// Decoupled double integrators: B = diag(m), n = 0.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct DoubleIntegrator<const N: usize> {
    pub m: Vector<N>,
}

impl<const N: usize> DoubleIntegrator<N> {
    pub fn new(m: [f64; N]) -> Self {
        Self { m: Vector::from(m) }
    }
}

impl<const N: usize> Manipulator<N> for DoubleIntegrator<N> {
    type Configuration = Vector<N>;
    fn configuration(&self, q: &Vector<N>) -> Vector<N> {
        *q
    }
    fn inertia_at(&self, q: &Vector<N>) -> Matrix<N> {
        self.inertia(q)
    }
    fn n_at(&self, q: &Vector<N>, qd: &Vector<N>) -> Vector<N> {
        self.n(q, qd)
    }
    fn gravity_at(&self, q: &Vector<N>) -> Vector<N> {
        self.gravity(q)
    }
    fn inertia(&self, _q: &Vector<N>) -> Matrix<N> {
        Matrix::from_diagonal(&self.m)
    }
    fn coriolis(&self, _q: &Vector<N>, _qd: &Vector<N>) -> Matrix<N> {
        Matrix::zeros()
    }
    fn gravity(&self, _q: &Vector<N>) -> Vector<N> {
        Vector::zeros()
    }
    fn friction(&self, _qd: &Vector<N>) -> Vector<N> {
        Vector::zeros()
    }
}

/// Three coupled bodies: constant, full SPD inertia B, a coupling spring K (its potential
/// ½ qᵀKq plays the role of gravity, g = K q, position-dependent like a robot's) and viscous
/// damping D q̇. Open-loop stable (B, K, D SPD), so each GOS observer's component i, which runs
/// on the model alone, is stable too.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct Coupled3 {
    pub b: Matrix3<f64>,
    pub k: Matrix3<f64>,
    pub d: Matrix3<f64>,
}

impl Default for Coupled3 {
    fn default() -> Self {
        Self {
            b: Matrix3::new(2.0, 0.5, 0.2, 0.5, 1.5, 0.3, 0.2, 0.3, 1.0),
            k: Matrix3::new(40.0, -20.0, 10.0, -20.0, 30.0, -8.0, 10.0, -8.0, 20.0),
            d: Matrix3::new(4.0, 0.5, 0.0, 0.5, 3.0, 0.5, 0.0, 0.5, 2.0),
        }
    }
}

impl Manipulator<3> for Coupled3 {
    type Configuration = Vector<3>;
    fn configuration(&self, q: &Vector<3>) -> Vector<3> {
        *q
    }
    fn inertia_at(&self, q: &Vector<3>) -> Matrix<3> {
        self.inertia(q)
    }
    fn n_at(&self, q: &Vector<3>, qd: &Vector<3>) -> Vector<3> {
        self.n(q, qd)
    }
    fn gravity_at(&self, q: &Vector<3>) -> Vector<3> {
        self.gravity(q)
    }
    fn inertia(&self, _q: &Vector<3>) -> Matrix<3> {
        self.b
    }
    fn coriolis(&self, _q: &Vector<3>, _qd: &Vector<3>) -> Matrix<3> {
        Matrix::zeros()
    }
    fn gravity(&self, q: &Vector<3>) -> Vector<3> {
        self.k * q
    }
    fn friction(&self, qd: &Vector<3>) -> Vector<3> {
        self.d * qd
    }
}

/// Integrate the plant q̈ = B⁻¹(q)(τ(t) − n(q, q̇)) from t over h with `substeps` RK4 steps.
/// `tau(t)` is the actual torque (nominal plus actuator fault).
pub fn rk4_step<const N: usize, R: Manipulator<N>>(
    model: &R,
    q: &Vector<N>,
    qd: &Vector<N>,
    t: f64,
    h: f64,
    substeps: usize,
    tau: impl Fn(f64) -> Vector<N>,
) -> (Vector<N>, Vector<N>) {
    let dt = h / substeps as f64;
    let (mut q, mut qd) = (*q, *qd);
    let acc = |t: f64, q: &Vector<N>, qd: &Vector<N>| model.forward_dynamics(q, qd, &tau(t));
    for s in 0..substeps {
        let t = t + s as f64 * dt;
        let k1v = qd;
        let k1a = acc(t, &q, &qd);
        let k2v = qd + k1a * (0.5 * dt);
        let k2a = acc(t + 0.5 * dt, &(q + k1v * (0.5 * dt)), &k2v);
        let k3v = qd + k2a * (0.5 * dt);
        let k3a = acc(t + 0.5 * dt, &(q + k2v * (0.5 * dt)), &k3v);
        let k4v = qd + k3a * dt;
        let k4a = acc(t + dt, &(q + k3v * dt), &k4v);
        q += (k1v + k2v * 2.0 + k3v * 2.0 + k4v) * (dt / 6.0);
        qd += (k1a + k2a * 2.0 + k3a * 2.0 + k4a) * (dt / 6.0);
    }
    (q, qd)
}
