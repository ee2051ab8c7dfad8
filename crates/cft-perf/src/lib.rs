//! `cft-perf`: what the 2 kHz co-simulation of N robots costs, and where the time goes.
//!
//! The system is the report's (chapter 4): CFT robots (eq. 2.2, Appendix A, Table B.1),
//! each under the mutual synchronization controller (eqs. 3.2–3.6, 3.15), sampled at 2 kHz,
//! coupled by the master's one loop, `cft_cosim::run::run_with`. This crate drives that loop
//! four ways, in one process, so that every comparison is a ratio of one run on one machine:
//!
//! - as the `cft-cosim` binary does: the packaged FMUs, with the CSV streamed to a file
//!   ([`run_cosim`]);
//! - through the packaged FMUs (`cft_cosim::fmi2`) in memory, with fmi2Instantiate's
//!   `loggingOn` chosen ([`run_fmi`]);
//! - natively: the same loop over [`native::Native`], i.e. `fmu_plant::PlantModel` and
//!   `fmu_controller::ControllerModel` called through the `fmi_runtime::Model` trait in one
//!   process — the same numerics as the FMUs with no C ABI, no runtime checks and no
//!   logging ([`run_native`]), also with the CSV streamed as the binary streams it
//!   ([`run_native_csv`], the native loop to hold the binary's path against);
//! - the dynamics alone: `cft_model::forward_dynamics` against the C code generated from the
//!   symbolic model by `tools/dynamics_codegen.py` ([`csym`]).
//!
//! The criterion benches are in `benches/perf.rs`; long runs (10–1000 s simulated, N
//! robots) in the `cft-perf` binary. Results and commands: `docs/performance.md`.

pub mod csym;
pub mod native;
pub mod proto;

use std::path::{Path, PathBuf};

pub use cft_cosim::Topology;
use cft_cosim::participant::{Component, SlaveError};
use cft_cosim::run::{Options, RunError, RunResult};
use cft_cosim::scenario::{Scenario, ScenarioError, Setup};
use cft_cosim::slave::{Fmu, Slave};
use fmu_controller::ControllerModel;
use fmu_plant::PlantModel;
use native::Native;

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

/// Options of one loop run beyond the scenario.
#[derive(Clone, Copy, Debug, Default)]
pub struct LoopOptions {
    /// Read every plant's `rhs_evaluations` after every step (extra calls: not for timing).
    pub count_evaluations: bool,
}

/// What one loop run produced.
#[derive(Clone, Debug)]
pub struct LoopResult {
    /// Wall-clock seconds of the stepping loop only.
    pub wall_seconds: f64,
    /// CPU seconds of the stepping loop ([`thread_cpu_seconds`]).
    pub cpu_seconds: f64,
    pub steps: usize,
    /// Simulated seconds.
    pub simulated: f64,
    /// Recorded rows `[t, plant outputs..., controller outputs...]`.
    pub rows: Vec<Vec<f64>>,
    /// Right-hand-side evaluations of all plants together, if they were counted.
    pub rhs_evaluations: Option<u64>,
}

impl LoopResult {
    fn from_run(r: RunResult, step: f64) -> LoopResult {
        LoopResult {
            wall_seconds: r.wall_seconds,
            cpu_seconds: r.cpu_seconds.unwrap_or(f64::NAN),
            steps: r.steps,
            simulated: r.steps as f64 * step,
            rows: r.rows,
            rhs_evaluations: r.counted,
        }
    }

    /// Simulated seconds per wall second.
    pub fn real_time_factor(&self) -> f64 {
        self.simulated / self.wall_seconds
    }

    /// Simulated seconds per CPU second.
    pub fn cpu_real_time_factor(&self) -> f64 {
        self.simulated / self.cpu_seconds
    }

    /// CPU seconds per simulated second.
    pub fn cost_per_simulated_second(&self) -> f64 {
        self.cpu_seconds / self.simulated
    }
}

/// The master's loop over `setup`.
fn drive<P: Component, C: Component>(
    scenario: &Scenario,
    setup: &Setup,
    plant: &P,
    controller: &C,
    options: LoopOptions,
    csv: Option<&Path>,
) -> Result<LoopResult, RunError> {
    let options = Options {
        cpu_clock: Some(thread_cpu_seconds),
        plant_counter: options.count_evaluations.then_some("rhs_evaluations"),
        csv,
        ..Options::default()
    };
    let r = cft_cosim::run::run_with(scenario, "perf", setup, plant, controller, options)?;
    Ok(LoopResult::from_run(r, scenario.step))
}

/// The master's loop over the models called directly (no FMI), with `robots` robots of
/// `setup` (robot i with the start values of robot i mod its robots) in `topology`.
pub fn run_native(
    scenario: &Scenario,
    setup: &Setup,
    robots: usize,
    topology: Topology,
    options: LoopOptions,
) -> Result<LoopResult, RunError> {
    let (plant, controller) = (Native::<PlantModel>::new(), Native::<ControllerModel>::new());
    let setup = setup.resized(robots, topology);
    drive(scenario, &setup, &plant, &controller, options, None)
}

/// [`run_native`] for the report's two robots with the CSV streamed to a file as
/// [`run_cosim`] streams it: the same work as the binary's path but for FMI.
pub fn run_native_csv(scenario: &Scenario, setup: &Setup) -> Result<LoopResult, CosimError> {
    let (plant, controller) = (Native::<PlantModel>::new(), Native::<ControllerModel>::new());
    with_csv(|csv| drive(scenario, setup, &plant, &controller, LoopOptions::default(), Some(csv)))
}

/// `run(path)` with `path` a `signals.csv` in a temporary folder, removed afterwards.
fn with_csv(
    run: impl FnOnce(&Path) -> Result<LoopResult, RunError>,
) -> Result<LoopResult, CosimError> {
    let dir = std::env::temp_dir().join(format!(
        "cft-perf-{}-{:?}",
        std::process::id(),
        std::thread::current().id()
    ));
    std::fs::create_dir_all(&dir).map_err(CosimError::Temp)?;
    let r = run(&dir.join("signals.csv"));
    let _ = std::fs::remove_dir_all(&dir);
    Ok(r?)
}

/// The two packaged FMUs, loaded (and unpacked) once.
pub struct Fmus {
    pub plant: Fmu,
    pub controller: Fmu,
}

impl Fmus {
    /// `dir/cft_plant.fmu` and `dir/cft_controller.fmu`.
    pub fn load(dir: &Path) -> Result<Fmus, SlaveError> {
        Ok(Fmus {
            plant: Fmu::load(&dir.join("cft_plant.fmu"))?,
            controller: Fmu::load(&dir.join("cft_controller.fmu"))?,
        })
    }
}

/// An FMU whose instances get fmi2Instantiate's `loggingOn` = `on`.
struct Logging<'f> {
    fmu: &'f Fmu,
    on: bool,
}

impl Component for Logging<'_> {
    type Instance<'a>
        = Slave<'a>
    where
        Self: 'a;

    fn instantiate(&self, name: &str) -> Result<Slave<'_>, SlaveError> {
        self.fmu.instantiate_with_logging(name, self.on)
    }

    fn real_outputs(&self) -> Vec<String> {
        self.fmu.real_outputs()
    }

    fn kind_of(&self, name: &str) -> Option<cft_cosim::Kind> {
        self.fmu.kind_of(name)
    }
}

/// The master's loop through the packaged FMUs, in memory, with `robots` robots of `setup`
/// in `topology` (as [`run_native`]); `logging_on` is
/// fmi2Instantiate's `loggingOn` for every instance (`cft-cosim` passes `false`).
pub fn run_fmi(
    fmus: &Fmus,
    scenario: &Scenario,
    setup: &Setup,
    robots: usize,
    topology: Topology,
    logging_on: bool,
    options: LoopOptions,
) -> Result<LoopResult, RunError> {
    let plant = Logging { fmu: &fmus.plant, on: logging_on };
    let controller = Logging { fmu: &fmus.controller, on: logging_on };
    let setup = setup.resized(robots, topology);
    drive(scenario, &setup, &plant, &controller, options, None)
}

/// Why a run as the `cft-cosim` binary makes it failed.
#[derive(Debug, thiserror::Error)]
pub enum CosimError {
    #[error(transparent)]
    Run(#[from] RunError),
    #[error("cannot create a temporary folder for the CSV: {0}")]
    Temp(std::io::Error),
}

/// One run of the report's two robots as the `cft-cosim` binary makes it: the packaged
/// FMUs (loggingOn false), the CSV streamed to a file (in a temporary folder, removed).
pub fn run_cosim(
    fmus: &Fmus,
    scenario: &Scenario,
    setup: &Setup,
) -> Result<LoopResult, CosimError> {
    with_csv(|csv| {
        drive(scenario, setup, &fmus.plant, &fmus.controller, LoopOptions::default(), Some(csv))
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
        let chain =
            run_native(&sc, &setup, 2, Topology::Chain, LoopOptions::default()).expect("runs");
        assert_eq!(ring.rows, chain.rows);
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
