//! `cft-cosim`: run, list and check co-simulation scenarios (`cft-cosim --help`).
//!
//! `run` runs the variants of one or more scenarios in parallel and writes
//! `<out>/<scenario>/<variant>/signals.csv` (streamed while running), the report's figures
//! as PNG, `<out>/<scenario>/indices.md` and the page `<out>/<scenario>/index.html`, and
//! prints the error-index table, beside the report's published values where the scenario
//! names its table (`[report]`, [`cft_cosim::report`]).

use std::io::Write;
use std::num::NonZeroUsize;
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::{Condvar, Mutex, OnceLock};

use cft_cosim::binary_cache::{BinaryCache, CacheError};
use cft_cosim::declared::Declared;
use cft_cosim::fmu_archive::Cached;
use cft_cosim::model_description::ModelDescription;
use cft_cosim::output::{OutputDir, OutputError};
use cft_cosim::overrides::{self, Override};
use cft_cosim::realtime::{self, Pacer};
use cft_cosim::report::{self, Reading};
use cft_cosim::run::{self, Options, RunError, StartedRun};
use cft_cosim::scenario::{Setup, escaped};
use cft_cosim::timing::{FmuClock, Timed, Timing};
use cft_cosim::{Component, RunResult, Scenario, SlaveError, index_table, interrupt, page, plot};
use clap::{Args, Parser, Subcommand};
use indicatif::{MultiProgress, ProgressBar, ProgressDrawTarget, ProgressStyle};

const EXIT_CODES: &str = "\
Exit codes:
  0    every run completed
  1    a run failed (its message is on standard error; what it recorded is kept)
  2    bad usage, a scenario that does not pass its checks, or an OUT/<scenario> that is
       not cft-cosim's own results (nothing was run)
  130  interrupted (SIGINT or SIGTERM): what the runs recorded so far is kept
A closed standard output (`cft-cosim list | head -1`) is no error: the master stops
printing, finishes its work and exits with the code it would have had.";

const OUTPUT_FOLDER: &str = "\
Output folder:
  The runs write into OUT/.<scenario>.partial-<pid>/, which replaces OUT/<scenario>/ when
  they end (marked by a .cft-cosim-result file). Only a folder with that marker is
  replaced: anything else at OUT/<scenario> is refused (exit 2, before anything runs).
  A failed or interrupted run never replaces complete results: its own results then go
  to OUT/.<scenario>.incomplete/. (Should something else appear at OUT/<scenario> during
  the runs, the commit is refused too, with exit 2, and the results stay in the staging
  folder until the next run of the scenario there.)";

/// `eprintln!` that never panics: a closed standard error loses the message, not the run.
macro_rules! errln {
    ($($arg:tt)*) => {{
        let _ = writeln!(std::io::stderr(), $($arg)*);
    }};
}

/// Whether standard output was found closed (or failing): nothing more is printed there.
static STDOUT_GONE: AtomicBool = AtomicBool::new(false);

/// Prints one line on standard output, as `println!`, but a closed pipe (`cft-cosim list |
/// head -1`) or another write error does not panic: the master stops printing there (and
/// says why on standard error unless the pipe was closed) and goes on with its work.
fn say(line: std::fmt::Arguments) {
    if STDOUT_GONE.load(Ordering::Relaxed) {
        return;
    }
    let mut out = std::io::stdout().lock();
    if let Err(e) = out.write_fmt(line).and_then(|()| out.write_all(b"\n")) {
        STDOUT_GONE.store(true, Ordering::Relaxed);
        if e.kind() != std::io::ErrorKind::BrokenPipe {
            errln!("cft-cosim: cannot write to standard output ({e}); printing nothing more there");
        }
    }
}

/// `println!` that never panics (see [`say`]).
macro_rules! outln {
    ($($arg:tt)*) => { say(format_args!($($arg)*)) };
}

/// The co-simulation master of N CFT robots (FMI 2.0 or FMI 3.0 Co-Simulation FMUs at 2 kHz).
#[derive(Parser)]
#[command(name = "cft-cosim", version, after_help = EXIT_CODES)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Run one or more scenarios: every variant (or those named with --variant), all in
    /// parallel; with scenarios that reproduce the same table of the report, one table of
    /// the report's values beside each scenario's
    #[command(after_help = format!("{EXIT_CODES}\n\n{OUTPUT_FOLDER}"))]
    Run(RunArgs),
    /// List scenarios and their variants
    #[command(after_help = EXIT_CODES)]
    List {
        /// Scenario files or folders of them
        #[arg(default_value = "scenarios")]
        paths: Vec<PathBuf>,
    },
    /// Check a scenario without running it: every rule `run` applies before it starts
    /// (bounds, names, windows; start values against the FMUs' declared causality,
    /// variability, type, min/max and finiteness; then each run initialized by the FMUs)
    #[command(after_help = EXIT_CODES)]
    Check {
        /// The scenario file (TOML)
        scenario: PathBuf,
        #[command(flatten)]
        common: Common,
    },
    /// Linearise an FMU at an operating point from its exact directional derivatives (FMI
    /// 2.0 Model Exchange): A = ∂ẋ/∂x, B = ∂ẋ/∂u, C = ∂y/∂x, D = ∂y/∂u and the eigenvalues of A
    #[command(after_help = EXIT_CODES)]
    Linearize(LinearizeArgs),
}

/// The arguments of `linearize`.
#[derive(Args)]
struct LinearizeArgs {
    /// The FMU: FMI 2.0 with <ModelExchange providesDirectionalDerivative="true">
    #[arg(long, value_name = "FILE", default_value = "build/fmus/cft_plant.fmu")]
    fmu: PathBuf,
    /// One value of the operating point (repeatable): a parameter (set before
    /// initialization, e.g. robot=2), a state (q[2]=0.1, qd[1]=0.5) or a continuous input
    /// (tau[3]=2); the others keep their start values
    #[arg(long = "at", value_name = "NAME=VALUE", allow_negative_numbers = true)]
    at: Vec<String>,
    /// The time of the point
    #[arg(long, value_name = "SECONDS", default_value_t = 0.0, allow_negative_numbers = true)]
    time: f64,
    /// An output of C and D, by element name (repeatable; default: the outputs that are
    /// states)
    #[arg(long = "output", value_name = "NAME")]
    outputs: Vec<String>,
    /// Also write A.csv, B.csv, C.csv, D.csv, point.csv and eigenvalues.csv into DIR
    #[arg(long, value_name = "DIR")]
    out: Option<PathBuf>,
}

#[derive(Args)]
struct Common {
    /// Folder holding cft_plant.fmu and cft_controller.fmu (the FMI 3.0 ones in DIR/fmi3)
    #[arg(long, value_name = "DIR", default_value = "build/fmus")]
    fmus: PathBuf,
    /// FMI version of the FMUs to run: 2 (DIR/*.fmu) or 3 (DIR/fmi3/*.fmu)
    #[arg(long, value_name = "VERSION", default_value_t = 2, value_parser = clap::value_parser!(u8).range(2..=3))]
    fmi: u8,
    /// Run only the first SECONDS of the scenario (windows are cut or dropped to fit)
    #[arg(long, value_name = "SECONDS", allow_negative_numbers = true)]
    duration: Option<f64>,
    /// Change one value of the scenario file, as if the file said it (repeatable):
    /// TABLE.KEY=VALUE, e.g. controller1.k=0.2, 'plant.noise_std[1]=1e-6', robots.count=4,
    /// duration=10, variant.NAME.controller2.k=0.1. VALUE is a TOML value (a bare word is a
    /// string); the file's rules and messages apply
    #[arg(long = "set", value_name = "TABLE.KEY=VALUE")]
    sets: Vec<String>,
}

#[derive(Args)]
struct RunArgs {
    /// The scenario file(s) (TOML; `cft-cosim list` shows those in scenarios/)
    #[arg(required = true, value_name = "SCENARIO")]
    scenarios: Vec<PathBuf>,
    #[command(flatten)]
    common: Common,
    /// Results go to OUT/<scenario name>/<variant>/
    #[arg(long, value_name = "DIR", default_value = "out")]
    out: PathBuf,
    /// Run only this variant (repeatable)
    #[arg(long = "variant", value_name = "NAME")]
    variants: Vec<String>,
    /// Runs at a time (default: the number of CPUs, at most the number of runs)
    #[arg(long, short, value_name = "N")]
    jobs: Option<NonZeroUsize>,
    /// No progress bars and no per-run lines (the index table and errors still print)
    #[arg(long, short)]
    quiet: bool,
    /// Pace the communication steps to the wall clock, and report how late each began
    /// against its deadline (RUN/realtime.md, .csv, .png; docs/realtime.md)
    #[arg(long)]
    realtime: bool,
    /// With --realtime: simulated seconds per wall-clock second
    #[arg(long, value_name = "X", default_value_t = 1.0, requires = "realtime")]
    speed: f64,
    /// With --realtime: spin this long before each deadline instead of sleeping
    #[arg(long, value_name = "MICROSECONDS", default_value_t = realtime::DEFAULT_SPIN_US, requires = "realtime")]
    spin: u64,
    /// Time the FMU calls of the loop and report per step the wall time, the time inside
    /// the FMUs and the master's own (RUN/timing.md, and one line per run)
    #[arg(long, conflicts_with = "realtime")]
    timing: bool,
}

/// A refusal before anything ran (exit 2) or a failure (exit 1).
enum Failure {
    Usage(String),
    Run(String),
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Run(args) if args.common.fmi == 3 => run::<cft_cosim::fmi3::Fmu>(args),
        Command::Run(args) => run::<cft_cosim::fmi2::Fmu>(args),
        Command::List { paths } => list(&paths),
        Command::Check { scenario, common } if common.fmi == 3 => {
            check::<cft_cosim::fmi3::Fmu>(&scenario, &common)
        }
        Command::Check { scenario, common } => check::<cft_cosim::fmi2::Fmu>(&scenario, &common),
        Command::Linearize(args) => linearize(&args),
    };
    match result {
        Ok(()) if interrupt::requested() => ExitCode::from(interrupt::EXIT_INTERRUPTED),
        Ok(()) => ExitCode::SUCCESS,
        Err(failure) => {
            let (message, code) = match failure {
                Failure::Usage(m) => (m, 2),
                Failure::Run(m) => (m, 1),
            };
            errln!("cft-cosim: {message}");
            if interrupt::requested() {
                ExitCode::from(interrupt::EXIT_INTERRUPTED)
            } else {
                ExitCode::from(code)
            }
        }
    }
}

/// The scenario file with the `--set` overrides, checked, cut to `--duration`.
fn load_scenario(path: &Path, common: &Common) -> Result<Scenario, Failure> {
    let sets: Vec<(String, Override)> =
        overrides::parse_all(&common.sets).map_err(|e| Failure::Usage(e.to_string()))?;
    let s = overrides::load(path, &sets).map_err(|e| Failure::Usage(e.to_string()))?;
    match common.duration {
        Some(d) => s.with_duration(d).map_err(|e| Failure::Usage(e.to_string())),
        None => Ok(s),
    }
}

/// An FMU of one FMI version, loaded from its .fmu file.
trait Load: Component + Sized + Send + Sync {
    /// Where this version's FMUs are, in the `--fmus` folder.
    fn folder(fmus: &Path) -> PathBuf;
    fn load(path: &Path, cache: Option<&BinaryCache>) -> Result<Self, SlaveError>;
    /// The modelDescription.xml read when the FMU was loaded.
    fn model_description(&self) -> &ModelDescription;
    /// Where its binary came from.
    fn cached(&self) -> &Cached;
}

impl Load for cft_cosim::fmi2::Fmu {
    fn folder(fmus: &Path) -> PathBuf {
        fmus.to_path_buf()
    }
    fn load(path: &Path, cache: Option<&BinaryCache>) -> Result<Self, SlaveError> {
        cft_cosim::fmi2::Fmu::load_cached(path, cache)
    }
    fn model_description(&self) -> &ModelDescription {
        cft_cosim::fmi2::Fmu::model_description(self)
    }
    fn cached(&self) -> &Cached {
        cft_cosim::fmi2::Fmu::cached(self)
    }
}

impl Load for cft_cosim::fmi3::Fmu {
    fn folder(fmus: &Path) -> PathBuf {
        fmus.join("fmi3")
    }
    fn load(path: &Path, cache: Option<&BinaryCache>) -> Result<Self, SlaveError> {
        cft_cosim::fmi3::Fmu::load_cached(path, cache)
    }
    fn model_description(&self) -> &ModelDescription {
        cft_cosim::fmi3::Fmu::model_description(self)
    }
    fn cached(&self) -> &Cached {
        cft_cosim::fmi3::Fmu::cached(self)
    }
}

/// Loads both FMUs of the FMI version `F` from the `--fmus` folder `dir`, their binaries
/// through the user's binary cache ([`cft_cosim::binary_cache`]); unless `quiet`, says once
/// why the cache is not used, if it is not (switched off, or no cache on this platform:
/// nothing), and for which FMU it failed.
fn load_fmus<F: Load>(dir: &Path, quiet: bool) -> Result<(F, F), String> {
    let cache = match BinaryCache::open() {
        Ok(c) => Some(c),
        // (Switched off, or a platform without one: nothing to say.)
        Err(CacheError::Off | CacheError::Unsupported) => None,
        Err(e) => {
            if !quiet {
                errln!("cft-cosim: not using the binary cache ({e}): unpacking the binaries");
            }
            None
        }
    };
    let dir = F::folder(dir);
    let load = |name: &str| -> Result<F, String> {
        let path = dir.join(name);
        let fmu = F::load(&path, cache.as_ref()).map_err(|e| e.to_string())?;
        if let Cached::Failed(why) = fmu.cached()
            && !quiet
        {
            errln!(
                "cft-cosim: the binary cache failed for {} ({why}): unpacked its binary instead",
                path.display()
            );
        }
        Ok(fmu)
    };
    // The two at once (each is mostly hashing or inflating its binary and reading its
    // description); the plant's error first if both fail, as one after the other.
    let (plant, controller) = std::thread::scope(|s| {
        let controller = s.spawn(|| load("cft_controller.fmu"));
        let plant = load("cft_plant.fmu");
        let controller = controller
            .join()
            .unwrap_or_else(|_| Err("loading cft_controller.fmu panicked".to_string()));
        (plant, controller)
    });
    Ok((plant?, controller?))
}

// ---- the scenario's rules (`check`, and `run` before it starts)

/// The start values of `runs` that the FMUs' declarations refuse (nothing instantiated).
fn start_value_problems<F: Load>(
    runs: &[(String, Setup)],
    plant: &F,
    controller: &F,
) -> Vec<String> {
    let plant_declared = Declared::new(plant.model_description());
    let controller_declared = Declared::new(controller.model_description());
    runs.iter()
        .flat_map(|(name, setup)| {
            cft_cosim::run::check_start_values(name, setup, &plant_declared, &controller_declared)
        })
        .collect()
}

/// The one message of a scenario's refusal.
fn refusal_of(problems: Vec<String>) -> Failure {
    Failure::Usage(format!(
        "the scenario's start values do not fit the FMUs:\n  {}",
        problems.join("\n  ")
    ))
}

/// The rules of [`cft_cosim::run::check_runs`] for `runs` with the loaded FMUs (judged on
/// the descriptions they were loaded with): the one check `check` and `run` make, with one
/// message for every refusal.
fn check_runs<F: Load>(
    scenario: &Scenario,
    runs: &[(String, Setup)],
    plant: &F,
    controller: &F,
) -> Result<(), Failure> {
    let plant_declared = Declared::new(plant.model_description());
    let controller_declared = Declared::new(controller.model_description());
    cft_cosim::run::check_runs(
        scenario,
        runs,
        (plant, &plant_declared),
        (controller, &controller_declared),
    )
    .map_err(|refused| refusal_of(refused.problems))
}

// ---- end of the scenario's rules

fn check<F: Load>(path: &Path, common: &Common) -> Result<(), Failure> {
    let s = load_scenario(path, common)?;
    let runs = s.runs();
    let (plant, controller) = load_fmus::<F>(&common.fmus, false).map_err(Failure::Usage)?;
    check_runs(&s, &runs, &plant, &controller)?;
    outln!(
        "{}: ok — {} run(s), {} robots ({}), {} steps of {} s, {} window(s); start values match {}",
        escaped(&path.display().to_string()),
        runs.len(),
        s.setup.robots.len(),
        s.setup.topology.name(),
        s.steps(),
        s.step,
        s.windows.len(),
        F::folder(&common.fmus).display()
    );
    Ok(())
}

/// `linearize`: the matrices and the eigenvalues of A on standard output (and as CSV files
/// with `--out`).
fn linearize(args: &LinearizeArgs) -> Result<(), Failure> {
    use cft_cosim::linearize::{Point, Setting, linearize_fmi2, matrix_csv};
    let mut settings = Vec::new();
    for item in &args.at {
        let (name, value) = item
            .split_once('=')
            .ok_or_else(|| Failure::Usage(format!("--at {item:?}: expected NAME=VALUE")))?;
        let value: f64 = value
            .trim()
            .parse()
            .map_err(|_| Failure::Usage(format!("--at {item:?}: {value:?} is not a number")))?;
        settings.push(Setting { name: name.trim().to_string(), value });
    }
    let point = Point { settings, time: args.time };
    let lin = linearize_fmi2(&args.fmu, &point, &args.outputs)
        .map_err(|e| Failure::Usage(format!("{}: {e}", args.fmu.display())))?;
    let show = |title: &str, rows: &[String], columns: &[String], m: &[Vec<f64>]| {
        outln!("{title} ({} × {})", rows.len(), columns.len());
        let header: String = columns.iter().map(|c| format!(" {c:>11}")).collect();
        outln!("{:>10}{header}", "");
        for (name, row) in rows.iter().zip(m) {
            let cells: String = row.iter().map(|x| format!(" {x:>11.4e}")).collect();
            outln!("{name:>10}{cells}");
        }
        outln!("");
    };
    let derivative_names: Vec<String> = lin.states.iter().map(|s| format!("d/dt {s}")).collect();
    outln!("operating point (t = {}):", args.time);
    for (s, x) in lin.states.iter().zip(&lin.x) {
        outln!("  {s} = {x:e}");
    }
    for (u, x) in lin.inputs.iter().zip(&lin.u) {
        outln!("  {u} = {x:e}");
    }
    outln!("");
    show("A = ∂ẋ/∂x", &derivative_names, &lin.states, &lin.a);
    show("B = ∂ẋ/∂u", &derivative_names, &lin.inputs, &lin.b);
    show("C = ∂y/∂x", &lin.outputs, &lin.states, &lin.c);
    show("D = ∂y/∂u", &lin.outputs, &lin.inputs, &lin.d);
    let eigenvalues = lin.eigenvalues();
    outln!("eigenvalues of A (1/s):");
    for (re, im) in &eigenvalues {
        outln!("  {re:>12.5e} {} {:.5e}i", if *im < 0.0 { '-' } else { '+' }, im.abs());
    }
    if let Some(dir) = &args.out {
        let write = |file: &str, text: String| {
            std::fs::write(dir.join(file), text).map_err(|e| {
                Failure::Run(format!("cannot write {}: {e}", dir.join(file).display()))
            })
        };
        std::fs::create_dir_all(dir)
            .map_err(|e| Failure::Run(format!("cannot create {}: {e}", dir.display())))?;
        write("A.csv", matrix_csv(&derivative_names, &lin.states, &lin.a))?;
        write("B.csv", matrix_csv(&derivative_names, &lin.inputs, &lin.b))?;
        write("C.csv", matrix_csv(&lin.outputs, &lin.states, &lin.c))?;
        write("D.csv", matrix_csv(&lin.outputs, &lin.inputs, &lin.d))?;
        let mut point = String::from("name,value\n");
        for (name, x) in lin.states.iter().zip(&lin.x).chain(lin.inputs.iter().zip(&lin.u)) {
            point.push_str(&format!("{name},{x:e}\n"));
        }
        write("point.csv", point)?;
        let mut eig = String::from("real,imaginary\n");
        for (re, im) in &eigenvalues {
            eig.push_str(&format!("{re:e},{im:e}\n"));
        }
        write("eigenvalues.csv", eig)?;
    }
    Ok(())
}

fn list(paths: &[PathBuf]) -> Result<(), Failure> {
    let mut files = vec![];
    for p in paths {
        if p.is_dir() {
            let entries = std::fs::read_dir(p)
                .map_err(|e| Failure::Usage(format!("cannot list {}: {e}", p.display())))?;
            let mut found: Vec<PathBuf> = entries
                .flatten()
                .map(|e| e.path())
                .filter(|f| f.extension().is_some_and(|x| x == "toml"))
                .collect();
            found.sort();
            files.extend(found);
        } else {
            files.push(p.clone());
        }
    }
    let mut bad = 0;
    for f in &files {
        match Scenario::from_file(f) {
            Ok(s) => {
                let robots: Vec<String> = std::iter::once(&s.setup)
                    .chain(s.variants.iter().map(|v| &v.setup))
                    .map(|x| format!("{} robots ({})", x.robots.len(), x.topology.name()))
                    .collect();
                let mut shapes = robots.clone();
                shapes.dedup();
                let file = escaped(&f.display().to_string()).into_owned();
                outln!("{file}: {} — {} s, {}", s.name, s.duration, shapes.join(" / "));
                if !s.description.is_empty() {
                    outln!("    {}", escaped(&s.description));
                }
                for v in &s.variants {
                    outln!("    variant {:?}", v.name);
                }
            }
            Err(e) => {
                bad += 1;
                outln!("{}: INVALID: {e}", escaped(&f.display().to_string()));
            }
        }
    }
    if bad > 0 {
        return Err(Failure::Usage(format!("{bad} of {} scenario(s) are not valid", files.len())));
    }
    Ok(())
}

/// How one run ended.
enum Outcome {
    Done(RunResult),
    Failed { message: String, partial: Option<RunResult> },
    Interrupted(RunResult),
}

/// One scenario of a `run`, with its output folder.
struct Plan {
    scenario: Scenario,
    output: OutputDir,
}

/// How the runs are paced (`--realtime`).
#[derive(Clone, Copy)]
struct Pacing {
    speed: f64,
    spin_us: u64,
}

fn run<F: Load>(args: RunArgs) -> Result<(), Failure> {
    interrupt::install()
        .map_err(|e| Failure::Run(format!("cannot install the signal handler: {e}")))?;
    if args.realtime && !(args.speed.is_finite() && args.speed > 0.0) {
        return Err(Failure::Usage(format!(
            "--speed must be a positive number, got {}",
            args.speed
        )));
    }
    let pacing = args.realtime.then_some(Pacing { speed: args.speed, spin_us: args.spin });
    let mut loaded: Vec<(Scenario, Vec<(String, Setup)>)> = vec![];
    for path in &args.scenarios {
        let scenario = load_scenario(path, &args.common)?;
        if let Some((other, _)) = loaded.iter().find(|(s, _)| s.name == scenario.name) {
            return Err(Failure::Usage(format!(
                "{} is scenario {:?} again: each scenario writes {}/{}, once per run",
                path.display(),
                other.name,
                args.out.display(),
                other.name
            )));
        }
        let mut runs = scenario.runs();
        if !args.variants.is_empty() {
            let known: Vec<String> = runs.iter().map(|(n, _)| n.clone()).collect();
            if let Some(v) = args.variants.iter().find(|v| !known.contains(v)) {
                return Err(Failure::Usage(format!(
                    "scenario {} has no variant {v:?} (it has {})",
                    scenario.name,
                    known.iter().map(|k| format!("{k:?}")).collect::<Vec<_>>().join(", ")
                )));
            }
            runs.retain(|(n, _)| args.variants.contains(n));
        }
        loaded.push((scenario, runs));
    }
    // Each FMU archive is opened and unpacked once per process; every run shares it.
    let (plant, controller) =
        load_fmus::<F>(&args.common.fmus, args.quiet).map_err(Failure::Usage)?;
    let quiet = args.quiet;
    // Every run of every scenario, as (scenario, run) pairs.
    let jobs_list: Vec<(usize, usize)> = loaded
        .iter()
        .enumerate()
        .flat_map(|(p, (_, runs))| (0..runs.len()).map(move |r| (p, r)))
        .collect();
    let several = loaded.len() > 1;
    // (The runs share the loaded FMUs and are CPU-bound: more jobs than CPUs gain nothing.)
    let cpus = std::thread::available_parallelism().map_or(1, NonZeroUsize::get);
    let jobs = args.jobs.map_or(cpus, NonZeroUsize::get).min(jobs_list.len()).max(1);
    // The scenario's rules, as `check` applies them: the start values against the FMUs'
    // declarations, then every run started (and the FMUs judge the rest). So that the first
    // run of each worker is not started twice, the workers start the runs, each keeps its
    // first one started and runs it once the output folders are open. (With --timing the
    // runs are started by timed participants, and a scenario whose start values are refused
    // is refused exactly as `check` refuses it: both are checked here, as `check` does.)
    let values_fit =
        loaded.iter().all(|(_, runs)| start_value_problems(runs, &plant, &controller).is_empty());
    let keep = values_fit && !args.timing;
    if !keep {
        for (scenario, runs) in &loaded {
            check_runs(scenario, runs, &plant, &controller)?;
        }
    }
    let bars = MultiProgress::with_draw_target(if quiet {
        ProgressDrawTarget::hidden()
    } else {
        ProgressDrawTarget::stderr()
    });
    let style =
        ProgressStyle::with_template("{msg:>16} [{bar:40}] {percent:>3}% sim {prefix} eta {eta}")
            .map_err(|e| Failure::Run(e.to_string()))?;
    let next = AtomicUsize::new(0);
    // Per run: why it cannot start (a refusal), once a worker started it.
    let refusals: Mutex<(usize, Vec<Option<String>>)> =
        Mutex::new((0, jobs_list.iter().map(|_| None).collect()));
    let started_all = Condvar::new();
    let kept: Vec<AtomicBool> = jobs_list.iter().map(|_| AtomicBool::new(false)).collect();
    // Whether the runs go ahead (set once, when the output folders are open, or not).
    let go: Mutex<Option<bool>> = Mutex::new(None);
    let decided = Condvar::new();
    let outputs: OnceLock<Vec<OutputDir>> = OnceLock::new();
    type Slot = Option<(Outcome, Option<String>)>;
    let outcomes: Mutex<Vec<Slot>> = Mutex::new((0..jobs_list.len()).map(|_| None).collect());
    // Each worker takes runs until none is left; all share the loaded FMUs.
    let (plant, controller) = (&plant, &controller);
    let run_one = |k: usize, started: Option<_>, outputs: &[OutputDir]| {
        let (p, r) = jobs_list[k];
        let (scenario, runs) = &loaded[p];
        let (name, setup) = &runs[r];
        let outcome = if interrupt::requested() {
            if let Some(s) = started {
                let _ = StartedRun::<F, F>::terminate(s);
            }
            (
                Outcome::Failed {
                    message: format!("{name}: not run (interrupted before it started)"),
                    partial: None,
                },
                None,
            )
        } else {
            let label = if several { format!("{}/{name}", scenario.name) } else { name.clone() };
            let bar =
                bars.add(ProgressBar::new(1000).with_message(label).with_style(style.clone()));
            let o = one_run(
                scenario,
                name,
                setup,
                (plant, controller, started),
                &outputs[p],
                &bar,
                pacing,
                args.timing,
            );
            bar.finish_and_clear();
            o
        };
        outcomes.lock().unwrap_or_else(|p| p.into_inner())[k] = Some(outcome);
    };
    // Worker `w` starts runs w, w + jobs, w + 2 jobs, … and keeps run w started.
    let worker = |w: usize| {
        let mut mine: Option<(usize, StartedRun<'_, F, F>)> = None;
        if keep {
            for k in (w..jobs_list.len()).step_by(jobs) {
                let (p, r) = jobs_list[k];
                let (scenario, runs) = &loaded[p];
                let (name, setup) = &runs[r];
                // (A panic while starting is a refusal here, not a wait without end below.)
                let started = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
                    run::start_run(scenario, name, setup, plant, controller, None)
                }));
                let refusal = match started.unwrap_or_else(|_| {
                    Err(RunError::Setup { what: format!("{name}: the start panicked") })
                }) {
                    Ok(started) if mine.is_none() => {
                        kept[k].store(true, Ordering::Relaxed);
                        mine = Some((k, started));
                        None
                    }
                    Ok(started) => started.terminate().err().map(|e| run::start_refusal(name, &e)),
                    Err(e) => Some(run::start_refusal(name, &e)),
                };
                let mut r = refusals.lock().unwrap_or_else(|p| p.into_inner());
                r.0 += 1;
                r.1[k] = refusal;
                started_all.notify_all();
            }
        }
        let mut decision = go.lock().unwrap_or_else(|p| p.into_inner());
        while decision.is_none() {
            decision = decided.wait(decision).unwrap_or_else(|p| p.into_inner());
        }
        let (ahead, outputs) = (*decision == Some(true), outputs.get());
        drop(decision);
        let Some(outputs) = outputs.filter(|_| ahead) else {
            if let Some((_, s)) = mine {
                let _ = s.terminate();
            }
            return;
        };
        if let Some((k, started)) = mine {
            run_one(k, Some(started), outputs);
        }
        loop {
            let k = next.fetch_add(1, Ordering::Relaxed);
            if k >= jobs_list.len() {
                break;
            }
            if !kept[k].load(Ordering::Relaxed) {
                run_one(k, None, outputs);
            }
        }
    };
    let refused = std::thread::scope(|scope| {
        let worker = &worker;
        for w in 0..jobs {
            scope.spawn(move || worker(w));
        }
        let decide = |ahead: bool| {
            *go.lock().unwrap_or_else(|p| p.into_inner()) = Some(ahead);
            decided.notify_all();
        };
        // Should this thread panic before it decides, the workers are told not to go ahead
        // (they would wait for ever, and the scope with them).
        struct Undecided<'g>(&'g Mutex<Option<bool>>, &'g Condvar);
        impl Drop for Undecided<'_> {
            fn drop(&mut self) {
                let mut go = self.0.lock().unwrap_or_else(|p| p.into_inner());
                if go.is_none() {
                    *go = Some(false);
                    self.1.notify_all();
                }
            }
        }
        let _undecided = Undecided(&go, &decided);
        if keep {
            let mut r = refusals.lock().unwrap_or_else(|p| p.into_inner());
            while r.0 < jobs_list.len() {
                r = started_all.wait(r).unwrap_or_else(|p| p.into_inner());
            }
            // The first scenario with a run that cannot start is refused, as `check` does.
            for p in 0..loaded.len() {
                let problems: Vec<String> = jobs_list
                    .iter()
                    .zip(&r.1)
                    .filter(|((q, _), _)| *q == p)
                    .filter_map(|(_, refusal)| refusal.clone())
                    .collect();
                if !problems.is_empty() {
                    decide(false);
                    return Some(refusal_of(problems));
                }
            }
        }
        let mut opened = vec![];
        for (scenario, _) in &loaded {
            let output = OutputDir::open(&args.out, &scenario.name, interrupt::flag(), |lock| {
                errln!(
                    "cft-cosim: another cft-cosim is writing {}; waiting for it (lock {})",
                    args.out.join(&scenario.name).display(),
                    lock.display()
                )
            });
            match output {
                Ok(o) => opened.push(o),
                Err(e) => {
                    decide(false);
                    return Some(match e {
                        OutputError::NotOurs { .. } => Failure::Usage(e.to_string()),
                        _ => Failure::Run(e.to_string()),
                    });
                }
            }
            if !quiet {
                outln!("scenario {}: {}", scenario.name, escaped(&scenario.description));
            }
        }
        let _ = outputs.set(opened);
        decide(true);
        None
    });
    if let Some(failure) = refused {
        return Err(failure);
    }
    let plans: Vec<Plan> = loaded
        .into_iter()
        .zip(outputs.into_inner().unwrap_or_default())
        .map(|((scenario, _), output)| Plan { scenario, output })
        .collect();
    let mut outcomes: Vec<Slot> = outcomes.into_inner().unwrap_or_else(|p| p.into_inner());
    let mut summaries = vec![];
    for (p, plan) in plans.into_iter().enumerate() {
        let mine: Vec<(Outcome, Option<String>)> = jobs_list
            .iter()
            .enumerate()
            .filter(|(_, (q, _))| *q == p)
            .map(|(k, _)| {
                outcomes[k].take().unwrap_or((
                    Outcome::Failed { message: "the run panicked".into(), partial: None },
                    None,
                ))
            })
            .collect();
        summaries.push(summarize(plan, mine));
    }
    report(summaries, quiet)
}

/// One run into its staging folder: the CSV streamed, then the plots (and with `pacing`,
/// the lateness statistics, whose line is returned). Generic over the participants, so that
/// FMUs of another FMI version run through the same code.
#[allow(clippy::too_many_arguments)]
fn one_run<'a, P: Component, C: Component>(
    scenario: &Scenario,
    name: &str,
    setup: &Setup,
    (plant, controller, started): (&'a P, &'a C, Option<StartedRun<'a, P, C>>),
    output: &OutputDir,
    bar: &ProgressBar,
    pacing: Option<Pacing>,
    timing: bool,
) -> (Outcome, Option<String>) {
    let dir = match output.run_dir(name) {
        Ok(d) => d,
        Err(e) => {
            return (Outcome::Failed { message: format!("{name}: {e}"), partial: None }, None);
        }
    };
    let csv = dir.join("signals.csv");
    let mut progress = |t: f64, stop: f64| {
        bar.set_position((1000.0 * t / stop) as u64);
        bar.set_prefix(format!("{t:.0}/{stop:.0} s"));
    };
    let mut pacer = pacing.map(|p| Pacer::new(scenario.step, p.speed, p.spin_us));
    let refused = if pacer.is_some() { Pacer::prepare() } else { vec![] };
    realtime::say_once(&refused);
    let options = Options {
        progress: Some(&mut progress),
        stop: Some(interrupt::flag()),
        csv: Some(&csv),
        pace: pacer.as_mut(),
        ..Options::default()
    };
    // With --timing the loop runs with timed participants (chosen here, once).
    let clock = FmuClock::new();
    let ran = if timing {
        let (p, c) = (Timed::new(plant, &clock), Timed::new(controller, &clock));
        run::run_with(scenario, name, setup, &p, &c, options)
    } else if let Some(started) = started {
        run::run_started(scenario, name, setup, plant, controller, started, options)
    } else {
        run::run_with(scenario, name, setup, plant, controller, options)
    };
    let timed = match (&ran, timing) {
        (Ok(r), true) => {
            let t = Timing::new(r.steps, r.wall_seconds, &clock);
            let line = format!("{name}: {}", t.line());
            Some(match t.write(&dir, name) {
                Ok(()) => line,
                Err(e) => format!("{line} (cannot write {}: {e})", dir.join("timing.md").display()),
            })
        }
        _ => None,
    };
    let outcome = match ran {
        Ok(r) => Outcome::Done(r),
        Err(RunError::Interrupted { partial, .. }) => Outcome::Interrupted(*partial),
        Err(e) => {
            let message = format!("{name}: {e}");
            let partial = match e {
                RunError::Step { partial, .. } => Some(*partial),
                RunError::Io { partial, .. } => partial.map(|p| *p),
                _ => None,
            };
            Outcome::Failed { message, partial }
        }
    };
    let paced = pacer.as_ref().map(|p| {
        let line = format!("{name}: real time ×{}: {}", p.stats().speed, p.stats().line());
        match p.write(&dir, name, &refused) {
            Ok(()) => line,
            Err(e) => format!("{line} ({e})"),
        }
    });
    let drawn = match &outcome {
        Outcome::Done(r) | Outcome::Interrupted(r) => draw(r, &dir),
        Outcome::Failed { partial: Some(r), .. } => draw(r, &dir),
        Outcome::Failed { partial: None, .. } => Ok(()),
    };
    let outcome = match (outcome, drawn) {
        (Outcome::Done(r), Err(e)) => {
            Outcome::Failed { message: format!("{name}: {e}"), partial: Some(r) }
        }
        (o, _) => o,
    };
    (outcome, paced.or(timed))
}

/// The run's figures, drawn by as many threads as there are CPUs (at most one per figure),
/// each taking the next figure not yet drawn and reusing its pixel memory
/// ([`plot::Canvas`]); the first failure in figure order is reported.
fn draw(r: &RunResult, dir: &Path) -> Result<(), String> {
    let figures = plot::figures(r.robots);
    let cpus = std::thread::available_parallelism().map_or(1, NonZeroUsize::get);
    let workers = cpus.min(figures.len()).max(1);
    let next = AtomicUsize::new(0);
    let drawn: Mutex<Vec<Option<Result<(), String>>>> =
        Mutex::new(figures.iter().map(|_| None).collect());
    let worker = || {
        let mut canvas = plot::Canvas::new();
        loop {
            let k = next.fetch_add(1, Ordering::Relaxed);
            let Some(fig) = figures.get(k) else { break };
            let shown = dir.join(&fig.file).display().to_string();
            // (A drawing that panics is reported as such; the canvas is plain memory.)
            let result = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
                plot::draw_on(&mut canvas, r, fig, dir).map(|_| ()).map_err(|e| e.to_string())
            }))
            .unwrap_or_else(|_| Err("the drawing panicked".into()))
            .map_err(|e| format!("cannot draw {shown}: {e}"));
            drawn.lock().unwrap_or_else(|p| p.into_inner())[k] = Some(result);
        }
    };
    std::thread::scope(|s| {
        for _ in 1..workers {
            s.spawn(worker);
        }
        worker(); // this thread draws too
    });
    let drawn = drawn.into_inner().unwrap_or_else(|p| p.into_inner());
    drawn.into_iter().zip(&figures).try_for_each(|(d, fig)| {
        d.unwrap_or_else(|| {
            Err(format!("cannot draw {}: not drawn", dir.join(&fig.file).display()))
        })
    })
}

/// What the runs of one scenario gave, before it is written.
struct Summary {
    plan: Plan,
    /// The runs that recorded something, in order.
    tabled: Vec<RunResult>,
    /// (always shown, what the run did, its name): its folder is added once the results
    /// are in place.
    lines: Vec<(bool, String, Option<String>)>,
    /// Per run that recorded something: its name and what became of it.
    statuses: Vec<(String, String)>,
    failures: Vec<String>,
    kept: bool,
    /// Every run completed: only then do the results replace complete ones of an earlier run.
    complete: bool,
}

fn summarize(plan: Plan, outcomes: Vec<(Outcome, Option<String>)>) -> Summary {
    let kept = outcomes.iter().any(|(o, _)| !matches!(o, Outcome::Failed { partial: None, .. }));
    let complete = outcomes.iter().all(|(o, _)| matches!(o, Outcome::Done(_)));
    let mut failures = vec![];
    let mut tabled = vec![];
    let mut lines: Vec<(bool, String, Option<String>)> = vec![];
    let mut statuses = vec![];
    for (o, paced) in outcomes {
        match o {
            Outcome::Failed { message, partial } => {
                if let Some(r) = partial {
                    let status =
                        format!("FAILED; what it recorded up to t = {} s is kept", r.reached());
                    let what =
                        format!("FAILED; what it recorded up to t = {} s is in", r.reached());
                    lines.push((true, what, Some(r.name.clone())));
                    statuses.push((r.name.clone(), format!("{status}: {message}")));
                }
                failures.push(message);
            }
            Outcome::Interrupted(r) => {
                let what = format!(
                    "INTERRUPTED at t = {} s; what it recorded ({} rows, indices of the \
                     windows begun) is in",
                    r.reached(),
                    r.recorded,
                );
                lines.push((true, what, Some(r.name.clone())));
                statuses.push((r.name.clone(), format!("INTERRUPTED at t = {} s", r.reached())));
                tabled.push(r);
            }
            Outcome::Done(r) => {
                let status = format!(
                    "{} steps of {} s in {:.1} s wall ({:.0}x real time)",
                    r.steps,
                    plan.scenario.step,
                    r.wall_seconds,
                    r.steps as f64 * plan.scenario.step / r.wall_seconds,
                );
                lines.push((false, format!("{status}; results in"), Some(r.name.clone())));
                statuses.push((r.name.clone(), status));
                tabled.push(r);
            }
        }
        if let Some(p) = paced {
            lines.push((true, p, None));
        }
    }
    Summary { plan, tabled, lines, statuses, failures, kept, complete }
}

/// Writes each scenario's index table and page, swaps its output folder in and prints
/// where everything is; then the report's values beside all scenarios that name them.
fn report(summaries: Vec<Summary>, quiet: bool) -> Result<(), Failure> {
    let readings: Vec<Reading<'_>> = summaries
        .iter()
        .filter(|s| s.kept)
        .map(|s| Reading { scenario: &s.plan.scenario, runs: &s.tabled })
        .collect();
    let several = summaries.len() > 1;
    // One table for all scenarios that name a table of the report (printed once, at the end).
    let combined = if several { report::comparison(&readings) } else { None };
    let mut texts_per: Vec<Vec<page::Text>> = vec![];
    for s in &summaries {
        let mine = report::comparison(&[Reading { scenario: &s.plan.scenario, runs: &s.tabled }]);
        let mut texts = vec![];
        if let Some(c) = &combined
            && s.plan.scenario.report.is_some()
        {
            texts.push(page::Text {
                heading: "The report's values beside the readings run together".into(),
                markdown: c.clone(),
            });
        } else if let Some(m) = mine {
            texts.push(page::Text {
                heading: "The report's values beside this scenario".into(),
                markdown: m,
            });
        }
        texts_per.push(texts);
    }
    drop(readings);
    let mut failures = vec![];
    let mut printed_any = false;
    for (s, mut texts) in summaries.into_iter().zip(texts_per) {
        let Summary { plan, tabled, lines, statuses, failures: mut f, kept, complete } = s;
        let Plan { scenario, output, .. } = plan;
        if !kept {
            // Nothing ran far enough to record anything: no table, the previous results stay.
            drop(output);
            if !several {
                return Err(Failure::Run(format!(
                    "{} run(s) failed before recording anything:\n  {}",
                    f.len(),
                    f.join("\n  ")
                )));
            }
            failures.push(format!(
                "{}: {} run(s) failed before recording anything:\n  {}",
                scenario.name,
                f.len(),
                f.join("\n  ")
            ));
            continue;
        }
        // indices.md is written whenever a run recorded something (only its header when no
        // window lies in the run); the table is printed when it has rows.
        let t = index_table(&scenario, &tabled);
        let path = output.staging().join("indices.md");
        std::fs::write(&path, &t)
            .map_err(|e| Failure::Run(format!("cannot write {}: {e}", path.display())))?;
        let table = tabled.iter().any(|r| !r.indices.is_empty()).then_some(t);
        if let Some(t) = &table {
            texts.insert(
                0,
                page::Text { heading: "Error indices (eq. 4.7)".into(), markdown: t.clone() },
            );
        }
        let figure_order: Vec<String> =
            plot::figures(scenario.setup.robots.len()).into_iter().map(|f| f.file).collect();
        let sections: Vec<page::RunSection> = statuses
            .into_iter()
            .map(|(name, status)| {
                let (figures, files) = page::files_of(&output.staging().join(&name), &figure_order);
                page::RunSection { name, status, figures, files }
            })
            .collect();
        let html = output.staging().join("index.html");
        std::fs::write(&html, page::render(&scenario, &texts, &sections))
            .map_err(|e| Failure::Run(format!("cannot write {}: {e}", html.display())))?;
        let committed = output.commit(complete).map_err(|e| match e {
            OutputError::NotOurs { .. } => Failure::Usage(e.to_string()),
            _ => Failure::Run(e.to_string()),
        })?;
        if several && !quiet {
            outln!("\nscenario {}:", scenario.name);
        }
        for (always, what, name) in &lines {
            if *always || !quiet {
                match name {
                    Some(name) => outln!("  {name}: {what} {}", committed.dir.join(name).display()),
                    None => outln!("  {what}"),
                }
            }
        }
        match table {
            // With several scenarios and one table of the report beside them all, each
            // scenario's own table is on its page.
            Some(_) if combined.is_some() && scenario.report.is_some() => {}
            Some(t) => {
                outln!("\nError indices (eq. 4.7):\n{t}");
                if let Some(page::Text { markdown, .. }) = texts.get(1) {
                    outln!("{markdown}");
                }
            }
            None if !quiet => outln!("\n(no [[window]] lies in the run: no error indices)"),
            None => {}
        }
        if !quiet || several {
            outln!("page: {}", committed.dir.join("index.html").display());
        }
        printed_any = true;
        if let Some(previous) = &committed.complete_kept {
            outln!(
                "not complete: the complete results of an earlier run stay in {}; this run's are in {}",
                previous.display(),
                committed.dir.display()
            );
        } else if interrupt::requested() {
            outln!("interrupted: the results so far are in {}", committed.dir.display());
        }
        failures.append(&mut f);
    }
    if let Some(c) = combined
        && printed_any
    {
        outln!("\n{c}");
    }
    if failures.is_empty() {
        Ok(())
    } else {
        Err(Failure::Run(format!("{} run(s) failed:\n  {}", failures.len(), failures.join("\n  "))))
    }
}
