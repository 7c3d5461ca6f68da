//! The whole simulation state of an instance (model, state machine, time) and its serialized
//! form: an envelope with a magic, a format version, the GUID and a checksum, so truncated,
//! corrupted or foreign bytes are rejected instead of being loaded.

use crate::ffi::Fmi2Status;
use crate::model::Model;
use crate::state::State;
use serde::{Deserialize, Serialize};

/// Everything that evolves: restored bit-exactly by `fmi2SetFMUstate`.
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(bound = "M: Model")]
pub struct Sim<M> {
    /// State machine state.
    pub state: State,
    /// The model.
    pub model: M,
    /// Start time of `fmi2SetupExperiment`.
    pub start_time: f64,
    /// Stop time, when defined.
    pub stop_time: Option<f64>,
    /// Communication time reached.
    pub time: f64,
    /// Internal steps taken since the start time.
    pub steps: u64,
    /// The model's internal step, fixed at initialization.
    pub fixed_step: f64,
    /// Status of the last `fmi2DoStep` (for `fmi2GetStatus(fmi2DoStepStatus)`).
    #[serde(with = "status_serde")]
    pub last_step_status: Fmi2Status,
}

mod status_serde {
    use crate::ffi::Fmi2Status;
    use serde::{Deserialize, Deserializer, Serializer};

    pub fn serialize<S: Serializer>(s: &Fmi2Status, ser: S) -> Result<S::Ok, S::Error> {
        ser.serialize_u8(*s as u8)
    }

    pub fn deserialize<'de, D: Deserializer<'de>>(de: D) -> Result<Fmi2Status, D::Error> {
        Ok(match u8::deserialize(de)? {
            0 => Fmi2Status::Ok,
            1 => Fmi2Status::Warning,
            _ => return Err(serde::de::Error::custom("invalid step status")),
        })
    }
}

impl<M: Model> Sim<M> {
    /// A freshly instantiated simulation.
    pub fn new(model: M) -> Self {
        Sim {
            state: State::Instantiated,
            model,
            start_time: 0.0,
            stop_time: None,
            time: 0.0,
            steps: 0,
            fixed_step: 0.0,
            last_step_status: Fmi2Status::Ok,
        }
    }
}

const MAGIC: [u8; 8] = *b"RSFMI2ST";
const FORMAT_VERSION: u32 = 1;

#[derive(Serialize, Deserialize)]
struct Envelope<'a> {
    magic: [u8; 8],
    version: u32,
    guid: &'a str,
    #[serde(borrow)]
    payload: &'a [u8],
    checksum: u64,
}

/// 64-bit FNV-1a, enough to catch corruption (not an adversary).
fn fnv1a_64(bytes: &[u8]) -> u64 {
    let mut h: u64 = 0xcbf29ce484222325;
    for &b in bytes {
        h ^= b as u64;
        h = h.wrapping_mul(0x100000001b3);
    }
    h
}

/// Serialize `sim` for the FMU with `guid`.
pub fn serialize<M: Model>(guid: &str, sim: &Sim<M>) -> Vec<u8> {
    // postcard writes f64 as its IEEE bytes: the round trip is bit-exact.
    let payload = postcard::to_allocvec(sim).unwrap_or_default();
    let env = Envelope {
        magic: MAGIC,
        version: FORMAT_VERSION,
        guid,
        payload: &payload,
        checksum: fnv1a_64(&payload),
    };
    postcard::to_allocvec(&env).unwrap_or_default()
}

/// The bytes of a serialized FMU state with its payload (the postcard bytes of the [`Sim`])
/// changed by `edit`, wrapped again with a valid checksum; `None` if `bytes` is not an
/// envelope. For conformance tests and fuzzers that craft states [`deserialize`] must reject by
/// their content rather than by the checksum.
pub fn rewrap(bytes: &[u8], edit: impl FnOnce(&mut Vec<u8>)) -> Option<Vec<u8>> {
    let env: Envelope<'_> = postcard::from_bytes(bytes).ok()?;
    let mut payload = env.payload.to_vec();
    edit(&mut payload);
    postcard::to_allocvec(&Envelope {
        payload: &payload,
        checksum: fnv1a_64(&payload),
        ..env
    })
    .ok()
}

/// Parse bytes written by [`serialize`] for the same FMU.
pub fn deserialize<M: Model>(guid: &str, bytes: &[u8]) -> Result<Sim<M>, String> {
    let (env, rest): (Envelope<'_>, _) = postcard::take_from_bytes(bytes)
        .map_err(|e| format!("not an FMU state of this FMU ({e})"))?;
    if env.magic != MAGIC {
        return Err("not an FMU state of this FMU (bad magic)".into());
    }
    if env.version != FORMAT_VERSION {
        return Err(format!(
            "FMU state format version {} is not {FORMAT_VERSION}",
            env.version
        ));
    }
    if env.guid != guid {
        return Err(format!(
            "FMU state belongs to GUID {}, not {guid}",
            env.guid
        ));
    }
    if !rest.is_empty() {
        return Err(format!("{} trailing bytes after the FMU state", rest.len()));
    }
    if fnv1a_64(env.payload) != env.checksum {
        return Err("FMU state checksum mismatch (corrupted bytes)".into());
    }
    let (sim, rest): (Sim<M>, _) = postcard::take_from_bytes(env.payload)
        .map_err(|e| format!("FMU state payload is invalid ({e})"))?;
    if !rest.is_empty() {
        return Err("FMU state payload has trailing bytes".into());
    }
    if sim.state == State::Fatal {
        return Err("FMU state was taken after a fatal error".into());
    }
    if !(sim.time.is_finite() && sim.start_time.is_finite() && sim.fixed_step >= 0.0) {
        return Err("FMU state has invalid time keeping".into());
    }
    sim.model.validate_state().map_err(|e| e.0)?;
    Ok(sim)
}
