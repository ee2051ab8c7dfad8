//! The serialized FMU state (fmi2SerializeFMUstate / fmi2DeSerializeFMUstate, FMI 2.0 §2.1.8;
//! fmi3SerializeFMUState / fmi3DeserializeFMUState, FMI 3.0 §2.2.6.4): a versioned,
//! self-describing, checksummed byte string, portable between processes and machines of
//! either endianness.
//!
//! Every integer is little-endian; every `f64` is stored as its IEEE-754 bit pattern
//! (`f64::to_bits`), so a state is restored bit for bit.
//!
//! ```text
//! offset  size  field
//! 0       8     magic            the version module's Machine::MAGIC, e.g. b"FMI2SLV\0"
//! 8       2     format version   u16 = 1
//! 10      2     a = length of the modelIdentifier, u16
//! 12      a     modelIdentifier  (UTF-8)
//! 12+a    2     g = length of the GUID / instantiation token, u16
//! 14+a    g     GUID             (UTF-8, as in modelDescription.xml)
//! 14+a+g  8     p = payload length, u64
//! 22+a+g  p     payload          (below)
//! 22+a+g+p 8    checksum: FNV-1a 64 of every byte before it, u64
//!
//! payload:
//! 0       2     the version's state-machine codes (Machine::codes; for FMI 2.0: the
//!               state 1 Instantiated, 2 InitializationMode, 3 StepComplete, 4 StepFailed,
//!               5 Terminated, 6 Error, then the status of the last fmi2DoStep, 0 fmi2OK or
//!               2 fmi2Discard)
//! 2       1     flags: bit 0 stopTime defined, bit 1 tolerance defined, bit 2 the last
//!               step was refused as terminal; other bits 0
//! 3       1     reserved, 0
//! 4       8     instance time               f64
//! 12      8     startTime                   f64
//! 20      8     stopTime   (0 if undefined) f64
//! 28      8     tolerance  (0 if undefined) f64
//! 36      8     m = length of the model's bytes, u64
//! 44      m     the model's bytes (`Model::serialize`), read back by `Model::deserialize`
//! ```
//!
//! Decoding checks, in order: magic, version, that the length fields fit the buffer exactly
//! (truncated or trailing bytes are refused), the checksum (any single altered byte is
//! detected: each FNV-1a step is a bijection of the hash state), the model identity
//! (a state of another model or of another version of its interface is refused), then the
//! payload's fields. Every failure is a [`BlobError`], never a panic.
//!
//! The checksum detects accidents (a truncated file, a flipped bit), not intent: anyone can
//! recompute it. What a restored state may contain is decided by the content checks of the
//! restore path ([`crate::instance`]), as for any value a master sets.

use crate::Experiment;

pub const FORMAT_VERSION: u16 = 1;
const PAYLOAD_FIXED: usize = 44;

/// The version-specific part of the runtime's state that an FMU state saves: the version's
/// state machine, as two bytes.
pub trait Machine: Copy {
    /// The first eight bytes of every blob of this version module.
    const MAGIC: [u8; 8];
    /// The two state-machine bytes of the payload.
    fn codes(&self) -> [u8; 2];
    /// The state machine of two payload bytes, or why they are none (the text completes
    /// "serialized FMU state has an invalid payload: …").
    fn from_codes(codes: [u8; 2]) -> Result<Self, String>;
    /// The interface type whose state machine alone has this state (Co-Simulation's step
    /// states, Model Exchange's event and continuous-time modes), `None` for the states both
    /// have: an FMU state whose machine belongs to the other interface type is refused.
    fn interface(&self) -> Option<crate::InterfaceType> {
        None
    }
}

/// What the envelope carries besides the model's bytes.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Header<S> {
    pub machine: S,
    pub time: f64,
    pub experiment: Experiment,
    pub terminal: bool,
}

/// Why bytes are not a serialized FMU state of this model.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum BlobError {
    #[error("not a serialized FMU state of this runtime (bad magic bytes)")]
    BadMagic,
    #[error(
        "serialized FMU state has format version {found}; this FMU reads version {FORMAT_VERSION}"
    )]
    UnsupportedVersion { found: u16 },
    #[error("serialized FMU state is truncated: {size} bytes given, {needed} needed")]
    Truncated { size: usize, needed: usize },
    #[error("serialized FMU state has {extra} trailing bytes after its checksum")]
    TrailingBytes { extra: usize },
    #[error(
        "serialized FMU state is corrupted: checksum {stored:#018x} stored, \
         {computed:#018x} computed"
    )]
    Checksum { stored: u64, computed: u64 },
    #[error(
        "serialized FMU state belongs to model {identifier:?} with GUID {guid}, \
         not to this model {expected_identifier:?} with GUID {expected_guid}"
    )]
    ForeignModel {
        identifier: String,
        guid: String,
        expected_identifier: String,
        expected_guid: String,
    },
    #[error("serialized FMU state has an invalid payload: {0}")]
    BadPayload(String),
}

/// FNV-1a, 64 bit.
pub fn fnv1a64(bytes: &[u8]) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for &b in bytes {
        h ^= u64::from(b);
        h = h.wrapping_mul(0x0000_0100_0000_01b3);
    }
    h
}

/// Writes the envelope around the runtime state `header` and the model's bytes.
pub fn encode<S: Machine>(
    identifier: &str,
    guid: &str,
    header: &Header<S>,
    model_bytes: &[u8],
) -> Vec<u8> {
    let mut out = Vec::with_capacity(
        22 + identifier.len() + guid.len() + PAYLOAD_FIXED + model_bytes.len() + 8,
    );
    out.extend_from_slice(&S::MAGIC);
    out.extend_from_slice(&FORMAT_VERSION.to_le_bytes());
    for text in [identifier, guid] {
        // An identifier or GUID longer than 65535 bytes cannot occur in a modelDescription
        // we write; clamp rather than panic.
        let bytes = &text.as_bytes()[..text.len().min(u16::MAX as usize)];
        out.extend_from_slice(&(bytes.len() as u16).to_le_bytes());
        out.extend_from_slice(bytes);
    }
    let payload_len = PAYLOAD_FIXED + model_bytes.len();
    out.extend_from_slice(&(payload_len as u64).to_le_bytes());
    let flags = u8::from(header.experiment.stop_time.is_some())
        | (u8::from(header.experiment.tolerance.is_some()) << 1)
        | (u8::from(header.terminal) << 2);
    let [c0, c1] = header.machine.codes();
    out.extend_from_slice(&[c0, c1, flags, 0]);
    for x in [
        header.time,
        header.experiment.start_time,
        header.experiment.stop_time.unwrap_or(0.0),
        header.experiment.tolerance.unwrap_or(0.0),
    ] {
        out.extend_from_slice(&x.to_bits().to_le_bytes());
    }
    out.extend_from_slice(&(model_bytes.len() as u64).to_le_bytes());
    out.extend_from_slice(model_bytes);
    let checksum = fnv1a64(&out);
    out.extend_from_slice(&checksum.to_le_bytes());
    out
}

/// A cursor that refuses to read past the end.
struct Reader<'a> {
    bytes: &'a [u8],
    at: usize,
}

impl<'a> Reader<'a> {
    fn take(&mut self, n: usize) -> Result<&'a [u8], BlobError> {
        let needed = self.at.saturating_add(n);
        if needed > self.bytes.len() {
            return Err(BlobError::Truncated { size: self.bytes.len(), needed });
        }
        let s = &self.bytes[self.at..needed];
        self.at = needed;
        Ok(s)
    }
    fn array<const N: usize>(&mut self) -> Result<[u8; N], BlobError> {
        let s = self.take(N)?;
        let mut a = [0; N];
        a.copy_from_slice(s);
        Ok(a)
    }
    fn u16(&mut self) -> Result<u16, BlobError> {
        Ok(u16::from_le_bytes(self.array()?))
    }
    fn u64(&mut self) -> Result<u64, BlobError> {
        Ok(u64::from_le_bytes(self.array()?))
    }
    fn f64(&mut self) -> Result<f64, BlobError> {
        Ok(f64::from_bits(self.u64()?))
    }
    fn len(&mut self) -> Result<usize, BlobError> {
        let n = self.u64()?;
        usize::try_from(n)
            .map_err(|_| BlobError::Truncated { size: self.bytes.len(), needed: usize::MAX })
    }
}

/// Checks the envelope and returns the runtime state and the model's bytes.
pub fn decode<'a, S: Machine>(
    identifier: &str,
    guid: &str,
    bytes: &'a [u8],
) -> Result<(Header<S>, &'a [u8]), BlobError> {
    let mut r = Reader { bytes, at: 0 };
    if r.take(S::MAGIC.len()).map_err(|_| BlobError::BadMagic)? != S::MAGIC {
        return Err(BlobError::BadMagic);
    }
    let version = r.u16()?;
    if version != FORMAT_VERSION {
        return Err(BlobError::UnsupportedVersion { found: version });
    }
    let n = usize::from(r.u16()?);
    let found_identifier = r.take(n)?;
    let n = usize::from(r.u16()?);
    let found_guid = r.take(n)?;
    let payload_len = r.len()?;
    let payload = r.take(payload_len)?;
    let body_len = r.at;
    let stored = r.u64()?;
    if r.at < bytes.len() {
        return Err(BlobError::TrailingBytes { extra: bytes.len() - r.at });
    }
    let computed = fnv1a64(&bytes[..body_len]);
    if stored != computed {
        return Err(BlobError::Checksum { stored, computed });
    }
    if found_identifier != identifier.as_bytes() || found_guid != guid.as_bytes() {
        return Err(BlobError::ForeignModel {
            identifier: String::from_utf8_lossy(found_identifier).into_owned(),
            guid: String::from_utf8_lossy(found_guid).into_owned(),
            expected_identifier: identifier.to_string(),
            expected_guid: guid.to_string(),
        });
    }
    decode_payload(payload)
}

fn decode_payload<S: Machine>(payload: &[u8]) -> Result<(Header<S>, &[u8]), BlobError> {
    let bad = |what: String| BlobError::BadPayload(what);
    let mut r = Reader { bytes: payload, at: 0 };
    let [c0, c1, flags, reserved] = r.array::<4>().map_err(|_| bad("too short".into()))?;
    let machine = S::from_codes([c0, c1]).map_err(bad)?;
    if flags & !0b111 != 0 || reserved != 0 {
        return Err(bad(format!("flags {flags:#04x}, reserved {reserved:#04x}")));
    }
    let short = |_| bad("too short".into());
    let time = r.f64().map_err(short)?;
    let start_time = r.f64().map_err(short)?;
    let stop_time = r.f64().map_err(short)?;
    let tolerance = r.f64().map_err(short)?;
    for (name, x) in [
        ("time", time),
        ("startTime", start_time),
        ("stopTime", stop_time),
        ("tolerance", tolerance),
    ] {
        if !x.is_finite() {
            return Err(bad(format!("{name} is {x}")));
        }
    }
    let model_len = r.len().map_err(short)?;
    let model_bytes = r.take(model_len).map_err(short)?;
    if r.at != payload.len() {
        return Err(bad(format!("{} bytes after the model's bytes", payload.len() - r.at)));
    }
    let experiment = Experiment {
        start_time,
        stop_time: (flags & 1 != 0).then_some(stop_time),
        tolerance: (flags & 2 != 0).then_some(tolerance),
    };
    Ok((Header { machine, time, experiment, terminal: flags & 4 != 0 }, model_bytes))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A state machine of two codes, each below 7.
    #[derive(Clone, Copy, Debug, PartialEq)]
    struct Test([u8; 2]);

    impl Machine for Test {
        const MAGIC: [u8; 8] = *b"TESTSLV\0";
        fn codes(&self) -> [u8; 2] {
            self.0
        }
        fn from_codes(codes: [u8; 2]) -> Result<Self, String> {
            if codes.iter().all(|&c| c < 7) { Ok(Test(codes)) } else { Err("codes".into()) }
        }
    }

    fn sample() -> Header<Test> {
        Header {
            machine: Test([4, 2]),
            time: 0.1 + 0.2,
            experiment: Experiment { start_time: -1.5, stop_time: Some(10.0), tolerance: None },
            terminal: true,
        }
    }

    #[test]
    fn fnv1a64_matches_the_published_test_vectors() {
        // Test vectors of the FNV reference (draft-eastlake-fnv): "" and "a".
        assert_eq!(fnv1a64(b""), 0xcbf29ce484222325);
        assert_eq!(fnv1a64(b"a"), 0xaf63dc4c8601ec8c);
        assert_eq!(fnv1a64(b"foobar"), 0x85944171f73967e8);
    }

    #[test]
    fn encode_then_decode_returns_the_same_header_and_model_bytes() {
        let header = sample();
        let blob = encode("m", "{g}", &header, &[1, 2, 3, 255]);
        let (back, model) = decode::<Test>("m", "{g}", &blob).unwrap();
        assert_eq!(back, header);
        assert_eq!(back.time.to_bits(), header.time.to_bits());
        assert_eq!(model, &[1, 2, 3, 255]);
        assert_eq!(&blob[..8], b"TESTSLV\0");
        assert_eq!(blob.len(), 22 + 1 + 3 + PAYLOAD_FIXED + 4 + 8);
    }

    #[test]
    fn every_single_byte_alteration_and_every_truncation_is_refused() {
        let blob = encode("model", "{guid}", &sample(), b"model bytes");
        fn decode(b: &[u8]) -> Result<(Header<Test>, &[u8]), BlobError> {
            super::decode::<Test>("model", "{guid}", b)
        }
        for i in 0..blob.len() {
            for flip in [0x01u8, 0x80, 0xff] {
                let mut bad = blob.clone();
                bad[i] ^= flip;
                assert!(decode(&bad).is_err(), "byte {i} ^ {flip:#x} accepted");
            }
        }
        for n in 0..blob.len() {
            assert!(decode(&blob[..n]).is_err(), "truncated to {n} accepted");
        }
        let mut longer = blob.clone();
        longer.push(0);
        assert_eq!(decode(&longer), Err(BlobError::TrailingBytes { extra: 1 }));
    }

    #[test]
    fn a_state_of_another_model_is_refused_as_foreign() {
        let blob = encode("other", "{guid}", &sample(), b"");
        assert!(matches!(
            decode::<Test>("model", "{guid}", &blob),
            Err(BlobError::ForeignModel { .. })
        ));
        let blob = encode("model", "{other-guid}", &sample(), b"");
        assert!(matches!(
            decode::<Test>("model", "{guid}", &blob),
            Err(BlobError::ForeignModel { .. })
        ));
    }

    #[test]
    fn a_newer_format_version_is_refused_by_name() {
        let mut blob = encode("m", "g", &sample(), b"");
        blob[8] = 2;
        assert_eq!(
            decode::<Test>("m", "g", &blob),
            Err(BlobError::UnsupportedVersion { found: 2 })
        );
    }

    #[test]
    fn state_machine_codes_the_version_does_not_know_are_refused() {
        let mut header = sample();
        header.machine = Test([9, 0]);
        let blob = encode("m", "g", &header, b"");
        assert_eq!(decode::<Test>("m", "g", &blob), Err(BlobError::BadPayload("codes".into())));
    }
}
