//! `cft-perf`: what the 2 kHz two-robot co-simulation costs, and where the time goes.
//!
//! The system is the report's (chapter 4): two CFT robots (eq. 2.2, Appendix A, Table B.1),
//! each under the mutual synchronization controller (eqs. 3.2–3.6, 3.15), sampled at 2 kHz.
//! This crate measures it four ways, in one process, so that every comparison is a ratio
//! of one run on one machine:
//!
//! - through FMI with the project's master, `cft_cosim::run::run` ([`run_cosim`]);
//! - through FMI with this crate's loop ([`system::run`] over [`slave::FmiSlave`]), which
//!   makes the same calls as `cft_cosim::run::run` but lets fmi2Instantiate's `loggingOn`
//!   be chosen ([`run_fmi`]);
//! - natively: the same loop over [`slave::NativeSlave`], i.e. `fmu_plant::PlantModel` and
//!   `fmu_controller::ControllerModel` called through the `fmi2_slave::Model` trait in one
//!   process — the same numerics as the FMUs with no C ABI, no runtime checks and no
//!   logging ([`run_native`]);
//! - the dynamics alone: `cft_model::forward_dynamics` against the C code generated from the
//!   symbolic model by `tools/dynamics_codegen.py` ([`csym`]).
//!
//! The criterion benches are in `benches/perf.rs`; long runs (10–1000 s simulated, N
//! robots) in the `cft-perf` binary. Results and commands: `docs/performance.md`.

pub mod csym;
pub mod proto;
pub mod slave;
pub mod system;

use std::path::{Path, PathBuf};

use cft_cosim::scenario::{Scenario, ScenarioError, Setup};
use fmu_controller::ControllerModel;
use fmu_plant::PlantModel;

pub use slave::{FmiSlave, FmuFile, NativeSlave, Participant, SlaveError};
pub use system::{LoopError, LoopOptions, LoopResult, Topology};

/// The workspace root (this crate lives in `<root>/crates/cft-perf`).
pub fn workspace_root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

/// Where the packaged FMUs are: `$CFT_FMU_DIR`, else `<root>/build/fmus`.
pub fn fmu_dir() -> PathBuf {
    std::env::var_os("CFT_FMU_DIR")
        .map(PathBuf::from)
        .unwrap_or_else(|| workspace_root().join("build/fmus"))
}

/// A shipped scenario (`<root>/scenarios/<file>`), cut to `duration` simulated seconds.
pub fn scenario(file: &str, duration: f64) -> Result<Scenario, ScenarioError> {
    Ok(Scenario::from_file(&workspace_root().join("scenarios").join(file))?.shortened(duration))
}

/// The setup of the scenario's first run (its first variant, or the base).
pub fn first_setup(scenario: &Scenario) -> Setup {
    scenario.runs().into_iter().next().map(|(_, s)| s).unwrap_or_default()
}

/// The two packaged FMUs, loaded (and unpacked) once.
pub struct Fmus {
    pub plant: FmuFile,
    pub controller: FmuFile,
}

impl Fmus {
    /// `dir/cft_plant.fmu` and `dir/cft_controller.fmu`.
    pub fn load(dir: &Path) -> Result<Fmus, SlaveError> {
        Ok(Fmus {
            plant: FmuFile::load(&dir.join("cft_plant.fmu"), &fmu_plant::INTERFACE)?,
            controller: FmuFile::load(&dir.join("cft_controller.fmu"), &fmu_controller::INTERFACE)?,
        })
    }
}

/// The loop of [`system::run`] over the models called directly (no FMI).
pub fn run_native(
    scenario: &Scenario,
    setup: &Setup,
    robots: usize,
    topology: Topology,
    options: LoopOptions,
) -> Result<LoopResult, LoopError> {
    let stop = (scenario.duration / scenario.step).round() * scenario.step;
    let (plants, controllers) = system::build(
        robots,
        topology,
        setup,
        stop,
        NativeSlave::<PlantModel>::instantiate,
        NativeSlave::<ControllerModel>::instantiate,
    )?;
    system::run(scenario, topology, plants, controllers, options)
}

/// The loop of [`system::run`] through the packaged FMUs; `logging_on` is fmi2Instantiate's
/// `loggingOn` for every instance (`cft-cosim` passes `true`).
pub fn run_fmi(
    fmus: &Fmus,
    scenario: &Scenario,
    setup: &Setup,
    robots: usize,
    topology: Topology,
    logging_on: bool,
    options: LoopOptions,
) -> Result<LoopResult, LoopError> {
    let stop = (scenario.duration / scenario.step).round() * scenario.step;
    let (plants, controllers) = system::build(
        robots,
        topology,
        setup,
        stop,
        |name| fmus.plant.instantiate(name, logging_on),
        |name| fmus.controller.instantiate(name, logging_on),
    )?;
    system::run(scenario, topology, plants, controllers, options)
}

/// Why a run of the project's master failed.
#[derive(Debug, thiserror::Error)]
pub enum CosimError {
    #[error(transparent)]
    Slave(#[from] cft_cosim::slave::SlaveError),
    #[error(transparent)]
    Run(#[from] cft_cosim::run::RunError),
}

/// The project's FMUs as `cft-cosim` loads them.
pub struct CosimFmus {
    pub plant: cft_cosim::slave::Fmu,
    pub controller: cft_cosim::slave::Fmu,
}

impl CosimFmus {
    pub fn load(dir: &Path) -> Result<CosimFmus, CosimError> {
        Ok(CosimFmus {
            plant: cft_cosim::slave::Fmu::load(&dir.join("cft_plant.fmu"))?,
            controller: cft_cosim::slave::Fmu::load(&dir.join("cft_controller.fmu"))?,
        })
    }
}

/// One run of `cft_cosim::run::run` (the project's master, two robots), as a [`LoopResult`].
pub fn run_cosim(
    fmus: &CosimFmus,
    scenario: &Scenario,
    setup: &Setup,
) -> Result<LoopResult, CosimError> {
    let cpu = thread_cpu_seconds();
    let r = cft_cosim::run::run(
        scenario,
        "perf",
        setup,
        &fmus.plant,
        &fmus.controller,
        &mut |_, _| {},
    )?;
    let cpu_seconds = thread_cpu_seconds() - cpu;
    Ok(LoopResult {
        wall_seconds: r.wall_seconds,
        cpu_seconds,
        steps: r.steps,
        simulated: r.steps as f64 * scenario.step,
        rows: r.rows,
        index_sums: vec![],
        rhs_evaluations: None,
    })
}

/// `struct timespec` of `<time.h>` on 64-bit Linux.
#[repr(C)]
struct Timespec {
    tv_sec: i64,
    tv_nsec: i64,
}

/// `CLOCK_THREAD_CPUTIME_ID` of `<time.h>` (Linux).
const CLOCK_THREAD_CPUTIME_ID: i32 = 3;

unsafe extern "C" {
    fn clock_gettime(clock: i32, tp: *mut Timespec) -> i32;
}

/// CPU seconds the calling thread has run so far (`clock_gettime(CLOCK_THREAD_CPUTIME_ID)`).
///
/// On a machine shared with other jobs, wall time also counts the time the thread waited
/// for a core; CPU time does not, so ratios of CPU times are the steadier measure.
pub fn thread_cpu_seconds() -> f64 {
    let mut ts = Timespec { tv_sec: 0, tv_nsec: 0 };
    // SAFETY: clock_gettime writes one `struct timespec` (two 64-bit fields on x86_64 and
    // aarch64 Linux, as `Timespec` is laid out) to the pointer, which points to a live local.
    let status = unsafe { clock_gettime(CLOCK_THREAD_CPUTIME_ID, &mut ts) };
    if status == 0 { ts.tv_sec as f64 + 1e-9 * ts.tv_nsec as f64 } else { f64::NAN }
}

/// The largest absolute difference between the last recorded rows of two runs (0 when the
/// two runs computed the same numbers).
pub fn last_row_difference(a: &LoopResult, b: &LoopResult) -> f64 {
    match (a.rows.last(), b.rows.last()) {
        (Some(x), Some(y)) if x.len() == y.len() => {
            x.iter().zip(y).map(|(u, v)| (u - v).abs()).fold(0.0, f64::max)
        }
        _ => f64::INFINITY,
    }
}

/// The median of a non-empty sample (NaN if empty).
pub fn median(values: &[f64]) -> f64 {
    let mut v = values.to_vec();
    v.sort_by(f64::total_cmp);
    match v.len() {
        0 => f64::NAN,
        n if n % 2 == 1 => v[n / 2],
        n => 0.5 * (v[n / 2 - 1] + v[n / 2]),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn median_of_odd_and_even_samples() {
        assert_eq!(median(&[3.0, 1.0, 2.0]), 2.0);
        assert_eq!(median(&[4.0, 1.0, 3.0, 2.0]), 2.5);
        assert!(median(&[]).is_nan());
    }

    #[test]
    fn thread_cpu_time_advances_with_work() {
        let before = thread_cpu_seconds();
        let mut x = 0.0f64;
        for k in 0..2_000_000 {
            x = std::hint::black_box(x + f64::from(k).sqrt());
        }
        assert!(x > 0.0);
        assert!(thread_cpu_seconds() > before);
    }

    #[test]
    fn two_robot_native_loop_is_the_same_in_both_topologies_and_moves_the_robots() {
        let sc = scenario("b-adaptation.toml", 0.05).expect("scenario b parses");
        let setup = first_setup(&sc);
        let ring =
            run_native(&sc, &setup, 2, Topology::Ring, LoopOptions::default()).expect("runs");
        let all =
            run_native(&sc, &setup, 2, Topology::AllToAll, LoopOptions::default()).expect("runs");
        assert_eq!(ring.rows, all.rows);
        assert_eq!(ring.steps, 100);
        let (first, last) = (&ring.rows[0], ring.rows.last().expect("rows"));
        assert!(first.iter().zip(last).skip(1).any(|(a, b)| a != b), "the state changed");
    }

    #[test]
    fn counted_rhs_evaluations_are_at_least_the_new_stages_of_one_internal_step() {
        // The plant's default pair evaluates at least its new stages once per step.
        let per_step = u64::from(fmu_plant::interface::DEFAULT_INTEGRATOR.new_stages_per_step());
        let sc = scenario("b-adaptation.toml", 0.05).expect("scenario b parses");
        let r = run_native(
            &sc,
            &first_setup(&sc),
            2,
            Topology::Ring,
            LoopOptions { count_evaluations: true },
        )
        .expect("runs");
        let evaluations = r.rhs_evaluations.expect("counted");
        assert!(
            evaluations >= per_step * 2 * r.steps as u64,
            "{evaluations} for {} steps",
            r.steps
        );
    }
}
