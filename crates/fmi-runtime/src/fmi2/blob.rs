//! The serialized FMU state of this runtime (fmi2SerializeFMUstate / fmi2DeSerializeFMUstate,
//! FMI 2.0 §2.1.8): the envelope of `crate::blob` with the magic `b"FMI2SLV\0"` and the
//! FMI 2.0 state machine as its two state bytes (see [`Fmi2Machine`]). The layout is
//! documented in `crate::blob`.

pub use crate::blob::{BlobError, FORMAT_VERSION, fnv1a64};
use crate::blob::{Header, Machine};

use crate::fmi2::state::{Fmi2Machine, Run};

pub const MAGIC: [u8; 8] = Fmi2Machine::MAGIC;

/// Writes the envelope around the runtime state `run` and the model's bytes.
pub fn encode(identifier: &str, guid: &str, run: &Run, model_bytes: &[u8]) -> Vec<u8> {
    let (clock, machine) = run.parts();
    let header = Header {
        machine,
        time: clock.time,
        experiment: clock.experiment,
        terminal: clock.terminal,
    };
    crate::blob::encode(identifier, guid, &header, model_bytes)
}

/// Checks the envelope and returns the runtime state and the model's bytes.
pub fn decode<'a>(
    identifier: &str,
    guid: &str,
    bytes: &'a [u8],
) -> Result<(Run, &'a [u8]), BlobError> {
    let (h, model_bytes) = crate::blob::decode::<Fmi2Machine>(identifier, guid, bytes)?;
    let run = Run {
        state: h.machine.state,
        time: h.time,
        experiment: h.experiment,
        last_step: h.machine.last_step,
        terminal: h.terminal,
    };
    Ok((run, model_bytes))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::Experiment;
    use crate::fmi2::ffi::fmi2Discard;
    use crate::fmi2::state::State;

    fn sample_run() -> Run {
        Run {
            state: State::StepFailed,
            time: 0.1 + 0.2,
            experiment: Experiment { start_time: -1.5, stop_time: Some(10.0), tolerance: None },
            last_step: fmi2Discard,
            terminal: true,
        }
    }

    #[test]
    fn encode_then_decode_returns_the_same_run_and_model_bytes() {
        let run = sample_run();
        let blob = encode("m", "{g}", &run, &[1, 2, 3, 255]);
        let (back, model) = decode("m", "{g}", &blob).unwrap();
        assert_eq!(back, run);
        assert_eq!(model, &[1, 2, 3, 255]);
        assert_eq!(&blob[..8], b"FMI2SLV\0");
        // The state bytes: StepFailed is 4, fmi2Discard 2; the flags: stopTime, terminal.
        assert_eq!(blob[12 + 1 + 2 + 3 + 8..][..4], [4, 2, 0b101, 0]);
    }

    #[test]
    fn unknown_state_codes_and_step_statuses_are_refused_by_name() {
        let mut blob = encode("m", "g", &sample_run(), b"");
        let at = 12 + 1 + 2 + 1 + 8;
        blob[at] = 9;
        let end = blob.len() - 8;
        let sum = fnv1a64(&blob[..end]);
        blob[end..].copy_from_slice(&sum.to_le_bytes());
        assert_eq!(decode("m", "g", &blob), Err(BlobError::BadPayload("state code 9".into())));
        blob[at] = 3;
        blob[at + 1] = 1;
        let sum = fnv1a64(&blob[..end]);
        blob[end..].copy_from_slice(&sum.to_le_bytes());
        assert_eq!(
            decode("m", "g", &blob),
            Err(BlobError::BadPayload("last step status 1".into()))
        );
    }
}
