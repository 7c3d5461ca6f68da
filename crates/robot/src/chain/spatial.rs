//! Spatial (6-D) vectors and rigid-body inertias in Featherstone's sense, all expressed in one
//! frame (the chain's root frame) and taken about its origin: a motion is (ω, v_O), the angular
//! velocity and the velocity of the body point at the origin; a force is (n_O, f), the moment
//! about the origin and the resultant. Three-vector pairs instead of 6×6 matrices: every
//! operation is a handful of cross products, nothing is allocated.

use nalgebra::{Matrix3, Vector3};

/// Spatial motion vector (twist or spatial acceleration, or a joint's motion subspace).
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Motion {
    pub w: Vector3<f64>,
    pub v: Vector3<f64>,
}

/// Spatial force vector (wrench or momentum).
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Force {
    pub n: Vector3<f64>,
    pub f: Vector3<f64>,
}

impl Motion {
    pub const ZERO: Self = Self {
        w: Vector3::new(0.0, 0.0, 0.0),
        v: Vector3::new(0.0, 0.0, 0.0),
    };

    #[inline]
    pub fn scaled(&self, s: f64) -> Self {
        Self {
            w: self.w * s,
            v: self.v * s,
        }
    }

    #[inline]
    pub fn add(&self, o: &Self) -> Self {
        Self {
            w: self.w + o.w,
            v: self.v + o.v,
        }
    }

    /// self ×m: the rate of change of `m` carried along by a frame moving with velocity `self`.
    #[inline]
    pub fn cross(&self, m: &Motion) -> Motion {
        Motion {
            w: self.w.cross(&m.w),
            v: self.w.cross(&m.v) + self.v.cross(&m.w),
        }
    }

    /// self ×f, the dual of [`Motion::cross`]: m·(s ×f f) = −(s ×m m)·f.
    #[inline]
    pub fn cross_force(&self, f: &Force) -> Force {
        Force {
            n: self.w.cross(&f.n) + self.v.cross(&f.f),
            f: self.w.cross(&f.f),
        }
    }

    /// Power of `f` on this motion.
    #[inline]
    pub fn dot(&self, f: &Force) -> f64 {
        self.w.dot(&f.n) + self.v.dot(&f.f)
    }
}

impl Force {
    pub const ZERO: Self = Self {
        n: Vector3::new(0.0, 0.0, 0.0),
        f: Vector3::new(0.0, 0.0, 0.0),
    };

    #[inline]
    pub fn add(&self, o: &Self) -> Self {
        Self {
            n: self.n + o.n,
            f: self.f + o.f,
        }
    }
}

/// Rigid-body inertia about the frame origin: mass m, first moment h = m c (c the centre of
/// mass) and rotational inertia I_O = I_c + m (|c|² 1 − c cᵀ). Additive over bodies in one frame.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Inertia {
    pub m: f64,
    pub h: Vector3<f64>,
    pub i: Matrix3<f64>,
}

impl Inertia {
    pub const ZERO: Self = Self {
        m: 0.0,
        h: Vector3::new(0.0, 0.0, 0.0),
        i: Matrix3::new(0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0),
    };

    /// From mass, centre of mass and inertia about the centre of mass (parallel-axis theorem).
    pub fn from_com(m: f64, c: &Vector3<f64>, ic: &Matrix3<f64>) -> Self {
        Self {
            m,
            h: c * m,
            i: ic + (Matrix3::identity() * c.norm_squared() - c * c.transpose()) * m,
        }
    }

    /// The spatial momentum (or I a) of this body moving with `v`:
    /// n = I_O ω + h × v_O, f = m v_O − h × ω (= m times the velocity of the centre of mass).
    #[inline]
    pub fn apply(&self, v: &Motion) -> Force {
        Force {
            n: self.i * v.w + self.h.cross(&v.v),
            f: v.v * self.m - self.h.cross(&v.w),
        }
    }

    /// This inertia, given in a frame whose axes are `r` and whose origin is `p` in the target
    /// frame, expressed in the target frame. With h' = r h:
    /// I_O' = r I_O rᵀ − [h']×[p]× − [p]×[h']× − m [p]×², h'' = h' + m p (no division by m,
    /// so massless bodies pass through). By [a]×[b]× = b aᵀ − (a·b) 1 the last three terms are
    /// 2 (u·p) 1 − (p uᵀ + u pᵀ) with u = h' + ½ m p: no matrix product.
    #[inline]
    pub fn transformed(&self, r: &Matrix3<f64>, p: &Vector3<f64>) -> Self {
        let hr = r * self.h;
        let u = hr + p * (0.5 * self.m);
        let up = 2.0 * u.dot(p);
        // r I_O rᵀ is symmetric: entry (j, k) is row j of r I_O dotted with row k of r.
        let ri = r * self.i;
        let e = |j: usize, k: usize| {
            ri[(j, 0)] * r[(k, 0)] + ri[(j, 1)] * r[(k, 1)] + ri[(j, 2)] * r[(k, 2)]
                - (p[j] * u[k] + u[j] * p[k])
        };
        let (xy, xz, yz) = (e(0, 1), e(0, 2), e(1, 2));
        let i = Matrix3::new(
            e(0, 0) + up,
            xy,
            xz,
            xy,
            e(1, 1) + up,
            yz,
            xz,
            yz,
            e(2, 2) + up,
        );
        Self {
            m: self.m,
            h: hr + p * self.m,
            i,
        }
    }

    #[inline]
    pub fn add(&self, o: &Self) -> Self {
        Self {
            m: self.m + o.m,
            h: self.h + o.h,
            i: self.i + o.i,
        }
    }

    /// Rotational inertia about the centre of mass, I_c = I_O − m (|c|² 1 − c cᵀ), written with
    /// h so that it stays finite for m → 0: (|h|² 1 − h hᵀ) / m. `None` for m ≤ 0. (The URDF
    /// loader's, to hand merged bodies over as mass, centre and inertia.)
    #[cfg(any(feature = "urdf", test))]
    pub fn about_com(&self) -> Option<Matrix3<f64>> {
        (self.m > 0.0).then(|| {
            self.i
                - (Matrix3::identity() * self.h.norm_squared() - self.h * self.h.transpose())
                    / self.m
        })
    }
}

/// Articulated-body inertia I^A, a symmetric 6×6 operator from motions to forces in blocks:
/// n = A ω + B v_O, f = Bᵀ ω + C v_O (A, C symmetric). A rigid body's is A = I_O, B = [h]×,
/// C = m 1; the articulated-body algorithm subtracts rank-one terms from it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct ArticulatedInertia {
    pub a: Matrix3<f64>,
    pub b: Matrix3<f64>,
    pub c: Matrix3<f64>,
}

impl ArticulatedInertia {
    pub const ZERO: Self = Self {
        a: Matrix3::new(0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0),
        b: Matrix3::new(0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0),
        c: Matrix3::new(0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0),
    };

    /// This plus a rigid body's inertia (A += I_O, B += [h]×, C += m 1).
    #[inline]
    pub fn add_rigid(&self, i: &Inertia) -> Self {
        let mut out = *self;
        out.a += i.i;
        out.b += i.h.cross_matrix();
        for k in 0..3 {
            out.c[(k, k)] += i.m;
        }
        out
    }

    /// I^A m.
    #[inline]
    pub fn apply(&self, m: &Motion) -> Force {
        Force {
            n: self.a * m.w + self.b * m.v,
            f: self.b.tr_mul(&m.w) + self.c * m.v,
        }
    }

    /// I^A − U Uᵀ / d for the force U = I^A S (U Uᵀ as a 6×6 operator, U · motion = power).
    #[inline]
    pub fn minus_outer(&self, u: &Force, d: f64) -> Self {
        let (n, f) = (u.n / d, u.f / d);
        Self {
            a: self.a - n * u.n.transpose(),
            b: self.b - n * u.f.transpose(),
            c: self.c - f * u.f.transpose(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A point-mass cloud, summed directly, against the compact formulas.
    #[test]
    fn inertia_of_point_masses_transforms_and_applies_like_the_sum() {
        let pts = [
            (1.5, Vector3::new(0.3, -0.2, 0.7)),
            (0.4, Vector3::new(-0.5, 0.1, 0.2)),
            (2.0, Vector3::new(0.05, 0.6, -0.3)),
        ];
        let point = |m: f64, x: &Vector3<f64>| Inertia::from_com(m, x, &Matrix3::zeros());
        let body = pts
            .iter()
            .fold(Inertia::ZERO, |a, (m, x)| a.add(&point(*m, x)));
        let r = nalgebra::Rotation3::from_euler_angles(0.3, -1.1, 2.0).into_inner();
        let p = Vector3::new(0.2, -0.4, 1.3);
        let moved = body.transformed(&r, &p);
        let direct = pts
            .iter()
            .fold(Inertia::ZERO, |a, (m, x)| a.add(&point(*m, &(r * x + p))));
        assert!((moved.i - direct.i).amax() < 1e-13, "{moved:?} {direct:?}");
        assert!((moved.h - direct.h).amax() < 1e-14);
        // Momentum of a twist: Σ m_k (x_k × u_k, u_k) with u_k = v + ω × x_k.
        let v = Motion {
            w: Vector3::new(0.7, -1.2, 0.4),
            v: Vector3::new(-0.3, 0.5, 2.0),
        };
        let (mut n, mut f) = (Vector3::zeros(), Vector3::zeros());
        for (m, x) in &pts {
            let u = v.v + v.w.cross(x);
            n += x.cross(&u) * *m;
            f += u * *m;
        }
        let h = body.apply(&v);
        assert!((h.n - n).amax() < 1e-13 && (h.f - f).amax() < 1e-13);
        assert!(body.about_com().unwrap().symmetric_eigenvalues().min() > 0.0);
    }
}
