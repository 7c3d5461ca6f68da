//! Closed-form dynamics of the 3-link planar arm in a vertical plane, see [`Planar3`].

use nalgebra::{Matrix3, Vector3};

use crate::{Manipulator, Matrix, ParamError, Planar3Params, Vector, math};

/// 3-link planar arm in a vertical plane.
///
/// Kinematics: gravity along −y, q1 the absolute angle of link 1 from the horizontal x axis,
/// q2 and q3 relative angles, so link i points at θ_i = q1 + … + q_i. The centre of mass of
/// link i lies on the link at distance lc_i from joint i.
///
/// Dynamics in the textbook way (Siciliano, Sciavicco, Villani, Oriolo, *Robotics: Modelling,
/// Planning and Control*, ch. 7): B(q) = Σ m_i J_P,iᵀ J_P,i + I_i J_O,iᵀ J_O,i from the link
/// Jacobians, C(q, q̇) from the Christoffel symbols of the first kind, g(q) = ∂U/∂q; together
/// the paper's (1). The reflected rotor inertias kr_i² J_m,i are added on the diagonal of B; the
/// rotors' gyroscopic coupling with the links (the off-diagonal rotor terms, of order kr_i J_m,i
/// against kr_i² J_m,i) is neglected, as is the rotor mass (lumped into the link masses).
///
/// Every method is allocation-free and evaluates sin/cos of q1, q2, q3 once per call.
///
/// Serializes as its parameters; deserializing validates them and rebuilds the constants.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(try_from = "Planar3Params", into = "Planar3Params")]
pub struct Planar3 {
    params: Planar3Params,
    k: Coeffs,
}

/// Lumped constants of B and g, computed once from the parameters.
///
/// B(q) = K + 2-link-style cosine terms, see [`Planar3::inertia_from`]:
/// - `k11`, `k22`, `k33`: configuration-independent parts of B11, B22 (= B12's), B33 (= B13's,
///   B23's), rotors excluded;
/// - `p2 = m2 l1 lc2 + m3 l1 l2`, `p23 = m3 l1 lc3`, `p3 = m3 l2 lc3`: the coefficients of
///   cos q2, cos(q2 + q3), cos q3 (cosines of the angles between the link vectors);
/// - `r`: reflected rotor inertias kr_i² J_m,i;
/// - `a`: gravity coefficients, U = a1 sin θ1 + a2 sin θ2 + a3 sin θ3.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Coeffs {
    k11: f64,
    k22: f64,
    k33: f64,
    p2: f64,
    p23: f64,
    p3: f64,
    r: [f64; 3],
    a: [f64; 3],
}

impl Coeffs {
    fn new(p: &Planar3Params) -> Self {
        let [l1, l2, _] = p.l;
        let [lc1, lc2, lc3] = p.lc;
        let [m1, m2, m3] = p.m;
        let [i1, i2, i3] = p.inertia;
        // Σ m_i J_P,iᵀ J_P,i + I_i J_O,iᵀ J_O,i: link 3 contributes to every entry,
        // link 2 to the top-left 2×2 block, link 1 to B11 only.
        let k33 = i3 + m3 * lc3 * lc3;
        let k22 = i2 + m2 * lc2 * lc2 + m3 * l2 * l2 + k33;
        let k11 = i1 + m1 * lc1 * lc1 + (m2 + m3) * l1 * l1 + k22;
        Self {
            k11,
            k22,
            k33,
            p2: (m2 * lc2 + m3 * l2) * l1,
            p23: m3 * l1 * lc3,
            p3: m3 * l2 * lc3,
            r: [
                p.kr[0] * p.kr[0] * p.jm[0],
                p.kr[1] * p.kr[1] * p.jm[1],
                p.kr[2] * p.kr[2] * p.jm[2],
            ],
            a: [
                p.g * (m1 * lc1 + (m2 + m3) * l1),
                p.g * (m2 * lc2 + m3 * l2),
                p.g * m3 * lc3,
            ],
        }
    }
}

/// The configuration of a [`Planar3`] ([`Manipulator::configuration`]): the sines and cosines
/// a call needs, of the relative angles q2, q3, q2 + q3 (B and C) and of the absolute link
/// angles θ1, θ2, θ3 (g, U). Three `sin_cos`, the rest by angle addition.
#[derive(Clone, Copy, Debug)]
pub struct Trig {
    /// The (q1, q2, q3) these are of, and their own sines and cosines.
    q: Vector<3>,
    sc: [(f64, f64); 3],
    s2: f64,
    c2: f64,
    s3: f64,
    c3: f64,
    s23: f64,
    c23: f64,
    s_abs: [f64; 3],
    c_abs: [f64; 3],
}

impl Trig {
    #[inline]
    fn new(q: &Vector<3>) -> Self {
        Self::from_sc(q, [0, 1, 2].map(|i| math::sin_cos(q[i])))
    }

    /// At q, from the sines and cosines of `near` by angle addition ([`math::sin_cos_near`]).
    #[inline]
    fn near(q: &Vector<3>, near: &Self) -> Self {
        Self::from_sc(
            q,
            [0, 1, 2].map(|i| math::sin_cos_near(q[i], near.q[i], near.sc[i])),
        )
    }

    #[inline]
    fn from_sc(q: &Vector<3>, sc: [(f64, f64); 3]) -> Self {
        let [(s1, c1), (s2, c2), (s3, c3)] = sc;
        let s12 = s1 * c2 + c1 * s2;
        let c12 = c1 * c2 - s1 * s2;
        Self {
            q: *q,
            sc,
            s2,
            c2,
            s3,
            c3,
            s23: s2 * c3 + c2 * s3,
            c23: c2 * c3 - s2 * s3,
            s_abs: [s1, s12, s12 * c3 + c12 * s3],
            c_abs: [c1, c12, c12 * c3 - s12 * s3],
        }
    }
}

impl Planar3 {
    /// An arm with the given parameters, after [`Planar3Params::validate`].
    pub fn new(params: Planar3Params) -> Result<Self, ParamError> {
        params.validate()?;
        let k = Coeffs::new(&params);
        Ok(Self { params, k })
    }

    /// The parameters this arm was built from.
    pub fn params(&self) -> &Planar3Params {
        &self.params
    }

    /// Kinetic energy ½ q̇ᵀ B(q) q̇ \[J\] (links and reflected rotors).
    pub fn kinetic_energy(&self, q: &Vector<3>, qd: &Vector<3>) -> f64 {
        0.5 * qd.dot(&(self.inertia(q) * qd))
    }

    /// Potential energy Σ m_i g y_c,i \[J\], zero with the arm horizontal (y = 0 at joint 1).
    pub fn potential_energy(&self, q: &Vector<3>) -> f64 {
        let t = Trig::new(q);
        let a = &self.k.a;
        a[0] * t.s_abs[0] + a[1] * t.s_abs[1] + a[2] * t.s_abs[2]
    }

    /// B(q) with rotors; depends on q2, q3 only (a planar arm's inertia does not change
    /// with the base rotation q1).
    #[inline]
    fn inertia_from(&self, t: &Trig) -> Matrix<3> {
        let k = &self.k;
        let (w2, w23, w3) = (k.p2 * t.c2, k.p23 * t.c23, k.p3 * t.c3);
        let b11 = k.k11 + k.r[0] + 2.0 * (w2 + w23 + w3);
        let b12 = k.k22 + w2 + w23 + 2.0 * w3;
        let b13 = k.k33 + w23 + w3;
        let b22 = k.k22 + k.r[1] + 2.0 * w3;
        let b23 = k.k33 + w3;
        let b33 = k.k33 + k.r[2];
        Matrix3::new(b11, b12, b13, b12, b22, b23, b13, b23, b33)
    }

    /// C(q, q̇) from the Christoffel symbols of the first kind:
    /// c_ij = Σ_k ½ (∂B_ij/∂q_k + ∂B_ik/∂q_j − ∂B_jk/∂q_i) q̇_k, i.e. C = ½ (Ḃ + P − Pᵀ) with
    /// P_ij = Σ_k ∂B_ik/∂q_j q̇_k, column j of P being (∂B/∂q_j) q̇. Ḃ − 2C = Pᵀ − P is then
    /// skew-symmetric by construction.
    #[inline]
    fn coriolis_from(&self, t: &Trig, qd: &Vector<3>) -> Matrix<3> {
        let k = &self.k;
        let (h2, h23, h3) = (k.p2 * t.s2, k.p23 * t.s23, k.p3 * t.s3);
        // ∂B/∂q1 = 0. ∂B/∂q2 and ∂B/∂q3, differentiating the cosines of inertia_from.
        let d2 = -Matrix3::new(
            2.0 * (h2 + h23),
            h2 + h23,
            h23,
            h2 + h23,
            0.0,
            0.0,
            h23,
            0.0,
            0.0,
        );
        let d3 = -Matrix3::new(
            2.0 * (h23 + h3),
            h23 + 2.0 * h3,
            h23 + h3,
            h23 + 2.0 * h3,
            2.0 * h3,
            h3,
            h23 + h3,
            h3,
            0.0,
        );
        let bdot = d2 * qd[1] + d3 * qd[2];
        let p = Matrix3::from_columns(&[Vector3::zeros(), d2 * qd, d3 * qd]);
        0.5 * (bdot + p - p.transpose())
    }

    /// g(q) = ∂U/∂q: joint i carries the weight of links i..3, so g_i sums the
    /// absolute-angle cosines from link i outwards.
    #[inline]
    fn gravity_from(&self, t: &Trig) -> Vector<3> {
        let a = &self.k.a;
        let g3 = a[2] * t.c_abs[2];
        let g2 = a[1] * t.c_abs[1] + g3;
        let g1 = a[0] * t.c_abs[0] + g2;
        Vector3::new(g1, g2, g3)
    }

    /// C(q, q̇) q̇ without the matrix: with u = (∂B/∂q₂) q̇ and v = (∂B/∂q₃) q̇ (the columns of P
    /// in [`Self::coriolis_from`]), C q̇ = ½ (Ḃ + P − Pᵀ) q̇ = Ḃ q̇ − ½ (0, q̇ᵀu, q̇ᵀv) and
    /// Ḃ q̇ = u q̇₂ + v q̇₃. About 40 flops instead of five 3×3 matrices; equal to
    /// `coriolis_from(t, qd) * qd` to rounding (tests/planar3.rs).
    #[inline]
    fn coriolis_qd_from(&self, t: &Trig, qd: &Vector<3>) -> Vector<3> {
        let (u, v) = self.partials_qd(t, qd);
        let (a, b, c) = (qd[0], qd[1], qd[2]);
        let qu = a * u[0] + b * u[1] + c * u[2];
        let qv = a * v[0] + b * v[1] + c * v[2];
        Vector3::new(
            u[0] * b + v[0] * c,
            u[1] * b + v[1] * c - 0.5 * qu,
            u[2] * b + v[2] * c - 0.5 * qv,
        )
    }

    /// Cᵀ(q, q̇) q̇ = ½ q̇ᵀ (∂B/∂q_j) q̇ = (0, ½ q̇ᵀu, ½ q̇ᵀv), with u, v of
    /// [`Self::coriolis_qd_from`] (∂B/∂q₁ = 0).
    #[inline]
    fn coriolis_transpose_qd_from(&self, t: &Trig, qd: &Vector<3>) -> Vector<3> {
        let (u, v) = self.partials_qd(t, qd);
        let (a, b, c) = (qd[0], qd[1], qd[2]);
        Vector3::new(
            0.0,
            0.5 * (a * u[0] + b * u[1] + c * u[2]),
            0.5 * (a * v[0] + b * v[1] + c * v[2]),
        )
    }

    /// u = (∂B/∂q₂) q̇ and v = (∂B/∂q₃) q̇, differentiating the cosines of
    /// [`Self::inertia_from`].
    #[inline]
    fn partials_qd(&self, t: &Trig, qd: &Vector<3>) -> ([f64; 3], [f64; 3]) {
        let k = &self.k;
        let (h2, h23, h3) = (k.p2 * t.s2, k.p23 * t.s23, k.p3 * t.s3);
        let (a, b, c) = (qd[0], qd[1], qd[2]);
        let u = [
            -(2.0 * (h2 + h23) * a + (h2 + h23) * b + h23 * c),
            -(h2 + h23) * a,
            -h23 * a,
        ];
        let v = [
            -(2.0 * (h23 + h3) * a + (h23 + 2.0 * h3) * b + (h23 + h3) * c),
            -((h23 + 2.0 * h3) * a + 2.0 * h3 * b + h3 * c),
            -((h23 + h3) * a + h3 * b),
        ];
        (u, v)
    }

    #[inline]
    fn n_from(&self, t: &Trig, qd: &Vector<3>) -> Vector<3> {
        self.coriolis_qd_from(t, qd) + self.gravity_from(t) + self.friction(qd)
    }
}

impl Default for Planar3 {
    /// The arm with [`Planar3Params::default`] (representative, not identified, values).
    fn default() -> Self {
        Self::new(Planar3Params::default()).expect("default parameters are valid")
    }
}

impl Manipulator<3> for Planar3 {
    type Configuration = Trig;

    fn configuration(&self, q: &Vector<3>) -> Trig {
        Trig::new(q)
    }

    /// The sines and cosines of q from `near`'s by angle addition ([`math::sin_cos_near`]).
    fn configuration_near(&self, q: &Vector<3>, near: &Trig) -> Trig {
        Trig::near(q, near)
    }

    fn inertia_at(&self, t: &Trig) -> Matrix<3> {
        self.inertia_from(t)
    }

    fn n_at(&self, t: &Trig, qd: &Vector<3>) -> Vector<3> {
        self.n_from(t, qd)
    }

    fn gravity_at(&self, t: &Trig) -> Vector<3> {
        self.gravity_from(t)
    }

    fn inertia(&self, q: &Vector<3>) -> Matrix<3> {
        self.inertia_from(&Trig::new(q))
    }

    fn coriolis(&self, q: &Vector<3>, qd: &Vector<3>) -> Matrix<3> {
        self.coriolis_from(&Trig::new(q), qd)
    }

    fn gravity(&self, q: &Vector<3>) -> Vector<3> {
        self.gravity_from(&Trig::new(q))
    }

    /// F_v q̇ + F_c tanh(q̇ / v_c): viscous plus Coulomb smoothed over ±v_c so that the plant's
    /// ODE stays Lipschitz (no sticking model). Set `fc = 0` for the paper's viscous-only (1).
    fn friction(&self, qd: &Vector<3>) -> Vector<3> {
        let p = &self.params;
        let vc = p.coulomb_velocity;
        Vector3::from_fn(|i, _| p.fv[i] * qd[i] + p.fc[i] * math::tanh(qd[i] / vc))
    }

    fn coulomb(&self, qd: &Vector<3>) -> Vector<3> {
        let p = &self.params;
        Vector3::from_fn(|i, _| p.fc[i] * math::tanh(qd[i] / p.coulomb_velocity))
    }

    fn n(&self, q: &Vector<3>, qd: &Vector<3>) -> Vector<3> {
        self.n_from(&Trig::new(q), qd)
    }

    fn inertia_and_n(&self, q: &Vector<3>, qd: &Vector<3>) -> (Matrix<3>, Vector<3>) {
        let t = Trig::new(q);
        (self.inertia_from(&t), self.n_from(&t, qd))
    }

    fn coriolis_transpose_qd(&self, q: &Vector<3>, qd: &Vector<3>) -> Vector<3> {
        self.coriolis_transpose_qd_from(&Trig::new(q), qd)
    }

    fn inertia_and_beta(&self, q: &Vector<3>, qd: &Vector<3>) -> (Matrix<3>, Vector<3>) {
        let t = Trig::new(q);
        let beta =
            self.gravity_from(&t) + self.friction(qd) - self.coriolis_transpose_qd_from(&t, qd);
        (self.inertia_from(&t), beta)
    }
}

impl From<Planar3> for Planar3Params {
    fn from(p: Planar3) -> Self {
        p.params
    }
}

impl TryFrom<Planar3Params> for Planar3 {
    type Error = ParamError;
    fn try_from(p: Planar3Params) -> Result<Self, ParamError> {
        Planar3::new(p)
    }
}
