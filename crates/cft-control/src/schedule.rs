//! The coupling weight k of eqs. 3.2, 4.2 and 4.6: a constant or a piecewise-constant
//! schedule of at most [`MAX_BREAKPOINTS`] breakpoints.
//!
//! A schedule is a list of breakpoints `(t_i, k_i)`, `i = 0..n`, with strictly increasing
//! times. It is right-continuous:
//!
//! ```text
//! k(t) = k_0            for t < t_1   (also before t_0)
//! k(t) = k_i            for t_i <= t < t_{i+1}
//! k(t) = k_{n-1}        for t >= t_{n-1}
//! ```
//!
//! Presets: [`KSchedule::fig_4_1`] (§4.1, Fig. 4.1: k = 0, 0.2, …, 1.0, one step of 0.2 every
//! 50 s, constant 1 from 250 s), [`KSchedule::section_4_2`] (0 until 200 s, then 0.1),
//! [`KSchedule::section_5_2`] (0 until 50 s, then 0.1) and [`KSchedule::section_5_3`]
//! (0 until 600 s, then 0.1).
//!
//! The schedule is evaluated at the sample time t_n; k is held over the sample. A step of k
//! makes q_r (eq. 3.2.a) jump by −Δk·Σ_j e_ij; no Dirac term enters q̇_r or q̈_r, because they
//! are formed as k(t_n) times the estimated derivatives (eqs. 3.2.b, 3.2.c).

use thiserror::Error;

/// Largest number of breakpoints a [`KSchedule`] holds (fixed size, no allocation).
pub const MAX_BREAKPOINTS: usize = 16;

/// Why a schedule was rejected.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum ScheduleError {
    /// No breakpoint was given.
    #[error("a k schedule needs at least one breakpoint")]
    Empty,
    /// More breakpoints than [`MAX_BREAKPOINTS`].
    #[error("{given} breakpoints given, at most {max} allowed")]
    TooManyBreakpoints { given: usize, max: usize },
    /// `times` and `values` differ in length.
    #[error("{times} times but {values} values")]
    LengthMismatch { times: usize, values: usize },
    /// A time or value is NaN or infinite.
    #[error("breakpoint {index} is not finite (t = {t}, k = {k})")]
    NotFinite { index: usize, t: f64, k: f64 },
    /// Times are not strictly increasing at `index`.
    #[error("breakpoint times must increase strictly: t[{index}] = {t} <= t[{}] = {previous}", index - 1)]
    NotIncreasing { index: usize, t: f64, previous: f64 },
}

/// A piecewise-constant k(t). `Copy`, fixed size.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct KSchedule {
    len: usize,
    times: [f64; MAX_BREAKPOINTS],
    values: [f64; MAX_BREAKPOINTS],
}

impl KSchedule {
    /// k(t) = `k` for all t.
    pub fn constant(k: f64) -> Self {
        let mut values = [0.0; MAX_BREAKPOINTS];
        values[0] = k;
        Self { len: 1, times: [0.0; MAX_BREAKPOINTS], values }
    }

    /// A schedule from breakpoint times (strictly increasing) and the values that hold from
    /// each of them on.
    pub fn piecewise(times: &[f64], values: &[f64]) -> Result<Self, ScheduleError> {
        if times.len() != values.len() {
            return Err(ScheduleError::LengthMismatch { times: times.len(), values: values.len() });
        }
        if times.is_empty() {
            return Err(ScheduleError::Empty);
        }
        if times.len() > MAX_BREAKPOINTS {
            return Err(ScheduleError::TooManyBreakpoints {
                given: times.len(),
                max: MAX_BREAKPOINTS,
            });
        }
        let mut s = Self {
            len: times.len(),
            times: [0.0; MAX_BREAKPOINTS],
            values: [0.0; MAX_BREAKPOINTS],
        };
        for (index, (&t, &k)) in times.iter().zip(values).enumerate() {
            if !t.is_finite() || !k.is_finite() {
                return Err(ScheduleError::NotFinite { index, t, k });
            }
            if index > 0 && t <= times[index - 1] {
                return Err(ScheduleError::NotIncreasing { index, t, previous: times[index - 1] });
            }
            s.times[index] = t;
            s.values[index] = k;
        }
        Ok(s)
    }

    /// Fig. 4.1 (§4.1): k rises by 0.2 every 50 s from 0 at t = 0 to 1.0 at t = 250 s and stays.
    pub fn fig_4_1() -> Self {
        Self::piecewise(&[0.0, 50.0, 100.0, 150.0, 200.0, 250.0], &[0.0, 0.2, 0.4, 0.6, 0.8, 1.0])
            .expect("the Fig. 4.1 breakpoints are valid")
    }

    /// §4.2: k = 0 for the first 200 s, then 0.1.
    pub fn section_4_2() -> Self {
        Self::step(200.0, 0.1)
    }

    /// §5.2: k = 0 for the first 50 s, then 0.1.
    pub fn section_5_2() -> Self {
        Self::step(50.0, 0.1)
    }

    /// §5.3: k = 0 for the first 600 s, then 0.1.
    pub fn section_5_3() -> Self {
        Self::step(600.0, 0.1)
    }

    fn step(at: f64, k: f64) -> Self {
        Self::piecewise(&[0.0, at], &[0.0, k]).expect("a single step is a valid schedule")
    }

    /// k(t) (right-continuous, see the module documentation).
    pub fn at(&self, t: f64) -> f64 {
        let mut k = self.values[0];
        for i in 1..self.len {
            if t >= self.times[i] {
                k = self.values[i];
            } else {
                break;
            }
        }
        k
    }

    /// The breakpoint times.
    pub fn times(&self) -> &[f64] {
        &self.times[..self.len]
    }

    /// The breakpoint values.
    pub fn values(&self) -> &[f64] {
        &self.values[..self.len]
    }
}

impl Default for KSchedule {
    /// k = 0 (no coupling), the §4.2/§5.3 value before the switch.
    fn default() -> Self {
        Self::constant(0.0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fig_4_1_schedule_steps_by_0_2_every_50_s_and_holds_1_after_250_s() {
        let s = KSchedule::fig_4_1();
        // Sample the schedule on a 0.5 ms grid as the controller does and compare with the
        // description of Fig. 4.1: k = 0.2 * floor(t / 50) capped at 1.
        let h = 0.5e-3;
        for n in 0..(400.0 / h) as usize {
            let t = n as f64 * h;
            let expected = (0.2 * (t / 50.0).floor()).min(1.0);
            assert!(
                (s.at(t) - expected).abs() < 1e-12,
                "t = {t}: k = {} but Fig. 4.1 gives {expected}",
                s.at(t)
            );
        }
        // Just before and at a breakpoint.
        assert_eq!(s.at(149.9995), 0.4);
        assert_eq!(s.at(150.0), 0.6);
    }

    #[test]
    fn section_4_2_schedule_is_zero_until_200_s_then_0_1() {
        let s = KSchedule::section_4_2();
        assert_eq!(s.at(0.0), 0.0);
        assert_eq!(s.at(199.9995), 0.0);
        assert_eq!(s.at(200.0), 0.1);
        assert_eq!(s.at(1000.0), 0.1);
    }

    #[test]
    fn schedule_holds_first_value_before_first_breakpoint() {
        let s = KSchedule::piecewise(&[10.0, 20.0], &[0.3, 0.5]).unwrap();
        assert_eq!(s.at(-1.0), 0.3);
        assert_eq!(s.at(15.0), 0.3);
        assert_eq!(s.at(25.0), 0.5);
    }

    #[test]
    fn constant_schedule_is_constant() {
        let s = KSchedule::constant(0.7);
        for t in [-5.0, 0.0, 1e6] {
            assert_eq!(s.at(t), 0.7);
        }
    }

    #[test]
    fn invalid_schedules_are_rejected_with_the_reason() {
        assert_eq!(KSchedule::piecewise(&[], &[]), Err(ScheduleError::Empty));
        assert_eq!(
            KSchedule::piecewise(&[0.0], &[0.0, 1.0]),
            Err(ScheduleError::LengthMismatch { times: 1, values: 2 })
        );
        let many = [0.0; MAX_BREAKPOINTS + 1];
        assert_eq!(
            KSchedule::piecewise(&many, &many),
            Err(ScheduleError::TooManyBreakpoints {
                given: MAX_BREAKPOINTS + 1,
                max: MAX_BREAKPOINTS
            })
        );
        assert!(matches!(
            KSchedule::piecewise(&[0.0, 0.0], &[0.0, 1.0]),
            Err(ScheduleError::NotIncreasing { index: 1, .. })
        ));
        assert!(matches!(
            KSchedule::piecewise(&[0.0, f64::NAN], &[0.0, 1.0]),
            Err(ScheduleError::NotFinite { index: 1, .. })
        ));
        let times: Vec<f64> = (0..MAX_BREAKPOINTS).map(|i| i as f64).collect();
        assert!(KSchedule::piecewise(&times, &times).is_ok());
    }
}
