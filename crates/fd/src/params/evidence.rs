//! The sensor evidence of q̄ beyond the paper's residuals: jumps and kinks of q̄, which resolve a
//! residual pattern to a sensor in the latch ([`crate::latch`]).

use robot::Vector;
use serde::{Deserialize, Serialize};

use super::{FdParamError, non_negative, positive};

/// The jump and kink tests of q̄.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SensorEvidence<const N: usize> {
    /// Jump thresholds of q̄ \[rad\]: |q̄_j(k) − q̄_j(k−1) − χ̂2_j Ts| above T_jump,j over one
    /// sample is a step of sensor j (the arm cannot move that far in 1 ms beyond what the UIO
    /// predicts); it resolves the residuals of its window to sensor j ([`crate::latch`]).
    pub t_jump: Vector<N>,
    /// Kink thresholds of q̄ \[rad\]: a change of q̄_j's slope, per sample, that the commanded
    /// torque does not explain and no acceleration step fits ([`crate::kink`]) above T_kink,j
    /// is the start or end of a sensor ramp (an actuator fault steps the acceleration, not the
    /// slope); in an episode it resolves the residuals to sensor j like a jump, but opens no
    /// episode ([`crate::latch`]).
    pub t_kink: Vector<N>,
    /// Beyond the paper, for joints with dry friction: no kink of q̄_j is reported where q̄_j's
    /// velocity is below v_stick anywhere in the kink test's window, and the kink test's model
    /// takes its Coulomb term at the differentiator's velocity v̂ instead of q̄'s central
    /// difference (a joint that sticks and breaks away kinks; tanh(q̄̇/v_c) of a noisy q̄̇ flips
    /// within the stick band) \[rad/s\]; 0: off, the test as the FD has it.
    pub v_stick: f64,
}

impl<const N: usize> SensorEvidence<N> {
    /// Check the group.
    pub fn validate(&self) -> Result<(), FdParamError> {
        for j in 0..N {
            positive("t_jump", Some(j), self.t_jump[j])?;
            positive("t_kink", Some(j), self.t_kink[j])?;
        }
        non_negative("v_stick", None, self.v_stick)
    }
}
