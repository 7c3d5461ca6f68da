//! The Co-Simulation state machine of FMI 2.0 (section 4.2.4) as one table, and the serialized
//! form of an FMU state.

use serde::{Deserialize, Serialize};
use std::fmt;

/// The states of an instance (`StartAndEnd` is "no instance"; `StepInProgress` never occurs since
/// `fmi2DoStep` is synchronous).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum State {
    /// After `fmi2Instantiate` or `fmi2Reset`.
    Instantiated,
    /// Between enter and exit initialization mode.
    InitializationMode,
    /// Ready for `fmi2DoStep`.
    StepComplete,
    /// A step returned `fmi2Discard` (not used by this layer, kept for the table).
    StepFailed,
    /// After `fmi2CancelStep` (not reachable: no asynchronous steps).
    StepCanceled,
    /// After `fmi2Terminate`.
    Terminated,
    /// After a call returned `fmi2Error`.
    Error,
    /// After a call returned `fmi2Fatal`.
    Fatal,
}

impl State {
    const fn bit(self) -> u16 {
        1 << (self as u16)
    }
}

impl fmt::Display for State {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let s = match self {
            State::Instantiated => "Instantiated",
            State::InitializationMode => "InitializationMode",
            State::StepComplete => "StepComplete",
            State::StepFailed => "StepFailed",
            State::StepCanceled => "StepCanceled",
            State::Terminated => "Terminated",
            State::Error => "Error",
            State::Fatal => "Fatal",
        };
        f.write_str(s)
    }
}

/// The FMI functions that take an instance, for the state table and for messages.
#[allow(missing_docs)]
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Func {
    SetDebugLogging,
    FreeInstance,
    SetupExperiment,
    EnterInitializationMode,
    ExitInitializationMode,
    Terminate,
    Reset,
    GetReal,
    GetInteger,
    GetBoolean,
    GetString,
    SetReal,
    SetInteger,
    SetBoolean,
    SetString,
    GetFMUstate,
    SetFMUstate,
    FreeFMUstate,
    SerializedFMUstateSize,
    SerializeFMUstate,
    DeSerializeFMUstate,
    GetDirectionalDerivative,
    SetRealInputDerivatives,
    GetRealOutputDerivatives,
    DoStep,
    CancelStep,
    GetStatus,
    GetRealStatus,
    GetIntegerStatus,
    GetBooleanStatus,
    GetStringStatus,
}

use State::*;

const fn mask(states: &[State]) -> u16 {
    let mut m = 0;
    let mut i = 0;
    while i < states.len() {
        m |= states[i].bit();
        i += 1;
    }
    m
}

/// Every state in which an instance exists, except Fatal.
const ALIVE: u16 = mask(&[
    Instantiated,
    InitializationMode,
    StepComplete,
    StepFailed,
    StepCanceled,
    Terminated,
    Error,
]);
/// The states in which values may be read (FMI 2.0 CS table: not before initialization).
const READABLE: u16 = mask(&[
    InitializationMode,
    StepComplete,
    StepFailed,
    StepCanceled,
    Terminated,
    Error,
]);
/// The states in which values may be written.
const WRITABLE: u16 = mask(&[Instantiated, InitializationMode, StepComplete]);

impl Func {
    /// The exported function name.
    pub fn name(self) -> &'static str {
        match self {
            Func::SetDebugLogging => "fmi2SetDebugLogging",
            Func::FreeInstance => "fmi2FreeInstance",
            Func::SetupExperiment => "fmi2SetupExperiment",
            Func::EnterInitializationMode => "fmi2EnterInitializationMode",
            Func::ExitInitializationMode => "fmi2ExitInitializationMode",
            Func::Terminate => "fmi2Terminate",
            Func::Reset => "fmi2Reset",
            Func::GetReal => "fmi2GetReal",
            Func::GetInteger => "fmi2GetInteger",
            Func::GetBoolean => "fmi2GetBoolean",
            Func::GetString => "fmi2GetString",
            Func::SetReal => "fmi2SetReal",
            Func::SetInteger => "fmi2SetInteger",
            Func::SetBoolean => "fmi2SetBoolean",
            Func::SetString => "fmi2SetString",
            Func::GetFMUstate => "fmi2GetFMUstate",
            Func::SetFMUstate => "fmi2SetFMUstate",
            Func::FreeFMUstate => "fmi2FreeFMUstate",
            Func::SerializedFMUstateSize => "fmi2SerializedFMUstateSize",
            Func::SerializeFMUstate => "fmi2SerializeFMUstate",
            Func::DeSerializeFMUstate => "fmi2DeSerializeFMUstate",
            Func::GetDirectionalDerivative => "fmi2GetDirectionalDerivative",
            Func::SetRealInputDerivatives => "fmi2SetRealInputDerivatives",
            Func::GetRealOutputDerivatives => "fmi2GetRealOutputDerivatives",
            Func::DoStep => "fmi2DoStep",
            Func::CancelStep => "fmi2CancelStep",
            Func::GetStatus => "fmi2GetStatus",
            Func::GetRealStatus => "fmi2GetRealStatus",
            Func::GetIntegerStatus => "fmi2GetIntegerStatus",
            Func::GetBooleanStatus => "fmi2GetBooleanStatus",
            Func::GetStringStatus => "fmi2GetStringStatus",
        }
    }

    /// The states in which the function may be called (FMI 2.0, section 4.2.4, table of
    /// Co-Simulation calling sequences). After `fmi2Fatal` only `fmi2FreeInstance` is allowed.
    pub const fn allowed(self) -> u16 {
        match self {
            Func::SetDebugLogging => ALIVE,
            Func::FreeInstance => ALIVE | Fatal.bit(),
            Func::SetupExperiment | Func::EnterInitializationMode => Instantiated.bit(),
            Func::ExitInitializationMode => InitializationMode.bit(),
            Func::Terminate => mask(&[StepComplete, StepFailed]),
            Func::Reset => ALIVE,
            Func::GetReal | Func::GetInteger | Func::GetBoolean | Func::GetString => READABLE,
            Func::SetReal | Func::SetInteger | Func::SetBoolean | Func::SetString => WRITABLE,
            Func::GetFMUstate
            | Func::SetFMUstate
            | Func::FreeFMUstate
            | Func::SerializedFMUstateSize
            | Func::SerializeFMUstate
            | Func::DeSerializeFMUstate => ALIVE,
            Func::GetDirectionalDerivative => READABLE,
            Func::SetRealInputDerivatives => WRITABLE,
            Func::GetRealOutputDerivatives => {
                mask(&[StepComplete, StepFailed, StepCanceled, Terminated, Error])
            }
            Func::DoStep => StepComplete.bit(),
            Func::CancelStep => 0, // StepInProgress only, which never occurs
            Func::GetStatus
            | Func::GetRealStatus
            | Func::GetIntegerStatus
            | Func::GetBooleanStatus
            | Func::GetStringStatus => mask(&[StepComplete, StepFailed, StepCanceled, Terminated]),
        }
    }

    /// Whether the function only reads the instance (its model and time are the same after
    /// it); every other call may change what the getters return.
    pub const fn is_read_only(self) -> bool {
        matches!(
            self,
            Func::GetReal
                | Func::GetInteger
                | Func::GetBoolean
                | Func::GetString
                | Func::GetFMUstate
                | Func::FreeFMUstate
                | Func::SerializedFMUstateSize
                | Func::SerializeFMUstate
                | Func::DeSerializeFMUstate
                | Func::GetDirectionalDerivative
                | Func::GetRealOutputDerivatives
                | Func::GetStatus
                | Func::GetRealStatus
                | Func::GetIntegerStatus
                | Func::GetBooleanStatus
                | Func::GetStringStatus
        )
    }

    /// Whether the function may be called in `state`.
    pub fn allowed_in(self, state: State) -> bool {
        self.allowed() & state.bit() != 0
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn do_step_only_when_step_complete() {
        for s in [
            Instantiated,
            InitializationMode,
            StepFailed,
            Terminated,
            Error,
            Fatal,
        ] {
            assert!(!Func::DoStep.allowed_in(s), "{s}");
        }
        assert!(Func::DoStep.allowed_in(StepComplete));
    }

    #[test]
    fn after_fatal_only_free() {
        for f in [
            Func::Reset,
            Func::GetReal,
            Func::SetDebugLogging,
            Func::GetFMUstate,
        ] {
            assert!(!f.allowed_in(Fatal), "{}", f.name());
        }
        assert!(Func::FreeInstance.allowed_in(Fatal));
    }

    #[test]
    fn after_error_only_diagnosis_and_recovery() {
        assert!(Func::GetReal.allowed_in(Error));
        assert!(Func::SetFMUstate.allowed_in(Error));
        assert!(Func::Reset.allowed_in(Error));
        assert!(!Func::SetReal.allowed_in(Error));
        assert!(!Func::Terminate.allowed_in(Error));
    }
}
