//! Physical parameters of the 3-link planar arm and their validation.

use std::fmt;

use serde::{Deserialize, Serialize};

/// Parameters of [`crate::Planar3`], the 3-link planar arm in a vertical plane.
///
/// Index `i` of each array is joint / link `i + 1`. Units are SI.
///
/// The [`Default`] values are *representative* of a COMAU SMART3-S2 constrained to a vertical
/// plane, as in the paper: the identified parameters of that robot are not published, so link
/// lengths, masses and gear ratios follow the published data sheet figures and the rest are
/// plausible values of the same order (uniform slender links, small brushless rotors).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Planar3Params {
    /// Link lengths l_i \[m\].
    pub l: [f64; 3],
    /// Distance of the centre of mass of link i from joint i, along the link \[m\]; in [0, l_i].
    pub lc: [f64; 3],
    /// Link masses m_i \[kg\].
    pub m: [f64; 3],
    /// Link inertia about its own centre of mass, z axis (normal to the plane) \[kg m²\].
    pub inertia: [f64; 3],
    /// Rotor inertia J_m,i, motor side \[kg m²\]; enters B as kr_i² J_m,i.
    pub jm: [f64; 3],
    /// Gear ratios kr_i (motor turns per joint turn).
    pub kr: [f64; 3],
    /// Viscous friction coefficients F_v,i, joint side \[N m s/rad\].
    pub fv: [f64; 3],
    /// Coulomb friction levels F_c,i, joint side \[N m\].
    pub fc: [f64; 3],
    /// Smoothing velocity of the Coulomb term F_c tanh(q̇ / coulomb_velocity) \[rad/s\].
    pub coulomb_velocity: f64,
    /// Gravity acceleration, acting along −y \[m/s²\].
    pub g: f64,
}

impl Default for Planar3Params {
    /// Representative SMART3-S2-like values (see the type's docs: the identified ones are not
    /// published): l = [0.65, 0.66, 0.2] m, m = [30, 20, 5] kg, centres of mass at mid-link,
    /// uniform-rod inertias m l²/12, J_m = [4e-4, 4e-4, 1e-4] kg m², kr = [207, 60, 37] (the
    /// paper's), F_v = [30, 10, 1] N m s/rad, F_c = [10, 5, 0.5] N m, smoothing 0.01 rad/s,
    /// g = 9.81 m/s².
    ///
    /// Gravity torques at the worst configuration (arm stretched horizontally, q = 0) stay well
    /// inside the paper's torque limits {1825, 528, 71} N m:
    ///
    /// ```
    /// use robot::{Manipulator, Planar3, Vector};
    /// let arm = Planar3::default();
    /// let g0 = arm.gravity(&Vector::<3>::zeros());
    /// let limits = [1825.0, 528.0, 71.0];
    /// for i in 0..3 {
    ///     assert!(g0[i].abs() < limits[i], "joint {}: {} N m", i + 1, g0[i]);
    /// }
    /// // ≈ [357.1, 102.0, 4.9] N m, i.e. about 20 %, 19 %, 7 % of the limits.
    /// assert!((g0[0] - 357.084).abs() < 1e-3);
    /// ```
    fn default() -> Self {
        let l = [0.65, 0.66, 0.2];
        let m = [30.0, 20.0, 5.0];
        Self {
            l,
            lc: [l[0] / 2.0, l[1] / 2.0, l[2] / 2.0],
            m,
            inertia: [
                m[0] * l[0] * l[0] / 12.0,
                m[1] * l[1] * l[1] / 12.0,
                m[2] * l[2] * l[2] / 12.0,
            ],
            jm: [4e-4, 4e-4, 1e-4],
            kr: [207.0, 60.0, 37.0],
            fv: [30.0, 10.0, 1.0],
            fc: [10.0, 5.0, 0.5],
            coulomb_velocity: 0.01,
            g: 9.81,
        }
    }
}

impl Planar3Params {
    /// Check that the parameters describe a physical arm: every value finite; l, m, inertia,
    /// kr, coulomb_velocity > 0; jm, fv, fc, g >= 0; lc_i in [0, l_i].
    ///
    /// `inertia > 0` is what makes B(q) positive definite for every q (the link-inertia terms
    /// alone give Σ I_i J_ω,iᵀ J_ω,i, which has full rank), so [`crate::solve_spd`] never falls
    /// back to LU for a validated set. Reports the first offending value.
    pub fn validate(&self) -> Result<(), ParamError> {
        use Requirement::{NonNegative, Positive};
        let arrays: [(&'static str, &[f64; 3], Requirement); 8] = [
            ("l", &self.l, Positive),
            ("lc", &self.lc, NonNegative),
            ("m", &self.m, Positive),
            ("inertia", &self.inertia, Positive),
            ("jm", &self.jm, NonNegative),
            ("kr", &self.kr, Positive),
            ("fv", &self.fv, NonNegative),
            ("fc", &self.fc, NonNegative),
        ];
        for (name, values, req) in arrays {
            for (i, &value) in values.iter().enumerate() {
                check(name, Some(i + 1), value, req)?;
            }
        }
        // After the loop above, so that l is known to be valid here.
        for i in 0..3 {
            check(
                "lc",
                Some(i + 1),
                self.lc[i],
                Requirement::AtMostLinkLength(self.l[i]),
            )?;
        }
        check("coulomb_velocity", None, self.coulomb_velocity, Positive)?;
        check("g", None, self.g, NonNegative)?;
        Ok(())
    }
}

fn check(
    name: &'static str,
    joint: Option<usize>,
    value: f64,
    requirement: Requirement,
) -> Result<(), ParamError> {
    let ok = value.is_finite()
        && match requirement {
            Requirement::Finite => true,
            Requirement::Positive => value > 0.0,
            Requirement::NonNegative => value >= 0.0,
            Requirement::AtMostLinkLength(l) => value <= l,
        };
    if ok {
        Ok(())
    } else {
        let requirement = if value.is_finite() {
            requirement
        } else {
            Requirement::Finite
        };
        Err(ParamError {
            name,
            joint,
            value,
            requirement,
        })
    }
}

/// What a parameter value must satisfy.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Requirement {
    /// Not NaN or infinite.
    Finite,
    /// Strictly positive.
    Positive,
    /// Zero or positive.
    NonNegative,
    /// At most the link length of the same joint (the value carried).
    AtMostLinkLength(f64),
}

/// A parameter that [`Planar3Params::validate`] rejected.
///
/// Displays like `parameter m[2] = -1: must be > 0`.
#[derive(Clone, Debug, PartialEq)]
pub struct ParamError {
    /// Field name in [`Planar3Params`], e.g. `"m"`.
    pub name: &'static str,
    /// Joint index, 1-based; `None` for the scalar fields.
    pub joint: Option<usize>,
    /// The rejected value.
    pub value: f64,
    /// The rule it broke.
    pub requirement: Requirement,
}

impl fmt::Display for ParamError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "parameter {}", self.name)?;
        if let Some(j) = self.joint {
            write!(f, "[{j}]")?;
        }
        write!(f, " = {}: must be ", self.value)?;
        match self.requirement {
            Requirement::Finite => write!(f, "finite"),
            Requirement::Positive => write!(f, "> 0"),
            Requirement::NonNegative => write!(f, ">= 0"),
            Requirement::AtMostLinkLength(l) => match self.joint {
                Some(j) => write!(f, "<= l[{j}] = {l}"),
                None => write!(f, "<= {l}"),
            },
        }
    }
}

impl std::error::Error for ParamError {}
