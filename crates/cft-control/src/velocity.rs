//! Velocity and acceleration estimation from sampled positions (§4.1: "The velocities and
//! accelerations are obtained by taken the time derivative of the measured position
//! signal"; §5.1 and recommendation 6.2: a low-pass filter or an observer instead).
//!
//! Every option is a linear, time-invariant filter from a sampled 4-vector signal y_n to
//! estimates (ŷ̇_n, ŷ̈_n). The controller runs two channels with the same option:
//! - the own position q_i  → q̇_i, q̈_i (in ṡ, C(q, q̇), F̂(q̇), W(q̇), eqs. 3.3, 3.6, 3.15);
//! - the neighbours' sum S = Σ_j q_j → Ṡ, S̈, from which the coupling terms of eq. 3.2
//!   are formed as Σ_j (q̇_i − q̇_j) = n q̇_i − Ṡ (linearity makes differencing the sum
//!   the same as summing the differenced neighbours).
//!
//! The measured position itself (not a filtered one) is used in s, e_ii and e_ij.
//!
//! Options ([`VelocityEstimator`]):
//! - `BackwardDifference` (the report's): v_n = (y_n − y_{n−1})/h, a_n = (v_n − v_{n−1})/h,
//!   i.e. the position differenced twice. v_n lags the true velocity by h/2 and a_n the true
//!   acceleration by h; docs/reproduction.md analyses the k-stability threshold as a
//!   function of this delay.
//! - `LowPass { cutoff_hz }`: the backward differences passed through a first-order low
//!   pass 1/(1 + s/ω_c), ω_c = 2π·cutoff_hz, discretized with the exactly mapped pole
//!   z = a = e^{−ω_c h} and unit DC gain, fed with the current difference:
//!   v_n = a v_{n−1} + (1 − a)(y_n − y_{n−1})/h,
//!   a_n = a a_{n−1} + (1 − a)(v_n − v_{n−1})/h (the filtered velocity differenced and
//!   filtered again). Added lag ≈ 1/ω_c.
//! - `Observer { bandwidth_hz }`: a per-joint α-β-γ (Luenberger) observer of the
//!   constant-acceleration model (p, v, a), predict-then-correct with the current
//!   measurement:
//!   p⁻ = p + h v + h²/2 a, v⁻ = v + h a, a⁻ = a, r = y_n − p⁻,
//!   p = p⁻ + α r, v = v⁻ + (β/h) r, a = a⁻ + (2γ/h²) r,
//!   with the estimation-error dynamics placed at a triple pole z = ρ = e^{−2π·bandwidth·h}:
//!   α = 1 − ρ³, β = 3/2 (1 − ρ)²(1 + ρ), γ = 1/2 (1 − ρ)³.
//!   It is model-free (the applied τ is not used), so it serves the neighbours' sum just as
//!   well, and it is exact for signals of constant acceleration.
//!
//! First sample (no history): the estimates are the ones handed in by the caller (the
//! controller passes q̇_d(t_0), q̈_d(t_0) of the trajectory, or zero, see
//! [`crate::config::FirstSample`]). The memories are then seeded as if the signal had moved
//! with that velocity and acceleration before t_0: the stored velocity is v_0 − L·a_0 with
//! L the steady-state lag of the option for a constant acceleration ([`steady_state_lag`]:
//! h/2 for the backward difference, h/2 + h·a/(1 − a) for the low pass, 0 for the
//! observer). A signal that is a parabola from t_0 on therefore sees no start-up transient.

use cft_model::Vec4;

/// Which estimator turns positions into velocities and accelerations.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub enum VelocityEstimator {
    /// The report's backward differences (position differenced twice).
    #[default]
    BackwardDifference,
    /// Backward differences through a first-order low pass of cutoff `cutoff_hz` (Hz).
    LowPass { cutoff_hz: f64 },
    /// An α-β-γ observer with its error poles at e^{−2π·bandwidth_hz·h}.
    Observer { bandwidth_hz: f64 },
}

/// A signal and its estimated first two derivatives at one sample.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Estimate {
    /// The position estimate (the measurement itself except for the observer).
    pub pos: Vec4,
    pub vel: Vec4,
    pub acc: Vec4,
}

impl Estimate {
    pub fn zeros() -> Self {
        Self { pos: Vec4::zeros(), vel: Vec4::zeros(), acc: Vec4::zeros() }
    }
}

/// The memory of one channel between samples.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Channel {
    /// The last measurement y_{n−1}.
    last_y: Vec4,
    /// The last committed estimate.
    last: Estimate,
    /// False until the first commit.
    started: bool,
}

impl Default for Channel {
    fn default() -> Self {
        Self { last_y: Vec4::zeros(), last: Estimate::zeros(), started: false }
    }
}

/// The observer gains `(α, β, γ)` for a triple error pole at `rho`.
pub fn observer_gains(rho: f64) -> (f64, f64, f64) {
    let m = 1.0 - rho;
    (1.0 - rho * rho * rho, 1.5 * m * m * (1.0 + rho), 0.5 * m * m * m)
}

/// The steady-state lag (s) of the velocity estimate behind the true velocity for a signal
/// of constant acceleration sampled every `h`.
pub fn steady_state_lag(kind: &VelocityEstimator, h: f64) -> f64 {
    match *kind {
        VelocityEstimator::BackwardDifference => 0.5 * h,
        VelocityEstimator::LowPass { cutoff_hz } => {
            let a = (-2.0 * std::f64::consts::PI * cutoff_hz * h).exp();
            0.5 * h + h * a / (1.0 - a)
        }
        VelocityEstimator::Observer { .. } => 0.0,
    }
}

impl Channel {
    /// Has the channel seen a sample?
    pub fn started(&self) -> bool {
        self.started
    }

    /// The estimate at the new measurement `y`, a sample period `h` after the last one.
    /// Before the first commit the caller's `initial` velocity and acceleration are used.
    /// Pure: the memory does not change.
    pub fn estimate(
        &self,
        kind: &VelocityEstimator,
        y: &Vec4,
        h: f64,
        initial: (&Vec4, &Vec4),
    ) -> Estimate {
        if !self.started {
            return Estimate { pos: *y, vel: *initial.0, acc: *initial.1 };
        }
        match *kind {
            VelocityEstimator::BackwardDifference => {
                let vel = (y - self.last_y) / h;
                let acc = (vel - self.last.vel) / h;
                Estimate { pos: *y, vel, acc }
            }
            VelocityEstimator::LowPass { cutoff_hz } => {
                let a = (-2.0 * std::f64::consts::PI * cutoff_hz * h).exp();
                let vel = self.last.vel * a + (y - self.last_y) * ((1.0 - a) / h);
                let acc = self.last.acc * a + (vel - self.last.vel) * ((1.0 - a) / h);
                Estimate { pos: *y, vel, acc }
            }
            VelocityEstimator::Observer { bandwidth_hz } => {
                let rho = (-2.0 * std::f64::consts::PI * bandwidth_hz * h).exp();
                let (alpha, beta, gamma) = observer_gains(rho);
                let p = &self.last;
                let pos_pred = p.pos + p.vel * h + p.acc * (0.5 * h * h);
                let vel_pred = p.vel + p.acc * h;
                let r = y - pos_pred;
                Estimate {
                    pos: pos_pred + r * alpha,
                    vel: vel_pred + r * (beta / h),
                    acc: p.acc + r * (2.0 * gamma / (h * h)),
                }
            }
        }
    }

    /// Store the measurement `y` and its estimate as the memory for the next sample, `h`
    /// later. At the first sample the velocity memory is seeded with the lag of the option
    /// (see the module documentation).
    pub fn commit(&mut self, kind: &VelocityEstimator, y: &Vec4, estimate: &Estimate, h: f64) {
        self.last_y = *y;
        self.last = *estimate;
        if !self.started {
            self.last.vel -= estimate.acc * steady_state_lag(kind, h);
        }
        self.started = true;
    }

    /// Forget the history (the next sample is a first sample again).
    pub fn reset(&mut self) {
        *self = Self::default();
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Matrix3;

    const H: f64 = 0.5e-3;

    /// Runs a channel over y(t) = c0 + c1 t + c2 t², started with the exact derivatives,
    /// and returns the largest deviations over all samples of the velocity estimate from
    /// v(t_n − lag) and of the acceleration estimate from the true acceleration.
    fn run_quadratic(kind: VelocityEstimator, n: usize) -> (f64, f64) {
        let c0 = Vec4::new(0.1, -0.2, 2.4, -0.3);
        let c1 = Vec4::new(0.02, 0.19, -0.1, 0.05);
        let c2 = Vec4::new(0.002, -0.019, 0.01, 0.5);
        let y = |t: f64| c0 + c1 * t + c2 * (t * t);
        let v = |t: f64| c1 + c2 * (2.0 * t);
        let a = c2 * 2.0;
        let lag = steady_state_lag(&kind, H);
        let mut ch = Channel::default();
        let (mut dv, mut da): (f64, f64) = (0.0, 0.0);
        for i in 0..n {
            let t = i as f64 * H;
            let est = ch.estimate(&kind, &y(t), H, (&v(t), &a));
            if i > 0 {
                dv = dv.max((est.vel - v(t - lag)).norm());
                da = da.max((est.acc - a).norm());
            }
            ch.commit(&kind, &y(t), &est, H);
        }
        (dv, da)
    }

    #[test]
    fn backward_difference_started_on_a_parabola_lags_half_a_sample_without_transient() {
        let (dv, da) = run_quadratic(VelocityEstimator::BackwardDifference, 200);
        assert!(dv < 1e-10, "velocity deviates from v(t − h/2) by {dv}");
        assert!(da < 1e-6, "acceleration deviates by {da}");
    }

    #[test]
    fn low_pass_started_on_a_parabola_lags_by_its_steady_state_lag_without_transient() {
        let (dv, da) = run_quadratic(VelocityEstimator::LowPass { cutoff_hz: 20.0 }, 400);
        assert!(dv < 1e-9, "velocity deviates from v(t − lag) by {dv}");
        assert!(da < 1e-6, "acceleration deviates by {da}");
    }

    #[test]
    fn observer_started_on_a_parabola_is_exact() {
        let (dv, da) = run_quadratic(VelocityEstimator::Observer { bandwidth_hz: 30.0 }, 400);
        assert!(dv < 1e-9, "velocity deviates by {dv}");
        assert!(da < 1e-6, "acceleration deviates by {da}");
    }

    #[test]
    fn first_sample_uses_the_initial_derivatives() {
        let ch = Channel::default();
        for kind in [
            VelocityEstimator::BackwardDifference,
            VelocityEstimator::LowPass { cutoff_hz: 50.0 },
            VelocityEstimator::Observer { bandwidth_hz: 50.0 },
        ] {
            let y = Vec4::new(1.0, 2.0, 3.0, 4.0);
            let v0 = Vec4::new(0.1, 0.2, 0.3, 0.4);
            let a0 = Vec4::new(-1.0, -2.0, -3.0, -4.0);
            let e = ch.estimate(&kind, &y, H, (&v0, &a0));
            assert_eq!((e.pos, e.vel, e.acc), (y, v0, a0));
        }
    }

    #[test]
    fn low_pass_converges_to_the_differenced_ramp_velocity() {
        // y = c t: the difference is exactly c, the filter has unit DC gain.
        let kind = VelocityEstimator::LowPass { cutoff_hz: 20.0 };
        let c = Vec4::new(0.02, -0.1, 0.3, 1.0);
        let mut ch = Channel::default();
        let mut est = Estimate::zeros();
        for i in 0..4000 {
            let y = c * (i as f64 * H);
            est = ch.estimate(&kind, &y, H, (&Vec4::zeros(), &Vec4::zeros()));
            ch.commit(&kind, &y, &est, H);
        }
        assert!((est.vel - c).norm() < 1e-9);
        assert!(est.acc.norm() < 1e-6);
    }

    #[test]
    fn observer_error_dynamics_have_a_triple_pole_at_the_chosen_radius() {
        // Error dynamics e_n = (I − K H) F e_{n−1}; a triple pole at ρ of this
        // non-derogatory 3x3 matrix means (A − ρ I)³ = 0 (Cayley–Hamilton).
        for bw in [5.0, 30.0, 200.0] {
            let rho = (-2.0 * std::f64::consts::PI * bw * H).exp();
            let (alpha, beta, gamma) = observer_gains(rho);
            let f = Matrix3::new(1.0, H, 0.5 * H * H, 0.0, 1.0, H, 0.0, 0.0, 1.0);
            let k = nalgebra::Vector3::new(alpha, beta / H, 2.0 * gamma / (H * H));
            let hrow = nalgebra::RowVector3::new(1.0, 0.0, 0.0);
            let a = (Matrix3::identity() - k * hrow) * f;
            // Scale the states to make the matrix entries comparable: p, h·v, h²·a.
            let d = Matrix3::from_diagonal(&nalgebra::Vector3::new(1.0, H, H * H));
            let a_scaled = d * a * d.try_inverse().unwrap();
            let m = a_scaled - Matrix3::identity() * rho;
            let cube = m * m * m;
            assert!(cube.norm() < 1e-12, "bw {bw}: |(A − ρI)³| = {}", cube.norm());
        }
    }

    #[test]
    fn estimators_are_linear_so_the_sum_of_neighbours_can_be_differenced() {
        // est(y1 + y2) = est(y1) + est(y2) when the initial derivatives also add up.
        for kind in [
            VelocityEstimator::BackwardDifference,
            VelocityEstimator::LowPass { cutoff_hz: 40.0 },
            VelocityEstimator::Observer { bandwidth_hz: 40.0 },
        ] {
            let (mut c1, mut c2, mut c12) =
                (Channel::default(), Channel::default(), Channel::default());
            let mut worst: f64 = 0.0;
            for i in 0..200 {
                let t = i as f64 * H;
                let y1 = Vec4::repeat((3.0 * t).sin());
                let y2 = Vec4::new(t * t, (7.0 * t).cos(), 0.5, -t);
                let (v1, v2) = (Vec4::repeat(3.0), Vec4::new(0.0, 0.0, 0.0, -1.0));
                let a = Vec4::zeros();
                let e1 = c1.estimate(&kind, &y1, H, (&v1, &a));
                let e2 = c2.estimate(&kind, &y2, H, (&v2, &a));
                let e12 = c12.estimate(&kind, &(y1 + y2), H, (&(v1 + v2), &a));
                worst = worst
                    .max((e12.vel - e1.vel - e2.vel).norm())
                    .max((e12.acc - e1.acc - e2.acc).norm() * H);
                c1.commit(&kind, &y1, &e1, H);
                c2.commit(&kind, &y2, &e2, H);
                c12.commit(&kind, &(y1 + y2), &e12, H);
            }
            assert!(worst < 1e-9, "{kind:?}: {worst}");
        }
    }
}

/// The memory of a [`Channel`] as plain values, to save and restore a controller (FMU
/// states). Added for `fmu-controller`'s serialization.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ChannelMemory {
    /// The last measurement y_{n−1}.
    pub last_y: Vec4,
    /// The last committed estimate.
    pub last: Estimate,
    /// False until the first commit.
    pub started: bool,
}

impl Channel {
    /// The memory as plain values.
    pub fn memory(&self) -> ChannelMemory {
        ChannelMemory { last_y: self.last_y, last: self.last, started: self.started }
    }

    /// The channel with memory `m` (the inverse of [`Channel::memory`]).
    pub fn from_memory(m: &ChannelMemory) -> Self {
        Self { last_y: m.last_y, last: m.last, started: m.started }
    }
}
