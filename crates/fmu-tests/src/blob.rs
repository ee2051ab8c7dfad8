//! Reading the serialized FMU states of the slave runtimes from the outside, after the
//! format documented in `crates/fmi-runtime/src/blob.rs`: a magic of the runtime
//! (`FMI2SLV\0` for FMI 2.0, `cft-fmi3` for FMI 3.0, see [`Format`]), format version 1,
//! model identifier, GUID (FMI 3.0: the instantiation token), a payload (the runtime's two
//! state-machine codes, flags, instance time, start/stop time, tolerance, then the model's
//! bytes) and an FNV-1a 64 checksum over everything before it. Both runtimes share the
//! envelope; only the magic and the meaning of the two codes differ.
//!
//! The fuzzer uses this to know what state an accepted blob restores, and to forge blobs
//! whose checksum is right but whose contents are hostile ([`reseal`]), so that the checks
//! behind the checksum are exercised too.

use crate::fuzz::fmi2::Phase;

pub const MAGIC: &[u8; 8] = b"FMI2SLV\0";
/// The magic of the FMI 3.0 runtime's states.
pub const MAGIC3: &[u8; 8] = b"cft-fmi3";

/// Whose serialized states: the envelope is shared, the magic and the two state-machine
/// codes are the runtime's.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Format {
    /// FMI 2.0: state 1 Instantiated … 6 Error, then the last step's status (0 or 2).
    Fmi2,
    /// FMI 3.0: state 1 Instantiated, 2 InitializationMode, 3 StepMode, 4 Terminated,
    /// 5 Error, then 0.
    Fmi3,
}

impl Format {
    pub fn magic(self) -> &'static [u8; 8] {
        match self {
            Format::Fmi2 => MAGIC,
            Format::Fmi3 => MAGIC3,
        }
    }

    /// Are these the two state-machine codes of a state of this runtime?
    pub fn codes_valid(self, codes: [u8; 2]) -> bool {
        match self {
            Format::Fmi2 => Phase::from_code(codes[0]).is_some() && matches!(codes[1], 0 | 2),
            Format::Fmi3 => (1..=5).contains(&codes[0]) && codes[1] == 0,
        }
    }
}

/// The runtime part of a serialized state, whatever the runtime.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Header {
    pub codes: [u8; 2],
    pub time: f64,
    pub start: f64,
    pub stop: Option<f64>,
    pub tolerance: Option<f64>,
    /// Flag bit 2: the last step was refused as terminal.
    pub terminal: bool,
}

/// The runtime part of a serialized state.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Saved {
    pub phase: Phase,
    /// The status of the last fmi2DoStep as stored (0 fmi2OK, 2 fmi2Discard).
    pub last_step: u32,
    pub time: f64,
    pub start: f64,
    pub stop: Option<f64>,
    pub tolerance: Option<f64>,
    /// Flag bit 2: the last step was refused as terminal (fmi2Terminated answers true).
    pub terminal: bool,
}

/// Where the parts of a blob are.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Layout {
    /// Offset of the u64 payload length.
    pub payload_len_at: usize,
    /// Offset of the payload.
    pub payload_at: usize,
    /// Offset of the model's bytes (inside the payload) and their length.
    pub model_at: usize,
    pub model_len: usize,
}

impl Layout {
    /// Offset of a payload field: 0 state code, 1 last status, 2 flags, 3 reserved,
    /// 4 time, 12 startTime, 20 stopTime, 28 tolerance, 36 model length.
    pub fn field(&self, offset: usize) -> usize {
        self.payload_at + offset
    }
}

/// FNV-1a, 64 bit.
pub fn fnv1a64(bytes: &[u8]) -> u64 {
    bytes.iter().fold(0xcbf2_9ce4_8422_2325_u64, |h, &b| {
        (h ^ u64::from(b)).wrapping_mul(0x0000_0100_0000_01b3)
    })
}

fn u16_at(b: &[u8], at: usize) -> Option<usize> {
    Some(usize::from(u16::from_le_bytes(b.get(at..at + 2)?.try_into().ok()?)))
}

fn u64_at(b: &[u8], at: usize) -> Option<u64> {
    Some(u64::from_le_bytes(b.get(at..at + 8)?.try_into().ok()?))
}

fn f64_at(b: &[u8], at: usize) -> Option<f64> {
    u64_at(b, at).map(f64::from_bits)
}

/// The layout of an FMI 2.0 blob whose lengths are consistent (the checksum is not checked).
pub fn layout(b: &[u8]) -> Option<Layout> {
    layout_in(Format::Fmi2, b)
}

/// The layout of a blob of `format` whose lengths are consistent (the checksum is not
/// checked).
pub fn layout_in(format: Format, b: &[u8]) -> Option<Layout> {
    if b.get(..8)? != format.magic() {
        return None;
    }
    let id_len = u16_at(b, 10)?;
    let guid_len_at = 12 + id_len;
    let guid_len = u16_at(b, guid_len_at)?;
    let payload_len_at = guid_len_at + 2 + guid_len;
    let payload_len = usize::try_from(u64_at(b, payload_len_at)?).ok()?;
    let payload_at = payload_len_at + 8;
    if payload_at.checked_add(payload_len)?.checked_add(8)? != b.len() || payload_len < 44 {
        return None;
    }
    let model_len = usize::try_from(u64_at(b, payload_at + 36)?).ok()?;
    if model_len.checked_add(44)? != payload_len {
        return None;
    }
    Some(Layout { payload_len_at, payload_at, model_at: payload_at + 44, model_len })
}

/// The runtime state an FMI 2.0 blob restores, if the runtime must accept its envelope:
/// consistent lengths, right version and checksum, valid codes and finite times.
pub fn decode(b: &[u8]) -> Option<Saved> {
    let h = decode_header(Format::Fmi2, b)?;
    Some(Saved {
        phase: Phase::from_code(h.codes[0])?,
        last_step: u32::from(h.codes[1]),
        time: h.time,
        start: h.start,
        stop: h.stop,
        tolerance: h.tolerance,
        terminal: h.terminal,
    })
}

/// The runtime part of a blob of `format`, if the runtime must accept its envelope:
/// consistent lengths, right version and checksum, codes of the runtime, defined flags, a
/// zero reserved byte and finite times.
pub fn decode_header(format: Format, b: &[u8]) -> Option<Header> {
    let l = layout_in(format, b)?;
    if u16_at(b, 8)? != 1 {
        return None;
    }
    let body = b.len() - 8;
    if fnv1a64(&b[..body]) != u64_at(b, body)? {
        return None;
    }
    let p = l.payload_at;
    let codes = [b[p], b[p + 1]];
    let (flags, reserved) = (b[p + 2], b[p + 3]);
    if !format.codes_valid(codes) || flags & !0b111 != 0 || reserved != 0 {
        return None;
    }
    let [time, start, stop, tolerance] =
        [4, 12, 20, 28].map(|o| f64_at(b, p + o).unwrap_or(f64::NAN));
    if ![time, start, stop, tolerance].iter().all(|x| x.is_finite()) {
        return None;
    }
    Some(Header {
        codes,
        time,
        start,
        stop: (flags & 1 != 0).then_some(stop),
        tolerance: (flags & 2 != 0).then_some(tolerance),
        terminal: flags & 4 != 0,
    })
}

/// Rewrites the checksum so that it matches the (altered) bytes before it.
pub fn reseal(b: &mut [u8]) {
    if b.len() >= 8 {
        let body = b.len() - 8;
        let sum = fnv1a64(&b[..body]);
        b[body..].copy_from_slice(&sum.to_le_bytes());
    }
}

/// The layout of a blob of either runtime.
fn layout_any(b: &[u8]) -> Option<Layout> {
    layout_in(Format::Fmi2, b).or_else(|| layout_in(Format::Fmi3, b))
}

/// Changes the length of the model's bytes by removing (`delta < 0`) or appending zero
/// bytes at their end, keeping every length field consistent, and reseals.
pub fn resize_model_bytes(b: &mut Vec<u8>, delta: isize) -> Option<()> {
    let l = layout_any(b)?;
    let new_len = l.model_len.checked_add_signed(delta)?;
    let end = l.model_at + l.model_len;
    if delta < 0 {
        b.drain(end - delta.unsigned_abs()..end);
    } else {
        b.splice(end..end, std::iter::repeat_n(0u8, delta.unsigned_abs()));
    }
    b[l.payload_at + 36..l.payload_at + 44].copy_from_slice(&(new_len as u64).to_le_bytes());
    b[l.payload_len_at..l.payload_len_at + 8]
        .copy_from_slice(&((new_len + 44) as u64).to_le_bytes());
    reseal(b);
    Some(())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A blob as the runtime documents it, built by hand.
    fn sample(model: &[u8]) -> Vec<u8> {
        let mut b = MAGIC.to_vec();
        b.extend(1u16.to_le_bytes());
        for s in ["id", "{guid}"] {
            b.extend((s.len() as u16).to_le_bytes());
            b.extend(s.as_bytes());
        }
        b.extend(((44 + model.len()) as u64).to_le_bytes());
        b.extend([3, 0, 1, 0]);
        for x in [0.25, 0.0, 10.0, 0.0] {
            b.extend(f64::to_bits(x).to_le_bytes());
        }
        b.extend((model.len() as u64).to_le_bytes());
        b.extend(model);
        b.extend([0; 8]);
        reseal(&mut b);
        b
    }

    #[test]
    fn a_documented_blob_decodes_and_any_altered_byte_is_noticed() {
        let b = sample(b"model bytes");
        let saved = decode(&b).unwrap();
        assert_eq!(
            (saved.phase, saved.time, saved.stop, saved.tolerance),
            (Phase::StepComplete, 0.25, Some(10.0), None)
        );
        for i in 0..b.len() {
            let mut c = b.clone();
            c[i] ^= 0x10;
            assert_eq!(decode(&c), None, "byte {i}");
        }
    }

    #[test]
    fn an_fmi3_blob_has_its_own_magic_and_state_codes() {
        let mut b = sample(b"model");
        b[..8].copy_from_slice(MAGIC3);
        reseal(&mut b);
        assert_eq!(decode(&b), None, "not an FMI 2.0 state");
        let h = decode_header(Format::Fmi3, &b).unwrap();
        assert_eq!((h.codes, h.time, h.stop), ([3, 0], 0.25, Some(10.0)));
        assert_eq!(layout_in(Format::Fmi3, &b).map(|l| l.model_len), Some(5));
        let p = layout_in(Format::Fmi3, &b).unwrap().payload_at;
        for (codes, valid) in [([5, 0], true), ([6, 0], false), ([0, 0], false), ([3, 2], false)] {
            let mut c = b.clone();
            c[p..p + 2].copy_from_slice(&codes);
            reseal(&mut c);
            assert_eq!(decode_header(Format::Fmi3, &c).is_some(), valid, "{codes:?}");
        }
        // [3, 2] is a valid FMI 2.0 state (StepComplete after a discarded step).
        assert!(Format::Fmi2.codes_valid([3, 2]) && !Format::Fmi2.codes_valid([7, 0]));
    }

    #[test]
    fn resizing_the_model_bytes_keeps_the_envelope_consistent() {
        let mut b = sample(b"0123456789");
        resize_model_bytes(&mut b, -3).unwrap();
        assert_eq!(layout(&b).unwrap().model_len, 7);
        assert!(decode(&b).is_some());
        resize_model_bytes(&mut b, 5).unwrap();
        assert_eq!(layout(&b).unwrap().model_len, 12);
        assert!(decode(&b).is_some());
    }
}
