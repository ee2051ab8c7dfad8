//! A byte codec for [`Model::serialize`](crate::Model::serialize) payloads: fixed-width
//! little-endian fields (f64 as its bit pattern, so a restored value is bit-identical), a tag
//! that names the model and its layout version, and a reader that refuses truncated,
//! trailing or out-of-domain bytes with an error value instead of panicking.
//!
//! ```
//! use fmi_runtime::codec::{CodecError, StateReader, StateWriter};
//!
//! let mut bytes = Vec::new();
//! let mut w = StateWriter::new(&mut bytes, b"DEMOSTA1");
//! w.f64(0.1);
//! w.f64s(&[1.0, 2.0]);
//! w.option(None);
//!
//! let mut r = StateReader::new(&bytes, b"DEMOSTA1")?;
//! assert_eq!(r.f64()?.to_bits(), 0.1f64.to_bits());
//! assert_eq!(r.f64s::<2>()?, [1.0, 2.0]);
//! assert_eq!(r.option("limit")?, None);
//! r.finish()?;
//! assert!(matches!(StateReader::new(&bytes, b"OTHERST1"), Err(CodecError::Tag { .. })));
//! # Ok::<(), CodecError>(())
//! ```

/// Why bytes are not a state of this layout.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum CodecError {
    #[error("does not start with the tag {expected:?} (another model, or another layout version)")]
    Tag { expected: String },
    #[error("truncated at byte {at}")]
    Truncated { at: usize },
    #[error("{extra} unexpected bytes after the end")]
    Trailing { extra: usize },
    #[error("field {field} has the invalid value {value}")]
    Invalid { field: &'static str, value: String },
}

/// Appends fields to a payload, after the tag.
pub struct StateWriter<'a>(&'a mut Vec<u8>);

impl<'a> StateWriter<'a> {
    /// Start a payload with `tag` (model and layout version, e.g. `b"CFTPLNT1"`).
    pub fn new(out: &'a mut Vec<u8>, tag: &[u8]) -> Self {
        out.extend_from_slice(tag);
        StateWriter(out)
    }
    pub fn f64(&mut self, v: f64) {
        self.0.extend_from_slice(&v.to_bits().to_le_bytes());
    }
    pub fn f64s(&mut self, v: &[f64]) {
        v.iter().for_each(|&x| self.f64(x));
    }
    pub fn i32(&mut self, v: i32) {
        self.0.extend_from_slice(&v.to_le_bytes());
    }
    pub fn i32s(&mut self, v: &[i32]) {
        v.iter().for_each(|&x| self.i32(x));
    }
    pub fn u64(&mut self, v: u64) {
        self.0.extend_from_slice(&v.to_le_bytes());
    }
    pub fn bool(&mut self, v: bool) {
        self.0.push(u8::from(v));
    }
    /// A flag byte, then the value (0.0 when absent).
    pub fn option(&mut self, v: Option<f64>) {
        self.bool(v.is_some());
        self.f64(v.unwrap_or(0.0));
    }
}

/// Reads fields back in the order they were written.
pub struct StateReader<'a> {
    bytes: &'a [u8],
    at: usize,
}

impl<'a> StateReader<'a> {
    /// Check the tag and position the reader after it.
    pub fn new(bytes: &'a [u8], tag: &[u8]) -> Result<Self, CodecError> {
        if bytes.get(..tag.len()) != Some(tag) {
            return Err(CodecError::Tag { expected: String::from_utf8_lossy(tag).into_owned() });
        }
        Ok(StateReader { bytes, at: tag.len() })
    }
    fn take<const N: usize>(&mut self) -> Result<[u8; N], CodecError> {
        let chunk =
            self.bytes.get(self.at..self.at + N).ok_or(CodecError::Truncated { at: self.at })?;
        self.at += N;
        Ok(chunk.try_into().expect("length checked"))
    }
    pub fn f64(&mut self) -> Result<f64, CodecError> {
        Ok(f64::from_bits(u64::from_le_bytes(self.take()?)))
    }
    pub fn f64s<const N: usize>(&mut self) -> Result<[f64; N], CodecError> {
        let mut v = [0.0; N];
        for x in &mut v {
            *x = self.f64()?;
        }
        Ok(v)
    }
    pub fn i32(&mut self) -> Result<i32, CodecError> {
        Ok(i32::from_le_bytes(self.take()?))
    }
    pub fn i32s<const N: usize>(&mut self) -> Result<[i32; N], CodecError> {
        let mut v = [0; N];
        for x in &mut v {
            *x = self.i32()?;
        }
        Ok(v)
    }
    pub fn u64(&mut self) -> Result<u64, CodecError> {
        Ok(u64::from_le_bytes(self.take()?))
    }
    pub fn bool(&mut self, field: &'static str) -> Result<bool, CodecError> {
        match self.take::<1>()? {
            [0] => Ok(false),
            [1] => Ok(true),
            [b] => Err(CodecError::Invalid { field, value: b.to_string() }),
        }
    }
    pub fn option(&mut self, field: &'static str) -> Result<Option<f64>, CodecError> {
        let present = self.bool(field)?;
        let v = self.f64()?;
        Ok(present.then_some(v))
    }
    /// Every byte must have been read.
    pub fn finish(self) -> Result<(), CodecError> {
        match self.bytes.len() - self.at {
            0 => Ok(()),
            extra => Err(CodecError::Trailing { extra }),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_truncation_of_a_payload_is_refused() {
        let mut bytes = Vec::new();
        let mut w = StateWriter::new(&mut bytes, b"T1");
        w.f64(f64::NAN);
        w.i32(-7);
        w.option(Some(2.5));
        for n in 0..bytes.len() {
            let r = StateReader::new(&bytes[..n], b"T1").and_then(|mut r| {
                r.f64()?;
                r.i32()?;
                r.option("o")?;
                r.finish()
            });
            assert!(r.is_err(), "prefix of {n} bytes accepted");
        }
    }

    #[test]
    fn trailing_bytes_and_bad_flags_are_refused() {
        let mut bytes = Vec::new();
        StateWriter::new(&mut bytes, b"T1").bool(true);
        bytes.push(0);
        let mut r = StateReader::new(&bytes, b"T1").unwrap();
        assert!(r.bool("b").unwrap());
        assert_eq!(r.finish(), Err(CodecError::Trailing { extra: 1 }));
        let mut r = StateReader::new(&[b'T', b'1', 2], b"T1").unwrap();
        assert!(matches!(r.bool("b"), Err(CodecError::Invalid { field: "b", .. })));
    }
}
