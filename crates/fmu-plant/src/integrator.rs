//! An error-controlled explicit Runge–Kutta integrator for one communication step.
//!
//! The plant's right-hand side (eq. 2.2 with the friction of eq. 2.3 / Appendix A) is
//! mildly stiff: the identified tanh friction has slopes |∂f/∂q̇| of order 10⁴ near zero
//! velocity, so a fixed-step method at the 0.5 ms sample time is either inaccurate or needs
//! many sub-steps. This module integrates one communication step `[t, t + h]` with the
//! Dormand–Prince 5(4) pair (Dormand & Prince 1980: seven stages, the last one "first same as
//! last" (FSAL), local extrapolation: the 5th-order solution is propagated, the embedded
//! 4th-order one only estimates the error).
//!
//! # Accuracy contract
//!
//! Every accepted internal step satisfies, for every state component `i`,
//!
//! ```text
//! |x5_i − x4_i| ≤ abs_tol + rel_tol · max(|x_i(t_n)|, |x_i(t_n+1)|)
//! ```
//!
//! i.e. the error estimate in the **maximum norm**, weighted component by component
//! (`err = maxᵢ |x5ᵢ − x4ᵢ| / scᵢ ≤ 1`). The tolerances bound the *local* error estimate of the
//! 4th-order solution per internal step; the propagated 5th-order solution is normally much
//! more accurate than that. The global error over many steps is not bounded by the
//! tolerance; it is measured by the plant's accuracy test against an independent reference.
//!
//! # Step control
//!
//! `h_new = h · min(5, max(0.2, 0.9 · err^(−1/5)))`, never growing right after a rejection.
//! Within `[t, t + h]` the remaining interval is split into equal sub-steps no longer than the
//! proposed size, so that the last sub-step ends exactly at `t + h` (no rounding drift, no
//! sliver steps). The last proposed step size is carried to the next call
//! ([`DormandPrince::carried_step`]); it is part of the instance state.
//!
//! FSAL holds within one call; the first stage is evaluated afresh at the start of every
//! call, because the inputs (τ) change between communication steps.
//!
//! Everything lives on the stack (`SVector<f64, N>`); no call allocates.
//!
//! # Cost at the plant's default tolerance
//!
//! At `rel_tol = abs_tol = 1e-9` (the plant's default) the closed-loop PD response of the
//! accuracy test (eqs. 4.3/4.4, 2 s at h = 0.5 ms, both robots) takes on average 7.0
//! right-hand-side evaluations per 0.5 ms communication step, i.e. one internal step (1 + 6
//! with FSAL); only the first steps after rest need more (up to 55 for robot 1 and 103 for
//! robot 2), while the joint velocities cross the steep tanh friction near zero. Classical RK4
//! needs about 8 sub-steps (32 evaluations) per 0.5 ms for 1e-8. The measured global error
//! against the reference is below 3e-12 in q.

use nalgebra::SVector;

/// Tolerances and limits of one integration call.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Settings {
    /// Relative tolerance (dimensionless), > 0.
    pub rel_tol: f64,
    /// Absolute tolerance, in the units of each state component, ≥ 0.
    pub abs_tol: f64,
    /// Maximum number of attempted (accepted + rejected) internal steps per call.
    pub max_substeps: u32,
}

/// What one call did.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Stats {
    /// Right-hand-side evaluations.
    pub evaluations: u32,
    pub accepted: u32,
    pub rejected: u32,
}

/// Why an integration call failed; the caller's state was not changed.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum StepError<E: std::error::Error + 'static> {
    /// The right-hand side refused a stage state.
    #[error("at t = {t} s: {source}")]
    Rhs {
        /// Start time of the internal step whose stage failed.
        t: f64,
        #[source]
        source: E,
    },
    /// A stage derivative was NaN or infinite.
    #[error("at t = {t} s: the derivative of state component {component} is not finite")]
    NonFinite { t: f64, component: usize },
    /// The tolerance could not be met within `max_substeps` attempts.
    #[error(
        "at t = {t} s: the tolerance cannot be met within {max_substeps} internal steps \
         (last step size {h:e} s, largest error in state component {component})"
    )]
    TooManySubsteps {
        t: f64,
        max_substeps: u32,
        h: f64,
        component: usize,
    },
    /// The step size fell below the resolution of the time axis.
    #[error(
        "at t = {t} s: the step size {h:e} s is too small to meet the tolerance \
         (largest error in state component {component})"
    )]
    StepTooSmall { t: f64, h: f64, component: usize },
}

// Dormand–Prince 5(4) tableau.
const C2: f64 = 1.0 / 5.0;
const C3: f64 = 3.0 / 10.0;
const C4: f64 = 4.0 / 5.0;
const C5: f64 = 8.0 / 9.0;
const A21: f64 = 1.0 / 5.0;
const A31: f64 = 3.0 / 40.0;
const A32: f64 = 9.0 / 40.0;
const A41: f64 = 44.0 / 45.0;
const A42: f64 = -56.0 / 15.0;
const A43: f64 = 32.0 / 9.0;
const A51: f64 = 19372.0 / 6561.0;
const A52: f64 = -25360.0 / 2187.0;
const A53: f64 = 64448.0 / 6561.0;
const A54: f64 = -212.0 / 729.0;
const A61: f64 = 9017.0 / 3168.0;
const A62: f64 = -355.0 / 33.0;
const A63: f64 = 46732.0 / 5247.0;
const A64: f64 = 49.0 / 176.0;
const A65: f64 = -5103.0 / 18656.0;
// 5th-order weights (also row 7 of A: FSAL).
const B1: f64 = 35.0 / 384.0;
const B3: f64 = 500.0 / 1113.0;
const B4: f64 = 125.0 / 192.0;
const B5: f64 = -2187.0 / 6784.0;
const B6: f64 = 11.0 / 84.0;
// Error weights: 5th-order minus embedded 4th-order weights.
const E1: f64 = 71.0 / 57600.0;
const E3: f64 = -71.0 / 16695.0;
const E4: f64 = 71.0 / 1920.0;
const E5: f64 = -17253.0 / 339200.0;
const E6: f64 = 22.0 / 525.0;
const E7: f64 = -1.0 / 40.0;

const SAFETY: f64 = 0.9;
const FAC_MIN: f64 = 0.2;
const FAC_MAX: f64 = 5.0;

/// The Dormand–Prince 5(4) integrator; its only state is the carried step size.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct DormandPrince {
    carried: Option<f64>,
}

impl DormandPrince {
    pub const fn new() -> Self {
        DormandPrince { carried: None }
    }

    /// Rebuild from a carried step size (for deserialization).
    pub const fn with_carried_step(carried: Option<f64>) -> Self {
        DormandPrince { carried }
    }

    /// The step size proposed at the end of the last successful call (the first internal
    /// step of the next call), `None` before the first call.
    pub const fn carried_step(&self) -> Option<f64> {
        self.carried
    }

    /// Integrate `ẋ = f(t, x)` from `t0` to `t_end` (> `t0`), replacing `x` by the solution
    /// at exactly `t_end`. On error, `x` and the carried step size are left unchanged.
    pub fn integrate<const N: usize, E, F>(
        &mut self,
        mut f: F,
        t0: f64,
        t_end: f64,
        x: &mut SVector<f64, N>,
        settings: &Settings,
    ) -> Result<Stats, StepError<E>>
    where
        E: std::error::Error + 'static,
        F: FnMut(f64, &SVector<f64, N>) -> Result<SVector<f64, N>, E>,
    {
        let mut stats = Stats::default();
        let mut eval = |t: f64, y: &SVector<f64, N>, stats: &mut Stats, t_step: f64| {
            stats.evaluations += 1;
            let k = f(t, y).map_err(|source| StepError::Rhs { t: t_step, source })?;
            match k.iter().position(|v| !v.is_finite()) {
                Some(component) => Err(StepError::NonFinite {
                    t: t_step,
                    component,
                }),
                None => Ok(k),
            }
        };

        let mut t = t0;
        let mut y = *x;
        let mut k1 = eval(t, &y, &mut stats, t)?;
        let mut h_prop = self.carried.unwrap_or(t_end - t0).min(t_end - t0);
        let mut rejected_last = false;
        // Where the error estimate was largest in the last rejected step (for messages).
        let mut component = 0;

        loop {
            let remaining = t_end - t;
            // Equal sub-steps, none longer than the proposal; the last one ends at t_end.
            let pieces = (remaining / h_prop * (1.0 - 1e-12)).ceil().max(1.0);
            let last = pieces <= 1.0;
            let h = if last { remaining } else { remaining / pieces };
            if h <= f64::EPSILON * t.abs().max(1.0) * 4.0 {
                return Err(StepError::StepTooSmall { t, h, component });
            }
            if stats.accepted + stats.rejected >= settings.max_substeps {
                return Err(StepError::TooManySubsteps {
                    t,
                    max_substeps: settings.max_substeps,
                    h,
                    component,
                });
            }

            let k2 = eval(t + C2 * h, &(y + k1 * (h * A21)), &mut stats, t)?;
            let k3 = eval(t + C3 * h, &(y + (k1 * A31 + k2 * A32) * h), &mut stats, t)?;
            let k4 = eval(
                t + C4 * h,
                &(y + (k1 * A41 + k2 * A42 + k3 * A43) * h),
                &mut stats,
                t,
            )?;
            let k5 = eval(
                t + C5 * h,
                &(y + (k1 * A51 + k2 * A52 + k3 * A53 + k4 * A54) * h),
                &mut stats,
                t,
            )?;
            let k6 = eval(
                t + h,
                &(y + (k1 * A61 + k2 * A62 + k3 * A63 + k4 * A64 + k5 * A65) * h),
                &mut stats,
                t,
            )?;
            let t_new = if last { t_end } else { t + h };
            let y_new = y + (k1 * B1 + k3 * B3 + k4 * B4 + k5 * B5 + k6 * B6) * h;
            let k7 = eval(t_new, &y_new, &mut stats, t)?;
            let err_vec = (k1 * E1 + k3 * E3 + k4 * E4 + k5 * E5 + k6 * E6 + k7 * E7) * h;

            let (err, worst) = error_norm(&err_vec, &y, &y_new, settings);
            let fac = if err == 0.0 {
                FAC_MAX
            } else {
                SAFETY * err.powf(-0.2)
            };
            if err <= 1.0 {
                stats.accepted += 1;
                let fac = if rejected_last { fac.min(1.0) } else { fac };
                h_prop = h * fac.clamp(FAC_MIN, FAC_MAX);
                rejected_last = false;
                t = t_new;
                y = y_new;
                k1 = k7; // FSAL
                if last {
                    *x = y;
                    self.carried = Some(h_prop);
                    return Ok(stats);
                }
            } else {
                stats.rejected += 1;
                rejected_last = true;
                component = worst;
                h_prop = h * fac.clamp(FAC_MIN, 1.0);
            }
        }
    }
}

/// The weighted maximum norm of the error estimate and the component where it is largest.
fn error_norm<const N: usize>(
    err: &SVector<f64, N>,
    y: &SVector<f64, N>,
    y_new: &SVector<f64, N>,
    settings: &Settings,
) -> (f64, usize) {
    let mut worst = 0.0;
    let mut component = 0;
    for i in 0..N {
        let scale = settings.abs_tol + settings.rel_tol * y[i].abs().max(y_new[i].abs());
        let ratio = err[i].abs() / scale;
        if ratio.is_nan() {
            return (f64::INFINITY, i); // rejects the step
        }
        if ratio > worst {
            worst = ratio;
            component = i;
        }
    }
    (worst, component)
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Vector2;

    #[derive(Debug, PartialEq, thiserror::Error)]
    #[error("refused")]
    struct Refused;

    const TIGHT: Settings = Settings {
        rel_tol: 1e-10,
        abs_tol: 1e-12,
        max_substeps: 10_000,
    };

    fn oscillator(_t: f64, x: &Vector2<f64>) -> Result<Vector2<f64>, Refused> {
        Ok(Vector2::new(x[1], -x[0]))
    }

    #[test]
    fn harmonic_oscillator_matches_cos_and_sin_to_tolerance_scale() {
        let mut dp = DormandPrince::new();
        let mut x = Vector2::new(1.0, 0.0);
        let mut t = 0.0;
        for _ in 0..100 {
            dp.integrate(oscillator, t, t + 0.1, &mut x, &TIGHT)
                .unwrap();
            t += 0.1;
        }
        assert!((x[0] - t.cos()).abs() < 1e-8, "{}", x[0] - t.cos());
        assert!((x[1] + t.sin()).abs() < 1e-8);
    }

    #[test]
    fn global_error_shrinks_with_the_tolerance() {
        let run = |rel_tol: f64| {
            let s = Settings {
                rel_tol,
                abs_tol: rel_tol,
                max_substeps: 100_000,
            };
            let mut x = Vector2::new(1.0, 0.0);
            DormandPrince::new()
                .integrate(oscillator, 0.0, 10.0, &mut x, &s)
                .unwrap();
            (x[0] - 10f64.cos()).abs()
        };
        assert!(run(1e-10) < run(1e-6) / 100.0);
    }

    #[test]
    fn the_call_ends_exactly_at_t_end_with_equal_substeps() {
        // A constant-slope ODE integrates exactly; the result tells where the call ended.
        let mut dp = DormandPrince::with_carried_step(Some(0.3e-3));
        let mut x = SVector::<f64, 1>::new(0.0);
        let mut latest = 0.0;
        let slope = |t: f64, _x: &SVector<f64, 1>| {
            latest = t;
            Ok::<_, Refused>(SVector::<f64, 1>::new(1.0))
        };
        let stats = dp.integrate(slope, 1.0, 1.0005, &mut x, &TIGHT).unwrap();
        assert_eq!(
            latest, 1.0005,
            "the FSAL stage is evaluated at t_end itself"
        );
        assert!((x[0] - 0.0005).abs() < 1e-15);
        assert_eq!(stats.rejected, 0);
        assert_eq!(stats.accepted, 2, "0.5 ms in pieces of at most 0.3 ms");
        assert_eq!(
            stats.evaluations,
            1 + 6 * 2,
            "FSAL: six new stages per step"
        );
    }

    #[test]
    fn stiff_decay_is_stable_and_accurate_with_error_control() {
        // λ = −2·10⁴ s⁻¹ (the friction slopes' order of magnitude): λh = −10 over one
        // 0.5 ms call, far outside the method's stability region for a single step.
        let lam = -2.0e4;
        let f = |_t: f64, x: &SVector<f64, 1>| Ok::<_, Refused>(x * lam);
        let mut x = SVector::<f64, 1>::new(1.0);
        let stats = DormandPrince::new()
            .integrate(f, 0.0, 5e-4, &mut x, &TIGHT)
            .unwrap();
        let exact = (lam * 5e-4f64).exp();
        // Unstable steps would give errors of order 1 (or growth); error control keeps ~1e-9.
        assert!((x[0] - exact).abs() < 1e-7 * exact, "{} vs {exact}", x[0]);
        assert!(stats.accepted > 1);
    }

    #[test]
    fn a_refused_stage_leaves_state_and_step_size_unchanged() {
        let mut dp = DormandPrince::with_carried_step(Some(1e-4));
        let mut x = Vector2::new(1.0, 2.0);
        let f = |_t: f64, x: &Vector2<f64>| {
            if x[0] > 1.0 {
                Err(Refused)
            } else {
                Ok(Vector2::new(1.0, 0.0))
            }
        };
        let err = dp.integrate(f, 0.0, 1.0, &mut x, &TIGHT).unwrap_err();
        assert!(matches!(err, StepError::Rhs { .. }), "{err}");
        assert_eq!(x, Vector2::new(1.0, 2.0));
        assert_eq!(dp.carried_step(), Some(1e-4));
    }

    #[test]
    fn a_non_finite_derivative_is_reported_with_its_component() {
        let mut dp = DormandPrince::new();
        let mut x = Vector2::new(1.0, 2.0);
        let f = |_t: f64, _x: &Vector2<f64>| Ok::<_, Refused>(Vector2::new(0.0, f64::NAN));
        let err = dp.integrate(f, 0.0, 1.0, &mut x, &TIGHT).unwrap_err();
        assert_eq!(
            err,
            StepError::NonFinite {
                t: 0.0,
                component: 1
            }
        );
        assert_eq!(x, Vector2::new(1.0, 2.0));
    }

    #[test]
    fn too_few_substeps_for_the_tolerance_is_an_error() {
        let s = Settings {
            max_substeps: 3,
            ..TIGHT
        };
        let mut x = Vector2::new(1.0, 0.0);
        let err = DormandPrince::new()
            .integrate(oscillator, 0.0, 10.0, &mut x, &s)
            .unwrap_err();
        assert!(
            matches!(
                err,
                StepError::TooManySubsteps {
                    max_substeps: 3,
                    ..
                }
            ),
            "{err}"
        );
        assert_eq!(x, Vector2::new(1.0, 0.0));
    }
}
