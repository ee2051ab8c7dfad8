//! The co-simulation loop: N plants and N controllers, Gauss–Seidel at a fixed step.
//!
//! At each communication point t_n the master
//! 1. reads each plant's measured position `q_meas` (the plant's state at t_n),
//! 2. gives controller i its robot's position as `q` and the MEAN of its neighbours'
//!    positions as `q_other` (one set of 8 values; `n_neighbours` = their number is set at
//!    start), so that the controller's coupling Σ_{j ∈ N_i} (q_i − q_j) of eq. 4.6 is
//!    n_neighbours · (q_i − q_other),
//! 3. reads each controller's `tau` — a direct-feedthrough output computed from the
//!    positions at t_n (the controller FMU declares that dependency) — and sets it on its
//!    plant, to be held over [t_n, t_n + h),
//! 4. if the scenario has windows, reads `e`, `e_sync`, `s` of the index joint from every
//!    controller and accumulates their squares (eq. 4.7),
//! 5. every `record_every` samples (and at the end), reads every Real output of every
//!    instance into a row,
//! 6. steps the plants, then the controllers, from t_n to t_n + h.
//!
//! So τ over [t_n, t_n + h) is computed from the positions at t_n with no extra delay, as on
//! the report's dSPACE system at 2 kHz. Time is t_n = n·h (no accumulated drift). For two
//! robots this is, call for call, the report's pair: each robot's only neighbour is the
//! other, and the mean of one position is that position, bit for bit.
//!
//! Error indices (eq. 4.7), (1/(t2 − t1)) ∫ e(τ)² dτ, are accumulated at every sample by the
//! workspace's one definition of them, `cft_control::error_index`: each sample t_n held over
//! [t_n, t_n + h) and integrated exactly over the window (a window edge between two sample
//! times cuts the sample's interval), divided by the time covered. They are kept for one
//! joint (the scenario's `index_joint`; the report's tables are for q1), per robot: e_ii (its
//! tracking error), e_sync,i, s_i, and d_i = q_i − q̄, the distance of its position from the
//! mean position of all robots (which, unlike e_sync, does not depend on the topology). The
//! last time point t_N (the end of the run) is no sample of any window: nothing is held after
//! it.
//!
//! The loop is generic over [`Component`] and [`Participant`]: FMUs of any FMI version or
//! models linked into the process run through the same code.

use std::path::Path;
use std::sync::atomic::{AtomicBool, Ordering};

use cft_control::error_index::{self, SquareSums};

use crate::declared::Declared;
use crate::model_description::{Causality, Variable};
use crate::participant::{Component, Kind, Participant, SlaveError, StartValue};
use crate::record::{CsvWriter, IoError, Recorder};
use crate::scenario::{NOISE_SEED, Params, Scenario, Setup, Window, shortened};

/// The signals of the report's two-robot error tables, in this order: e11 = q1 − q_d of
/// robot 1, e22 = q2 − q_d of robot 2, e21 = q2 − q1 (robot 2's e_sync), s1, s2 (eqs.
/// 3.3–3.5).
pub const INDEX_SIGNALS: [&str; 5] = ["e11", "e22", "e21", "s1", "s2"];

/// The per-robot index signals, in the order of [`RobotIndices`].
pub const ROBOT_SIGNALS: [&str; 4] = ["e_ii", "e_sync,i", "s_i", "q_i − q̄"];

/// Error indices of robot i over one window: e_ii, e_sync,i, s_i, q_i − q̄ (see the module
/// documentation).
pub type RobotIndices = [f64; 4];

/// Error indices of one window.
#[derive(Clone, Debug, PartialEq)]
pub struct WindowIndices {
    /// The window (cut at the time reached, for an interrupted run).
    pub window: Window,
    /// In the order of [`INDEX_SIGNALS`], from robots 1 and 2 (NaN with one robot).
    pub values: [f64; 5],
    /// Per robot.
    pub robots: Vec<RobotIndices>,
}

/// What one run produced.
pub struct RunResult {
    pub name: String,
    /// `instance.variable` for every recorded Real output, after `time`: every plant's
    /// outputs (plant1, plant2, …), then every controller's.
    pub columns: Vec<String>,
    /// Recorded samples, each `[time, columns...]`: every `record_every`-th and the last,
    /// thinned evenly if there are more than fit in memory (see [`crate::record`]; the CSV
    /// has them all). The last recorded row is always here.
    pub rows: Vec<Vec<f64>>,
    /// Rows written to the CSV (all recorded rows).
    pub recorded: u64,
    pub indices: Vec<WindowIndices>,
    /// Wall-clock seconds the stepping loop took.
    pub wall_seconds: f64,
    /// CPU seconds of the stepping loop, if [`Options::cpu_clock`] was given.
    pub cpu_seconds: Option<f64>,
    /// Communication steps made.
    pub steps: usize,
    /// The number of robots.
    pub robots: usize,
    /// The sum over all plants and steps of the counted Integer output, if
    /// [`Options::plant_counter`] was given.
    pub counted: Option<u64>,
}

impl RunResult {
    /// The recorded series of a column, if it exists.
    pub fn column(&self, name: &str) -> Option<Vec<f64>> {
        let i = self.columns.iter().position(|c| c == name)?;
        Some(self.rows.iter().map(|r| r[i + 1]).collect())
    }

    pub fn time(&self) -> Vec<f64> {
        self.rows.iter().map(|r| r[0]).collect()
    }

    /// Simulated time of the last recorded row.
    pub fn reached(&self) -> f64 {
        self.rows.last().map_or(0.0, |r| r[0])
    }

    /// Writes the kept rows as CSV (the CLI streams the CSV while running instead).
    pub fn write_csv(&self, path: &Path) -> Result<(), IoError> {
        let mut w = CsvWriter::create(path, &self.columns)?;
        for r in &self.rows {
            w.write_row(r)?;
        }
        w.finish()
    }
}

impl std::fmt::Debug for RunResult {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("RunResult")
            .field("name", &self.name)
            .field("columns", &self.columns.len())
            .field("rows", &self.rows.len())
            .field("steps", &self.steps)
            .finish_non_exhaustive()
    }
}

#[derive(Debug, thiserror::Error)]
pub enum RunError {
    /// Before the first step (instantiation, start values, initialization).
    #[error(transparent)]
    Slave(#[from] SlaveError),
    /// A call failed during the stepping loop. `partial` holds the rows recorded before `t`
    /// (every `record_every`-th communication point, as in a successful run; no row is added
    /// at `t`, where the instances stepped before the failing one are already at t + h), so
    /// that the run that failed can still be looked at; its `indices` are empty.
    #[error("at t = {t:.6} s: {source}")]
    Step { t: f64, source: SlaveError, partial: Box<RunResult> },
    /// The stop flag was raised (SIGINT, SIGTERM): `partial` holds the rows up to `t` and the
    /// indices of the windows begun, over the part of them that was run.
    #[error("interrupted at t = {t:.6} s")]
    Interrupted { t: f64, partial: Box<RunResult> },
    /// Writing the CSV failed; `partial` is what was recorded.
    #[error("at t = {t:.6} s: {source}")]
    Io { t: f64, source: IoError, partial: Option<Box<RunResult>> },
    #[error("{what}")]
    Setup { what: String },
}

impl RunError {
    /// What the run recorded before it stopped, if it got so far.
    pub fn partial(&self) -> Option<&RunResult> {
        match self {
            RunError::Step { partial, .. } | RunError::Interrupted { partial, .. } => Some(partial),
            RunError::Io { partial, .. } => partial.as_deref(),
            _ => None,
        }
    }
}

/// Progress callback: (simulated time, duration).
pub type Progress<'a> = &'a mut dyn FnMut(f64, f64);

/// How a run is driven, beyond its scenario and setup.
#[derive(Default)]
pub struct Options<'a> {
    /// Called every 2000 steps with (t, stop time).
    pub progress: Option<Progress<'a>>,
    /// Checked before every step; when it is raised the run ends with
    /// [`RunError::Interrupted`].
    pub stop: Option<&'a AtomicBool>,
    /// Stream every recorded row to this CSV file.
    pub csv: Option<&'a Path>,
    /// A CPU clock (seconds) to time the stepping loop with (e.g. the thread's CPU time).
    pub cpu_clock: Option<fn() -> f64>,
    /// An Integer output of the plant to read after every step and sum over all plants
    /// (e.g. `rhs_evaluations`; extra calls, so not for timing).
    pub plant_counter: Option<&'a str>,
    /// Pace the communication points to the wall clock (`--realtime`, [`crate::realtime`]):
    /// the loop waits for each point's deadline before it reads the plants.
    pub pace: Option<&'a mut crate::realtime::Pacer>,
}

fn four(base: &str) -> Vec<String> {
    (1..=4).map(|i| format!("{base}[{i}]")).collect()
}

/// Instance name of robot i's plant (0-based i): `plant{i+1}`.
pub fn plant_name(i: usize) -> String {
    format!("plant{}", i + 1)
}

/// Instance name of robot i's controller (0-based i): `controller{i+1}`.
pub fn controller_name(i: usize) -> String {
    format!("controller{}", i + 1)
}

fn configure<P: Participant>(
    p: &mut P,
    params: &Params,
    extra: &[(&str, i64)],
    stop: f64,
) -> Result<(), SlaveError> {
    for (name, value) in extra {
        p.set_start(name, &toml::Value::Integer(*value))?;
    }
    for (name, value) in params {
        p.set_start(name, value)?;
    }
    p.setup(stop)?;
    p.enter_initialization()
}

/// The start values the master gives plant i (0-based) itself, before the scenario's: its
/// own noise seed, i + 1, unless the scenario sets one (see [`crate::scenario`]), and only
/// if the plant has an Integer `noise_seed`.
fn plant_extras<P: Component>(plant: &P, i: usize, params: &Params) -> Option<(&'static str, i64)> {
    let own = !params.contains_key(NOISE_SEED) && plant.kind_of(NOISE_SEED) == Some(Kind::Integer);
    own.then_some((NOISE_SEED, i as i64 + 1))
}

/// Why a scenario's setup may not run: every problem found, one line each (`run: instance:
/// what`).
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[error("{}", .problems.join("\n"))]
pub struct Refused {
    pub problems: Vec<String>,
}

/// The one check of what a scenario sets, before anything runs: `cft-cosim check` and
/// `cft-cosim run` (which exits 2 on a refusal, before it writes anything) both call it, on
/// the resolved setups of the runs (after `--duration` and any other change of values).
///
/// First every start value of every instance against what the FMU declares
/// ([`check_start_values`], all problems at once). If they all pass, every run is started as
/// [`run_with`] starts it — its instances made, given their start values and initialized,
/// inputs and all — and then terminated without a step ([`preflight`]): what only the FMU
/// can judge (rules that involve several values, such as increasing k-schedule breakpoints
/// or a reachable trajectory) is judged by the FMU, through the calls a run makes.
pub fn check_runs<P: Component, C: Component>(
    scenario: &Scenario,
    runs: &[(String, Setup)],
    plant: (&P, &Declared<'_>),
    controller: (&C, &Declared<'_>),
) -> Result<(), Refused> {
    let mut problems: Vec<String> = runs
        .iter()
        .flat_map(|(name, setup)| check_start_values(name, setup, plant.1, controller.1))
        .collect();
    if problems.is_empty() {
        for (name, setup) in runs {
            if let Err(e) = preflight(scenario, name, setup, plant.0, controller.0) {
                problems.push(start_refusal(name, &e));
            }
        }
    }
    if problems.is_empty() { Ok(()) } else { Err(Refused { problems }) }
}

/// Whether `value` may be the start value of `var`, by the FMU's declarations (`Err`: why
/// not). A scenario sets parameters (not calculated ones) and inputs, of a variability that
/// is not `constant` (FMI 2.0 §2.2.7, FMI 3.0 §2.4.7.4: only those may be set before
/// initialization), with a value of the variable's type, finite if it is a Real, within its
/// declared `[min, max]`.
pub fn check_start_value(var: &Variable, value: &toml::Value) -> Result<(), String> {
    use Causality as C;
    let settable = matches!(var.causality, C::Parameter | C::StructuralParameter | C::Input);
    if !settable || var.variability == "constant" {
        let what = match (var.causality, var.variability.as_str()) {
            (_, "constant") => "a constant".to_string(),
            (C::CalculatedParameter, _) => {
                "a calculated parameter (the FMU computes it from the others)".to_string()
            }
            (C::Output, _) => "an output (the FMU computes it)".to_string(),
            (C::Independent, _) => "the independent variable (time)".to_string(),
            (c, _) => format!("a {} variable", c.as_str()),
        };
        return Err(format!("is {what}: a scenario sets only parameters and inputs"));
    }
    let Some(kind) = var.kind() else {
        return Err(format!("is of type {}, which this master cannot set", var.element));
    };
    let Some(start) = StartValue::convert(kind, value) else {
        return Err(format!("is {kind:?}, the scenario gives {}", quoted_value(value)));
    };
    let x = match start {
        StartValue::Real(x) if !x.is_finite() => {
            return Err(format!("= {x} is not a finite number"));
        }
        StartValue::Real(x) => x,
        StartValue::Integer(i) => f64::from(i),
        StartValue::Boolean(_) | StartValue::String(_) => return Ok(()),
    };
    let shown = quoted_value(value);
    if let Some(min) = var.min
        && x < min
    {
        return Err(format!("= {shown} is below its declared min {min}"));
    }
    if let Some(max) = var.max
        && x > max
    {
        return Err(format!("= {shown} is above its declared max {max}"));
    }
    Ok(())
}

/// A scenario value for a message: as TOML writes it, escaped and shortened.
fn quoted_value(value: &toml::Value) -> String {
    shortened(&value.to_string()).into_owned()
}

/// Every start value of `setup` checked against what the two FMUs declare
/// ([`check_start_value`]), all problems at once; nothing is instantiated.
pub fn check_start_values(
    run: &str,
    setup: &Setup,
    plant: &Declared<'_>,
    controller: &Declared<'_>,
) -> Vec<String> {
    let mut problems = vec![];
    let run = shortened(run);
    let mut check = |instance: String, params: &Params, declared: &Declared<'_>| {
        for (name, value) in params {
            let shown = shortened(name);
            match declared.get(name) {
                None => problems.push(format!("{run}: {instance}: no variable named \"{shown}\"")),
                Some(var) => {
                    if let Err(why) = check_start_value(var, value) {
                        problems.push(format!("{run}: {instance}: {shown} {why}"));
                    }
                }
            }
        }
    };
    for (i, r) in setup.robots.iter().enumerate() {
        check(plant_name(i), &r.plant, plant);
        check(controller_name(i), &r.controller, controller);
    }
    problems
}

/// Starts one run of `setup` exactly as [`run_with`] does — instances made, start values set,
/// initialized with the plants' initial positions as the controllers' inputs — and
/// terminates it without a step. `Ok` if an FMU accepts every call of that.
pub fn preflight<P: Component, C: Component>(
    scenario: &Scenario,
    name: &str,
    setup: &Setup,
    plant: &P,
    controller: &C,
) -> Result<(), RunError> {
    let mut started = start(scenario, name, setup, plant, controller, None)?;
    for p in &mut started.plants {
        p.terminate()?;
    }
    for c in &mut started.controllers {
        c.terminate()?;
    }
    Ok(())
}

/// Run one setup of a scenario with the two FMUs, in memory (no CSV, no stop flag).
pub fn run<P: Component, C: Component>(
    scenario: &Scenario,
    name: &str,
    setup: &Setup,
    plant: &P,
    controller: &C,
    progress: Progress<'_>,
) -> Result<RunResult, RunError> {
    run_with(
        scenario,
        name,
        setup,
        plant,
        controller,
        Options { progress: Some(progress), ..Options::default() },
    )
}

/// The value references the loop uses, resolved once.
struct Vrs {
    q_meas: Vec<u32>,
    plant_tau: Vec<u32>,
    controller_in: Vec<u32>,
    controller_tau: Vec<u32>,
    index: Vec<u32>,
    plant_out: Vec<u32>,
    controller_out: Vec<u32>,
    counter: Option<u32>,
}

/// A run's instances, initialized: what [`start`] makes.
struct Started<'a, P: Component + 'a, C: Component + 'a> {
    plants: Vec<P::Instance<'a>>,
    controllers: Vec<C::Instance<'a>>,
    vrs: Vrs,
    neighbours: Vec<Vec<usize>>,
    /// The plants' positions at t = 0.
    q: Vec<[f64; 4]>,
}

/// Sets controller `c`'s inputs for robot `i`: its own position `q[i]` and, as `q_other`,
/// the mean of its neighbours' positions (the robot's own when it has none; the controller
/// then ignores it). Summed from the first neighbour, so that one neighbour's mean is its
/// position exactly.
#[inline]
fn set_inputs<I: Participant>(
    c: &mut I,
    vrs: &[u32],
    neighbours: &[usize],
    i: usize,
    q: &[[f64; 4]],
    inputs: &mut [f64; 8],
) -> Result<(), SlaveError> {
    inputs[..4].copy_from_slice(&q[i]);
    let mut mean = q[i];
    if let Some((&first, rest)) = neighbours.split_first() {
        mean = q[first];
        for &k in rest {
            for (m, x) in mean.iter_mut().zip(&q[k]) {
                *m += x;
            }
        }
        if !rest.is_empty() {
            let w = 1.0 / neighbours.len() as f64;
            for m in &mut mean {
                *m *= w;
            }
        }
    }
    inputs[4..].copy_from_slice(&mean);
    c.set_real(vrs, inputs)
}

/// Instantiates, configures and initializes the instances of one run: everything before
/// the first communication point.
fn start<'a, P: Component, C: Component>(
    scenario: &Scenario,
    name: &str,
    setup: &Setup,
    plant: &'a P,
    controller: &'a C,
    counter: Option<&str>,
) -> Result<Started<'a, P, C>, RunError> {
    let n = setup.robots.len();
    if n == 0 {
        return Err(RunError::Setup { what: format!("{name}: a run needs at least one robot") });
    }
    let h = scenario.step;
    let steps = (scenario.duration / h).round() as usize;
    let stop = steps as f64 * h;
    let neighbours: Vec<Vec<usize>> = (0..n).map(|i| setup.topology.neighbours(n, i)).collect();

    let mut plants = Vec::with_capacity(n);
    let mut controllers = Vec::with_capacity(n);
    for (i, robot) in setup.robots.iter().enumerate() {
        let mut p = plant.instantiate(&plant_name(i))?;
        let extras: Vec<(&str, i64)> = plant_extras(plant, i, &robot.plant).into_iter().collect();
        configure(&mut p, &robot.plant, &extras, stop)?;
        plants.push(p);
    }
    for (i, robot) in setup.robots.iter().enumerate() {
        let mut c = controller.instantiate(&controller_name(i))?;
        let count = neighbours[i].len() as i64;
        configure(&mut c, &robot.controller, &[("n_neighbours", count)], stop)?;
        controllers.push(c);
    }

    let j = scenario.index_joint;
    let (p0, c0) = (&plants[0], &controllers[0]);
    let vrs = Vrs {
        q_meas: p0.real_vrs(&four("q_meas"))?,
        plant_tau: p0.real_vrs(&four("tau"))?,
        controller_in: [c0.real_vrs(&four("q"))?, c0.real_vrs(&four("q_other"))?].concat(),
        controller_tau: c0.real_vrs(&four("tau"))?,
        index: c0.real_vrs(&[format!("e[{j}]"), format!("e_sync[{j}]"), format!("s[{j}]")])?,
        plant_out: p0.real_vrs(&plant.real_outputs())?,
        controller_out: c0.real_vrs(&controller.real_outputs())?,
        counter: match counter {
            Some(c) => Some(p0.vr_of(Kind::Integer, c)?),
            None => None,
        },
    };

    // Inputs must be valid before initialization ends: give the controllers the plants'
    // initial positions (the plants' outputs are available in initialization mode).
    let mut q = vec![[0.0f64; 4]; n];
    let mut inputs = [0.0; 8];
    for p in &mut plants {
        p.exit_initialization()?;
    }
    for (i, p) in plants.iter_mut().enumerate() {
        p.get_real(&vrs.q_meas, &mut q[i])?;
    }
    for (i, c) in controllers.iter_mut().enumerate() {
        set_inputs(c, &vrs.controller_in, &neighbours[i], i, &q, &mut inputs)?;
    }
    for c in &mut controllers {
        c.exit_initialization()?;
    }
    Ok(Started { plants, controllers, vrs, neighbours, q })
}

/// A run started by [`start_run`]: its instances made, given their start values and
/// initialized, ready for [`run_started`]. (Not `Send`: it runs on the thread that started
/// it.)
pub struct StartedRun<'a, P: Component + 'a, C: Component + 'a>(Started<'a, P, C>);

impl<P: Component, C: Component> StartedRun<'_, P, C> {
    /// Ends the run without a step, as [`preflight`] does.
    pub fn terminate(self) -> Result<(), RunError> {
        let mut started = self.0;
        for p in &mut started.plants {
            p.terminate()?;
        }
        for c in &mut started.controllers {
            c.terminate()?;
        }
        Ok(())
    }
}

/// Starts one run as [`run_with`] does (what [`preflight`] checks), to be run by
/// [`run_started`] (so that a run checked by starting it is not started twice). `counter` is
/// [`Options::plant_counter`] of the run.
pub fn start_run<'a, P: Component, C: Component>(
    scenario: &Scenario,
    name: &str,
    setup: &Setup,
    plant: &'a P,
    controller: &'a C,
    counter: Option<&str>,
) -> Result<StartedRun<'a, P, C>, RunError> {
    start(scenario, name, setup, plant, controller, counter).map(StartedRun)
}

/// The refusal line of [`check_runs`] for a run that cannot be started.
pub fn start_refusal(name: &str, e: &RunError) -> String {
    format!("{}: {e}", shortened(name))
}

/// Run one setup of a scenario (see the module documentation).
pub fn run_with<P: Component, C: Component>(
    scenario: &Scenario,
    name: &str,
    setup: &Setup,
    plant: &P,
    controller: &C,
    options: Options<'_>,
) -> Result<RunResult, RunError> {
    let started = start_run(scenario, name, setup, plant, controller, options.plant_counter)?;
    run_started(scenario, name, setup, plant, controller, started, options)
}

/// [`run_with`] from a run [`start_run`] started with the same scenario, setup and FMUs
/// (its plant counter is the one given to [`start_run`]).
pub fn run_started<'a, P: Component, C: Component>(
    scenario: &Scenario,
    name: &str,
    setup: &Setup,
    plant: &'a P,
    controller: &'a C,
    started: StartedRun<'a, P, C>,
    mut options: Options<'_>,
) -> Result<RunResult, RunError> {
    let Started { mut plants, mut controllers, vrs, neighbours, mut q } = started.0;
    let n = setup.robots.len();
    let h = scenario.step;
    let steps = (scenario.duration / h).round() as usize;
    let stop = steps as f64 * h;
    let j = scenario.index_joint;
    let plant_outputs = plant.real_outputs();
    let controller_outputs = controller.real_outputs();
    let mut columns = vec![];
    for i in 0..n {
        columns.extend(plant_outputs.iter().map(|o| format!("{}.{o}", plant_name(i))));
    }
    for i in 0..n {
        columns.extend(controller_outputs.iter().map(|o| format!("{}.{o}", controller_name(i))));
    }
    let csv = match options.csv {
        Some(path) => Some(CsvWriter::create(path, &columns).map_err(|source| RunError::Io {
            t: 0.0,
            source,
            partial: None,
        })?),
        None => None,
    };
    let row_len = 1 + columns.len();
    let mut recorder = Recorder::new(row_len, csv);

    let mut inputs = [0.0; 8];
    let mut tau = [0.0; 4];
    let mut idx = [0.0; 3];
    // Per window, per robot: ∫ e², ∫ e_sync², ∫ s², ∫ (q − q̄)² over the window.
    let mut sums: Vec<Vec<SquareSums<4>>> = scenario
        .windows
        .iter()
        .map(|w| vec![SquareSums::new(error_index::Window { t1: w.from, t2: w.to }); n])
        .collect();
    let mut samples = vec![[0.0f64; 4]; n];
    let mut pbuf = vec![0.0; vrs.plant_out.len()];
    let mut cbuf = vec![0.0; vrs.controller_out.len()];
    let mut counted = 0u64;
    let mut count = [0i32; 1];

    let started = std::time::Instant::now();
    let cpu_started = options.cpu_clock.map(|clock| clock());
    let index_joint = j - 1;
    // How the stepping loop ended early: at t, why.
    enum Stop {
        Failed(SlaveError),
        Interrupted,
        Io(IoError),
    }
    // The stepping loop; returns the last step begun.
    let mut stepping = || -> Result<(), (f64, usize, Stop)> {
        for step in 0..=steps {
            let t = step as f64 * h;
            let at = |source| (t, step, Stop::Failed(source));
            if options.stop.is_some_and(|s| s.load(Ordering::Relaxed)) {
                return Err((t, step, Stop::Interrupted));
            }
            if let Some(pacer) = options.pace.as_deref_mut() {
                pacer.wait(step as u64);
            }
            for (i, p) in plants.iter_mut().enumerate() {
                p.get_real(&vrs.q_meas, &mut q[i]).map_err(at)?;
            }
            for (i, c) in controllers.iter_mut().enumerate() {
                set_inputs(c, &vrs.controller_in, &neighbours[i], i, &q, &mut inputs)
                    .map_err(at)?;
            }
            for (c, p) in controllers.iter_mut().zip(plants.iter_mut()) {
                c.get_real(&vrs.controller_tau, &mut tau).map_err(at)?;
                p.set_real(&vrs.plant_tau, &tau).map_err(at)?;
            }
            if !scenario.windows.is_empty() && step < steps {
                let mean = q.iter().map(|x| x[index_joint]).sum::<f64>() / n as f64;
                for (i, c) in controllers.iter_mut().enumerate() {
                    c.get_real(&vrs.index, &mut idx).map_err(at)?;
                    samples[i] = [idx[0], idx[1], idx[2], q[i][index_joint] - mean];
                }
                for sum in &mut sums {
                    for (robot, sample) in sum.iter_mut().zip(&samples) {
                        robot.add(t, h, sample);
                    }
                }
            }
            if step % scenario.record_every == 0 || step == steps {
                let mut row = Vec::with_capacity(row_len);
                row.push(t);
                for p in &mut plants {
                    p.get_real(&vrs.plant_out, &mut pbuf).map_err(at)?;
                    row.extend_from_slice(&pbuf);
                }
                for c in &mut controllers {
                    c.get_real(&vrs.controller_out, &mut cbuf).map_err(at)?;
                    row.extend_from_slice(&cbuf);
                }
                recorder.push(row).map_err(|e| (t, step, Stop::Io(e)))?;
            }
            if step == steps {
                break;
            }
            for p in &mut plants {
                p.do_step(t, h).map_err(at)?;
                if let Some(vr) = vrs.counter {
                    p.get_integer(&[vr], &mut count).map_err(at)?;
                    counted += count[0].max(0) as u64;
                }
            }
            for c in &mut controllers {
                c.do_step(t, h).map_err(at)?;
            }
            if step % 2000 == 0
                && let Some(progress) = options.progress.as_mut()
            {
                progress(t, stop);
            }
        }
        Ok(())
    };
    let ended = stepping();
    let wall_seconds = started.elapsed().as_secs_f64();
    let cpu_seconds = options.cpu_clock.zip(cpu_started).map(|(clock, c0)| clock() - c0);
    let recorded = recorder.recorded();
    let (rows, flushed) = recorder.finish();
    let indices_until = |reached: f64| -> Vec<WindowIndices> {
        scenario
            .windows
            .iter()
            .zip(&sums)
            .filter(|(w, _)| w.from < reached)
            .filter_map(|(w, sum)| {
                let window = Window { from: w.from, to: w.to.min(reached) };
                let robots: Vec<RobotIndices> =
                    sum.iter().map(SquareSums::indices).collect::<Option<_>>()?;
                let values = pair_values(&robots);
                Some(WindowIndices { window, values, robots })
            })
            .collect()
    };
    let result = |steps_done: usize, indices: Vec<WindowIndices>, rows: Vec<Vec<f64>>| RunResult {
        name: name.to_string(),
        columns: columns.clone(),
        rows,
        recorded,
        indices,
        wall_seconds,
        cpu_seconds,
        steps: steps_done,
        robots: n,
        counted: vrs.counter.map(|_| counted),
    };
    match ended {
        Ok(()) => {}
        Err((t, step, why)) => {
            return Err(match why {
                Stop::Failed(source) => {
                    let partial = Box::new(result(step, vec![], rows));
                    match flushed {
                        Ok(()) => RunError::Step { t, source, partial },
                        Err(e) => RunError::Io { t, source: e, partial: Some(partial) },
                    }
                }
                Stop::Interrupted => {
                    let partial = Box::new(result(step, indices_until(t), rows));
                    match flushed {
                        Ok(()) => RunError::Interrupted { t, partial },
                        Err(e) => RunError::Io { t, source: e, partial: Some(partial) },
                    }
                }
                Stop::Io(source) => {
                    RunError::Io { t, source, partial: Some(Box::new(result(step, vec![], rows))) }
                }
            });
        }
    }
    if let Some(progress) = options.progress.as_mut() {
        progress(stop, stop);
    }
    if let Err(source) = flushed {
        return Err(RunError::Io {
            t: stop,
            source,
            partial: Some(Box::new(result(steps, vec![], rows))),
        });
    }
    for p in &mut plants {
        p.terminate()?;
    }
    for c in &mut controllers {
        c.terminate()?;
    }
    let indices = indices_until(f64::INFINITY);
    Ok(result(steps, indices, rows))
}

/// The report's five two-robot indices from the per-robot ones (see [`INDEX_SIGNALS`]).
fn pair_values(robots: &[RobotIndices]) -> [f64; 5] {
    match robots {
        [r1, r2, ..] => [r1[0], r2[0], r2[1], r1[2], r2[2]],
        [r1] => [r1[0], f64::NAN, f64::NAN, r1[2], f64::NAN],
        [] => [f64::NAN; 5],
    }
}
