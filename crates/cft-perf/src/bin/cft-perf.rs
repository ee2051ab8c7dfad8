//! `cft-perf`: long measurements of the co-simulation (see docs/performance.md).
//!
//! ```text
//! cft-perf overhead   [--duration S] [--repeat N] [--scenario FILE]
//!     the 2+2 system through the master's one loop (cft_cosim::run::run_with): as the
//!     cft-cosim binary runs it (CSV streamed), through FMI in memory with loggingOn = true
//!     and = false, natively, and natively with the CSV streamed as the binary streams it
//!     (the binary's path is held against that one too); medians of N interleaved
//!     repetitions
//! cft-perf scaling    [--durations 10,100,1000] [--robots 2,4,8,16] [--duration S] [--repeat N] [--fmi]
//!     cost per simulated second against duration (2 robots), then against the number of
//!     robots in a ring and all-to-all (native loop; --fmi: through the FMUs, logging off)
//! cft-perf tolerance  [--duration S] [--tolerances 1e-6,1e-7,1e-8,1e-9,1e-10]
//!     plant rel_tol = abs_tol against RHS evaluations per step, cost, and the largest
//!     |q − q(rel_tol 1e-12)| along the scenario (native loop)
//! cft-perf dynamics   [--rounds N] [--evaluations N]
//!     cft_model::forward_dynamics against the generated C (both variants), the prototype
//!     of cft_perf::proto and the precomputed cft_model::Dynamics, interleaved in
//!     short blocks over a set of states along Table 4.1; median of the per-round ratios
//! cft-perf plant      [--rounds N]
//!     the plant's communication step (h = 0.5 ms, tau from the inverse dynamics of Table
//!     4.1) at the defaults and with Dormand–Prince 5(4) at 1e-9, against one right-hand-side
//!     evaluation, interleaved blocks of 1000 steps
//! cft-perf controller [--rounds N] [--steps N] [--only model|legacy]
//!     the controller alone (ControllerModel through the Model trait: one 8-value set of q,
//!     q_other, values_set, 4 gets of tau, do_step per sample, inputs precomputed along
//!     Table 4.1) interleaved with the former hot path emulated on cft-control (compute at
//!     t_n, commit, compute at t_n + h); --only runs one loop once (for callgrind)
//! cft-perf me         [--rounds N]
//!     the plant's Model Exchange through the packaged FMU's C ABI (FMI 2.0): one
//!     fmi2GetDerivatives (after fmi2SetContinuousStates) against one native right-hand
//!     side (PlantOde::derivatives), and the full Jacobian [A B] by 12 directional
//!     derivatives against 8 + 4 right-hand sides and against PlantOde::jacobian, on states
//!     along Table 4.1, interleaved blocks
//! cft-perf once       [--loop native|native-csv|fmi|fmi-quiet|cosim] [--duration S] [--robots N] [--count]
//!     one run of one loop (for profilers: perf record, valgrind --tool=callgrind); --count
//!     adds a native run that counts the plants' RHS evaluations
//! ```
//! The FMUs are read from `$CFT_FMU_DIR` (default `build/fmus`); the scenario defaults to
//! `b-adaptation.toml` (its first variant, "adaptive").

use std::process::ExitCode;

use cft_cosim::scenario::{Scenario, Setup};
use cft_perf::{
    Fmus, LoopOptions, LoopResult, Topology, first_setup, fmu_dir, last_row_difference, median,
    run_cosim, run_fmi, run_native, run_native_csv, scenario,
};

type Error = Box<dyn std::error::Error>;

struct Args {
    command: String,
    flags: Vec<(String, String)>,
    switches: Vec<String>,
}

impl Args {
    fn parse() -> Result<Args, String> {
        let mut it = std::env::args().skip(1);
        let command = it.next().ok_or("usage: cft-perf overhead|scaling|tolerance [options]")?;
        let (mut flags, mut switches) = (vec![], vec![]);
        while let Some(flag) = it.next() {
            if flag == "--fmi" || flag == "--count" {
                switches.push(flag);
                continue;
            }
            let value = it.next().ok_or_else(|| format!("{flag} needs a value"))?;
            flags.push((flag, value));
        }
        Ok(Args { command, flags, switches })
    }

    fn get(&self, name: &str) -> Option<&str> {
        self.flags.iter().rev().find(|(f, _)| f == name).map(|(_, v)| v.as_str())
    }

    fn number(&self, name: &str, default: f64) -> Result<f64, String> {
        self.get(name)
            .map_or(Ok(default), |v| v.parse().map_err(|_| format!("{name}: not a number: {v}")))
    }

    fn list(&self, name: &str, default: &str) -> Result<Vec<f64>, String> {
        self.get(name)
            .unwrap_or(default)
            .split(',')
            .map(|v| v.trim().parse().map_err(|_| format!("{name}: not a number: {v}")))
            .collect()
    }
}

fn main() -> ExitCode {
    match real_main() {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("cft-perf: {e}");
            ExitCode::FAILURE
        }
    }
}

fn real_main() -> Result<(), Error> {
    let args = Args::parse()?;
    let file = args.get("--scenario").unwrap_or("b-adaptation.toml").to_string();
    match args.command.as_str() {
        "overhead" => overhead(
            &file,
            args.number("--duration", 10.0)?,
            args.number("--repeat", 5.0)? as usize,
        ),
        "scaling" => scaling(
            &file,
            &args.list("--durations", "10,100,1000")?,
            &args.list("--robots", "2,4,8,16")?,
            args.number("--duration", 10.0)?,
            args.number("--repeat", 3.0)? as usize,
            args.switches.iter().any(|s| s == "--fmi"),
        ),
        "tolerance" => tolerance(
            &file,
            args.number("--duration", 10.0)?,
            &args.list("--tolerances", "1e-6,1e-7,1e-8,1e-9,1e-10")?,
        ),
        "dynamics" => dynamics(
            args.number("--rounds", 41.0)? as usize,
            args.number("--evaluations", 20000.0)? as usize,
        ),
        "plant" => plant(args.number("--rounds", 21.0)? as usize),
        "me" => model_exchange(args.number("--rounds", 21.0)? as usize),
        "controller" => controller(
            args.number("--rounds", 21.0)? as usize,
            args.number("--steps", 2000.0)? as usize,
            args.get("--only"),
        ),
        "once" => once(
            &file,
            args.get("--loop").unwrap_or("native"),
            args.number("--duration", 10.0)?,
            args.number("--robots", 2.0)? as usize,
            args.switches.iter().any(|s| s == "--count"),
        ),
        other => Err(format!("unknown command {other}").into()),
    }
}

/// The medians (wall, CPU) of runs.
fn medians(r: &[LoopResult]) -> (f64, f64) {
    (
        median(&r.iter().map(|x| x.wall_seconds).collect::<Vec<_>>()),
        median(&r.iter().map(|x| x.cpu_seconds).collect::<Vec<_>>()),
    )
}

fn report(label: &str, r: &[LoopResult], native: (f64, f64)) {
    let (wall, cpu) = medians(r);
    let simulated = r[0].simulated;
    println!(
        "| {label} | {wall:.3} | {cpu:.3} | {:.1} | {:.1} | {:.2} | {:.3}× | {:.3}× |",
        simulated / wall,
        simulated / cpu,
        1e6 * cpu / r[0].steps as f64,
        cpu / native.1,
        wall / native.0,
    );
}

fn overhead(file: &str, duration: f64, repeat: usize) -> Result<(), Error> {
    let sc = scenario(file, duration)?;
    let setup = first_setup(&sc);
    let dir = fmu_dir();
    let fmus = Fmus::load(&dir)?;
    let mut runs: [Vec<LoopResult>; 5] = Default::default();
    for k in 0..repeat.max(1) {
        // Rotate the order so that a slow phase of the machine hits every variant alike.
        for v in 0..5 {
            let which = (v + k) % 5;
            let r = match which {
                0 => run_cosim(&fmus, &sc, &setup)?,
                1 => run_fmi(&fmus, &sc, &setup, 2, Topology::Ring, true, LoopOptions::default())?,
                2 => run_fmi(&fmus, &sc, &setup, 2, Topology::Ring, false, LoopOptions::default())?,
                3 => run_native(&sc, &setup, 2, Topology::Ring, LoopOptions::default())?,
                _ => run_native_csv(&sc, &setup)?,
            };
            runs[which].push(r);
        }
    }
    let native = medians(&runs[3]);
    let native_csv = medians(&runs[4]);
    println!(
        "scenario {} (first variant), {} s simulated = {} steps, median of {} runs, FMUs from {}",
        sc.name,
        runs[3][0].simulated,
        runs[3][0].steps,
        repeat,
        dir.display()
    );
    println!(
        "| loop | wall [s] | CPU [s] | RTF (wall) | RTF (CPU) | CPU µs per step (2+2) | CPU / native | wall / native |"
    );
    println!("|---|---|---|---|---|---|---|---|");
    report("cft-cosim as the binary runs it (loggingOn = false, CSV streamed)", &runs[0], native);
    report("the master's loop through FMI, loggingOn = true, in memory", &runs[1], native);
    report("the master's loop through FMI, loggingOn = false, in memory", &runs[2], native);
    report("the master's loop, native (Model trait, no ABI)", &runs[3], native);
    report("the master's loop, native, CSV streamed as the binary streams it", &runs[4], native);
    let (wall, cpu) = medians(&runs[0]);
    println!(
        "cft-cosim as the binary runs it / native with the same CSV: {:.3}× CPU, {:.3}× wall",
        cpu / native_csv.1,
        wall / native_csv.0
    );
    println!(
        "largest difference of the last recorded row against native: cosim {:e}, FMI log on {:e}, FMI log off {:e}",
        last_row_difference(&runs[0][0], &runs[3][0]),
        last_row_difference(&runs[1][0], &runs[3][0]),
        last_row_difference(&runs[2][0], &runs[3][0]),
    );
    Ok(())
}

fn timed(
    sc: &Scenario,
    setup: &Setup,
    robots: usize,
    topology: Topology,
    fmus: Option<&Fmus>,
    repeat: usize,
) -> Result<f64, Error> {
    let mut cost = vec![];
    for _ in 0..repeat.max(1) {
        let r = match fmus {
            Some(f) => {
                run_fmi(f, sc, setup, robots, topology.clone(), false, LoopOptions::default())?
            }
            None => run_native(sc, setup, robots, topology.clone(), LoopOptions::default())?,
        };
        cost.push(r.cost_per_simulated_second());
    }
    Ok(median(&cost))
}

fn scaling(
    file: &str,
    durations: &[f64],
    robots: &[f64],
    duration: f64,
    repeat: usize,
    through_fmi: bool,
) -> Result<(), Error> {
    let fmus = if through_fmi { Some(Fmus::load(&fmu_dir())?) } else { None };
    let mode = if through_fmi { "FMI loop, loggingOn = false" } else { "native loop" };
    println!(
        "{mode}; cost = CPU seconds per simulated second (median of {repeat}); RTF = 1 / cost"
    );
    println!("| simulated [s] | robots | cost [ms/s] | real-time factor | cost / first row |");
    println!("|---|---|---|---|---|");
    let mut first = None;
    for &d in durations {
        let sc = scenario(file, d)?;
        let setup = first_setup(&sc);
        let reps = if d >= 500.0 { 1 } else { repeat };
        let c = timed(&sc, &setup, 2, Topology::Ring, fmus.as_ref(), reps)?;
        let base = *first.get_or_insert(c);
        println!("| {d} | 2 | {:.2} | {:.1} | {:.3} |", 1e3 * c, 1.0 / c, c / base);
    }
    let sc = scenario(file, duration)?;
    let setup = first_setup(&sc);
    println!(
        "\n{duration} s simulated; cost per robot relative to N = {}",
        robots.first().copied().unwrap_or(2.0)
    );
    println!(
        "| robots | topology | neighbours each | cost [ms/s] | real-time factor | cost per robot [ms/s] | per robot / first |"
    );
    println!("|---|---|---|---|---|---|---|");
    for topology in [Topology::Ring, Topology::AllToAll] {
        let mut first_per_robot = None;
        for &n in robots {
            let n = n as usize;
            let c = timed(&sc, &setup, n, topology.clone(), fmus.as_ref(), repeat)?;
            let per_robot = c / n as f64;
            let base = *first_per_robot.get_or_insert(per_robot);
            println!(
                "| {n} | {} | {} | {:.2} | {:.1} | {:.3} | {:.3} |",
                topology.name(),
                topology.neighbours(n, 0).len(),
                1e3 * c,
                1.0 / c,
                1e3 * per_robot,
                per_robot / base
            );
        }
    }
    Ok(())
}

fn with_tolerance(setup: &Setup, tol: f64) -> Setup {
    let mut s = setup.clone();
    s.set_plants("rel_tol", toml::Value::Float(tol));
    s.set_plants("abs_tol", toml::Value::Float(tol));
    s
}

/// `setup` with the plants' `integrator` parameter set (1 Dormand–Prince, 2 Bogacki–Shampine).
fn with_integrator(setup: &Setup, method: i64) -> Setup {
    let mut s = setup.clone();
    s.set_plants("integrator", toml::Value::Integer(method));
    s
}

/// The plant positions q[1..4] of both robots in every recorded row.
fn positions(r: &LoopResult) -> Vec<[f64; 8]> {
    let plant_outputs = cft_perf::native::real_outputs(&fmu_plant::INTERFACE);
    let q0 = plant_outputs.iter().position(|n| n == "q[1]").expect("the plant outputs q");
    let width = plant_outputs.len();
    r.rows
        .iter()
        .map(|row| {
            let mut x = [0.0; 8];
            for k in 0..4 {
                x[k] = row[1 + q0 + k];
                x[4 + k] = row[1 + width + q0 + k];
            }
            x
        })
        .collect()
}

fn tolerance(file: &str, duration: f64, tolerances: &[f64]) -> Result<(), Error> {
    let mut sc = scenario(file, duration)?;
    sc.record_every = 1;
    let setup = first_setup(&sc);
    let counted = LoopOptions { count_evaluations: true };
    let reference = run_native(
        &sc,
        &with_tolerance(&with_integrator(&setup, 1), 1e-12),
        2,
        Topology::Ring,
        counted,
    )?;
    let q_ref = positions(&reference);
    let per_step = |r: &LoopResult| r.rhs_evaluations.unwrap_or(0) as f64 / (2.0 * r.steps as f64);
    println!(
        "scenario {}, {duration} s; reference: plant rel_tol = abs_tol = 1e-12 ({:.1} RHS evaluations per plant step)",
        sc.name,
        per_step(&reference)
    );
    println!(
        "| integrator | rel_tol = abs_tol | RHS evaluations per plant step | native cost [ms/s] | max |q − q_ref| [m, rad] |"
    );
    println!("|---|---|---|---|---|");
    for (method, &tol) in [1, 2].iter().flat_map(|m| tolerances.iter().map(move |t| (*m, t))) {
        let s = with_tolerance(&with_integrator(&setup, method), tol);
        let r = run_native(&sc, &s, 2, Topology::Ring, counted)?;
        let mut walls = vec![];
        for _ in 0..3 {
            walls.push(
                run_native(&sc, &s, 2, Topology::Ring, LoopOptions::default())?
                    .cost_per_simulated_second(),
            );
        }
        let err = positions(&r)
            .iter()
            .zip(&q_ref)
            .flat_map(|(a, b)| a.iter().zip(b).map(|(x, y)| (x - y).abs()))
            .fold(0.0, f64::max);
        let name = if method == 1 { "Dormand–Prince 5(4)" } else { "Bogacki–Shampine 3(2)" };
        println!(
            "| {name} | {tol:e} | {:.2} | {:.2} | {err:.2e} |",
            per_step(&r),
            1e3 * median(&walls)
        );
    }
    Ok(())
}

fn once(file: &str, which: &str, duration: f64, robots: usize, count: bool) -> Result<(), Error> {
    let sc = scenario(file, duration)?;
    let setup = first_setup(&sc);
    let options = LoopOptions::default();
    let r = match which {
        "native" => run_native(&sc, &setup, robots, Topology::Ring, options)?,
        "native-csv" => run_native_csv(&sc, &setup)?,
        "fmi" | "fmi-quiet" => {
            let fmus = Fmus::load(&fmu_dir())?;
            run_fmi(&fmus, &sc, &setup, robots, Topology::Ring, which == "fmi", options)?
        }
        "cosim" => run_cosim(&Fmus::load(&fmu_dir())?, &sc, &setup)?,
        other => {
            let expected = "native, native-csv, fmi, fmi-quiet or cosim";
            return Err(format!("--loop {other}: expected {expected}").into());
        }
    };
    println!(
        "{which}: {} steps ({} s simulated) in {:.3} s wall, {:.3} s CPU: real-time factor {:.1} (wall), {:.1} (CPU); {:.2} CPU µs per step",
        r.steps,
        r.simulated,
        r.wall_seconds,
        r.cpu_seconds,
        r.real_time_factor(),
        r.cpu_real_time_factor(),
        1e6 * r.cpu_seconds / r.steps as f64
    );
    if count {
        let counted = run_native(
            &sc,
            &setup,
            robots,
            Topology::Ring,
            LoopOptions { count_evaluations: true },
        )?;
        let evaluations = counted.rhs_evaluations.unwrap_or(0) as f64;
        println!(
            "plant RHS evaluations per plant step: {:.2}",
            evaluations / (robots as f64 * counted.steps as f64)
        );
    }
    Ok(())
}

fn dynamics(rounds: usize, evaluations: usize) -> Result<(), Error> {
    use cft_perf::csym::{self, Variant};
    use cft_perf::thread_cpu_seconds;
    use std::hint::black_box;

    let p = cft_model::Parameters::table_b1(cft_model::Robot::One);
    let trajectory = cft_model::SineTrajectory::table_4_1();
    // 64 states along the Table 4.1 motion (positions, velocities) with a gravity torque.
    let states: Vec<_> = (0..64)
        .map(|k| {
            let s = trajectory.joint(0.1 * k as f64).expect("Table 4.1 is reachable");
            let tau = cft_model::gravity(&p, &cft_model::Trig::new(&s.q));
            (s.q, s.qd, tau)
        })
        .collect();
    let time = |f: &dyn Fn(usize) -> f64| {
        let started = thread_cpu_seconds();
        let mut acc = 0.0;
        for k in 0..evaluations {
            acc += f(k % states.len());
        }
        black_box(acc);
        1e9 * (thread_cpu_seconds() - started) / evaluations as f64
    };
    let rust = |k: usize| {
        let (q, qd, tau) = &states[k];
        cft_model::forward_dynamics(&p, black_box(q), black_box(qd), tau).map_or(0.0, |a| a[0])
    };
    let c_trig = |k: usize| {
        let (q, qd, tau) = &states[k];
        csym::forward_dynamics(Variant::Trig, &p, black_box(q), black_box(qd), tau)
            .map_or(0.0, |a| a[0])
    };
    let c_poly = |k: usize| {
        let (q, qd, tau) = &states[k];
        csym::forward_dynamics(Variant::Poly, &p, black_box(q), black_box(qd), tau)
            .map_or(0.0, |a| a[0])
    };
    let proto = |k: usize| {
        let (q, qd, tau) = &states[k];
        cft_perf::proto::forward_dynamics_exp_friction(&p, black_box(q), black_box(qd), tau)
            .map_or(0.0, |a| a[0])
    };
    // The precomputed path, built once outside the timed blocks.
    let fast = cft_model::Dynamics::new(&p);
    let structured = |k: usize| {
        let (q, qd, tau) = &states[k];
        dynamics_forward(black_box(&fast), black_box(q), black_box(qd), tau).map_or(0.0, |a| a[0])
    };
    const N: usize = 5;
    let mut ns_all: [Vec<f64>; N] = Default::default();
    let mut ratio: [Vec<f64>; N] = Default::default();
    for round in 0..rounds.max(1) {
        // Rotate the order inside each round.
        let mut ns = [0.0; N];
        for v in 0..N {
            let which = (v + round) % N;
            ns[which] = match which {
                0 => time(&rust),
                1 => time(&c_trig),
                2 => time(&c_poly),
                3 => time(&proto),
                _ => time(&structured),
            };
        }
        for i in 0..N {
            ns_all[i].push(ns[i]);
            ratio[i].push(ns[0] / ns[i]);
        }
    }
    let labels = [
        "cft_model::forward_dynamics (Rust, free function)",
        "generated C, CSE, trig (-O2)",
        "generated C, CSE, poly (-O2)",
        "prototype: cft-model terms + exp-form friction",
        "cft_model::Dynamics::forward_dynamics (precomputed)",
    ];
    println!(
        "forward dynamics, {evaluations} evaluations per block, {rounds} rounds, CPU time, medians:"
    );
    println!("| implementation | ns per evaluation | free function / this |");
    println!("|---|---|---|");
    for i in 0..N {
        println!("| {} | {:.0} | {:.3} |", labels[i], median(&ns_all[i]), median(&ratio[i]));
    }
    let poly_over_fast: Vec<f64> = ns_all[2].iter().zip(&ns_all[4]).map(|(c, f)| c / f).collect();
    println!(
        "generated C poly / Dynamics (median of the per-round ratios): {:.3}",
        median(&poly_over_fast)
    );
    Ok(())
}

/// `Dynamics::forward_dynamics` kept out of line, so that callgrind attributes its
/// instructions (the free function and the C are out of line already).
#[inline(never)]
fn dynamics_forward(
    d: &cft_model::Dynamics,
    q: &cft_model::Vec4,
    qd: &cft_model::Vec4,
    tau: &cft_model::Vec4,
) -> Result<cft_model::Vec4, cft_model::DynamicsError> {
    d.forward_dynamics(q, qd, tau)
}

/// The cost of the plant's Model Exchange (see the `me` command in the module doc).
fn model_exchange(rounds: usize) -> Result<(), Error> {
    use cft_cosim::linearize::{Instance, Point, Setting};
    use cft_perf::thread_cpu_seconds;
    use fmu_plant::State;
    use fmu_plant::ode::PlantOde;
    use std::hint::black_box;

    const POINTS: usize = 500;
    let path = fmu_dir().join("cft_plant.fmu");
    let loaded = cft_cosim::loaded::load(&path, cft_cosim::fmu_archive::Version::Fmi2, None)?;
    let point = Point { settings: vec![Setting { name: "robot".into(), value: 1.0 }], time: 0.0 };
    let mut fmu = Instance::at(&loaded, &point)?;
    let mut native = fmu_plant::PlantModel::new();
    let ode = PlantOde::of(&native);
    // States along Table 4.1, torques from its inverse dynamics.
    let params = *ode.parameters();
    let trajectory = cft_model::SineTrajectory::table_4_1();
    let points: Vec<(State, cft_model::Vec4)> = (0..POINTS)
        .map(|n| {
            let s = trajectory.joint(n as f64 * 0.01).expect("Table 4.1 is reachable");
            let mut x = State::zeros();
            x.fixed_rows_mut::<4>(0).copy_from(&s.q);
            x.fixed_rows_mut::<4>(4).copy_from(&s.qd);
            (x, cft_model::inverse_dynamics(&params, &s.q, &s.qd, &s.qdd))
        })
        .collect();
    let (states, derivatives, inputs) =
        (fmu.state_vrs.clone(), fmu.derivative_vrs.clone(), fmu.input_vrs.clone());
    let knowns: Vec<u32> = states.iter().chain(&inputs).copied().collect();
    // Each block: CPU ns per point.
    let mut block = |which: usize| -> Result<f64, String> {
        let c0 = thread_cpu_seconds();
        let mut acc = 0.0;
        let mut dx = [0.0; 8];
        let mut column = [0.0; 8];
        for (x, tau) in &points {
            match which {
                0 => {
                    fmu.set_states(x.as_slice())?;
                    fmu.derivatives(&mut dx)?;
                    acc += dx[7];
                }
                1 => acc += ode.derivatives(black_box(x), tau).map(|d| d[7]).unwrap_or(0.0),
                2 => {
                    fmu.set_states(x.as_slice())?;
                    for &k in &knowns {
                        fmu.directional(&derivatives, &[k], &[1.0], &mut column)?;
                        acc += column[7];
                    }
                }
                3 => {
                    for j in 0..12 {
                        let (mut xs, mut us) = (*x, *tau);
                        if j < 8 {
                            xs[j] += 1e-7;
                        } else {
                            us[j - 8] += 1e-7;
                        }
                        acc += ode.derivatives(black_box(&xs), &us).map(|d| d[7]).unwrap_or(0.0);
                    }
                }
                4 => acc += ode.jacobian(black_box(x), tau).map(|l| l.a[(7, 7)]).unwrap_or(0.0),
                _ => {
                    use fmi_runtime::Model;
                    native.set_continuous_states(x.as_slice()).map_err(|e| e.to_string())?;
                    for (k, &known) in knowns.iter().enumerate() {
                        if k == 8 {
                            for (i, &vr) in inputs.iter().enumerate() {
                                native.set_real(vr, tau[i]).map_err(|e| e.to_string())?;
                            }
                        }
                        native
                            .directional_derivative(&derivatives, &[known], &[1.0], &mut column)
                            .map_err(|e| e.to_string())?;
                        acc += column[7];
                    }
                }
            }
        }
        black_box(acc);
        Ok(1e9 * (thread_cpu_seconds() - c0) / POINTS as f64)
    };
    let mut ns: Vec<Vec<f64>> = vec![vec![]; 6];
    for round in 0..rounds.max(1) {
        for v in 0..6 {
            let which = (v + round) % 6;
            ns[which].push(block(which)?);
        }
    }
    let m: Vec<f64> = ns.iter().map(|v| median(v)).collect();
    println!(
        "plant Model Exchange, {POINTS} states along Table 4.1 per block, {rounds} rounds interleaved, CPU ns per state, medians:"
    );
    println!("| what | ns | ratio |");
    println!("|---|---|---|");
    println!(
        "| fmi2SetContinuousStates + fmi2GetDerivatives (C ABI of the packaged FMU) | {:.0} | {:.2} × one native RHS |",
        m[0],
        m[0] / m[1]
    );
    println!("| one native right-hand side (PlantOde::derivatives) | {:.0} | 1 |", m[1]);
    println!(
        "| [A B] by 12 fmi2GetDirectionalDerivative (after fmi2SetContinuousStates) | {:.0} | {:.2} × 12 native RHS |",
        m[2],
        m[2] / m[3]
    );
    println!(
        "| 8 + 4 native right-hand sides (what one-sided differences cost) | {:.0} | 1 |",
        m[3]
    );
    println!(
        "| [A B] natively in one dual evaluation (PlantOde::jacobian) | {:.0} | {:.2} × 12 native RHS |",
        m[4],
        m[4] / m[3]
    );
    println!(
        "| the same 12 directional derivatives through the Model trait (no C ABI) | {:.0} | {:.2} × 12 native RHS |",
        m[5],
        m[5] / m[3]
    );
    Ok(())
}

fn plant(rounds: usize) -> Result<(), Error> {
    use cft_perf::thread_cpu_seconds;
    use fmi_runtime::{Experiment, InstanceContext, Model, NoLog};
    use fmu_plant::PlantModel;
    use fmu_plant::interface::{VR_ABS_TOL, VR_INTEGRATOR, VR_REL_TOL, VR_RHS_EVALUATIONS, VR_TAU};
    use std::hint::black_box;

    const H: f64 = 0.5e-3;
    const STEPS: usize = 1000;
    let context = InstanceContext { instance_name: "perf".into(), resource_dir: None };
    // `integrator`, tolerance: None = the plant's defaults.
    let initialized = |setting: Option<(i32, f64)>| -> Result<PlantModel, String> {
        let mut p = PlantModel::instantiate(&context).map_err(|e| e.to_string())?;
        if let Some((method, tol)) = setting {
            p.set_integer(VR_INTEGRATOR, method).map_err(|e| e.to_string())?;
            p.set_real(VR_REL_TOL, tol).map_err(|e| e.to_string())?;
            p.set_real(VR_ABS_TOL, tol).map_err(|e| e.to_string())?;
        }
        let experiment = Experiment { start_time: 0.0, stop_time: None, tolerance: None };
        p.enter_initialization(&experiment, &mut NoLog).map_err(|e| e.to_string())?;
        p.exit_initialization(&mut NoLog).map_err(|e| e.to_string())?;
        Ok(p)
    };
    let default = initialized(None)?;
    let dormand_prince = initialized(Some((1, 1e-9)))?;
    let params = *default.parameters();
    let trajectory = cft_model::SineTrajectory::table_4_1();
    let taus: Vec<cft_model::Vec4> = (0..STEPS)
        .map(|n| {
            let s = trajectory.joint(n as f64 * H).expect("Table 4.1 is reachable");
            cft_model::inverse_dynamics(&params, &s.q, &s.qd, &s.qdd)
        })
        .collect();
    // The states the steps pass through (for the one-evaluation block) and the evaluations.
    let mut states = vec![];
    let mut counts = [0i64; 2];
    for (which, start) in [&default, &dormand_prince].into_iter().enumerate() {
        let mut p = start.clone();
        for (n, tau) in taus.iter().enumerate() {
            for i in 0..4 {
                p.set_real(VR_TAU + i as u32, tau[i]).map_err(|e| e.to_string())?;
            }
            p.do_step(n as f64 * H, H, &mut NoLog).map_err(|e| e.to_string())?;
            counts[which] += i64::from(p.get_integer(VR_RHS_EVALUATIONS));
            if which == 0 {
                states.push((*p.state(), *tau));
            }
        }
    }
    let do_step = |start: &PlantModel| -> Result<f64, String> {
        let mut p = start.clone();
        let c0 = thread_cpu_seconds();
        for (n, tau) in taus.iter().enumerate() {
            for i in 0..4 {
                p.set_real(VR_TAU + i as u32, tau[i]).map_err(|e| e.to_string())?;
            }
            p.do_step(n as f64 * H, H, &mut NoLog).map_err(|e| e.to_string())?;
        }
        black_box(p.state());
        Ok(1e9 * (thread_cpu_seconds() - c0) / STEPS as f64)
    };
    let one_evaluation = || -> f64 {
        let c0 = thread_cpu_seconds();
        let mut acc = 0.0;
        for (x, tau) in &states {
            acc += default.ode(black_box(x), tau).map(|dx| dx[7]).unwrap_or(0.0);
        }
        black_box(acc);
        1e9 * (thread_cpu_seconds() - c0) / STEPS as f64
    };
    let (mut a, mut b, mut c, mut ra, mut rb) = (vec![], vec![], vec![], vec![], vec![]);
    for round in 0..rounds.max(1) {
        let mut ns = [0.0; 3];
        for v in 0..3 {
            let which = (v + round) % 3;
            ns[which] = match which {
                0 => do_step(&default)?,
                1 => do_step(&dormand_prince)?,
                _ => one_evaluation(),
            };
        }
        a.push(ns[0]);
        b.push(ns[1]);
        c.push(ns[2]);
        ra.push(ns[0] / ns[2]);
        rb.push(ns[1] / ns[2]);
    }
    let per_step = |n: i64| n as f64 / STEPS as f64;
    println!(
        "plant, {STEPS} steps of 0.5 ms per block along Table 4.1 (tau = inverse dynamics), {rounds} rounds interleaved, CPU ns per step, medians:"
    );
    println!("| block | RHS evaluations per step | ns per step | / one evaluation |");
    println!("|---|---|---|---|");
    println!(
        "| PlantModel::do_step, defaults (Bogacki–Shampine 3(2), 1e-8) | {:.2} | {:.0} | {:.2} |",
        per_step(counts[0]),
        median(&a),
        median(&ra)
    );
    println!(
        "| PlantModel::do_step, Dormand–Prince 5(4), 1e-9 | {:.2} | {:.0} | {:.2} |",
        per_step(counts[1]),
        median(&b),
        median(&rb)
    );
    println!("| one right-hand-side evaluation (PlantModel::ode) | 1 | {:.0} | 1 |", median(&c));
    Ok(())
}

/// The controller's per-sample cost (see the `controller` command in the module doc).
fn controller(rounds: usize, steps: usize, only: Option<&str>) -> Result<(), Error> {
    use cft_control::{Controller, Inputs};
    use cft_perf::thread_cpu_seconds;
    use fmi_runtime::{Experiment, InstanceContext, Model, NoLog};
    use fmu_controller::ControllerModel;
    use fmu_controller::interface::{VR_K, VR_Q, VR_TAU, VR_THETA_REL_ERROR};
    use std::hint::black_box;

    const H: f64 = 0.5e-3;
    let context = InstanceContext { instance_name: "perf".into(), resource_dir: None };
    let mut start = ControllerModel::instantiate(&context).map_err(|e| e.to_string())?;
    // §4.2 after the switch: q1 adaptive with +50 % error, k = 0.1.
    for p in [0, 4, 8] {
        start.set_real(VR_THETA_REL_ERROR + p, 0.5).map_err(|e| e.to_string())?;
    }
    start.set_real(VR_K, 0.1).map_err(|e| e.to_string())?;
    start.values_set().map_err(|e| e.to_string())?;
    let experiment = Experiment { start_time: 0.0, stop_time: None, tolerance: None };
    start.enter_initialization(&experiment, &mut NoLog).map_err(|e| e.to_string())?;
    start.exit_initialization(&mut NoLog).map_err(|e| e.to_string())?;
    let trajectory = cft_model::SineTrajectory::table_4_1();
    // Own and other position: the trajectory with small, different, moving offsets.
    let inputs: Vec<[f64; 8]> = (0..steps)
        .map(|n| {
            let t = n as f64 * H;
            let q = trajectory.joint(t).expect("Table 4.1 is reachable").q;
            let (a, b) = (1e-3 * (7.0 * t).sin(), 1e-3 * (5.0 * t).cos());
            std::array::from_fn(|i| if i < 4 { q[i] + a } else { q[i - 4] - b })
        })
        .collect();
    let model_loop = || -> Result<f64, String> {
        let mut m = start.clone();
        let mut acc = 0.0;
        let c0 = thread_cpu_seconds();
        for (n, x) in inputs.iter().enumerate() {
            for (i, &v) in x.iter().enumerate() {
                m.set_real(VR_Q + i as u32, v).map_err(|e| e.to_string())?;
            }
            m.values_set().map_err(|e| e.to_string())?;
            for i in 0..4 {
                acc += m.get_real(VR_TAU + i);
            }
            m.do_step(n as f64 * H, H, &mut NoLog).map_err(|e| e.to_string())?;
        }
        black_box(acc);
        Ok(1e9 * (thread_cpu_seconds() - c0) / steps as f64)
    };
    // The former control flow on cft-control: full compute at t_n (values_set), commit, and
    // a full compute at t_n + h with the old inputs (do_step). No FMU bookkeeping, so it is
    // a lower bound of the former model's cost.
    let ctrl0: Controller = start.controller().clone();
    let legacy_loop = || -> f64 {
        let mut c = ctrl0.clone();
        let mut acc = 0.0;
        let c0 = thread_cpu_seconds();
        for (n, x) in inputs.iter().enumerate() {
            let t = n as f64 * H;
            let q = cft_model::Vec4::new(x[0], x[1], x[2], x[3]);
            let qo = cft_model::Vec4::new(x[4], x[5], x[6], x[7]);
            let inp = Inputs { q, neighbours_sum: qo, n_neighbours: 1 };
            let out = c.compute(t, &inp);
            acc += out.tau.sum();
            c.commit(t, H, &inp, &out);
            let next = c.compute(t + H, &inp);
            acc += next.desired.q[0] + next.theta_hat[0];
        }
        black_box(acc);
        1e9 * (thread_cpu_seconds() - c0) / steps as f64
    };
    match only {
        Some("model") => {
            println!("ControllerModel: {:.0} ns per sample", model_loop()?);
            return Ok(());
        }
        Some("legacy") => {
            println!("former compute/commit/compute: {:.0} ns per sample", legacy_loop());
            return Ok(());
        }
        Some(other) => return Err(format!("--only {other}: expected model or legacy").into()),
        None => {}
    }
    let (mut a, mut b, mut r) = (vec![], vec![], vec![]);
    for round in 0..rounds.max(1) {
        let (x, y) = if round % 2 == 0 {
            let x = model_loop()?;
            (x, legacy_loop())
        } else {
            let y = legacy_loop();
            (model_loop()?, y)
        };
        a.push(x);
        b.push(y);
        r.push(y / x);
    }
    println!(
        "controller, {steps} samples of 0.5 ms per block, {rounds} interleaved rounds, CPU ns per sample, medians:"
    );
    println!("| loop | ns per sample |");
    println!("|---|---|");
    println!(
        "| ControllerModel: set q, q_other; values_set; get tau; do_step | {:.0} |",
        median(&a)
    );
    println!(
        "| former flow on cft-control: compute(t_n), commit, compute(t_n + h) | {:.0} |",
        median(&b)
    );
    println!("former / ControllerModel = {:.3}", median(&r));
    Ok(())
}
