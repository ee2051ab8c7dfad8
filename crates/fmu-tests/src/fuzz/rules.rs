//! The rules both FMI versions share, written out independently of the runtime: the time
//! rule of a step, the experiment rule, the rule for a restored state's times, and the
//! hostile values and step sizes both masters draw from.

use crate::source::Source;

/// Values a hostile master likes.
pub(crate) const NASTY: [f64; 20] = [
    0.0,
    -0.0,
    1.0,
    -1.0,
    0.5,
    2.0,
    1e3,
    -1e3,
    1e6,
    1e300,
    -1e300,
    1e-300,
    f64::MAX,
    f64::MIN,
    f64::MIN_POSITIVE,
    5e-324,
    f64::NAN,
    f64::INFINITY,
    f64::NEG_INFINITY,
    f64::EPSILON,
];

/// Tolerances of a hostile experiment.
pub(crate) const TOLERANCES: [f64; 10] =
    [1e-6, 1e-9, 1e-3, 0.0, -1.0, f64::NAN, f64::INFINITY, 1e-15, 1.0, 1e-300];

/// Step sizes a hostile master likes: the default, small and large ones, 1e308 (an end that
/// is still finite), and invalid ones.
pub(crate) const STEP_SIZES: [f64; 24] = [
    5e-4,
    5e-4,
    1e-3,
    2.5e-4,
    1e-6,
    1e-9,
    1e-2,
    0.1,
    1.0,
    10.0,
    1e3,
    1e300,
    1e308,
    1e-12,
    1e-20,
    1e-300,
    0.0,
    -0.0,
    -5e-4,
    5e-324,
    f64::NAN,
    f64::INFINITY,
    f64::NEG_INFINITY,
    f64::MAX,
];

/// The communication point and step size of an fmi2DoStep / fmi3DoStep for an instance at
/// time `now` (started at `start`): the default step at `now` when `good`, else now and then
/// hostile. Step sizes at the edge of what `now` can represent (t + h == t, or t plus one
/// ulp, or just enough), or from [`STEP_SIZES`]; points well inside (a tenth) or well
/// outside (ten times, a whole step) the tolerance of `step_is_valid`, skipped or repeated
/// intervals, the start time, or [`NASTY`] values.
pub(crate) fn communication_step(
    src: &mut impl Source,
    now: f64,
    start: f64,
    default_h: f64,
    good: bool,
) -> (f64, f64) {
    let h = if good || src.chance(50) {
        default_h
    } else if src.chance(20) {
        src.pick(&[0.5, 1.0, 1.9, 2.0, 4.0]) * ulp(now)
    } else {
        src.pick(&STEP_SIZES)
    };
    let tol = point_tolerance(now).min(0.5 * h.abs());
    let t = if good {
        now
    } else {
        match src.below(100) {
            0..=64 => now,
            65..=69 => now + tol * 0.1 * (src.unit() - 0.5),
            70..=72 => now + src.pick(&[10.0, -10.0]) * tol,
            // A skipped or a repeated interval.
            73..=77 => now + src.pick(&[1.0, -1.0, 2.0]) * h,
            78..=84 => now + src.pick(&[1e-6, -1e-6, 1e-3, 1.0]) * now.abs().max(1.0),
            85..=89 => start,
            _ => src.pick(&NASTY),
        }
    };
    (t, h)
}

/// The spacing of doubles at `x`: from `|x|` to the next larger double (at the largest
/// double, to the next smaller one); NaN for a non-finite `x`.
pub fn ulp(x: f64) -> f64 {
    let a = x.abs();
    if !a.is_finite() {
        f64::NAN
    } else if a == f64::MAX {
        a - a.next_down()
    } else {
        a.next_up() - a
    }
}

/// How far a communication point may be from a reference time `x` (the instance time, or
/// stopTime) and still be `x`: `max(1e-9 s, 4·ulp(x))`. It does not grow with `|x|` beyond
/// a few ulps, so no step is ever skipped or repeated unseen.
pub fn point_tolerance(x: f64) -> f64 {
    1e-9_f64.max(4.0 * ulp(x))
}

/// Is a step (fmi2DoStep, fmi3DoStep) from t by h valid for an instance at time `now` with stopTime `stop`?
/// The time rule the runtime documents (`fmi_runtime::time`), written out independently:
/// finite t; finite, positive h; a finite end t + h; h at least two ulps of t (else t + h
/// is t, or t plus one ulp); |t − now| within `point_tolerance(now)` and within half a
/// step; the end not past stopTime (up to `point_tolerance(stop)`).
pub fn step_is_valid(now: f64, stop: Option<f64>, t: f64, h: f64) -> bool {
    let end = t + h;
    t.is_finite()
        && h.is_finite()
        && h > 0.0
        && end.is_finite()
        && h >= 2.0 * ulp(t)
        && (t - now).abs() <= point_tolerance(now).min(0.5 * h)
        && stop.is_none_or(|stop| end <= stop + point_tolerance(stop))
}

/// Are these the settings of a valid experiment? A finite startTime, a finite stopTime not
/// before it, a finite positive tolerance (fmi2SetupExperiment, fmi3EnterInitializationMode,
/// and a restored state).
pub fn experiment_is_valid(start: f64, stop: Option<f64>, tolerance: Option<f64>) -> bool {
    start.is_finite()
        && stop.is_none_or(|s| s.is_finite() && s >= start)
        && tolerance.is_none_or(|t| t.is_finite() && t > 0.0)
}

/// Does the FMU take `tolerance` as the experiment's? The tolerance replaces the parameter
/// `rel_tol` where the FMU declares one (the plant's integrator), so it must lie in that
/// parameter's declared `[min, max]` (`rel_tol`, from the modelDescription); an FMU without
/// it takes every tolerance [`experiment_is_valid`] takes.
pub fn tolerance_is_taken(
    rel_tol: Option<(Option<f64>, Option<f64>)>,
    tolerance: Option<f64>,
) -> bool {
    match (rel_tol, tolerance) {
        (Some((min, max)), Some(t)) => min.is_none_or(|m| t >= m) && max.is_none_or(|m| t <= m),
        _ => true,
    }
}

/// May a restored state hold these runtime fields? A valid experiment, and a finite
/// instance time neither before startTime nor after stopTime (each up to
/// `point_tolerance`). The model's own checks come on top. (Both runtimes restore states
/// through the same path.)
pub fn times_are_valid(time: f64, start: f64, stop: Option<f64>, tolerance: Option<f64>) -> bool {
    experiment_is_valid(start, stop, tolerance)
        && time.is_finite()
        && time >= start - point_tolerance(start)
        && stop.is_none_or(|stop| time <= stop + point_tolerance(stop))
}

/// Are two runs' times (instance time, start time, stop time) the same, bit for bit?
pub(crate) fn same_times(a: (f64, f64, Option<f64>), b: (f64, f64, Option<f64>)) -> bool {
    let bits = |(t, s, e): (f64, f64, Option<f64>)| (t.to_bits(), s.to_bits(), e.map(f64::to_bits));
    bits(a) == bits(b)
}
