//! What differs per arm in the plant FMU: [`PlantArm`], and its implementation for the 3-link
//! arm's [`Planar3Params`].

use fmi2::{InstanceContext, ModelError, ModelInfo};
use robot::Planar3Params;
use robot::fmi::ArmParams;

use crate::fault::Fault;
use crate::{ArmPlantParams, ControllerKind, EXC_A, EXC_B, EXC_FREQ, Trajectory, table};

/// A parameter set an arm plant is built from ([`crate::ArmPlant`]), with what differs per arm:
/// the FMU's model facts, the plant's default parameters and how `fmi2Instantiate` makes them.
pub trait PlantArm<const N: usize>: ArmParams<N> {
    /// Bound of the range of `q_offset` \[rad\]: ±π for the 3-link arm, whose offsets are angles
    /// from the horizontal; wider for an arm whose joint limits may be centred elsewhere.
    const Q_OFFSET_MAX: f64 = std::f64::consts::PI;

    /// The FMU's model facts. Static: the packager names a robot's FMU in its XML.
    fn info() -> ModelInfo;

    /// The plant parameters of a model that reads no resources ([`fmi2::Model::new`]).
    fn default_params() -> ArmPlantParams<N, Self>;

    /// The plant parameters `fmi2Instantiate` starts from, which may come from the FMU's
    /// resources; an error (a missing or malformed file, named) makes it fail.
    fn instantiate(_context: &InstanceContext) -> Result<ArmPlantParams<N, Self>, ModelError> {
        Ok(Self::default_params())
    }

    /// How joint `i` (from 0) is named in messages.
    fn joint_name(&self, i: usize) -> String {
        format!("joint {}", i + 1)
    }

    /// The viscous friction F_v of joint `i` (from 0).
    fn viscous(&self, i: usize) -> f64;
}

/// Resolvers on the motors with a 16-bit converter: 2π/2^16 per motor turn, divided by the gear
/// ratio `kr` at the joint \[rad\].
pub fn resolver_step(kr: f64) -> f64 {
    2.0 * std::f64::consts::PI / 65536.0 / kr
}

/// Standard deviation of the position noise of the default sensor model \[rad\].
pub const NOISE_STD: f64 = 5e-6;

impl PlantArm<3> for Planar3Params {
    fn viscous(&self, i: usize) -> f64 {
        self.fv[i]
    }

    fn info() -> ModelInfo {
        table::info()
    }

    fn default_params() -> ArmPlantParams<3, Self> {
        let robot = Planar3Params::default();
        let quant = |i: usize| resolver_step(robot.kr[i]);
        ArmPlantParams {
            internal_step: 1e-3,
            controller: ControllerKind::BuiltIn,
            // About 4 Hz closed-loop bandwidth on the diagonal of B (reflected rotors dominate
            // joints 1 and 2), well damped: at q_offset, B_ii = (48.9, 7.17, 0.204) kg m² give
            // sqrt(Kp_i / B_ii) / 2π = (3.2, 3.8, 4.3) Hz and ζ_i = Kd_i / (2 sqrt(Kp_i B_ii)) =
            // (0.76, 0.89, 0.91).
            ctrl_kp: [20000.0, 4000.0, 150.0],
            ctrl_kd: [1500.0, 300.0, 10.0],
            ctrl_tv: 2e-3,
            ctrl_gravity: true,
            tau_max: [1825.0, 528.0, 71.0],
            q_offset: [0.3, -0.6, 0.5],
            q_amp: [0.4, 0.5, 0.6],
            q_freq: [0.25, 0.35, 0.5],
            t_ramp: 1.0,
            trajectory: Trajectory::Reference,
            exc_freq: EXC_FREQ,
            exc_a: EXC_A,
            exc_b: EXC_B,
            fault: Fault::default(),
            quant_step: [quant(0), quant(1), quant(2)],
            noise_std: [NOISE_STD; 3],
            noise_seed: 1,
            robot,
        }
    }
}
