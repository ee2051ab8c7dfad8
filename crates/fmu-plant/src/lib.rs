//! `fmu-plant`: one CFT robot as an FMI 2.0 and FMI 3.0 Co-Simulation FMU (model identifier
//! `cft_plant`).
//!
//! The plant is eq. 2.2, `M(q) q̈ + C(q, q̇) q̇ + g(q) + f(q̇) = τ`, with M, C, g, f of
//! Appendix A and the parameters of Table B.1 (both from `cft-model`), a reflected rotor
//! inertia ("armature") on the diagonal of M, the tool coordinates of eq. 4.1 and the
//! Table 4.1 start. Inside every communication step it is integrated by an error-controlled
//! embedded Runge–Kutta pair ([`integrator`]: Bogacki–Shampine 3(2) by default, Dormand–Prince
//! 5(4) on request); `q_meas` is the encoder reading of §2.1
//! ([`encoder`]). The variable table is [`INTERFACE`]; the FMI functions come from
//! `fmi_runtime::export_fmi!` (feature `export`: the fmi2* and fmi3* functions in one library).
//!
//! Modules: [`interface`] (variable table, defaults), [`ode`] (the plant as an ODE with
//! exact derivatives and event indicators, for Model Exchange), [`plant`] (the [`Model`](fmi_runtime::Model)
//! implementation and the right-hand side), [`integrator`], [`encoder`], `serial` (FMU-state
//! bytes).

pub mod encoder;
pub mod integrator;
pub mod interface;
pub mod model_exchange;
pub mod ode;
pub mod plant;
mod serial;

pub use interface::INTERFACE;
pub use plant::{OdeError, PlantModel, State};

// The fmi2* and fmi3* C functions, only in the build fmu-pack packages (feature `export`,
// see Cargo.toml): the rlib must not define them. One library exports both versions (the
// names do not clash), so the FMI 2.0 and the FMI 3.0 archive carry the same file;
// `export_fmi!` implements the value-reference index once, for both.
#[cfg(feature = "export")]
fmi_runtime::export_fmi!(PlantModel);
