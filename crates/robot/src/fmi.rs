//! The robot parameters as FMU variables, declared once for every FMU that carries a robot model
//! (the plant's true arm, the diagnoser's nominal model), so both use the same names and a user
//! can copy them from one to the other.

use crate::Planar3Params;
use fmi2::{Embeds, Shape, Table};

/// A model that holds a [`Planar3Params`].
pub trait HasRobotParams {
    /// The parameters.
    fn robot_params(&self) -> &Planar3Params;
    /// The parameters, mutable (only written before initialization).
    fn robot_params_mut(&mut self) -> &mut Planar3Params;
}

/// Declare `l`, `lc`, `m`, `I`, `Jm`, `kr`, `Fv`, `Fc` (vectors of 3), `coulomb_velocity` and `g`
/// as fixed parameters. Ranges are the physical ones; [`Planar3Params::validate`] checks the
/// cross-parameter rule lc ≤ l at initialization. `M` holds the model `R` whose parameters these
/// are (`R` itself, or a composed model that embeds it).
pub fn add_robot_parameters<M: Embeds<R>, R: HasRobotParams>(t: &mut Table<M>, what: &str) {
    let v3 = Shape::Vector(3);
    t.real("l", v3, "", |m, i| m.embedded().robot_params().l[i])
        .parameter(|m, i, x| m.embedded_mut().robot_params_mut().l[i] = x)
        .unit("m")
        .range(1e-3, 10.0)
        .describe(|i| format!("{what}: length of link {}", i + 1));
    t.real("lc", v3, "", |m, i| m.embedded().robot_params().lc[i])
        .parameter(|m, i, x| m.embedded_mut().robot_params_mut().lc[i] = x)
        .unit("m")
        .range(0.0, 10.0)
        .describe(|i| {
            format!(
                "{what}: distance of the centre of mass of link {0} from joint {0}",
                i + 1
            )
        });
    t.real("m", v3, "", |m, i| m.embedded().robot_params().m[i])
        .parameter(|m, i, x| m.embedded_mut().robot_params_mut().m[i] = x)
        .unit("kg")
        .range(1e-3, 1e4)
        .describe(|i| format!("{what}: mass of link {}", i + 1));
    t.real("I", v3, "", |m, i| m.embedded().robot_params().inertia[i])
        .parameter(|m, i, x| m.embedded_mut().robot_params_mut().inertia[i] = x)
        .unit("kg.m2")
        .range(1e-6, 1e4)
        .describe(|i| format!("{what}: inertia of link {} about its centre of mass", i + 1));
    t.real("Jm", v3, "", |m, i| m.embedded().robot_params().jm[i])
        .parameter(|m, i, x| m.embedded_mut().robot_params_mut().jm[i] = x)
        .unit("kg.m2")
        .range(0.0, 10.0)
        .describe(|i| {
            format!(
                "{what}: rotor inertia of motor {} (reflected as kr^2 Jm)",
                i + 1
            )
        });
    t.real("kr", v3, "", |m, i| m.embedded().robot_params().kr[i])
        .parameter(|m, i, x| m.embedded_mut().robot_params_mut().kr[i] = x)
        .range(1e-3, 1e4)
        .describe(|i| format!("{what}: gear ratio of joint {}", i + 1));
    t.real("Fv", v3, "", |m, i| m.embedded().robot_params().fv[i])
        .parameter(|m, i, x| m.embedded_mut().robot_params_mut().fv[i] = x)
        .unit("N.m.s/rad")
        .range(0.0, 1e5)
        .describe(|i| format!("{what}: viscous friction of joint {}", i + 1));
    t.real("Fc", v3, "", |m, i| m.embedded().robot_params().fc[i])
        .parameter(|m, i, x| m.embedded_mut().robot_params_mut().fc[i] = x)
        .unit("N.m")
        .range(0.0, 1e4)
        .describe(|i| {
            format!(
                "{what}: Coulomb friction of joint {} (smoothed by tanh)",
                i + 1
            )
        });
    t.real("coulomb_velocity", Shape::Scalar, "", |m, _| {
        m.embedded().robot_params().coulomb_velocity
    })
    .parameter(|m, _, x| m.embedded_mut().robot_params_mut().coulomb_velocity = x)
    .unit("rad/s")
    .range(1e-6, 10.0)
    .describe(|_| format!("{what}: velocity scale of the Coulomb friction tanh(qd/v)"));
    t.real("g", Shape::Scalar, "", |m, _| m.embedded().robot_params().g)
        .parameter(|m, _, x| m.embedded_mut().robot_params_mut().g = x)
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
