//! The settling time of the residuals and the latch of the isolated fault ([`crate::latch`]).

use serde::{Deserialize, Serialize};

use super::{FdParamError, non_negative, positive};

/// When residuals count, and how the latch turns them into one isolated fault.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct LatchParams {
    /// Residuals are held at 0 for this long after the start (the observers start from an
    /// error and the filter from rest) \[s\].
    pub t_settle: f64,
    /// The least evidence (samples resolved to one row of Table II) that latches a row at the
    /// end of an isolation window, and the least number of flagged samples that latches
    /// "unknown" \[s\] ([`crate::latch`]).
    pub t_confirm: f64,
    /// Length of the isolation window opened by the first flag of an episode \[s\].
    pub t_window: f64,
    /// In an episode without a jump of q̄, the pattern of sensor j counts for sensor j for this
    /// long from the episode's first flag and for actuator j after it; r_τ_j raised without
    /// interruption for longer than this also makes r_τ = r_q = e_j actuator j \[s\]
    /// ([`crate::latch`], rule 1).
    pub t_persist: f64,
    /// Net evidence a refining row (sensor j → actuator j, actuator → several actuators,
    /// unknown → any row) needs to replace the latched one \[s\].
    pub t_replace: f64,
    /// A kink of q̄_j marks an episode whose first flag comes up to this long after it
    /// \[s\]: a ramp of a light link's sensor raises its residuals only once the offset has
    /// grown, long after the ramp's start ([`crate::latch`], rule 1).
    pub t_kink_memory: f64,
    /// Faults occur on actuators only: the r_q are ignored and several r_τ at once mean several
    /// simultaneous actuator faults (Section VII).
    pub actuator_faults_only: bool,
}

impl LatchParams {
    /// Check the group.
    pub fn validate(&self) -> Result<(), FdParamError> {
        non_negative("t_settle", None, self.t_settle)?;
        non_negative("t_confirm", None, self.t_confirm)?;
        positive("t_window", None, self.t_window)?;
        non_negative("t_persist", None, self.t_persist)?;
        non_negative("t_replace", None, self.t_replace)?;
        non_negative("t_kink_memory", None, self.t_kink_memory)
    }
}
