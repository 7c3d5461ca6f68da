//! Why a chain could not be built, naming the URDF element or side-file entry at fault.

use std::fmt;

/// A rejected chain description. Displays as one sentence that names the element.
#[derive(Clone, Debug, PartialEq)]
pub enum ChainError {
    /// A file could not be read.
    Io { path: String, message: String },
    /// The URDF is not well-formed or not URDF (the parser's message).
    Urdf(String),
    /// The side file is not valid TOML or has an unknown key (the parser's message).
    SideFile(String),
    /// A joint names a link that the URDF does not define.
    UnknownLink { joint: String, link: String },
    /// A link is the child of two joints: a kinematic loop.
    Loop { link: String, joints: [String; 2] },
    /// Not a single tree: no root link (every link has a parent) or several, or links that the
    /// root does not reach.
    NotATree { detail: String },
    /// Two moving joints hang from the same body: a tree, not a serial chain.
    Branching { body: String, joints: [String; 2] },
    /// A floating, planar or spherical joint (or a mimic joint): not a one-DOF serial chain.
    UnsupportedJoint { joint: String, kind: String },
    /// A moving joint whose axis is zero or not finite.
    ZeroAxis { joint: String },
    /// A moving joint whose body (child link and links fixed to it) has no inertial.
    MissingInertial { joint: String, link: Option<String> },
    /// A link (or merged body) with an inertial whose mass is not positive and finite.
    NonPositiveMass { link: String, mass: f64 },
    /// An inertia about the centre of mass that is not symmetric positive definite.
    InertiaNotPositiveDefinite { link: String },
    /// A link's `<inertial>` whose mass is negative or not finite.
    NegativeMass { link: String, mass: f64 },
    /// A link's `<inertia>` that is not symmetric positive semi-definite (ixx, iyy, izz, ixy,
    /// ixz, iyz).
    InertiaNotPositiveSemiDefinite { link: String, inertia: [f64; 6] },
    /// A side-file entry for a joint that is not a moving joint of the URDF.
    UnknownSideJoint { joint: String },
    /// A value out of its range: `key` of `joint` (or of the chain when `None`).
    Value {
        joint: Option<String>,
        key: &'static str,
        value: f64,
        requirement: &'static str,
    },
    /// The chain's number of moving joints differs from the N the caller built for.
    JointCount { found: usize, supported: usize },
}

impl fmt::Display for ChainError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::Io { path, message } => write!(f, "cannot read {path}: {message}"),
            Self::Urdf(m) => write!(f, "URDF: {m}"),
            Self::SideFile(m) => write!(f, "side file: {m}"),
            Self::UnknownLink { joint, link } => {
                write!(
                    f,
                    "joint {joint:?} refers to link {link:?}, which the URDF does not define"
                )
            }
            Self::Loop { link, joints } => write!(
                f,
                "kinematic loop: link {link:?} is the child of both joint {:?} and joint {:?}",
                joints[0], joints[1]
            ),
            Self::NotATree { detail } => write!(f, "not a single kinematic tree: {detail}"),
            Self::Branching { body, joints } => write!(
                f,
                "not a serial chain: moving joints {:?} and {:?} both hang from {body}",
                joints[0], joints[1]
            ),
            Self::UnsupportedJoint { joint, kind } => write!(
                f,
                "joint {joint:?} is {kind}: only revolute, continuous, prismatic and fixed joints form a serial chain"
            ),
            Self::ZeroAxis { joint } => write!(f, "joint {joint:?} has a zero or non-finite axis"),
            Self::MissingInertial { joint, link } => match link {
                Some(link) => write!(
                    f,
                    "link {link:?}, moved by joint {joint:?}, has no inertial (nor any link fixed to it)"
                ),
                None => write!(f, "the body of joint {joint:?} has no inertial"),
            },
            Self::NonPositiveMass { link, mass } => {
                write!(f, "link {link:?} has mass {mass}: must be > 0")
            }
            Self::InertiaNotPositiveDefinite { link } => write!(
                f,
                "the inertia of link {link:?} about its centre of mass is not symmetric positive definite"
            ),
            Self::NegativeMass { link, mass } => write!(
                f,
                "link {link:?}: <mass value=\"{mass}\"> must be finite and ≥ 0"
            ),
            Self::InertiaNotPositiveSemiDefinite { link, inertia: i } => write!(
                f,
                "link {link:?}: <inertia ixx=\"{}\" iyy=\"{}\" izz=\"{}\" ixy=\"{}\" ixz=\"{}\" iyz=\"{}\"> is not positive semi-definite (a point mass has all six 0)",
                i[0], i[1], i[2], i[3], i[4], i[5]
            ),
            Self::UnknownSideJoint { joint } => write!(
                f,
                "side file: joint {joint:?} is not a moving joint of the URDF"
            ),
            Self::Value {
                joint,
                key,
                value,
                requirement,
            } => {
                match joint {
                    Some(j) => write!(f, "joint {j:?}: {key} = {value}")?,
                    None => write!(f, "{key} = {value}")?,
                }
                write!(f, ": must be {requirement}")
            }
            Self::JointCount { found, supported } => write!(
                f,
                "the chain has {found} moving joints, this build is for exactly {supported}"
            ),
        }
    }
}

impl std::error::Error for ChainError {}
