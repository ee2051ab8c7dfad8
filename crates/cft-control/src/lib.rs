//! Controller laws of *Adaptive mutual synchronization of a CFT robot system* (2004),
//! chapters 3–5, for one robot of a group. No FMI here; `fmu-controller` wraps it.
//!
//! One module per concept:
//! - [`config`]: the plain [`Config`] struct and the chapter 4 / chapter 5 / §6.2 presets
//!   (eqs. 4.3–4.5, 5.12–5.16);
//! - [`reference`](mod@reference): q_r, s, e_ii, e_ij (eqs. 3.2–3.5, 4.6) and the coupling schemes (§3.1);
//! - [`velocity`]: velocity and acceleration estimation (§4.1, §5.1, §6.2);
//! - [`law`]: τ (eqs. 3.6, 5.6, 5.8, 5.10) and the per-joint modes of chapter 4;
//! - [`adaptation`]: θ̂̇ (eqs. 3.15, 5.5, 5.7, 5.11), Γ (eq. 4.5), θ̂(0) (§4.1);
//! - [`schedule`]: the weight k(t) (Fig. 4.1, §4.2, §5.2, §5.3);
//! - [`error_index`]: the running error indices (eq. 4.7);
//! - [`controller`]: the sampled [`Controller`] with a pure `compute` and a state-advancing
//!   `commit`.
//!
//! Joint order everywhere: q = (q1, q2, q4, q5) (m, rad, rad, rad), indices 0..3.
//!
//! ```
//! use cft_control::{Config, Controller, Inputs};
//! use cft_model::Vec4;
//!
//! let mut ctrl = Controller::new(Config::default()).unwrap();
//! let h = 0.5e-3;
//! let q0 = ctrl.compute(0.0, &Inputs::alone(Vec4::zeros())).desired.q;
//! let inputs = Inputs::with_neighbours(q0, &[q0]);
//! let out = ctrl.compute(0.0, &inputs);
//! ctrl.commit(0.0, h, &inputs, &out);
//! assert!(out.tau.iter().all(|x| x.is_finite()));
//! ```

pub mod adaptation;
pub mod config;
pub mod controller;
pub mod error_index;
pub mod law;
pub mod reference;
pub mod schedule;
pub mod velocity;

pub use adaptation::{InitialEstimate, Theta};
pub use config::{Config, ConfigError, FirstSample};
pub use controller::{Controller, ControllerState, Inputs, Outputs, StateOutputs};
pub use error_index::{ErrorIndices, Window};
pub use law::{JointMode, Law};
pub use reference::Coupling;
pub use schedule::{KSchedule, ScheduleError};
pub use velocity::VelocityEstimator;
