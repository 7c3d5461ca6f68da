//! The built-in fault: which signal, which joint, when, how large and with which time profile.

use serde::{Deserialize, Serialize};

/// What the built-in fault acts on (FMU enumeration `FaultKind`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum FaultKind {
    /// No built-in fault.
    None = 0,
    /// Additive actuator fault Δτ on the torque of one joint [N.m].
    Actuator = 1,
    /// Additive sensor fault Δq on the measured position of one joint \[rad\].
    Sensor = 2,
}

/// Time profile of the built-in fault (FMU enumeration `FaultProfile`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum FaultProfile {
    /// Abrupt: the full value from `time` on.
    Step = 1,
    /// Linear from 0 at `time` to the full value at `time + ramp_time`.
    Ramp = 2,
    /// On for `on_time` in every `period` from `time` on.
    Intermittent = 3,
}

impl TryFrom<i32> for FaultKind {
    type Error = i32;
    fn try_from(v: i32) -> Result<Self, i32> {
        match v {
            0 => Ok(FaultKind::None),
            1 => Ok(FaultKind::Actuator),
            2 => Ok(FaultKind::Sensor),
            _ => Err(v),
        }
    }
}

impl TryFrom<i32> for FaultProfile {
    type Error = i32;
    fn try_from(v: i32) -> Result<Self, i32> {
        match v {
            1 => Ok(FaultProfile::Step),
            2 => Ok(FaultProfile::Ramp),
            3 => Ok(FaultProfile::Intermittent),
            _ => Err(v),
        }
    }
}

/// Tolerance of the time comparisons of [`Fault::value_at`] \[s\]: sample instants are computed
/// as sums of steps, so 1.1 s arrives as 1.0999999999999999.
pub const TIME_EPS: f64 = 1e-9;

/// The built-in fault's parameters.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Fault {
    /// Kind.
    pub kind: FaultKind,
    /// Joint, 1-based.
    pub joint: usize,
    /// Onset time \[s\].
    pub time: f64,
    /// Value: N.m for an actuator fault, rad for a sensor fault.
    pub value: f64,
    /// Profile.
    pub profile: FaultProfile,
    /// Ramp duration \[s\] (profile Ramp).
    pub ramp_time: f64,
    /// Period \[s\] (profile Intermittent).
    pub period: f64,
    /// Active time in each period \[s\] (profile Intermittent).
    pub on_time: f64,
    /// Duration after which the fault disappears \[s\]; 0 = permanent.
    pub duration: f64,
}

impl Default for Fault {
    fn default() -> Self {
        Fault {
            kind: FaultKind::None,
            joint: 1,
            time: 5.0,
            value: 0.0,
            profile: FaultProfile::Step,
            ramp_time: 0.5,
            period: 1.0,
            on_time: 0.5,
            duration: 0.0,
        }
    }
}

impl Fault {
    /// The fault's value at time `t` (0 before onset, after the duration, or with kind None).
    pub fn value_at(&self, t: f64) -> f64 {
        if self.kind == FaultKind::None || t < self.time - TIME_EPS {
            return 0.0;
        }
        let since = (t - self.time).max(0.0);
        if self.duration > 0.0 && since >= self.duration - TIME_EPS {
            return 0.0;
        }
        match self.profile {
            FaultProfile::Step => self.value,
            FaultProfile::Ramp => self.value * (since / self.ramp_time).min(1.0),
            FaultProfile::Intermittent => {
                let phase = since - (since / self.period + TIME_EPS).floor() * self.period;
                if phase < self.on_time - TIME_EPS {
                    self.value
                } else {
                    0.0
                }
            }
        }
    }

    /// Check the parameter set of a plant with `joints` joints (called at initialization).
    pub fn validate(&self, joints: usize) -> Result<(), String> {
        if self.kind != FaultKind::None && !(1..=joints).contains(&self.joint) {
            return Err(match joints {
                3 => format!("fault_joint = {} must be 1, 2 or 3", self.joint),
                n => format!("fault_joint = {} must be in 1..={n}", self.joint),
            });
        }
        if self.profile == FaultProfile::Ramp && self.ramp_time <= 0.0 {
            return Err(format!(
                "fault_ramp_time = {} must be > 0 for a ramp",
                self.ramp_time
            ));
        }
        if self.profile == FaultProfile::Intermittent
            && !(self.on_time > 0.0 && self.on_time <= self.period)
        {
            return Err(format!(
                "fault_on_time = {} must be in (0, fault_period = {}] for an intermittent fault",
                self.on_time, self.period
            ));
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn fault(profile: FaultProfile) -> Fault {
        Fault {
            kind: FaultKind::Actuator,
            time: 1.0,
            value: -10.0,
            profile,
            ..Fault::default()
        }
    }

    #[test]
    fn profiles() {
        let s = fault(FaultProfile::Step);
        assert_eq!(s.value_at(0.999), 0.0);
        assert_eq!(s.value_at(1.0), -10.0);
        let r = Fault {
            ramp_time: 2.0,
            ..fault(FaultProfile::Ramp)
        };
        assert_eq!(r.value_at(2.0), -5.0);
        assert_eq!(r.value_at(10.0), -10.0);
        let i = Fault {
            period: 1.0,
            on_time: 0.25,
            ..fault(FaultProfile::Intermittent)
        };
        assert_eq!(i.value_at(1.1), -10.0);
        assert_eq!(i.value_at(1.5), 0.0);
        assert_eq!(i.value_at(2.2), -10.0);
        let d = Fault {
            duration: 0.5,
            ..fault(FaultProfile::Step)
        };
        assert_eq!(d.value_at(1.4), -10.0);
        assert_eq!(d.value_at(1.5), 0.0);
        assert_eq!(
            Fault {
                kind: FaultKind::None,
                ..s
            }
            .value_at(3.0),
            0.0
        );
    }
}
