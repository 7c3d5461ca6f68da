//! The robot parameters as FMU variables, declared once for every FMU that carries a robot model
//! (the plant's true arm, the diagnoser's nominal model), so both use the same names and a user
//! can copy them from one to the other.
//!
//! [`ArmParams`] is what an FMU needs of a robot's parameter set: the arm built from it and its
//! variables. Two implement it: [`Planar3Params`] (the closed-form 3-link arm) and
//! [`ChainParams`] (any serial chain, from a URDF).

use crate::{ChainError, ChainJoint, Manipulator, Planar3, Planar3Params, SerialChain};
use fmi2::{Embeds, Shape, Table};
use nalgebra::{Matrix3, Vector3};
use serde::{Deserialize, Serialize, de::DeserializeOwned};
use std::fmt;

/// A robot's parameter set as FMU parameters: the model an FMU builds from it at
/// initialization, and the variables that set it.
pub trait ArmParams<const N: usize>:
    Clone + fmt::Debug + PartialEq + Serialize + DeserializeOwned + Send + 'static
{
    /// The dynamics model built from the parameters.
    type Arm: Manipulator<N> + Clone + fmt::Debug + Serialize + DeserializeOwned + Send + 'static;
    /// The model, or why these parameters make none (the message names the parameter).
    fn build(&self) -> Result<Self::Arm, String>;
    /// Declare the parameters as fixed FMU parameters of the model `R` that `M` embeds;
    /// `what` says whose they are ("true arm", "nominal model of the observers").
    fn add_parameters<M: Embeds<R>, R: HasArm<N, Params = Self>>(t: &mut Table<M>, what: &str);
}

/// A model that holds an arm's parameters.
pub trait HasArm<const N: usize> {
    /// The parameter set.
    type Params: ArmParams<N>;
    /// The parameters.
    fn arm_params(&self) -> &Self::Params;
    /// The parameters, mutable (only written before initialization).
    fn arm_params_mut(&mut self) -> &mut Self::Params;
}

impl ArmParams<3> for Planar3Params {
    type Arm = Planar3;
    fn build(&self) -> Result<Planar3, String> {
        Planar3::new(self.clone()).map_err(|e| e.to_string())
    }
    fn add_parameters<M: Embeds<R>, R: HasArm<3, Params = Self>>(t: &mut Table<M>, what: &str) {
        add_robot_parameters::<M, R>(t, what);
    }
}

/// The parameters of a [`SerialChain`] with N moving joints, as read from a URDF (and side
/// file) and then set per body through the FMU: mass, centre of mass and inertia of each body,
/// the drives' J_m, kr, F_v, F_c, gravity and the Coulomb smoothing. The kinematics (joint
/// origins and axes) and the names are the URDF's and fixed.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ChainParams<const N: usize> {
    /// The URDF's robot name.
    pub name: String,
    /// The N moving joints, root first (a `Vec` of length N: serde has no const-generic arrays;
    /// [`ArmParams::build`] checks the length).
    pub joints: Vec<ChainJoint>,
    /// Gravity along −z of the root link \[m/s²\].
    pub g: f64,
    /// Coulomb smoothing velocity \[rad/s\].
    pub coulomb_velocity: f64,
}

impl<const N: usize> ChainParams<N> {
    /// The parameters of `chain`.
    pub fn of(chain: &SerialChain<N>) -> Self {
        Self {
            name: chain.name().to_string(),
            joints: chain.joints().to_vec(),
            g: chain.g(),
            coulomb_velocity: chain.coulomb_velocity(),
        }
    }

    /// The parameters of a chain model when no URDF was read (an FMU built by `cargo build-fmu
    /// --robot` always reads one): N revolute joints 0.15 m apart with alternating axes z, y,
    /// links lighter outwards, a 10:1 drive with a small rotor on each. Its use is a start value
    /// for every variable of a bare model (unit tests, the GUID of a model with no resources).
    pub fn example() -> Self {
        let axes = [
            Vector3::z(),
            Vector3::y(),
            Vector3::z(),
            -Vector3::y(),
            Vector3::z(),
            Vector3::y(),
            Vector3::z(),
        ];
        let joints = (0..N)
            .map(|i| ChainJoint {
                name: format!("j{}", i + 1),
                kind: crate::JointKind::Revolute,
                rotation: Matrix3::identity(),
                translation: Vector3::new(0.0, 0.0, 0.15),
                axis: axes[i % axes.len()],
                mass: 3.0 * 0.8f64.powi(i as i32),
                com: Vector3::new(0.0, 0.01, 0.07),
                inertia: Matrix3::from_diagonal(&Vector3::new(0.02, 0.02, 0.01))
                    * 0.8f64.powi(i as i32),
                jm: 1e-4,
                kr: 10.0,
                fv: 1.0,
                fc: 0.5,
                tau_max: 100.0,
            })
            .collect();
        Self {
            name: format!("example{N}"),
            joints,
            g: 9.81,
            coulomb_velocity: 0.01,
        }
    }

    /// The chain these parameters make.
    pub fn chain(&self) -> Result<SerialChain<N>, ChainError> {
        SerialChain::from_joints(
            self.name.clone(),
            self.joints.clone(),
            self.g,
            self.coulomb_velocity,
        )
    }
}

/// The robot description in a chain FMU's resources folder.
pub const URDF_FILE: &str = "robot.urdf";
/// The optional side file next to it ([`crate::SideFile`]).
pub const SIDE_FILE: &str = "robot.toml";

/// The robot of a chain FMU: `robot.urdf` and, when present, the side file `robot.toml` in the
/// FMU's resources folder `dir`, as [`ChainParams`] with N joints and the whole description
/// (position limits, side-file data). The error names the file and the element.
#[cfg(feature = "urdf")]
pub fn read_robot<const N: usize>(
    dir: Option<&std::path::Path>,
) -> Result<(ChainParams<N>, crate::ChainDescription), String> {
    let dir = dir.ok_or(
        "no resources folder (fmuResourceLocation is NULL or not a file: URI): the robot is read from resources/robot.urdf",
    )?;
    let urdf = dir.join(URDF_FILE);
    if !urdf.is_file() {
        return Err(format!(
            "{} not found: the robot is read from resources/robot.urdf",
            urdf.display()
        ));
    }
    let side = dir.join(SIDE_FILE);
    let side = side.is_file().then_some(side);
    let description = crate::ChainDescription::from_files(&urdf, side.as_deref())
        .map_err(|e| format!("{}: {e}", urdf.display()))?;
    if description.dof() != N {
        return Err(format!(
            "resources/{URDF_FILE} has {} moving joints; this FMU's binary is built for N = {N}",
            description.dof()
        ));
    }
    let params = ChainParams {
        name: description.name.clone(),
        joints: description.joints.clone(),
        g: description.g,
        coulomb_velocity: description.coulomb_velocity,
    };
    params
        .chain()
        .map_err(|e| format!("{}: {e}", urdf.display()))?;
    Ok((params, description))
}

/// The FD start values designed for the arm, next to its URDF (`cargo build-fmu --robot`
/// writes them: gains and thresholds for that arm).
pub const START_VALUES_FILE: &str = "fd.toml";

/// The start values of `resources/fd.toml` in the resources folder `dir`: variable name =
/// number, in the file's order; none when the file is absent. The error names the file and
/// the key.
#[cfg(feature = "urdf")]
pub fn read_start_values(dir: Option<&std::path::Path>) -> Result<Vec<(String, f64)>, String> {
    let Some(path) = dir
        .map(|d| d.join(START_VALUES_FILE))
        .filter(|p| p.is_file())
    else {
        return Ok(vec![]);
    };
    let text = std::fs::read_to_string(&path).map_err(|e| format!("{}: {e}", path.display()))?;
    let table: toml::Table = text
        .parse()
        .map_err(|e| format!("{}: {e}", path.display()))?;
    table
        .iter()
        .map(|(k, v)| match v {
            toml::Value::Float(x) => Ok((k.clone(), *x)),
            toml::Value::Integer(i) => Ok((k.clone(), *i as f64)),
            other => Err(format!(
                "{}: {k} = {other}: a start value must be a number",
                path.display()
            )),
        })
        .collect()
}

/// The number of joints of a chain FMU's cdylib from the compile-time value of
/// `MANIPULATOR_JOINTS` (`option_env!`): a decimal in 2..=7, 3 when unset. Any other value
/// stops the build with a message.
pub const fn joints_from_env(value: Option<&str>) -> usize {
    let Some(v) = value else {
        return 3;
    };
    let b = v.as_bytes();
    if b.len() != 1 || b[0] < b'2' || b[0] > b'7' {
        panic!("MANIPULATOR_JOINTS must be a number of joints from 2 to 7");
    }
    (b[0] - b'0') as usize
}

/// The six independent entries of a symmetric 3×3 inertia, in the order of the `I[i,k]`
/// variables: xx, yy, zz, xy, xz, yz.
const INERTIA_ENTRIES: [(usize, usize); 6] = [(0, 0), (1, 1), (2, 2), (0, 1), (0, 2), (1, 2)];
const INERTIA_NAMES: [&str; 6] = ["xx", "yy", "zz", "xy", "xz", "yz"];
const AXES: [&str; 3] = ["x", "y", "z"];

impl<const N: usize> ArmParams<N> for ChainParams<N> {
    type Arm = SerialChain<N>;
    fn build(&self) -> Result<SerialChain<N>, String> {
        self.chain().map_err(|e| e.to_string())
    }

    /// `m`, `Jm`, `kr`, `Fv`, `Fc` (vectors of N), `com` (N×3, joint-frame x, y, z), `I` (N×6,
    /// about the centre of mass in joint-frame axes: xx, yy, zz, xy, xz, yz), `coulomb_velocity`
    /// and `g`. [`SerialChain::new`] checks the rest at initialization (a positive-definite
    /// inertia per body).
    fn add_parameters<M: Embeds<R>, R: HasArm<N, Params = Self>>(t: &mut Table<M>, what: &str) {
        let vn = Shape::Vector(N);
        t.string(
            "robot",
            Shape::Scalar,
            "The robot: <robot name> of the FMU's resources/robot.urdf, read at fmi2Instantiate",
            |m, _| m.embedded().arm_params().name.clone(),
        )
        .constant();
        t.real("m", vn, "", |m, i| m.embedded().arm_params().joints[i].mass)
            .parameter(|m, i, x| m.embedded_mut().arm_params_mut().joints[i].mass = x)
            .unit("kg")
            .range(1e-6, 1e5)
            .describe(|i| {
                format!(
                    "{what}: mass of body {} (the links joint {} moves, fixed joints merged)",
                    i + 1,
                    i + 1
                )
            });
        t.real("com", Shape::Matrix(N, 3), "", |m, k| {
            m.embedded().arm_params().joints[k / 3].com[k % 3]
        })
        .parameter(|m, k, x| m.embedded_mut().arm_params_mut().joints[k / 3].com[k % 3] = x)
        .unit("m")
        .range(-100.0, 100.0)
        .describe(|k| {
            format!(
                "{what}: centre of mass of body {}, {} in the frame of joint {}",
                k / 3 + 1,
                AXES[k % 3],
                k / 3 + 1
            )
        });
        t.real("I", Shape::Matrix(N, 6), "", |m, k| {
            let (r, c) = INERTIA_ENTRIES[k % 6];
            m.embedded().arm_params().joints[k / 6].inertia[(r, c)]
        })
        .parameter(|m, k, x| {
            let (r, c) = INERTIA_ENTRIES[k % 6];
            let i = &mut m.embedded_mut().arm_params_mut().joints[k / 6].inertia;
            i[(r, c)] = x;
            i[(c, r)] = x;
        })
        .unit("kg.m2")
        .range(-1e4, 1e4)
        .describe(|k| {
            format!(
                "{what}: inertia I_{} of body {} about its centre of mass, axes of the frame of joint {} (positive definite)",
                INERTIA_NAMES[k % 6],
                k / 6 + 1,
                k / 6 + 1
            )
        });
        t.real("Jm", vn, "", |m, i| m.embedded().arm_params().joints[i].jm)
            .parameter(|m, i, x| m.embedded_mut().arm_params_mut().joints[i].jm = x)
            .unit("kg.m2")
            .range(0.0, 10.0)
            .describe(|i| {
                format!(
                    "{what}: rotor inertia of motor {} (reflected as kr^2 Jm)",
                    i + 1
                )
            });
        t.real("kr", vn, "", |m, i| m.embedded().arm_params().joints[i].kr)
            .parameter(|m, i, x| m.embedded_mut().arm_params_mut().joints[i].kr = x)
            .range(1e-3, 1e4)
            .describe(|i| format!("{what}: gear ratio of joint {}", i + 1));
        t.real("Fv", vn, "", |m, i| m.embedded().arm_params().joints[i].fv)
            .parameter(|m, i, x| m.embedded_mut().arm_params_mut().joints[i].fv = x)
            .unit("N.m.s/rad")
            .range(0.0, 1e5)
            .describe(|i| format!("{what}: viscous friction of joint {}", i + 1));
        t.real("Fc", vn, "", |m, i| m.embedded().arm_params().joints[i].fc)
            .parameter(|m, i, x| m.embedded_mut().arm_params_mut().joints[i].fc = x)
            .unit("N.m")
            .range(0.0, 1e4)
            .describe(|i| {
                format!(
                    "{what}: Coulomb friction of joint {} (smoothed by tanh)",
                    i + 1
                )
            });
        t.real("coulomb_velocity", Shape::Scalar, "", |m, _| {
            m.embedded().arm_params().coulomb_velocity
        })
        .parameter(|m, _, x| m.embedded_mut().arm_params_mut().coulomb_velocity = x)
        .unit("rad/s")
        .range(1e-6, 10.0)
        .describe(|_| format!("{what}: velocity scale of the Coulomb friction tanh(qd/v)"));
        t.real("g", Shape::Scalar, "", |m, _| m.embedded().arm_params().g)
            .parameter(|m, _, x| m.embedded_mut().arm_params_mut().g = x)
            .unit("m/s2")
            .range(0.0, 100.0)
            .describe(|_| format!("{what}: gravity acceleration (along -z of the root link)"));
    }
}

/// Declare `l`, `lc`, `m`, `I`, `Jm`, `kr`, `Fv`, `Fc` (vectors of 3), `coulomb_velocity` and `g`
/// as fixed parameters. Ranges are the physical ones; [`Planar3Params::validate`] checks the
/// cross-parameter rule lc ≤ l at initialization. `M` holds the model `R` whose parameters these
/// are (`R` itself, or a composed model that embeds it).
pub fn add_robot_parameters<M: Embeds<R>, R: HasArm<3, Params = Planar3Params>>(
    t: &mut Table<M>,
    what: &str,
) {
    let v3 = Shape::Vector(3);
    t.real("l", v3, "", |m, i| m.embedded().arm_params().l[i])
        .parameter(|m, i, x| m.embedded_mut().arm_params_mut().l[i] = x)
        .unit("m")
        .range(1e-3, 10.0)
        .describe(|i| format!("{what}: length of link {}", i + 1));
    t.real("lc", v3, "", |m, i| m.embedded().arm_params().lc[i])
        .parameter(|m, i, x| m.embedded_mut().arm_params_mut().lc[i] = x)
        .unit("m")
        .range(0.0, 10.0)
        .describe(|i| {
            format!(
                "{what}: distance of the centre of mass of link {0} from joint {0}",
                i + 1
            )
        });
    t.real("m", v3, "", |m, i| m.embedded().arm_params().m[i])
        .parameter(|m, i, x| m.embedded_mut().arm_params_mut().m[i] = x)
        .unit("kg")
        .range(1e-3, 1e4)
        .describe(|i| format!("{what}: mass of link {}", i + 1));
    t.real("I", v3, "", |m, i| m.embedded().arm_params().inertia[i])
        .parameter(|m, i, x| m.embedded_mut().arm_params_mut().inertia[i] = x)
        .unit("kg.m2")
        .range(1e-6, 1e4)
        .describe(|i| format!("{what}: inertia of link {} about its centre of mass", i + 1));
    t.real("Jm", v3, "", |m, i| m.embedded().arm_params().jm[i])
        .parameter(|m, i, x| m.embedded_mut().arm_params_mut().jm[i] = x)
        .unit("kg.m2")
        .range(0.0, 10.0)
        .describe(|i| {
            format!(
                "{what}: rotor inertia of motor {} (reflected as kr^2 Jm)",
                i + 1
            )
        });
    t.real("kr", v3, "", |m, i| m.embedded().arm_params().kr[i])
        .parameter(|m, i, x| m.embedded_mut().arm_params_mut().kr[i] = x)
        .range(1e-3, 1e4)
        .describe(|i| format!("{what}: gear ratio of joint {}", i + 1));
    t.real("Fv", v3, "", |m, i| m.embedded().arm_params().fv[i])
        .parameter(|m, i, x| m.embedded_mut().arm_params_mut().fv[i] = x)
        .unit("N.m.s/rad")
        .range(0.0, 1e5)
        .describe(|i| format!("{what}: viscous friction of joint {}", i + 1));
    t.real("Fc", v3, "", |m, i| m.embedded().arm_params().fc[i])
        .parameter(|m, i, x| m.embedded_mut().arm_params_mut().fc[i] = x)
        .unit("N.m")
        .range(0.0, 1e4)
        .describe(|i| {
            format!(
                "{what}: Coulomb friction of joint {} (smoothed by tanh)",
                i + 1
            )
        });
    t.real("coulomb_velocity", Shape::Scalar, "", |m, _| {
        m.embedded().arm_params().coulomb_velocity
    })
    .parameter(|m, _, x| m.embedded_mut().arm_params_mut().coulomb_velocity = x)
    .unit("rad/s")
    .range(1e-6, 10.0)
    .describe(|_| format!("{what}: velocity scale of the Coulomb friction tanh(qd/v)"));
    t.real("g", Shape::Scalar, "", |m, _| m.embedded().arm_params().g)
        .parameter(|m, _, x| m.embedded_mut().arm_params_mut().g = x)
        .unit("m/s2")
        .range(0.0, 100.0)
        .describe(|_| format!("{what}: gravity acceleration (along -y)"));
}

/// The unit definitions of the robot's quantities (FMI 2.0 UnitDefinitions); a model adds them
/// to its [`fmi2::ModelInfo::units`].
pub fn units() -> Vec<fmi2::UnitDefinition> {
    use fmi2::{BaseUnit, DisplayUnit, UnitDefinition};
    let u = |name, kg, m, s, rad| UnitDefinition {
        name,
        base: BaseUnit {
            kg,
            m,
            s,
            rad,
            factor: 1.0,
        },
        display: Vec::new(),
    };
    let mut rad = u("rad", 0, 0, 0, 1);
    rad.display.push(DisplayUnit {
        name: "deg",
        factor: 180.0 / std::f64::consts::PI,
        offset: 0.0,
    });
    vec![
        u("s", 0, 0, 1, 0),
        u("m", 0, 1, 0, 0),
        u("kg", 1, 0, 0, 0),
        u("kg.m2", 1, 2, 0, 0),
        u("N.m", 1, 2, -2, 0),
        u("N.m.s/rad", 1, 2, -1, -1),
        u("N.m/rad", 1, 2, -2, -1),
        u("m/s2", 0, 1, -2, 0),
        rad,
        u("rad/s", 0, 0, -1, 1),
        u("rad/s2", 0, 0, -2, 1),
        u("Hz", 0, 0, -1, 0),
    ]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn manipulator_joints_parses_2_to_7_and_defaults_to_3() {
        assert_eq!(joints_from_env(None), 3);
        for (text, n) in [("2", 2), ("6", 6), ("7", 7)] {
            assert_eq!(joints_from_env(Some(text)), n);
        }
        for bad in ["", "1", "8", "12", "six", "-3", " 6", "07"] {
            let r = std::panic::catch_unwind(|| joints_from_env(Some(bad)));
            assert!(r.is_err(), "{bad:?} accepted");
        }
    }

    #[test]
    fn example_chain_is_valid_for_every_supported_n() {
        fn check<const N: usize>() {
            let p = ChainParams::<N>::example();
            let chain = p.chain().expect("the example chain is physical");
            assert_eq!(ChainParams::of(&chain), p);
        }
        check::<2>();
        check::<3>();
        check::<6>();
        check::<7>();
    }
}
