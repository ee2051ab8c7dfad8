//! Forged serialized states: a valid blob altered in one named way ([`Mutation`]), and what
//! the runtime must do with the result ([`Outcome`]).

use super::rules::NASTY;
use super::rules::times_are_valid;
use crate::blob::{self, Format};
use crate::source::Source;

/// What the runtime must do with a (possibly altered) blob.
#[derive(Clone, Copy, Debug)]
pub(crate) enum Outcome {
    Accept,
    Refuse,
    /// A forged blob with a valid envelope whose model bytes were altered: the model may
    /// accept them (a different but valid state) or refuse them.
    Either,
}

/// Random bytes, sometimes behind the magic of `format`.
pub(crate) fn random_bytes_in(format: Format, src: &mut impl Source) -> Vec<u8> {
    let n = src.below(200);
    let mut b: Vec<u8> = (0..n).map(|_| src.byte()).collect();
    if src.chance(30) && b.len() >= 8 {
        b[..8].copy_from_slice(format.magic());
    }
    b
}

/// One way of altering a valid serialized state.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Mutation {
    /// One to three bits flipped anywhere (the checksum no longer matches).
    BitsFlipped,
    /// Cut short at a random length.
    Truncated,
    /// Random bytes appended.
    BytesAppended,
    /// One byte changed to another value.
    OneByteChanged,
    /// No bytes at all.
    Empty,
    /// The state-machine code set to 0..9, checksum recomputed (1..6 are valid).
    StateCode,
    /// The second state-machine code set to 0..5, resealed (FMI 2.0: the stored last-step
    /// status, 0 fmi2OK and 2 fmi2Discard are valid; FMI 3.0: only 0 is).
    LastStepStatus,
    /// The flags byte set to 0..15, resealed (0..7 are valid: bits 0..2 are defined);
    /// sometimes the reserved byte set instead (never valid).
    Flags,
    /// The time, startTime, stopTime or tolerance field set to a hostile value, resealed
    /// (accepted when the fields still make a valid state, [`times_are_valid`]).
    TimeField,
    /// A stopTime before the instance time (flag set), resealed: refused.
    StopBeforeNow,
    /// A tolerance of zero or below (flag set), resealed: refused.
    ToleranceNotPositive,
    /// An instance time before startTime, resealed: refused.
    TimeBeforeStart,
    /// The model-length field set to a wrong value, resealed.
    ModelLength,
    /// Model bytes removed, lengths and checksum made consistent.
    ModelBytesTruncated,
    /// Model bytes added, lengths and checksum made consistent.
    ModelBytesExtended,
    /// Eight model bytes overwritten with a hostile f64, resealed: the model decides.
    ModelBytesOverwritten,
    /// One model bit flipped, resealed: the model decides.
    ModelBitFlipped,
}

impl Mutation {
    /// The mutations a forged blob is drawn from, with their weights (repeated entries).
    pub const WEIGHTED: [Mutation; 19] = [
        Mutation::BitsFlipped,
        Mutation::Truncated,
        Mutation::BytesAppended,
        Mutation::OneByteChanged,
        Mutation::Empty,
        Mutation::StateCode,
        Mutation::LastStepStatus,
        Mutation::Flags,
        Mutation::TimeField,
        Mutation::TimeField,
        Mutation::StopBeforeNow,
        Mutation::ToleranceNotPositive,
        Mutation::TimeBeforeStart,
        Mutation::ModelLength,
        Mutation::ModelBytesTruncated,
        Mutation::ModelBytesExtended,
        Mutation::ModelBytesOverwritten,
        Mutation::ModelBytesOverwritten,
        Mutation::ModelBitFlipped,
    ];
}

/// An altered copy of a valid blob of either runtime (the envelope is shared, see
/// [`blob::Format`]): a mutation drawn from [`Mutation::WEIGHTED`], what was done, and what
/// the runtime must do with it.
pub(crate) fn forge_in(
    format: Format,
    base: &[u8],
    src: &mut impl Source,
) -> (Vec<u8>, &'static str, Outcome) {
    let mutation = src.pick(&Mutation::WEIGHTED);
    apply_in(format, mutation, base, src)
}

/// `base` (a blob of `format`) altered by `mutation` (details drawn from `src`), a
/// description, and what the runtime must do with it.
pub(crate) fn apply_in(
    format: Format,
    mutation: Mutation,
    base: &[u8],
    src: &mut impl Source,
) -> (Vec<u8>, &'static str, Outcome) {
    let mut b = base.to_vec();
    let layout = blob::layout_in(format, &b).expect("blobs in the pool are valid");
    let n = b.len();
    match mutation {
        Mutation::BitsFlipped => {
            for _ in 0..1 + src.below(3) {
                let i = src.below(n);
                b[i] ^= 1 << src.below(8);
            }
            if b == base {
                b[0] ^= 1;
            }
            (b, "bits flipped", Outcome::Refuse)
        }
        Mutation::Truncated => {
            b.truncate(src.below(n));
            (b, "truncated", Outcome::Refuse)
        }
        Mutation::BytesAppended => {
            b.extend((0..1 + src.below(16)).map(|_| src.byte()));
            (b, "bytes appended", Outcome::Refuse)
        }
        Mutation::OneByteChanged => {
            let i = src.below(n);
            b[i] = b[i].wrapping_add(1 + src.below(255) as u8);
            (b, "one byte changed", Outcome::Refuse)
        }
        Mutation::Empty => (Vec::new(), "empty", Outcome::Refuse),
        Mutation::StateCode => {
            let code = src.below(10) as u8;
            b[layout.field(0)] = code;
            blob::reseal(&mut b);
            let outcome = runtime_fields(format, &b);
            (b, "forged state code", outcome)
        }
        Mutation::LastStepStatus => {
            let v = src.below(6) as u8;
            b[layout.field(1)] = v;
            blob::reseal(&mut b);
            let outcome = runtime_fields(format, &b);
            (b, "forged last-step status", outcome)
        }
        Mutation::Flags => {
            // Bits 0..2 are defined (stopTime set, tolerance set, terminal step); bit 3 is not.
            let flags = src.below(16) as u8;
            b[layout.field(2)] = flags;
            if src.chance(30) {
                b[layout.field(3)] = 1;
                blob::reseal(&mut b);
                return (b, "forged reserved byte", Outcome::Refuse);
            }
            blob::reseal(&mut b);
            let outcome = runtime_fields(format, &b);
            (b, "forged flags", outcome)
        }
        Mutation::TimeField => {
            let field = src.pick(&[4, 12, 20, 28]);
            let x = src.pick(&NASTY);
            let at = layout.field(field);
            b[at..at + 8].copy_from_slice(&x.to_bits().to_le_bytes());
            blob::reseal(&mut b);
            let outcome = runtime_fields(format, &b);
            (b, "forged time field", outcome)
        }
        Mutation::StopBeforeNow => {
            let time = f64_at(&b, layout.field(4));
            let before = time - src.pick(&[1e-6, 1e-3, 1.0, 1e6]) * time.abs().max(1.0);
            b[layout.field(2)] |= 1;
            put_f64(&mut b, layout.field(20), before);
            blob::reseal(&mut b);
            (b, "forged stopTime before the instance time", Outcome::Refuse)
        }
        Mutation::ToleranceNotPositive => {
            b[layout.field(2)] |= 2;
            put_f64(&mut b, layout.field(28), src.pick(&[0.0, -0.0, -1.0, -1e-300, -5e-324]));
            blob::reseal(&mut b);
            (b, "forged tolerance <= 0", Outcome::Refuse)
        }
        Mutation::TimeBeforeStart => {
            let start = f64_at(&b, layout.field(12));
            let before = start - src.pick(&[1e-6, 1e-3, 1.0, 1e6]) * start.abs().max(1.0);
            put_f64(&mut b, layout.field(4), before);
            blob::reseal(&mut b);
            (b, "forged instance time before startTime", Outcome::Refuse)
        }
        Mutation::ModelLength => {
            let at = layout.field(36);
            let m = layout.model_len as u64;
            let wrong = src.pick(&[m + 1, m.saturating_sub(1), 0, u64::MAX, 1 << 40]);
            b[at..at + 8].copy_from_slice(&wrong.to_le_bytes());
            blob::reseal(&mut b);
            let outcome = runtime_fields(format, &b);
            (b, "forged model length", outcome)
        }
        Mutation::ModelBytesTruncated => {
            let cut = 1 + src.below(layout.model_len.max(1));
            if blob::resize_model_bytes(&mut b, -(cut.min(layout.model_len) as isize)).is_none() {
                return (Vec::new(), "empty", Outcome::Refuse);
            }
            (b, "model bytes truncated (resealed)", Outcome::Refuse)
        }
        Mutation::ModelBytesExtended => {
            let _ = blob::resize_model_bytes(&mut b, 1 + src.below(16) as isize);
            (b, "model bytes extended (resealed)", Outcome::Refuse)
        }
        Mutation::ModelBytesOverwritten => {
            if layout.model_len < 8 {
                return (b, "as serialized", Outcome::Accept);
            }
            let at = layout.model_at + src.below(layout.model_len - 7);
            let x = src.pick(&NASTY);
            b[at..at + 8].copy_from_slice(&x.to_bits().to_le_bytes());
            blob::reseal(&mut b);
            (b, "model bytes overwritten (resealed)", Outcome::Either)
        }
        Mutation::ModelBitFlipped => {
            if layout.model_len == 0 {
                return (b, "as serialized", Outcome::Accept);
            }
            let at = layout.model_at + src.below(layout.model_len);
            b[at] ^= 1 << src.below(8);
            blob::reseal(&mut b);
            (b, "model bit flipped (resealed)", Outcome::Either)
        }
    }
}

/// What the runtime must do with a resealed blob whose runtime fields were altered (the
/// model's bytes as taken): accept it exactly when its envelope and codes are valid
/// ([`blob::decode_header`]) and its times make a valid state ([`times_are_valid`]).
fn runtime_fields(format: Format, b: &[u8]) -> Outcome {
    if blob::decode_header(format, b)
        .is_some_and(|h| times_are_valid(h.time, h.start, h.stop, h.tolerance))
    {
        Outcome::Accept
    } else {
        Outcome::Refuse
    }
}

fn f64_at(b: &[u8], at: usize) -> f64 {
    f64::from_le_bytes(b[at..at + 8].try_into().expect("eight bytes"))
}

fn put_f64(b: &mut [u8], at: usize, x: f64) {
    b[at..at + 8].copy_from_slice(&x.to_le_bytes());
}
