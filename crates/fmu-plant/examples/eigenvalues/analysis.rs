//! The linearised plant of one robot along the desired trajectory, and its eigenvalues:
//! open loop, with the PD part of law 3.6, and with the whole chapter-4 law linearised.
//!
//! Shared by the `eigenvalues` example (CSV and summary) and by the property test
//! `tests/linearisation.rs`, so that both look at the same numbers.
//!
//! At time t the operating point is the desired state x₀ = (q_d, q̇_d) with the
//! computed torque τ₀ = M(q_d) q̈_d + C(q_d, q̇_d) q̇_d + g(q_d) + f(q̇_d) (eq. 2.2), so
//! that F(x₀, τ₀) = (q̇_d, q̈_d): the plant is exactly on the trajectory. Then
//! A = ∂F/∂x and B = ∂F/∂τ there (`PlantOde::jacobian`, forward-mode AD), and with a
//! feedback τ = τ₀ + K_x (x − x₀) the closed loop is A + B K_x:
//!
//! - `pd`: K_x = −(1 + k) [K_p K_d], the feedback −K_p s − K_d ṡ of law 3.6 with the
//!   other robot on its trajectory (s = (1 + k)(q − q_d) then), everything else held.
//! - `law`: K_x = ∂τ/∂x of the chapter-4 law itself (`cft_control::law::torque` with the
//!   chapter-4 joint modes, θ̂ = θ, exact measurements, the own acceleration estimate held
//!   at q̈_d), by central differences; this includes the model rows' M(q) q̈_r,
//!   C(q, q̇) q̇_r, g(q) and F̂(q̇), which cancel most of the plant's own q- and q̇-dependence
//!   on the model-based joints q1 and q2. `law` uses θ̂ = θ; `law0` the initial estimate
//!   θ̂(0) of §4.1 (+50 % on q1's three linear friction parameters), what the
//!   non-adaptive run keeps.

use cft_control::law::{self, Gains};
use cft_control::reference::{Coupling, Desired, Measured, desired_at, reference};
use cft_control::velocity::Estimate;
use cft_control::{Config, Theta};
use cft_model::trajectory::SineTrajectory;
use cft_model::{Dynamics, Vec4};
use fmu_plant::State;
use fmu_plant::ode::{EvalError, InputMatrix, NX, PlantOde, StateMatrix};
use nalgebra::{Complex, SMatrix};

/// A state feedback gain ∂τ/∂x (4×8).
pub type FeedbackMatrix = SMatrix<f64, 4, NX>;

/// The plant linearised at one point of the trajectory.
pub struct OperatingPoint {
    /// q_d, q̇_d, q̈_d.
    pub desired: Desired,
    /// x₀ = (q_d, q̇_d).
    pub x: State,
    /// The computed torque τ₀.
    pub tau: Vec4,
    /// A = ∂F/∂x at (x₀, τ₀).
    pub a: StateMatrix,
    /// B = ∂F/∂τ at (x₀, τ₀).
    pub b: InputMatrix,
}

/// The operating point at time `t` of `trajectory` for the plant `ode`.
pub fn operating_point(
    ode: &PlantOde,
    trajectory: &SineTrajectory,
    t: f64,
) -> Result<OperatingPoint, EvalError> {
    let desired = desired_at(trajectory, t);
    let x = State::from_fn(|i, _| if i < 4 { desired.q[i] } else { desired.qd[i - 4] });
    let tau =
        Dynamics::new(ode.parameters()).inverse_dynamics(&desired.q, &desired.qd, &desired.qdd);
    let lin = ode.jacobian(&x, &tau)?;
    Ok(OperatingPoint { desired, x, tau, a: lin.a, b: lin.b })
}

/// −(1 + k) [K_p K_d]: the PD part of law 3.6 with mutual coupling weight `k` and the
/// other robot on its trajectory.
pub fn pd_feedback(config: &Config, k: f64) -> FeedbackMatrix {
    FeedbackMatrix::from_fn(|i, j| {
        let gain = if j == i {
            config.kp[i]
        } else if j == i + 4 {
            config.kd[i]
        } else {
            0.0
        };
        -(1.0 + k) * gain
    })
}

/// The torque of the chapter-4 law (`config`, θ̂ = θ) at state `x`, with mutual coupling
/// weight `k` and the other robot exactly on the desired trajectory.
fn law_torque(
    config: &Config,
    model: &Dynamics,
    theta_hat: &Theta,
    desired: &Desired,
    x: &State,
    k: f64,
) -> Vec4 {
    let q = Vec4::from_fn(|i, _| x[i]);
    let qd = Vec4::from_fn(|i, _| x[i + 4]);
    let measured = Measured {
        q,
        own: Estimate { pos: q, vel: qd, acc: desired.qdd },
        n: 1,
        sum: desired.q,
        neighbours: Estimate { pos: desired.q, vel: desired.qd, acc: desired.qdd },
    };
    let r = reference(Coupling::Mutual, k, desired, &measured);
    let signals = config.law.signals(&qd, &r, desired);
    let gains = Gains { kp: config.kp, kd: config.kd };
    law::torque(model, &config.modes, &gains, &q, &signals, &r, theta_hat).tau
}

/// The exact friction estimate θ̂ = θ (θ13..θ24 of the controller's parameters).
pub fn exact_estimate(config: &Config) -> Theta {
    Theta::from_column_slice(&config.params.linear_friction())
}

/// The initial estimate θ̂(0) of §4.1 (+50 % on B_v1, B_f1,1, B_f2,1).
pub fn initial_estimate(config: &Config) -> Theta {
    config.theta0.resolve(&config.params.linear_friction())
}

/// ∂τ/∂x of the chapter-4 law with the friction estimate `theta_hat` at the operating
/// point, by central differences (step 1e-6 relative to max(1, |x_i|)).
pub fn law_feedback(
    config: &Config,
    theta_hat: &Theta,
    point: &OperatingPoint,
    k: f64,
) -> FeedbackMatrix {
    let model = Dynamics::new(&config.params);
    let mut kx = FeedbackMatrix::zeros();
    for j in 0..NX {
        let h = 1e-6 * point.x[j].abs().max(1.0);
        let mut plus = point.x;
        let mut minus = point.x;
        plus[j] += h;
        minus[j] -= h;
        let d = (law_torque(config, &model, theta_hat, &point.desired, &plus, k)
            - law_torque(config, &model, theta_hat, &point.desired, &minus, k))
            / (2.0 * h);
        kx.set_column(j, &d);
    }
    kx
}

/// The eigenvalues of `m`, sorted by real part, then imaginary part.
pub fn eigenvalues(m: &StateMatrix) -> [Complex<f64>; NX] {
    let mut ev: [Complex<f64>; NX] = m.complex_eigenvalues().into();
    ev.sort_by(|a, b| a.re.total_cmp(&b.re).then(a.im.total_cmp(&b.im)));
    ev
}

/// The closed-loop matrix A + B K_x.
pub fn closed_loop(point: &OperatingPoint, kx: &FeedbackMatrix) -> StateMatrix {
    point.a + point.b * kx
}

/// The two readings of the trajectory frequency (docs/reproduction.md): the printed
/// 0.2 rad/s and 0.2 Hz.
pub fn readings() -> [(&'static str, SineTrajectory); 2] {
    let printed = SineTrajectory::table_4_1();
    let hz = SineTrajectory { omega: core::f64::consts::TAU * 0.2, ..printed };
    [("0.2rad/s", printed), ("0.2Hz", hz)]
}
