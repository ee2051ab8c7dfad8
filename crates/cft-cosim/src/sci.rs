//! Numbers in the CSV: exactly the text of Rust's `{:e}` (`1.2345e-5`, `1e0`, `-0e0`, `NaN`,
//! `inf`), written several times faster.
//!
//! Both `{:e}` and `ryu` print the shortest digit string that reads back as the same `f64`
//! (and, of several, the one closest to the exact value), so the digits agree; only the
//! layout differs: `ryu` writes `0.001` or `1.0` or `1.2e-7` where `{:e}` writes `1e-3`,
//! `1e0`, `1.2e-7`. [`write()`] takes `ryu`'s digits and lays them out as `{:e}` does. The
//! tests compare both over millions of values, including every power of ten, subnormals and
//! random bit patterns.
//!
//! Why: the master records every output of every instance, and formatting those numbers
//! through `core::fmt` was the largest single cost of the binary's path above the FMI loop
//! (about 1.1 k instructions per number).

/// The longest text [`write()`] produces: a sign, 17 digits, a point, `e`, a sign and 3
/// exponent digits.
pub const MAX_LEN: usize = 24;

/// Appends the `{:e}` text of `x` to `out`.
pub fn write(out: &mut Vec<u8>, x: f64) {
    if !x.is_finite() {
        out.extend_from_slice(if x.is_nan() {
            b"NaN"
        } else if x > 0.0 {
            b"inf"
        } else {
            b"-inf"
        });
        return;
    }
    let mut buf = ryu::Buffer::new();
    let text = buf.format_finite(x).as_bytes();
    let (negative, text) = match text.split_first() {
        Some((b'-', rest)) => (true, rest),
        _ => (false, text),
    };
    if negative {
        out.push(b'-');
    }
    // ryu writes one of three layouts: `<d>[.<digits>]e<exp>` (already the `{:e}` text),
    // `0.<zeros><digits>` and `<digits>.<digits>` (no trailing zeros but in `<int>.0`).
    let (int, frac, exp_text) = split(text);
    let (first, rest, exp): (&[u8], &[u8], i32) = match exp_text {
        Some(e) => (int, frac, parse_exp(e)),
        None if int == b"0" => {
            let zeros = frac.iter().take_while(|&&d| d == b'0').count();
            if zeros == frac.len() {
                out.extend_from_slice(b"0e0");
                return;
            }
            (&frac[zeros..], &[], -(zeros as i32) - 1)
        }
        None if frac == b"0" => {
            let end = int.len() - int.iter().rev().take_while(|&&d| d == b'0').count();
            (&int[..end], &[], int.len() as i32 - 1)
        }
        None => (int, frac, int.len() as i32 - 1),
    };
    // The significant digits are `first` then `rest` (`first` alone when `rest` is empty).
    let len = (first.len() + rest.len()) as i32;
    // Of two shortest digit strings equally close to x, ryu keeps the even one and `{:e}`
    // the larger: take the larger when x lies exactly halfway (rare: x then has at most 19
    // significant decimal digits).
    if let Some(up) = halfway_above(x.abs(), first, rest, exp - len + 1) {
        // `up` has as many digits as before, or one more (`99` + 1 = `100`: one place up).
        let (mut v, exp) = if up == 10u64.pow(len as u32) { (1, exp + 1) } else { (up, exp) };
        while v % 10 == 0 {
            v /= 10;
        }
        let n = v.ilog10() as usize + 1;
        let mut digits = [0u8; 20];
        for slot in digits[..n].iter_mut().rev() {
            *slot = b'0' + (v % 10) as u8;
            v /= 10;
        }
        lay_out(out, &digits[..1], &digits[1..n], exp);
        return;
    }
    lay_out(out, first, rest, exp);
}

/// `text` as `(int, frac, exponent)`: the digits before the point, after it (empty without
/// a point) and after the `e` (if any).
fn split(text: &[u8]) -> (&[u8], &[u8], Option<&[u8]>) {
    let (mantissa, exp) = match text.iter().position(|&b| b == b'e') {
        Some(e) => (&text[..e], Some(&text[e + 1..])),
        None => (text, None),
    };
    match mantissa.iter().position(|&b| b == b'.') {
        Some(p) => (&mantissa[..p], &mantissa[p + 1..], exp),
        None => (mantissa, &[], exp),
    }
}

/// `d.ddde<exp>` from the digits `first` then `rest`: the first digit, a point if more
/// follow, the others, the exponent.
fn lay_out(out: &mut Vec<u8>, first: &[u8], rest: &[u8], exp: i32) {
    out.push(first[0]);
    if first.len() + rest.len() > 1 {
        out.push(b'.');
        out.extend_from_slice(&first[1..]);
        out.extend_from_slice(rest);
    }
    out.push(b'e');
    out.extend_from_slice(itoa_i32(exp).as_slice());
}

/// If `x` > 0 is exactly `(digits + 1/2) · 10^q` (`digits`: `first` then `rest`), that is, halfway between the digit string
/// `digits · 10^q` and the next one up, that next one (`digits + 1`). Exact, in integers: with
/// `x = m · 2^e`, `m` odd, the halfway point `(10 digits + 5) · 10^(q-1)` has 2-adic valuation
/// `q - 1` (its significand is odd), so `e = q - 1` (the cheap test that rules out almost
/// every `x`), and then `x` is it exactly when `m = (10 digits + 5) · 5^(q-1)` (for `q - 1 < 0`:
/// `m · 5^(1-q) = 10 digits + 5`).
fn halfway_above(x: f64, first: &[u8], rest: &[u8], q: i32) -> Option<u64> {
    let bits = x.to_bits();
    let (frac, biased) = (bits & ((1 << 52) - 1), (bits >> 52) as i32);
    let (mut m, mut e) = if biased == 0 { (frac, -1074) } else { (frac | 1 << 52, biased - 1075) };
    let tz = m.trailing_zeros();
    m >>= tz;
    e += tz as i32;
    if e != q - 1 {
        return None;
    }
    let value = first.iter().chain(rest).fold(0u64, |acc, &d| acc * 10 + u64::from(d - b'0'));
    let half = u128::from(value) * 10 + 5;
    let exact = if e >= 0 {
        // m = half · 5^e: only possible for small e (m < 2^53).
        e <= 22 && u128::from(m) == half * 5u128.pow(e as u32)
    } else {
        // half = m · 5^(-e), with half < 10^19: only possible for -e <= 27.
        -e <= 27 && u128::from(m) * 5u128.pow((-e) as u32) == half
    };
    exact.then_some(value + 1)
}

/// The exponent `ryu` wrote (`-7`, `16`).
fn parse_exp(text: &[u8]) -> i32 {
    let (sign, digits) = match text.split_first() {
        Some((b'-', rest)) => (-1, rest),
        _ => (1, text),
    };
    sign * digits.iter().fold(0i32, |acc, &d| acc * 10 + i32::from(d - b'0'))
}

/// A small decimal integer (an exponent, |e| < 400) as text.
fn itoa_i32(mut e: i32) -> Small {
    let mut s = Small::default();
    if e < 0 {
        s.push(b'-');
        e = -e;
    }
    let mut rev = [0u8; 4];
    let mut k = 0;
    loop {
        rev[k] = b'0' + (e % 10) as u8;
        k += 1;
        e /= 10;
        if e == 0 {
            break;
        }
    }
    for &d in rev[..k].iter().rev() {
        s.push(d);
    }
    s
}

/// A few bytes on the stack.
#[derive(Default)]
struct Small {
    bytes: [u8; 6],
    len: usize,
}

impl Small {
    fn push(&mut self, b: u8) {
        self.bytes[self.len] = b;
        self.len += 1;
    }
    fn as_slice(&self) -> &[u8] {
        &self.bytes[..self.len]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn text(x: f64) -> String {
        let mut out = Vec::new();
        write(&mut out, x);
        String::from_utf8(out).unwrap()
    }

    fn same(x: f64) {
        let want = format!("{x:e}");
        let got = text(x);
        assert_eq!(got, want, "bits {:#018x}", x.to_bits());
        assert!(got.len() <= MAX_LEN);
    }

    #[test]
    fn special_values_and_zeros_read_as_with_the_e_format() {
        for x in [0.0, -0.0, 1.0, -1.0, 10.0, 0.1, f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
            same(x);
        }
        for x in [f64::MIN_POSITIVE, f64::MAX, f64::MIN, f64::EPSILON, 5e-324, -5e-324] {
            same(x);
        }
    }

    #[test]
    fn every_power_of_ten_and_its_neighbours_read_as_with_the_e_format() {
        // 1e-324 reads as 0, whose neighbour below does not exist: from the smallest
        // power of ten that is a double.
        for e in -323..=308 {
            let x: f64 = format!("1e{e}").parse().unwrap();
            for y in [x, -x, f64::from_bits(x.to_bits() + 1), f64::from_bits(x.to_bits() - 1)] {
                same(y);
            }
            for m in [1.5, 2.0, 9.999_999_999_999_999, 1.234_567_890_123_4] {
                same(m * x);
            }
        }
    }

    #[test]
    fn random_bit_patterns_and_simulation_like_values_read_as_with_the_e_format() {
        // xorshift64*: reproducible without a dependency.
        let mut s = 0x9e37_79b9_7f4a_7c15u64;
        let mut next = || {
            s ^= s >> 12;
            s ^= s << 25;
            s ^= s >> 27;
            s.wrapping_mul(0x2545_f491_4f6c_dd1d)
        };
        for _ in 0..2_000_000 {
            let bits = next();
            same(f64::from_bits(bits));
            // Values of the magnitudes a run records (positions, torques, small errors).
            let u = (bits >> 11) as f64 / (1u64 << 53) as f64;
            same((u - 0.5) * 10f64.powi((bits % 24) as i32 - 12));
        }
        // Integers and short decimals, where ryu writes `123.0` / `0.25`.
        for i in -100_000..100_000 {
            same(f64::from(i));
            same(f64::from(i) / 1000.0);
        }
    }

    #[test]
    fn values_exactly_halfway_between_two_shortest_strings_take_the_larger_as_the_e_format_does() {
        // x = m · 2^e with a 53-bit m and small e: a 16-17 digit integer part and a short
        // binary fraction, where the shortest strings can tie.
        let mut s = 0x2545_f491_4f6c_dd1du64;
        let mut ties = 0;
        for i in 0..1_000_000u64 {
            s ^= s << 13;
            s ^= s >> 7;
            s ^= s << 17;
            let m = (s >> 11) | 1 << 52;
            let e = (i % 8) as i32 - 4;
            let x = m as f64 * 2f64.powi(e);
            let mut ryu = ryu::Buffer::new();
            let plain: f64 = ryu.format_finite(x).parse().unwrap();
            assert_eq!(plain, x);
            let mut out = Vec::new();
            write(&mut out, x);
            let got = String::from_utf8(out).unwrap();
            let want = format!("{x:e}");
            assert_eq!(got, want, "bits {:#018x}", x.to_bits());
            same(-x);
            // Counted where ryu's own significant digits differ from `{:e}`'s: the ties this
            // test is for.
            let significant = |text: &str| -> String {
                let mantissa = text.split('e').next().unwrap();
                let digits: String = mantissa.chars().filter(char::is_ascii_digit).collect();
                digits.trim_start_matches('0').trim_end_matches('0').to_string()
            };
            if significant(ryu.format_finite(x)) != significant(&want) {
                ties += 1;
            }
        }
        // With this seed 46 796 of the million are ties (the two shortest strings equally
        // close); far fewer means the construction no longer reaches them.
        assert!(ties > 10_000, "only {ties} ties met: the test does not exercise them");
    }
}
