//! The encoder model behind `q_meas`: quantisation to the encoder resolution (§2.1) and
//! optional zero-mean Gaussian noise from a per-instance pseudo-random generator.
//!
//! # Default resolution (§2.1)
//!
//! §2.1: "encoders with a resolution of 2000 RPR [counts per motor revolution]. This results
//! in an accuracy of ±0.5 mm in all motion directions." The report gives no gear ratios, so
//! the transmissions are inferred from that claim: one count moves the tool by at most
//! 1 mm, so that rounding to the nearest count is off by at most ±0.5 mm. With ℓⱼ the
//! largest tool displacement per unit of joint motion (the lever, from eq. 4.1 with
//! L4 + L6 = 0.35 m, L6 = 0.30 m),
//!
//! | joint | lever ℓⱼ | resolution Δⱼ = 1 mm / ℓⱼ | transmission (per motor revolution) |
//! |---|---|---|---|
//! | q1 (m)   | 1 (translation: x_c4 = q1 − d_s)              | 1.0e-3 m      | 2 m of travel (2000 × 1 mm) |
//! | q2 (rad) | 0.70 m ≥ d + 2 L6 = 0.692 m, the tool's largest distance from the q2 axis | 1.4286e-3 rad | 1/2.20 joint revolution |
//! | q4 (rad) | 0.70 m ≥ ‖∂x_c/∂q4‖ (≤ 2 (L4 + L6))           | 1.4286e-3 rad | 1/2.20 joint revolution |
//! | q5 (rad) | 0.35 m ≥ ‖∂x_c/∂q5‖ (≤ L4 + L6)               | 2.8571e-3 rad | 1/1.10 joint revolution |
//!
//! (joint revolutions per motor revolution = 2000 Δⱼ / 2π.) The levers are worst cases over
//! the workspace, so the tool error from rounding is at most ±0.5 mm per joint everywhere
//! (less where the arm is folded). The resolution is a parameter; 0 turns quantisation off.
//!
//! # Noise
//!
//! `q_meas = Δ · round((q + σ·n) / Δ)` with n ~ N(0, 1) per joint, drawn once per
//! communication point (Box–Muller on xoshiro256** seeded through splitmix64). The generator
//! state belongs to the instance and is serialized with it; four normals are drawn at every
//! sample whatever σ is, so the sequence depends only on the seed and the sample count.

use cft_model::Vec4;

/// The encoder settings of one robot.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Encoder {
    /// Joint units per count; 0 means no quantisation.
    pub resolution: [f64; 4],
    /// Standard deviation of the additive noise, joint units; 0 means none.
    pub noise_std: [f64; 4],
}

/// Tool displacement per joint motion used to derive the default resolution (see module doc).
pub const LEVER: [f64; 4] = [1.0, 0.70, 0.70, 0.35];
/// One count at the tool: twice the ±0.5 mm accuracy of §2.1.
pub const COUNT_AT_TOOL: f64 = 1.0e-3;
/// Counts per motor revolution (§2.1).
pub const COUNTS_PER_MOTOR_REV: f64 = 2000.0;
/// The default resolution Δⱼ = 1 mm / ℓⱼ.
pub const DEFAULT_RESOLUTION: [f64; 4] = [
    COUNT_AT_TOOL / LEVER[0],
    COUNT_AT_TOOL / LEVER[1],
    COUNT_AT_TOOL / LEVER[2],
    COUNT_AT_TOOL / LEVER[3],
];

impl Encoder {
    /// The reading for true position `q` and standard normal draws `n`.
    pub fn read(&self, q: &Vec4, n: &[f64; 4]) -> Vec4 {
        Vec4::from_fn(|i, _| quantise(q[i] + self.noise_std[i] * n[i], self.resolution[i]))
    }
}

/// `x` rounded to the nearest multiple of `step` (`x` itself for `step == 0`). A step finer
/// than the doubles near `x` (|x / step| ≥ 2⁵², where every double is a whole number of
/// steps, or x / step beyond the doubles) leaves `x` as it is: every `step` in [0, 1] is a
/// valid resolution, down to the smallest double.
pub fn quantise(x: f64, step: f64) -> f64 {
    const EXACT: f64 = 4_503_599_627_370_496.0; // 2^52
    let counts = x / step;
    if step > 0.0 && counts.abs() < EXACT { counts.round() * step } else { x }
}

/// xoshiro256** (Blackman & Vigna), seeded by splitmix64: small, fast, reproducible.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Rng {
    s: [u64; 4],
}

impl Rng {
    pub fn from_seed(seed: u64) -> Self {
        let mut z = seed;
        let mut next = || {
            z = z.wrapping_add(0x9E37_79B9_7F4A_7C15);
            let mut v = z;
            v = (v ^ (v >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
            v = (v ^ (v >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
            v ^ (v >> 31)
        };
        Rng { s: [next(), next(), next(), next()] }
    }

    /// The raw state (for serialization).
    pub const fn state(&self) -> [u64; 4] {
        self.s
    }

    /// Rebuild from [`Rng::state`]; `None` for the all-zero state, which xoshiro cannot leave.
    pub fn from_state(s: [u64; 4]) -> Option<Self> {
        if s == [0; 4] { None } else { Some(Rng { s }) }
    }

    pub fn next_u64(&mut self) -> u64 {
        let s = &mut self.s;
        let result = s[1].wrapping_mul(5).rotate_left(7).wrapping_mul(9);
        let t = s[1] << 17;
        s[2] ^= s[0];
        s[3] ^= s[1];
        s[1] ^= s[2];
        s[0] ^= s[3];
        s[2] ^= t;
        s[3] = s[3].rotate_left(45);
        result
    }

    /// Uniform in (0, 1].
    fn uniform_open0(&mut self) -> f64 {
        ((self.next_u64() >> 11) as f64 + 1.0) * (1.0 / (1u64 << 53) as f64)
    }

    /// Two independent standard normals (Box–Muller).
    pub fn normal_pair(&mut self) -> (f64, f64) {
        let r = (-2.0 * self.uniform_open0().ln()).sqrt();
        let phi = std::f64::consts::TAU * self.uniform_open0();
        (r * phi.cos(), r * phi.sin())
    }

    /// Four independent standard normals.
    pub fn normal4(&mut self) -> [f64; 4] {
        let (a, b) = self.normal_pair();
        let (c, d) = self.normal_pair();
        [a, b, c, d]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn default_resolution_moves_the_tool_one_millimetre_per_count() {
        for j in 0..4 {
            assert!((DEFAULT_RESOLUTION[j] * LEVER[j] - 1e-3).abs() < 1e-18);
        }
        // The inferred transmissions: joint revolutions per motor revolution below 1 for
        // the rotary joints (a reduction), as a servo drive has.
        for resolution in &DEFAULT_RESOLUTION[1..] {
            let joint_revs_per_motor_rev =
                COUNTS_PER_MOTOR_REV * resolution / std::f64::consts::TAU;
            assert!(joint_revs_per_motor_rev < 1.0);
        }
    }

    #[test]
    fn quantisation_error_is_at_most_half_a_count() {
        let step = DEFAULT_RESOLUTION[3];
        let mut x = -1.3;
        while x < 1.3 {
            let y = quantise(x, step);
            assert!((y - x).abs() <= 0.5 * step * (1.0 + 1e-12));
            assert_eq!(y, (y / step).round() * step, "an exact multiple of the step");
            x += 0.000_731;
        }
        assert_eq!(quantise(0.123, 0.0), 0.123);
    }

    #[test]
    fn normals_have_zero_mean_and_unit_variance() {
        let mut rng = Rng::from_seed(7);
        let n = 40_000;
        let (mut sum, mut sq) = (0.0, 0.0);
        for _ in 0..n / 2 {
            let (a, b) = rng.normal_pair();
            sum += a + b;
            sq += a * a + b * b;
        }
        let mean = sum / n as f64;
        let var = sq / n as f64 - mean * mean;
        // 5 standard errors.
        assert!(mean.abs() < 5.0 / (n as f64).sqrt(), "{mean}");
        assert!((var - 1.0).abs() < 5.0 * (2.0 / n as f64).sqrt(), "{var}");
    }

    #[test]
    fn the_generator_state_round_trips() {
        let mut a = Rng::from_seed(42);
        a.next_u64();
        let mut b = Rng::from_state(a.state()).unwrap();
        assert_eq!(a.normal4(), b.normal4());
        assert!(Rng::from_state([0; 4]).is_none());
    }
}
