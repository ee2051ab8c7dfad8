//! `fmu-controller`: the controller of one CFT robot as an FMI 2.0 and FMI 3.0 Co-Simulation
//! FMU (model identifier `cft_controller`, model name "CFT adaptive mutual synchronization
//! controller").
//!
//! The laws are cft-control's (chapters 3–5 of the report): the mutual synchronization
//! reference q_r = q_d − k Σ_j (q_i − q_j) (eqs. 3.2–3.5, 4.6), the control law 3.6 or one
//! of its noise-robust variants 5.6, 5.8, 5.10, the adaptation of the twelve linear
//! friction parameters (eqs. 3.15, 5.7, 5.11) with Γ of eq. 4.5, the weight k(t) and the
//! running error indices of eq. 4.7. The variable table is [`INTERFACE`]
//! ([`interface`]); parameters map onto `cft_control::Config` in [`settings`]; the
//! [`Model`](fmi_runtime::Model) implementation is [`model`]; the FMI functions come from
//! `fmi_runtime::export_fmi!` (feature `export`: the fmi2* and fmi3* functions in one library).
//!
//! # Inputs and neighbours
//!
//! `q` is robot i's measured position, `q_other` the neighbours' measured position: robot
//! j's for the report's two robots, the MEAN of the neighbours' positions for more, with
//! the parameter `n_neighbours` = n (default 1). cft-control takes the sum
//! Σ_j q_j = n · q_other; every coupling term is linear in it
//! (Σ_j (q_i − q_j) = n (q_i − q_other)). Velocities and accelerations are estimated from
//! the sampled positions (`velocity_estimator`); there are no velocity inputs, because
//! cft-control's `Inputs` has none (the report measures positions only, §4.1).
//!
//! # Timing
//!
//! τ applied over [t_n, t_n + h) is computed from the positions at t_n. After every
//! fmi2Set* call the runtime calls `values_set`, which recomputes τ_n and the other
//! direct-feedthrough outputs (`tau`, `s`, `sd`, `e`, `e_sync`, `qd_est`, `friction_hat`,
//! declared as depending on `q`, `q_other`) with the pure `Controller::compute(t_n, ..)`.
//! fmi2DoStep(t_n, h) then commits sample n (`Controller::commit`: difference memories,
//! θ̂_{n+1} = θ̂_n + h θ̂̇_n, error-index accumulators) with exactly the inputs and outputs of
//! t_n. If no input was set since the previous step, the step first computes sample n with
//! the inputs held (a position that did not change: zero velocity estimate).
//!
//! After the step to t_{n+1} and before the master sets new inputs:
//! - the outputs that do not depend on the inputs (`theta_hat`, `q_d`, `qd_d`, `k_now`,
//!   `index_*`) show their values at t_{n+1} (θ̂_{n+1}, the indices including sample n);
//! - the direct-feedthrough outputs keep their t_n values (τ_n from the positions at t_n).
//!   They are not recomputed with the old positions at t_{n+1}: with a position that seems
//!   to stand still the velocity estimate would be zero and τ meaningless.
//!
//! ## What a Jacobi master sees
//!
//! A Gauss–Seidel master (plants step, their positions are set here, τ is read and set on
//! the plants) gets τ_n computed from the positions at t_n: no delay. A Jacobi master
//! reads τ before it sets the new inputs, so at t_n it gets τ_{n−1}, computed from the
//! positions at t_{n−1}: one sample of delay, as in a real sampled controller whose
//! computation takes one period.
//!
//! # Failures
//!
//! Parameters are checked when set (a single value's domain) and at
//! fmi2ExitInitializationMode (`Config::validate`: the k schedule, the error-index window,
//! the reachability of the desired trajectory); every message names the FMI variable. A
//! sample whose τ is not finite (an unstable loop, a diverged θ̂) is refused — fmi2Discard
//! from fmi2DoStep or from the fmi2SetReal of the inputs — with the time, the joint and the
//! cause; the instance keeps its last good state (and, for a setter, its last good inputs).
//! No output is ever NaN. do_step and values_set allocate nothing unless they fail.
//!
//! # Model Exchange (draft)
//!
//! Not exported yet (the runtime's Model Exchange, `fmi_runtime::me`, runs the plant; the
//! controller's sampled form is not wired to it): [`model_exchange`]
//! declares the controller as a sampled system, the Co-Simulation table plus the fixed
//! parameter `sample_period` (default 0.5 ms), with time events every period and τ
//! constant between them; [`sampled`] is the model-level API a Model Exchange runtime
//! calls. At its events it gives bit for bit the outputs of Co-Simulation steps of
//! `sample_period`. Co-Simulation ignores `sample_period` and samples once per
//! communication step, as above.
//!
//! # Presets
//!
//! The defaults are the chapter 4 simulation, cft-control's `Config::chapter4(robot)`:
//! K_p = diag(1000, 1000, 12000, 12000) (eq. 4.3), K_d = diag(60, 30, 300, 300) (eq. 4.4),
//! Γ of eq. 4.5 (`Gamma` = 0 selects it), law 3.6/3.15 (`law` = 1), joint modes q1
//! Adaptive, q2 ModelBased, q4 and q5 Pd (`joint_mode` = 1, 2, 3, 3), k = 0, the Table 4.1
//! trajectory, backward differences, mutual coupling — except θ̂(0), which is exact by
//! default (`theta_rel_error` = 0). A scenario file sets:
//!
//! | preset | parameter values |
//! |---|---|
//! | §4.1 (`Config::chapter4`) | `theta_rel_error[1]` = `[5]` = `[9]` = 0.5; Fig. 4.1 k: `k_schedule_n` = 6, `k_schedule_t` = 0, 50, 100, 150, 200, 250, `k_schedule_k` = 0, 0.2, 0.4, 0.6, 0.8, 1.0 |
//! | §4.2 | as §4.1 with `k_schedule_n` = 2, `k_schedule_t` = 0, 200, `k_schedule_k` = 0, 0.1 |
//! | §5.3 (`Config::chapter5`) | `Kp` = 2000, 1000, 12000, 12000 (5.12); `Kd` = 10, 30, 300, 300 (5.13); `Gamma` = 0 (5.14, 5.15 = 4.5); `Lambda` = −1 (5.16: 5 for robot 1, 2 for robot 2); `law` = 4 (5.10, 5.11); `theta_rel_error` = 0; `k_schedule_n` = 2, `k_schedule_t` = 0, 600, `k_schedule_k` = 0, 0.1 |
//! | recommendation 6.2 (`Config::recommendation_6_2`) | as §4.1 with `joint_mode` = 1, 1, 1, 1 |
//!
//! The tests check that the defaults and these values reproduce the cft-control presets.

pub mod interface;
pub mod model;
pub mod model_exchange;
pub mod sampled;
mod serial;
pub mod settings;

pub use interface::INTERFACE;
pub use model::{ControllerModel, Phase, Sample, Shown};
pub use sampled::Sampled;
pub use settings::{Settings, SettingsError};

// The fmi2* and fmi3* C functions, only in the build fmu-pack packages (feature `export`,
// see Cargo.toml): the rlib must not define them. One library exports both versions (the
// names do not clash), so the FMI 2.0 and the FMI 3.0 archive carry the same file;
// `export_fmi!` implements the value-reference index once, for both.
#[cfg(feature = "export")]
fmi_runtime::export_fmi!(ControllerModel);
