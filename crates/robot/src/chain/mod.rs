//! Any serial manipulator: [`SerialChain`], revolute and prismatic joints with their links,
//! built from data or (feature `urdf`) from a URDF and an optional TOML side file.
//!
//! Pinocchio's split: the chain is a constant model; every algorithm fills a small workspace on
//! the stack (fixed-size arrays of [`spatial`] vectors, no allocation) and is named after
//! Featherstone's: [`SerialChain::crba`] (composite-rigid-body algorithm) for B(q),
//! [`SerialChain::rnea`] (recursive Newton-Euler) for inverse dynamics, n(q, q̇) and g(q),
//! [`SerialChain::aba`] (articulated-body algorithm, aba.rs) for the forward dynamics q̈.
//! All spatial quantities are expressed in the root frame (the URDF's root link), so the
//! recursions need no frame changes between bodies: body poses come from one forward pass.

mod aba;
mod error;
mod spatial;
#[cfg(feature = "urdf")]
mod urdf;

use nalgebra::{Matrix3, Vector3};
use serde::{Deserialize, Serialize};

pub use error::ChainError;
#[cfg(feature = "urdf")]
pub use urdf::{ChainDescription, SideFile, SideJoint};

use crate::{Manipulator, Matrix, Vector, math};
use spatial::{Force, Inertia, Motion};

/// The motion a joint allows about (revolute) or along (prismatic) its axis.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum JointKind {
    /// Rotation by q \[rad\] about the axis (URDF `revolute` and `continuous`).
    Revolute,
    /// Translation by q \[m\] along the axis.
    Prismatic,
}

/// One moving joint of a chain and the body it moves (its child link with every link fixed to
/// it merged in), with the drive data URDF does not carry.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ChainJoint {
    /// Joint name (the URDF's).
    pub name: String,
    /// Revolute or prismatic.
    pub kind: JointKind,
    /// Orientation of the joint frame in the previous body's frame at q = 0 (for the first
    /// joint: in the root frame), fixed joints on the way composed in.
    pub rotation: Matrix3<f64>,
    /// Origin of the joint frame in the previous body's frame \[m\].
    pub translation: Vector3<f64>,
    /// Joint axis in the joint frame (normalized by [`SerialChain::new`]).
    pub axis: Vector3<f64>,
    /// Mass of the body \[kg\].
    pub mass: f64,
    /// Centre of mass in the joint frame \[m\].
    pub com: Vector3<f64>,
    /// Inertia about the centre of mass, joint-frame axes \[kg m²\].
    pub inertia: Matrix3<f64>,
    /// Rotor inertia J_m, motor side \[kg m²\]; enters B as kr² J_m.
    pub jm: f64,
    /// Gear ratio kr (motor turns per joint turn).
    pub kr: f64,
    /// Viscous friction F_v, joint side \[N m s/rad or N s/m\].
    pub fv: f64,
    /// Coulomb friction level F_c, joint side \[N m or N\].
    pub fc: f64,
    /// Torque (force) limit of the drive; infinite where none is known.
    pub tau_max: f64,
}

/// A joint's constants in the form the algorithms use.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Body {
    kind: JointKind,
    rotation: Matrix3<f64>,
    translation: Vector3<f64>,
    /// The axis in the previous body's frame, `rotation` · axis.
    axis_before: Vector3<f64>,
    /// `rotation` [a]× and `rotation` [a]×², so that the joint frame after a rotation by q is
    /// `rotation` + sin q `rot_k` + (1 − cos q) `rot_k2` (Rodrigues) without a matrix product.
    rot_k: Matrix3<f64>,
    rot_k2: Matrix3<f64>,
    /// Inertia about the joint-frame origin, joint-frame axes.
    inertia: Inertia,
}

/// An N-joint serial manipulator: τ = B(q) q̈ + C(q, q̇) q̇ + g(q) + F_v q̇ + F_c tanh(q̇ / v_c),
/// with the conventions of [`crate::Planar3`]: the reflected rotor inertias kr² J_m on the
/// diagonal of B only (the rotors' gyroscopic coupling and their mass are neglected), C from the
/// Christoffel symbols of B, Coulomb friction smoothed over ±v_c. Gravity acts along −z of the
/// root frame.
///
/// The rigid-body algorithms ([`Self::crba`], [`Self::rnea`], [`Self::generalized_gravity`],
/// [`Self::coriolis_qd`], [`Self::coriolis_transpose_qd`]) leave the rotors and friction out,
/// like Pinocchio's with no armature; the [`Manipulator`] methods add them.
///
/// Serialized as what [`Self::new`] takes (name, joints, g, v_c) and rebuilt through it on
/// deserialization, so a snapshot (an FMU state, the diagnoser's) can never hold a chain that
/// `new` would refuse.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(into = "ChainData", try_from = "ChainData")]
pub struct SerialChain<const N: usize> {
    name: String,
    joints: [ChainJoint; N],
    bodies: [Body; N],
    /// kr² J_m per joint.
    rotor: Vector<N>,
    fv: Vector<N>,
    fc: Vector<N>,
    tau_max: Vector<N>,
    g: f64,
    coulomb_velocity: f64,
}

/// The serialized form of a [`SerialChain`]: the arguments of [`SerialChain::new`].
#[derive(Serialize, Deserialize)]
struct ChainData {
    name: String,
    joints: Vec<ChainJoint>,
    g: f64,
    coulomb_velocity: f64,
}

impl<const N: usize> From<SerialChain<N>> for ChainData {
    fn from(c: SerialChain<N>) -> Self {
        Self {
            name: c.name,
            joints: c.joints.into(),
            g: c.g,
            coulomb_velocity: c.coulomb_velocity,
        }
    }
}

impl<const N: usize> TryFrom<ChainData> for SerialChain<N> {
    type Error = ChainError;
    fn try_from(d: ChainData) -> Result<Self, ChainError> {
        Self::from_joints(d.name, d.joints, d.g, d.coulomb_velocity)
    }
}

/// The configuration of a [`SerialChain`] ([`Manipulator::configuration`]), what one forward
/// pass over q gives every algorithm: joint motion subspaces S_i and body inertias in the root
/// frame, and the sines and cosines of the revolute joints' q_i (for
/// [`Manipulator::configuration_near`]).
#[derive(Clone, Debug)]
pub struct ChainConfiguration<const N: usize> {
    q: Vector<N>,
    /// (sin q_i, cos q_i) of a revolute joint, (0, 1) of a prismatic one.
    trig: [(f64, f64); N],
    s: [Motion; N],
    body: [Inertia; N],
}

type Frames<const N: usize> = ChainConfiguration<N>;

impl<const N: usize> SerialChain<N> {
    /// [`Self::new`] from a list of joints, which must be N long ([`ChainError::JointCount`]
    /// otherwise): the form a URDF, a serialized chain or an FMU's parameters give.
    pub fn from_joints(
        name: impl Into<String>,
        joints: Vec<ChainJoint>,
        g: f64,
        coulomb_velocity: f64,
    ) -> Result<Self, ChainError> {
        let found = joints.len();
        let joints: [ChainJoint; N] = joints.try_into().map_err(|_| ChainError::JointCount {
            found,
            supported: N,
        })?;
        Self::new(name, joints, g, coulomb_velocity)
    }

    /// A chain from its joints, root first. `g` is the gravity acceleration along −z of the
    /// root frame, `coulomb_velocity` the smoothing velocity v_c of the Coulomb terms.
    ///
    /// Checks what makes the model physical: nonzero axes (normalized here); per body a mass > 0
    /// and a positive-definite inertia about the centre of mass (a body with neither is
    /// reported as missing its inertial); J_m, F_v, F_c ≥ 0, kr > 0, τ_max > 0, v_c > 0, g ≥ 0,
    /// all finite (τ_max may be +∞).
    pub fn new(
        name: impl Into<String>,
        mut joints: [ChainJoint; N],
        g: f64,
        coulomb_velocity: f64,
    ) -> Result<Self, ChainError> {
        if N == 0 {
            return Err(ChainError::JointCount {
                found: 0,
                supported: N,
            });
        }
        for j in joints.iter_mut() {
            let norm = j.axis.norm();
            if !(norm.is_finite() && norm > 0.0) {
                return Err(ChainError::ZeroAxis {
                    joint: j.name.clone(),
                });
            }
            // A unit axis stays as it is, so that `new` is idempotent (a deserialized chain is
            // rebuilt through it bit for bit).
            if (norm - 1.0).abs() > 4.0 * f64::EPSILON {
                j.axis /= norm;
            }
            let finite = j
                .rotation
                .iter()
                .chain(j.translation.iter())
                .all(|x| x.is_finite());
            if !finite {
                return Err(ChainError::Value {
                    joint: Some(j.name.clone()),
                    key: "origin",
                    value: f64::NAN,
                    requirement: "finite",
                });
            }
            check_body(j)?;
            // (key, value, allowed): τ_max alone may be +∞ (no known limit).
            let drive = [
                ("jm", j.jm, j.jm >= 0.0 && j.jm.is_finite(), ">= 0"),
                ("kr", j.kr, j.kr > 0.0 && j.kr.is_finite(), "> 0"),
                ("fv", j.fv, j.fv >= 0.0 && j.fv.is_finite(), ">= 0"),
                ("fc", j.fc, j.fc >= 0.0 && j.fc.is_finite(), ">= 0"),
                ("tau_max", j.tau_max, j.tau_max > 0.0, "> 0"),
            ];
            for (key, value, ok, requirement) in drive {
                if !ok {
                    return Err(ChainError::Value {
                        joint: Some(j.name.clone()),
                        key,
                        value,
                        requirement,
                    });
                }
            }
        }
        let globals = [
            ("gravity", g, g >= 0.0 && g.is_finite(), ">= 0"),
            (
                "coulomb_velocity",
                coulomb_velocity,
                coulomb_velocity > 0.0 && coulomb_velocity.is_finite(),
                "> 0",
            ),
        ];
        for (key, value, ok, requirement) in globals {
            if !ok {
                return Err(ChainError::Value {
                    joint: None,
                    key,
                    value,
                    requirement,
                });
            }
        }
        let bodies = std::array::from_fn(|i| {
            let j = &joints[i];
            let k = j.axis.cross_matrix();
            Body {
                kind: j.kind,
                rotation: j.rotation,
                translation: j.translation,
                axis_before: j.rotation * j.axis,
                rot_k: j.rotation * k,
                rot_k2: j.rotation * (k * k),
                inertia: Inertia::from_com(j.mass, &j.com, &j.inertia),
            }
        });
        Ok(Self {
            name: name.into(),
            rotor: Vector::from_fn(|i, _| joints[i].kr * joints[i].kr * joints[i].jm),
            fv: Vector::from_fn(|i, _| joints[i].fv),
            fc: Vector::from_fn(|i, _| joints[i].fc),
            tau_max: Vector::from_fn(|i, _| joints[i].tau_max),
            joints,
            bodies,
            g,
            coulomb_velocity,
        })
    }

    /// The robot's name (the URDF's `<robot name>`).
    pub fn name(&self) -> &str {
        &self.name
    }

    /// The moving joints, root first.
    pub fn joints(&self) -> &[ChainJoint; N] {
        &self.joints
    }

    /// Torque (force) limits of the drives, +∞ where none is known.
    pub fn tau_max(&self) -> Vector<N> {
        self.tau_max
    }

    /// Gravity acceleration along −z of the root frame \[m/s²\].
    pub fn g(&self) -> f64 {
        self.g
    }

    /// The smoothing velocity v_c of the Coulomb terms F_c tanh(q̇ / v_c).
    pub fn coulomb_velocity(&self) -> f64 {
        self.coulomb_velocity
    }

    /// Forward kinematics: S_i = (a_i, p_i × a_i) for a revolute joint with axis a_i through
    /// p_i, (0, a_i) for a prismatic one; body inertias moved to the root frame.
    #[inline]
    fn frames(&self, q: &Vector<N>) -> Frames<N> {
        let trig = std::array::from_fn(|i| match self.bodies[i].kind {
            JointKind::Revolute => math::sin_cos(q[i]),
            JointKind::Prismatic => (0.0, 1.0),
        });
        self.frames_from_trig(q, trig)
    }

    /// [`Self::frames`] with the sines and cosines of q given.
    #[inline]
    fn frames_from_trig(&self, q: &Vector<N>, trig: [(f64, f64); N]) -> Frames<N> {
        let mut s = [Motion::ZERO; N];
        let mut body = [Inertia::ZERO; N];
        let mut r = Matrix3::identity();
        let mut p = Vector3::zeros();
        for i in 0..N {
            let b = &self.bodies[i];
            let pj = p + r * b.translation;
            let a = r * b.axis_before;
            match b.kind {
                JointKind::Revolute => {
                    s[i] = Motion {
                        w: a,
                        v: pj.cross(&a),
                    };
                    let (sn, cs) = trig[i];
                    // The joint frame rotated by q_i about a_i (Rodrigues, its products with
                    // the constant part precomputed).
                    r *= b.rotation + b.rot_k * sn + b.rot_k2 * (1.0 - cs);
                    p = pj;
                }
                JointKind::Prismatic => {
                    s[i] = Motion {
                        w: Vector3::zeros(),
                        v: a,
                    };
                    r *= b.rotation;
                    p = pj + a * q[i];
                }
            }
            body[i] = b.inertia.transformed(&r, &p);
        }
        Frames {
            q: *q,
            trig,
            s,
            body,
        }
    }

    /// CRBA: composite inertias I^c_j = Σ_{k ≥ j} I_k from the tip, B_ij = S_iᵀ I^c_j S_j for
    /// i ≤ j (in a serial chain body j's subtree is bodies j..N).
    #[inline]
    fn crba_from(fr: &Frames<N>) -> Matrix<N> {
        let mut b = Matrix::<N>::zeros();
        let mut ic = Inertia::ZERO;
        for j in (0..N).rev() {
            ic = ic.add(&fr.body[j]);
            let f = ic.apply(&fr.s[j]);
            for i in 0..=j {
                let bij = fr.s[i].dot(&f);
                b[(i, j)] = bij;
                b[(j, i)] = bij;
            }
        }
        b
    }

    /// RNEA in the root frame: v_i = v_{i−1} + S_i q̇_i, a_i = a_{i−1} + S_i q̈_i + v_i × S_i q̇_i
    /// (a_0 = −gravity, the base accelerating upwards), f_i = I_i a_i + v_i ×* I_i v_i, then
    /// τ_i = S_iᵀ Σ_{k ≥ i} f_k. `g` is the gravity acceleration to use (0 for C q̇ alone).
    #[inline]
    fn rnea_from(fr: &Frames<N>, qd: &Vector<N>, qdd: Option<&Vector<N>>, g: f64) -> Vector<N> {
        let mut f = [Force::ZERO; N];
        let mut v = Motion::ZERO;
        let mut a = Motion {
            w: Vector3::zeros(),
            v: Vector3::new(0.0, 0.0, g),
        };
        for i in 0..N {
            let vj = fr.s[i].scaled(qd[i]);
            v = v.add(&vj);
            a = a.add(&v.cross(&vj));
            if let Some(qdd) = qdd {
                a = a.add(&fr.s[i].scaled(qdd[i]));
            }
            let h = fr.body[i].apply(&v);
            f[i] = fr.body[i].apply(&a).add(&v.cross_force(&h));
        }
        let mut tau = Vector::<N>::zeros();
        let mut fc = Force::ZERO;
        for i in (0..N).rev() {
            fc = fc.add(&f[i]);
            tau[i] = fr.s[i].dot(&fc);
        }
        tau
    }

    /// g_i = S_iᵀ Σ_{k ≥ i} I_k a_0: the RNEA at rest.
    #[inline]
    fn gravity_from(&self, fr: &Frames<N>) -> Vector<N> {
        let a0 = Motion {
            w: Vector3::zeros(),
            v: Vector3::new(0.0, 0.0, self.g),
        };
        let mut tau = Vector::<N>::zeros();
        let mut fc = Force::ZERO;
        for i in (0..N).rev() {
            fc = fc.add(&fr.body[i].apply(&a0));
            tau[i] = fr.s[i].dot(&fc);
        }
        tau
    }

    /// B(q) of the links alone (no rotors), by the composite-rigid-body algorithm.
    pub fn crba(&self, q: &Vector<N>) -> Matrix<N> {
        Self::crba_from(&self.frames(q))
    }

    /// Rigid-body inverse dynamics τ = B q̈ + C q̇ + g (no rotors, no friction), by recursive
    /// Newton-Euler.
    pub fn rnea(&self, q: &Vector<N>, qd: &Vector<N>, qdd: &Vector<N>) -> Vector<N> {
        Self::rnea_from(&self.frames(q), qd, Some(qdd), self.g)
    }

    /// Generalized gravity g(q) = ∂U/∂q.
    pub fn generalized_gravity(&self, q: &Vector<N>) -> Vector<N> {
        self.gravity_from(&self.frames(q))
    }

    /// C(q, q̇) q̇ without forming C: the RNEA with q̈ = 0 and no gravity.
    pub fn coriolis_qd(&self, q: &Vector<N>, qd: &Vector<N>) -> Vector<N> {
        Self::rnea_from(&self.frames(q), qd, None, 0.0)
    }

    /// Cᵀ(q, q̇) q̇, which a momentum observer needs (ṗ = τ + Cᵀq̇ − g for p = B q̇), without
    /// forming C. It is unique for any C with Ḃ = C + Cᵀ (Cᵀq̇ = Ḃq̇ − Cq̇) and equals
    /// ∂T/∂q = ½ q̇ᵀ (∂B/∂q_j) q̇. Moving q_j screws bodies j..N about S_j, which gives
    /// (Cᵀq̇)_j = (v_j × S_j)ᵀ Σ_{k ≥ j} I_k v_k: one velocity pass and one momentum sum.
    pub fn coriolis_transpose_qd(&self, q: &Vector<N>, qd: &Vector<N>) -> Vector<N> {
        Self::coriolis_transpose_qd_from(&self.frames(q), qd)
    }

    fn coriolis_transpose_qd_from(fr: &Frames<N>, qd: &Vector<N>) -> Vector<N> {
        let mut v = [Motion::ZERO; N];
        let mut vi = Motion::ZERO;
        for i in 0..N {
            vi = vi.add(&fr.s[i].scaled(qd[i]));
            v[i] = vi;
        }
        let mut out = Vector::<N>::zeros();
        let mut hc = Force::ZERO;
        for j in (0..N).rev() {
            hc = hc.add(&fr.body[j].apply(&v[j]));
            out[j] = v[j].cross(&fr.s[j]).dot(&hc);
        }
        out
    }

    /// ∂B/∂q_k for every k (links only; the rotor terms are constant), differentiating B_ij = S_iᵀ I^c_j S_j (i ≤ j) through ∂S_i/∂q_k = S_k × S_i (k < i) and
    /// ∂I^c_m/∂q_k = S_k ×* I^c_M − I^c_M S_k × (M = max(m, k)):
    /// 0 for k ≤ i; −(S_k × S_i)ᵀ I^c_j S_j for i < k ≤ j;
    /// −(S_k × S_i)ᵀ I^c_k S_j − (S_k × S_j)ᵀ I^c_k S_i for k > j.
    fn inertia_partials(fr: &Frames<N>) -> [Matrix<N>; N] {
        let mut ic = [Inertia::ZERO; N];
        let mut acc = Inertia::ZERO;
        for k in (0..N).rev() {
            acc = acc.add(&fr.body[k]);
            ic[k] = acc;
        }
        let mut d = [Matrix::<N>::zeros(); N];
        for (k, dk) in d.iter_mut().enumerate() {
            for j in 0..N {
                for i in 0..=j {
                    let value = if k <= i {
                        0.0
                    } else if k <= j {
                        -fr.s[k].cross(&fr.s[i]).dot(&ic[j].apply(&fr.s[j]))
                    } else {
                        -fr.s[k].cross(&fr.s[i]).dot(&ic[k].apply(&fr.s[j]))
                            - fr.s[k].cross(&fr.s[j]).dot(&ic[k].apply(&fr.s[i]))
                    };
                    dk[(i, j)] = value;
                    dk[(j, i)] = value;
                }
            }
        }
        d
    }

    /// Ḃ(q, q̇) = Σ_k (∂B/∂q_k) q̇_k, exactly (no finite differences).
    pub fn inertia_rate(&self, q: &Vector<N>, qd: &Vector<N>) -> Matrix<N> {
        let d = Self::inertia_partials(&self.frames(q));
        d.iter()
            .zip(qd.iter())
            .fold(Matrix::<N>::zeros(), |acc, (dk, &w)| acc + dk * w)
    }

    fn friction_of(&self, qd: &Vector<N>) -> Vector<N> {
        let vc = self.coulomb_velocity;
        Vector::from_fn(|i, _| self.fv[i] * qd[i] + self.fc[i] * math::tanh(qd[i] / vc))
    }
}

/// A body must have an inertial: mass > 0 and an inertia about the centre of mass that is
/// positive definite (Cholesky succeeds), every entry finite.
fn check_body(j: &ChainJoint) -> Result<(), ChainError> {
    let empty = j.mass == 0.0 && j.inertia.iter().all(|&x| x == 0.0);
    if empty {
        return Err(ChainError::MissingInertial {
            joint: j.name.clone(),
            link: None,
        });
    }
    if !(j.mass > 0.0 && j.mass.is_finite()) {
        return Err(ChainError::NonPositiveMass {
            link: format!("body of joint {}", j.name),
            mass: j.mass,
        });
    }
    if !j.com.iter().all(|x| x.is_finite()) || !positive_definite(&j.inertia) {
        return Err(ChainError::InertiaNotPositiveDefinite {
            link: format!("body of joint {}", j.name),
        });
    }
    Ok(())
}

/// Symmetric (to rounding) with no eigenvalue below −1e-12 of the largest entry: a link's own
/// inertia (zero for a point mass). Used by the URDF reader only.
#[cfg(feature = "urdf")]
pub(crate) fn positive_semi_definite(i: &Matrix3<f64>) -> bool {
    let scale = i.amax();
    if !i.iter().all(|x| x.is_finite()) {
        return false;
    }
    if scale == 0.0 {
        return true;
    }
    (i - i.transpose()).amax() <= 1e-12 * scale && i.symmetric_eigenvalues().min() >= -1e-12 * scale
}

/// Symmetric (to rounding) and Cholesky-factorizable.
pub(crate) fn positive_definite(i: &Matrix3<f64>) -> bool {
    let scale = i.amax();
    i.iter().all(|x| x.is_finite())
        && scale > 0.0
        && (i - i.transpose()).amax() <= 1e-12 * scale
        && i.cholesky().is_some()
}

impl<const N: usize> Manipulator<N> for SerialChain<N> {
    type Configuration = ChainConfiguration<N>;

    fn configuration(&self, q: &Vector<N>) -> ChainConfiguration<N> {
        self.frames(q)
    }

    /// The sines and cosines of q from `near`'s by angle addition ([`math::sin_cos_near`]).
    fn configuration_near(
        &self,
        q: &Vector<N>,
        near: &ChainConfiguration<N>,
    ) -> ChainConfiguration<N> {
        let trig = std::array::from_fn(|i| match self.bodies[i].kind {
            JointKind::Revolute => math::sin_cos_near(q[i], near.q[i], near.trig[i]),
            JointKind::Prismatic => (0.0, 1.0),
        });
        self.frames_from_trig(q, trig)
    }

    fn inertia_at(&self, c: &ChainConfiguration<N>) -> Matrix<N> {
        Self::crba_from(c) + Matrix::from_diagonal(&self.rotor)
    }

    fn n_at(&self, c: &ChainConfiguration<N>, qd: &Vector<N>) -> Vector<N> {
        Self::rnea_from(c, qd, None, self.g) + self.friction_of(qd)
    }

    fn gravity_at(&self, c: &ChainConfiguration<N>) -> Vector<N> {
        self.gravity_from(c)
    }

    /// By the articulated-body algorithm ([`SerialChain::aba`]), friction subtracted from τ.
    fn forward_dynamics_at(
        &self,
        c: &ChainConfiguration<N>,
        qd: &Vector<N>,
        tau: &Vector<N>,
    ) -> Vector<N> {
        self.aba_from(c, qd, &(tau - self.friction_of(qd)))
    }

    /// [`Manipulator::forward_dynamics_at`]: O(N) by the articulated-body algorithm.
    fn forward_dynamics(&self, q: &Vector<N>, qd: &Vector<N>, tau: &Vector<N>) -> Vector<N> {
        self.forward_dynamics_at(&self.frames(q), qd, tau)
    }

    /// CRBA plus kr² J_m on the diagonal.
    fn inertia(&self, q: &Vector<N>) -> Matrix<N> {
        self.crba(q) + Matrix::from_diagonal(&self.rotor)
    }

    /// C = ½ (Ḃ + P − Pᵀ) with column j of P = (∂B/∂q_j) q̇: the Christoffel symbols of the
    /// first kind, as in [`crate::Planar3`]. O(N³); the observers use [`Self::n`] and
    /// [`SerialChain::coriolis_transpose_qd`] instead.
    fn coriolis(&self, q: &Vector<N>, qd: &Vector<N>) -> Matrix<N> {
        let d = Self::inertia_partials(&self.frames(q));
        let mut bdot = Matrix::<N>::zeros();
        let mut p = Matrix::<N>::zeros();
        for (k, dk) in d.iter().enumerate() {
            bdot += dk * qd[k];
            p.set_column(k, &(dk * qd));
        }
        (bdot + p - p.transpose()) * 0.5
    }

    fn gravity(&self, q: &Vector<N>) -> Vector<N> {
        self.generalized_gravity(q)
    }

    /// F_v q̇ + F_c tanh(q̇ / v_c), as [`crate::Planar3`].
    fn friction(&self, qd: &Vector<N>) -> Vector<N> {
        self.friction_of(qd)
    }

    fn coulomb(&self, qd: &Vector<N>) -> Vector<N> {
        let vc = self.coulomb_velocity;
        Vector::from_fn(|i, _| self.fc[i] * math::tanh(qd[i] / vc))
    }

    /// RNEA (C q̇ + g in one pass) plus friction.
    fn n(&self, q: &Vector<N>, qd: &Vector<N>) -> Vector<N> {
        Self::rnea_from(&self.frames(q), qd, None, self.g) + self.friction_of(qd)
    }

    fn inertia_and_n(&self, q: &Vector<N>, qd: &Vector<N>) -> (Matrix<N>, Vector<N>) {
        let fr = self.frames(q);
        (
            Self::crba_from(&fr) + Matrix::from_diagonal(&self.rotor),
            Self::rnea_from(&fr, qd, None, self.g) + self.friction_of(qd),
        )
    }

    /// [`SerialChain::coriolis_transpose_qd`] (the rotors' kr² J_m is constant: no term).
    fn coriolis_transpose_qd(&self, q: &Vector<N>, qd: &Vector<N>) -> Vector<N> {
        SerialChain::coriolis_transpose_qd(self, q, qd)
    }

    fn inertia_and_beta(&self, q: &Vector<N>, qd: &Vector<N>) -> (Matrix<N>, Vector<N>) {
        let fr = self.frames(q);
        let beta = self.gravity_from(&fr) + self.friction_of(qd)
            - Self::coriolis_transpose_qd_from(&fr, qd);
        (
            Self::crba_from(&fr) + Matrix::from_diagonal(&self.rotor),
            beta,
        )
    }
}
