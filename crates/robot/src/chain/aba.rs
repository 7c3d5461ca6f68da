//! Forward dynamics by the articulated-body algorithm (Featherstone, *Rigid Body Dynamics
//! Algorithms*, 2008, §7.3), in the root frame like the chain's other algorithms: O(N), where
//! B(q) by CRBA and its Cholesky factorisation are O(N²) and O(N³). The chain is the constant
//! model; the algorithm's workspace (articulated inertias, bias forces, U, D, u per body) lives
//! on the stack of one call.
//!
//! In the root frame no body-to-body transforms are needed: articulated inertias and bias forces
//! of the bodies are summed where they are.

use super::spatial::{ArticulatedInertia, Force, Motion};
use super::{Frames, SerialChain};
use crate::Vector;
use nalgebra::Vector3;

/// The per-body quantities of one call that a later pass needs.
struct Workspace<const N: usize> {
    /// v_i, the velocity of body i.
    v: [Motion; N],
    /// c_i = v_i × S_i q̇_i, the velocity-product acceleration of joint i.
    c: [Motion; N],
    /// U_i = I^A_i S_i.
    u: [Force; N],
    /// D_i = S_iᵀ U_i + kr_i² J_m,i.
    d: [f64; N],
    /// u_i = τ_i − S_iᵀ p^A_i.
    tau_bias: [f64; N],
}

impl<const N: usize> SerialChain<N> {
    /// q̈ of the rigid-body model with the rotors: the solution of
    /// B(q) q̈ + C(q, q̇) q̇ + g(q) = τ, B with kr² J_m on its diagonal (Pinocchio's `aba` with
    /// the rotors as `armature`), by the articulated-body algorithm. Friction is not included
    /// ([`crate::Manipulator::forward_dynamics`] subtracts it from τ).
    pub fn aba(&self, q: &Vector<N>, qd: &Vector<N>, tau: &Vector<N>) -> Vector<N> {
        self.aba_from(&self.frames(q), qd, tau)
    }

    /// [`Self::aba`] on the poses of one forward-kinematics pass.
    #[inline]
    pub(super) fn aba_from(&self, fr: &Frames<N>, qd: &Vector<N>, tau: &Vector<N>) -> Vector<N> {
        let mut w = Workspace {
            v: [Motion::ZERO; N],
            c: [Motion::ZERO; N],
            u: [Force::ZERO; N],
            d: [0.0; N],
            tau_bias: [0.0; N],
        };
        let mut v = Motion::ZERO;
        for i in 0..N {
            let vj = fr.s[i].scaled(qd[i]);
            v = v.add(&vj);
            w.v[i] = v;
            w.c[i] = v.cross(&vj);
        }
        // From the tip: body i's articulated inertia I^A_i and bias force p^A_i (its own,
        // v_i ×* I_i v_i, plus what its child passes on), joint i's motion eliminated and the
        // rest passed to the parent (the same frame: no transform). A serial chain has one
        // child per body, so they are carried, not stored.
        let mut ia_child = ArticulatedInertia::ZERO;
        let mut pa_child = Force::ZERO;
        for i in (0..N).rev() {
            let body = &fr.body[i];
            let ia = ia_child.add_rigid(body);
            let pa = w.v[i].cross_force(&body.apply(&w.v[i])).add(&pa_child);
            let u = ia.apply(&fr.s[i]);
            let d = fr.s[i].dot(&u) + self.rotor[i];
            let tau_bias = tau[i] - fr.s[i].dot(&pa);
            if i > 0 {
                ia_child = ia.minus_outer(&u, d);
                let f = ia_child.apply(&w.c[i]);
                let k = tau_bias / d;
                pa_child = Force {
                    n: pa.n + f.n + u.n * k,
                    f: pa.f + f.f + u.f * k,
                };
            }
            w.u[i] = u;
            w.d[i] = d;
            w.tau_bias[i] = tau_bias;
        }
        // From the root: q̈_i = (u_i − U_iᵀ a) / D_i with a = a_{i−1} + c_i, the base
        // accelerating upwards (a_0 = −gravity), as the RNEA.
        let mut a = Motion {
            w: Vector3::zeros(),
            v: Vector3::new(0.0, 0.0, self.g),
        };
        let mut qdd = Vector::<N>::zeros();
        for i in 0..N {
            a = a.add(&w.c[i]);
            qdd[i] = (w.tau_bias[i] - a.dot(&w.u[i])) / w.d[i];
            a = a.add(&fr.s[i].scaled(qdd[i]));
        }
        qdd
    }
}
