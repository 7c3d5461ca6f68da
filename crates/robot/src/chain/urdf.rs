//! A [`SerialChain`] from a URDF (parsed by the `urdf-rs` crate) and an optional TOML side file
//! with what URDF does not carry.
//!
//! The side file, every key optional:
//!
//! ```toml
//! gravity = 9.81            # m/s², along −z of the root link
//! coulomb_velocity = 0.01   # rad/s, smoothing of F_c tanh(q̇ / v_c)
//!
//! [joints.joint1]           # a moving joint's URDF name
//! jm = 4e-4                 # rotor inertia, motor side [kg m²]; default 0
//! kr = 207                  # gear ratio; default 1
//! fv = 30                   # viscous friction; default <dynamics damping>, else 0
//! fc = 10                   # Coulomb friction; default <dynamics friction>, else 0
//! tau_max = 1825            # torque limit; default <limit effort> when > 0, else none
//! q_offset = 0.3            # reference offset of a plant FMU [rad or m]; default the middle
//!                           #   of <limit lower upper>, 0 for a joint without position limits
//! q_amp = 0.4               # reference amplitude; default min(0.3, a quarter of the range)
//! q_freq = 0.25             # reference frequency [Hz]; default spread over 0.2-0.5 Hz
//! ```
//!
//! `q_offset`, `q_amp` and `q_freq` do not enter the chain: they are the start values of the
//! reference trajectory of a plant built from the URDF (the `manipulator-plant` crate's chain
//! plant), kept in [`ChainDescription::side`] with the URDF's position limits in
//! [`ChainDescription::position_limits`].

use std::collections::{BTreeMap, HashMap};
use std::path::Path;

use nalgebra::{Matrix3, Vector3};
use serde::Deserialize;
use urdf_rs::JointType;

use super::spatial::Inertia;
use super::{ChainError, ChainJoint, JointKind, SerialChain, positive_semi_definite};
use crate::math;

/// The side file's content (see the module docs); unknown keys are errors.
#[derive(Clone, Debug, Default, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SideFile {
    /// Gravity acceleration along −z of the root link \[m/s²\]; default 9.81.
    pub gravity: Option<f64>,
    /// Smoothing velocity of the Coulomb terms; default 0.01.
    pub coulomb_velocity: Option<f64>,
    /// Drive data per moving joint, by URDF joint name.
    #[serde(default)]
    pub joints: BTreeMap<String, SideJoint>,
}

/// Drive data of one joint, and a plant's reference for it; `None` keeps the URDF's value or
/// the default.
#[derive(Clone, Debug, Default, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SideJoint {
    /// Rotor inertia J_m, motor side \[kg m²\]; default 0.
    pub jm: Option<f64>,
    /// Gear ratio kr; default 1.
    pub kr: Option<f64>,
    /// Viscous friction F_v; default `<dynamics damping>`, else 0.
    pub fv: Option<f64>,
    /// Coulomb friction F_c; default `<dynamics friction>`, else 0.
    pub fc: Option<f64>,
    /// Torque (force) limit; default `<limit effort>` when > 0, else none.
    pub tau_max: Option<f64>,
    /// A plant's reference offset \[rad or m\] (not part of the chain).
    pub q_offset: Option<f64>,
    /// A plant's reference amplitude \[rad or m\] (not part of the chain).
    pub q_amp: Option<f64>,
    /// A plant's reference frequency \[Hz\] (not part of the chain).
    pub q_freq: Option<f64>,
}

impl SideFile {
    /// Parse TOML text.
    pub fn parse(text: &str) -> Result<Self, ChainError> {
        toml::from_str(text).map_err(|e| ChainError::SideFile(e.to_string().trim_end().to_owned()))
    }
}

/// A chain read from a URDF before N is fixed: what the caller dispatches on
/// ([`Self::dof`]) before [`Self::build`].
#[derive(Clone, Debug, PartialEq)]
pub struct ChainDescription {
    /// `<robot name>`.
    pub name: String,
    /// The moving joints, root first.
    pub joints: Vec<ChainJoint>,
    /// Gravity along −z of the root link \[m/s²\].
    pub g: f64,
    /// Coulomb smoothing velocity.
    pub coulomb_velocity: f64,
    /// Position limits (lower, upper) of each moving joint, from its `<limit lower upper>`;
    /// `None` for a continuous joint or one whose limits are no range (upper ≤ lower, as when
    /// `<limit>` gives none). Not part of the chain's dynamics.
    pub position_limits: Vec<Option<(f64, f64)>>,
    /// The side file's entry of each moving joint (every value `None` where it has none).
    pub side: Vec<SideJoint>,
}

const DEFAULT_G: f64 = 9.81;
const DEFAULT_COULOMB_VELOCITY: f64 = 0.01;

/// Rotation of URDF's fixed-axis roll, pitch, yaw: R = R_z(yaw) R_y(pitch) R_x(roll).
fn rpy_rotation(rpy: &[f64; 3]) -> Matrix3<f64> {
    let (sr, cr) = math::sin_cos(rpy[0]);
    let (sp, cp) = math::sin_cos(rpy[1]);
    let (sy, cy) = math::sin_cos(rpy[2]);
    Matrix3::new(
        cy * cp,
        cy * sp * sr - sy * cr,
        cy * sp * cr + sy * sr,
        sy * cp,
        sy * sp * sr + cy * cr,
        sy * sp * cr - cy * sr,
        -sp,
        cp * sr,
        cp * cr,
    )
}

/// A pose (R, p) composed as x ↦ R x + p.
#[derive(Clone, Copy)]
struct Pose {
    r: Matrix3<f64>,
    p: Vector3<f64>,
}

impl Pose {
    const IDENTITY: Self = Self {
        r: Matrix3::new(1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0),
        p: Vector3::new(0.0, 0.0, 0.0),
    };

    fn from_urdf(pose: &urdf_rs::Pose) -> Self {
        Self {
            r: rpy_rotation(&pose.rpy.0),
            p: Vector3::from(pose.xyz.0),
        }
    }

    fn then(&self, inner: &Self) -> Self {
        Self {
            r: self.r * inner.r,
            p: self.p + self.r * inner.p,
        }
    }
}

/// The link's inertial as a spatial inertia in its own frame; `None` when it has none (URDF's
/// absent `<inertial>` reads as all zeros). A present one needs mass ≥ 0 and a symmetric
/// positive semi-definite inertia, as Pinocchio accepts: a frame link of a tool or a gripper
/// with a tiny mass and no inertia is a point mass, merged into the body it is fixed to. Only
/// each moving body as a whole must have a positive-definite inertia (`check_body`).
fn link_inertia(link: &urdf_rs::Link) -> Result<Option<Inertia>, ChainError> {
    let inertial = &link.inertial;
    let t = &inertial.inertia;
    let ic = Matrix3::new(
        t.ixx, t.ixy, t.ixz, t.ixy, t.iyy, t.iyz, t.ixz, t.iyz, t.izz,
    );
    let m = inertial.mass.value;
    if m == 0.0 && ic.iter().all(|&x| x == 0.0) {
        return Ok(None);
    }
    if !(m >= 0.0 && m.is_finite()) {
        return Err(ChainError::NegativeMass {
            link: link.name.clone(),
            mass: m,
        });
    }
    if !positive_semi_definite(&ic) {
        return Err(ChainError::InertiaNotPositiveSemiDefinite {
            link: link.name.clone(),
            inertia: [t.ixx, t.iyy, t.izz, t.ixy, t.ixz, t.iyz],
        });
    }
    let origin = Pose::from_urdf(&inertial.origin);
    if !origin.p.iter().all(|x| x.is_finite()) {
        return Err(ChainError::Urdf(format!(
            "link {:?}: inertial origin not finite",
            link.name
        )));
    }
    let in_link = origin.r * ic * origin.r.transpose();
    Ok(Some(Inertia::from_com(m, &origin.p, &in_link)))
}

impl ChainDescription {
    /// Read a URDF file and optionally a side file.
    pub fn from_files(urdf: &Path, side: Option<&Path>) -> Result<Self, ChainError> {
        let read = |p: &Path| {
            std::fs::read_to_string(p).map_err(|e| ChainError::Io {
                path: p.display().to_string(),
                message: e.to_string(),
            })
        };
        let urdf_text = read(urdf)?;
        let side_file = match side {
            Some(p) => SideFile::parse(&read(p)?).map_err(|e| match e {
                ChainError::SideFile(m) => ChainError::SideFile(format!("{}: {m}", p.display())),
                other => other,
            })?,
            None => SideFile::default(),
        };
        let robot =
            urdf_rs::read_from_string(&urdf_text).map_err(|e| ChainError::Urdf(e.to_string()))?;
        Self::from_robot(&robot, &side_file)
    }

    /// From URDF text and optional side-file text.
    pub fn from_urdf_str(urdf: &str, side: Option<&str>) -> Result<Self, ChainError> {
        let robot = urdf_rs::read_from_string(urdf).map_err(|e| ChainError::Urdf(e.to_string()))?;
        let side = side.map(SideFile::parse).transpose()?.unwrap_or_default();
        Self::from_robot(&robot, &side)
    }

    /// From a parsed URDF and side file.
    pub fn from_robot(robot: &urdf_rs::Robot, side: &SideFile) -> Result<Self, ChainError> {
        let mut link_index = HashMap::new();
        for (i, l) in robot.links.iter().enumerate() {
            if link_index.insert(l.name.as_str(), i).is_some() {
                return Err(ChainError::NotATree {
                    detail: format!("link {:?} is defined twice", l.name),
                });
            }
        }
        // Joint kinds first: the message names the joint, whatever its place in the tree.
        for j in &robot.joints {
            let kind = match j.joint_type {
                JointType::Floating => Some("floating"),
                JointType::Planar => Some("planar"),
                JointType::Spherical => Some("spherical"),
                _ => None,
            };
            if let Some(kind) = kind {
                return Err(ChainError::UnsupportedJoint {
                    joint: j.name.clone(),
                    kind: kind.into(),
                });
            }
            if j.mimic.is_some() && j.joint_type != JointType::Fixed {
                return Err(ChainError::UnsupportedJoint {
                    joint: j.name.clone(),
                    kind: "a mimic joint (its motion is tied to another joint's)".into(),
                });
            }
        }
        let n_links = robot.links.len();
        let mut parent: Vec<Option<usize>> = vec![None; n_links];
        let mut children: Vec<Vec<usize>> = vec![Vec::new(); n_links];
        for (ji, j) in robot.joints.iter().enumerate() {
            let find = |name: &str| {
                link_index
                    .get(name)
                    .copied()
                    .ok_or_else(|| ChainError::UnknownLink {
                        joint: j.name.clone(),
                        link: name.to_owned(),
                    })
            };
            let (p, c) = (find(&j.parent.link)?, find(&j.child.link)?);
            if let Some(other) = parent[c] {
                return Err(ChainError::Loop {
                    link: j.child.link.clone(),
                    joints: [robot.joints[other].name.clone(), j.name.clone()],
                });
            }
            parent[c] = Some(ji);
            children[p].push(ji);
        }
        let roots: Vec<usize> = (0..n_links).filter(|&l| parent[l].is_none()).collect();
        let root = match roots.as_slice() {
            [r] => *r,
            [] if n_links == 0 => {
                return Err(ChainError::NotATree {
                    detail: "the URDF defines no link".into(),
                });
            }
            [] => {
                return Err(ChainError::NotATree {
                    detail: "every link is the child of a joint, so the joints close a loop".into(),
                });
            }
            [a, b, ..] => {
                return Err(ChainError::NotATree {
                    detail: format!(
                        "links {:?} and {:?} both have no parent joint",
                        robot.links[*a].name, robot.links[*b].name
                    ),
                });
            }
        };

        // Depth-first from the root: each link's owner (the moving joint whose body it belongs
        // to, None for the fixed base) and its pose in the owner's joint frame.
        let mut owner: Vec<Option<usize>> = vec![None; n_links];
        let mut pose = vec![Pose::IDENTITY; n_links];
        let mut visited = vec![false; n_links];
        // Per body (None = base): the moving joint already hanging from it.
        let mut moving_child: HashMap<Option<usize>, usize> = HashMap::new();
        let mut moving: Vec<(usize, Pose)> = Vec::new(); // (URDF joint index, pose in parent body)
        let mut stack = vec![root];
        visited[root] = true;
        while let Some(l) = stack.pop() {
            for &ji in &children[l] {
                let j = &robot.joints[ji];
                let c = link_index[j.child.link.as_str()];
                let at = pose[l].then(&Pose::from_urdf(&j.origin));
                if j.joint_type == JointType::Fixed {
                    owner[c] = owner[l];
                    pose[c] = at;
                } else {
                    if let Some(&other) = moving_child.get(&owner[l]) {
                        let body = match owner[l] {
                            None => {
                                format!("the fixed base (root link {:?})", robot.links[root].name)
                            }
                            Some(m) => {
                                format!("the body of joint {:?}", robot.joints[moving[m].0].name)
                            }
                        };
                        return Err(ChainError::Branching {
                            body,
                            joints: [robot.joints[other].name.clone(), j.name.clone()],
                        });
                    }
                    moving_child.insert(owner[l], ji);
                    owner[c] = Some(moving.len());
                    pose[c] = Pose::IDENTITY;
                    moving.push((ji, at));
                }
                visited[c] = true;
                stack.push(c);
            }
        }
        if let Some(l) = (0..n_links).find(|&l| !visited[l]) {
            return Err(ChainError::NotATree {
                detail: format!(
                    "link {:?} is not reachable from the root link {:?} (its joints close a loop)",
                    robot.links[l].name, robot.links[root].name
                ),
            });
        }
        // With at most one moving joint per body, the moving joints form one path from the
        // base, and depth-first discovery lists them along it: joint k hangs from body k − 1.

        let mut body = vec![Inertia::ZERO; moving.len()];
        for (l, link) in robot.links.iter().enumerate() {
            if let (Some(inertia), Some(m)) = (link_inertia(link)?, owner[l]) {
                body[m] = body[m].add(&inertia.transformed(&pose[l].r, &pose[l].p));
            }
        }

        let names: Vec<&str> = moving
            .iter()
            .map(|(ji, _)| robot.joints[*ji].name.as_str())
            .collect();
        if let Some(unknown) = side.joints.keys().find(|k| !names.contains(&k.as_str())) {
            return Err(ChainError::UnknownSideJoint {
                joint: unknown.clone(),
            });
        }

        let mut joints = Vec::with_capacity(moving.len());
        let mut position_limits = Vec::with_capacity(moving.len());
        let mut side_joints = Vec::with_capacity(moving.len());
        for (m, (ji, at)) in moving.iter().enumerate() {
            let j = &robot.joints[*ji];
            let Some(ic) = body[m].about_com() else {
                return Err(ChainError::MissingInertial {
                    joint: j.name.clone(),
                    link: Some(j.child.link.clone()),
                });
            };
            let extra = side.joints.get(&j.name).cloned().unwrap_or_default();
            let (lower, upper) = (j.limit.lower, j.limit.upper);
            let limited = j.joint_type != JointType::Continuous
                && lower.is_finite()
                && upper.is_finite()
                && upper > lower;
            position_limits.push(limited.then_some((lower, upper)));
            let dynamics = j.dynamics.clone().unwrap_or_default();
            let effort = if j.limit.effort > 0.0 {
                j.limit.effort
            } else {
                f64::INFINITY
            };
            joints.push(ChainJoint {
                name: j.name.clone(),
                kind: if j.joint_type == JointType::Prismatic {
                    JointKind::Prismatic
                } else {
                    JointKind::Revolute
                },
                rotation: at.r,
                translation: at.p,
                axis: Vector3::from(j.axis.xyz.0),
                mass: body[m].m,
                com: body[m].h / body[m].m,
                inertia: ic,
                jm: extra.jm.unwrap_or(0.0),
                kr: extra.kr.unwrap_or(1.0),
                fv: extra.fv.unwrap_or(dynamics.damping),
                fc: extra.fc.unwrap_or(dynamics.friction),
                tau_max: extra.tau_max.unwrap_or(effort),
            });
            side_joints.push(extra);
        }
        Ok(Self {
            name: robot.name.clone(),
            joints,
            g: side.gravity.unwrap_or(DEFAULT_G),
            coulomb_velocity: side.coulomb_velocity.unwrap_or(DEFAULT_COULOMB_VELOCITY),
            position_limits,
            side: side_joints,
        })
    }

    /// Number of moving joints.
    pub fn dof(&self) -> usize {
        self.joints.len()
    }

    /// The chain with N = [`Self::dof`] joints; [`ChainError::JointCount`] for any other N.
    pub fn build<const N: usize>(&self) -> Result<SerialChain<N>, ChainError> {
        SerialChain::from_joints(
            self.name.clone(),
            self.joints.clone(),
            self.g,
            self.coulomb_velocity,
        )
    }
}

impl<const N: usize> SerialChain<N> {
    /// From URDF text and optional side-file text (see [`ChainDescription`]).
    pub fn from_urdf_str(urdf: &str, side: Option<&str>) -> Result<Self, ChainError> {
        ChainDescription::from_urdf_str(urdf, side)?.build()
    }

    /// From a URDF file and an optional side file.
    pub fn from_urdf_files(urdf: &Path, side: Option<&Path>) -> Result<Self, ChainError> {
        ChainDescription::from_files(urdf, side)?.build()
    }
}
