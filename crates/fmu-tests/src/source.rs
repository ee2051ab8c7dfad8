//! Where the fuzzer's decisions come from: a seeded PRNG ([`Prng`], SplitMix64) for the
//! reproducible CI runs, or the bytes of a libFuzzer input ([`Bytes`]). The generator in
//! [`crate::fuzz`] only asks a [`Source`] for small numbers, so the same code turns either
//! into a call sequence.

/// A stream of decisions.
pub trait Source {
    /// The next byte of decisions.
    fn byte(&mut self) -> u8;

    /// No more meaningful decisions (a byte source at its end); a PRNG never is.
    fn exhausted(&self) -> bool {
        false
    }

    /// A number in `0..n` (0 for `n <= 1`).
    fn below(&mut self, n: usize) -> usize {
        match n {
            0 | 1 => 0,
            2..=256 => usize::from(self.byte()) % n,
            _ => {
                let x = u32::from_le_bytes([self.byte(), self.byte(), self.byte(), self.byte()]);
                x as usize % n
            }
        }
    }

    /// True with probability `percent`/100 (for a uniform source).
    fn chance(&mut self, percent: usize) -> bool {
        self.below(100) < percent
    }

    /// One of `items` (which must not be empty).
    fn pick<T: Copy>(&mut self, items: &[T]) -> T {
        items[self.below(items.len())]
    }

    /// A number in [0, 1].
    fn unit(&mut self) -> f64 {
        f64::from(u16::from_le_bytes([self.byte(), self.byte()])) / f64::from(u16::MAX)
    }

    /// Eight bytes as a little-endian u64.
    fn u64(&mut self) -> u64 {
        let mut b = [0u8; 8];
        b.iter_mut().for_each(|x| *x = self.byte());
        u64::from_le_bytes(b)
    }
}

/// SplitMix64 (Steele, Lea, Flood 2014): a tiny, well-mixed generator, enough to draw
/// call sequences reproducibly from a seed.
#[derive(Clone, Debug)]
pub struct Prng {
    state: u64,
    buffer: u64,
    left: u32,
}

impl Prng {
    pub fn new(seed: u64) -> Prng {
        Prng { state: seed, buffer: 0, left: 0 }
    }

    pub fn next_u64(&mut self) -> u64 {
        self.state = self.state.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = self.state;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        z ^ (z >> 31)
    }
}

impl Source for Prng {
    fn byte(&mut self) -> u8 {
        if self.left == 0 {
            self.buffer = self.next_u64();
            self.left = 8;
        }
        let b = self.buffer as u8;
        self.buffer >>= 8;
        self.left -= 1;
        b
    }
}

/// The bytes of a fuzzer input, read front to back; zeros after the end.
#[derive(Clone, Debug)]
pub struct Bytes<'a> {
    data: &'a [u8],
    at: usize,
}

impl<'a> Bytes<'a> {
    pub fn new(data: &'a [u8]) -> Bytes<'a> {
        Bytes { data, at: 0 }
    }
}

impl Source for Bytes<'_> {
    fn byte(&mut self) -> u8 {
        let b = self.data.get(self.at).copied().unwrap_or(0);
        self.at = self.at.saturating_add(1);
        b
    }

    fn exhausted(&self) -> bool {
        self.at >= self.data.len()
    }
}

/// Four short libFuzzer-like inputs (empty, zeros, every byte value, a spread of bytes):
/// each must make a valid call sequence, for either FMI version's fuzzer.
pub fn sample_inputs() -> [Vec<u8>; 4] {
    [
        Vec::new(),
        vec![0; 64],
        (0..=255).collect(),
        (0u32..4096).map(|i| (i.wrapping_mul(2_654_435_761) >> 13) as u8).collect(),
    ]
}

/// The number in the environment variable `name`, if set (the fuzz tests' sequence count
/// and first seed).
///
/// # Panics
/// If the variable is set but not a number.
pub fn env_number(name: &str) -> Option<u64> {
    std::env::var(name)
        .ok()
        .map(|v| v.parse().unwrap_or_else(|_| panic!("{name}={v:?} is not a number")))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_prng_is_reproducible_and_covers_every_residue() {
        let draw = |seed| {
            let mut p = Prng::new(seed);
            (0..2000).map(|_| p.below(7)).collect::<Vec<_>>()
        };
        assert_eq!(draw(3), draw(3));
        assert_ne!(draw(3), draw(4));
        let d = draw(5);
        assert!((0..7).all(|r| d.iter().filter(|&&x| x == r).count() > 200), "{d:?}");
    }

    #[test]
    fn a_byte_source_ends_with_its_input() {
        let mut b = Bytes::new(&[1, 2]);
        assert!(!b.exhausted());
        assert_eq!((b.byte(), b.byte()), (1, 2));
        assert!(b.exhausted());
        assert_eq!(b.byte(), 0);
    }
}
