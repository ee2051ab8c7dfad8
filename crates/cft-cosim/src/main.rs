//! `cft-cosim run <scenario.toml> [--fmus DIR] [--out DIR] [--duration SECONDS]`
//!
//! Runs every variant of the scenario, prints the error-index table and writes
//! `<out>/<scenario>/<variant>/signals.csv`, the report's figures as PNG, and
//! `<out>/<scenario>/indices.md`.

use std::path::PathBuf;
use std::process::ExitCode;

use cft_cosim::{RunResult, Scenario, index_table, plot, run, slave::Fmu};
use indicatif::{MultiProgress, ProgressBar, ProgressStyle};

struct Args {
    scenario: PathBuf,
    fmus: PathBuf,
    out: PathBuf,
    duration: Option<f64>,
}

const USAGE: &str =
    "usage: cft-cosim run <scenario.toml> [--fmus DIR] [--out DIR] [--duration SECONDS]";

fn parse_args() -> Result<Args, String> {
    let mut it = std::env::args().skip(1);
    if it.next().as_deref() != Some("run") {
        return Err(USAGE.into());
    }
    let scenario = it.next().ok_or(USAGE)?.into();
    let mut args = Args { scenario, fmus: "build/fmus".into(), out: "out".into(), duration: None };
    while let Some(flag) = it.next() {
        let value = it.next().ok_or_else(|| format!("{flag} needs a value\n{USAGE}"))?;
        match flag.as_str() {
            "--fmus" => args.fmus = value.into(),
            "--out" => args.out = value.into(),
            "--duration" => {
                args.duration =
                    Some(value.parse().map_err(|_| format!("--duration: not a number: {value}"))?)
            }
            _ => return Err(format!("unknown option {flag}\n{USAGE}")),
        }
    }
    Ok(args)
}

fn main() -> ExitCode {
    match real_main() {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("cft-cosim: {e}");
            ExitCode::FAILURE
        }
    }
}

fn real_main() -> Result<(), Box<dyn std::error::Error>> {
    cft_cosim::fmu_log::install();
    let args = parse_args()?;
    let mut scenario = Scenario::from_file(&args.scenario)?;
    if let Some(d) = args.duration {
        scenario = scenario.shortened(d);
    }
    let plant_path = args.fmus.join("cft_plant.fmu");
    let controller_path = args.fmus.join("cft_controller.fmu");
    let dir = args.out.join(&scenario.name);
    std::fs::create_dir_all(&dir)?;
    println!("scenario {}: {}", scenario.name, scenario.description);
    // The variants are independent co-simulations: run them on parallel threads, each with
    // its own unpacked copies of the FMUs.
    let bars = MultiProgress::new();
    let style =
        ProgressStyle::with_template("{msg:>16} [{bar:40}] {percent:>3}% sim {prefix} eta {eta}")?;
    let runs = scenario.runs();
    // A failed run gives its message and, when it failed while stepping, what it recorded.
    type Failure = (String, Option<Box<RunResult>>);
    let results: Vec<Result<RunResult, Failure>> = std::thread::scope(|scope| {
        let handles: Vec<_> = runs
            .iter()
            .map(|(name, setup)| {
                let bar = bars.add(
                    ProgressBar::new(1000).with_message(name.clone()).with_style(style.clone()),
                );
                let (scenario, plant_path, controller_path) =
                    (&scenario, &plant_path, &controller_path);
                scope.spawn(move || -> Result<RunResult, Failure> {
                    let plant = Fmu::load(plant_path).map_err(|e| (e.to_string(), None))?;
                    let controller =
                        Fmu::load(controller_path).map_err(|e| (e.to_string(), None))?;
                    let mut progress = |t: f64, stop: f64| {
                        bar.set_position((1000.0 * t / stop) as u64);
                        bar.set_prefix(format!("{t:.0}/{stop:.0} s"));
                    };
                    let r = run::run(scenario, name, setup, &plant, &controller, &mut progress)
                        .map_err(|e| {
                            let message = format!("{name}: {e}");
                            match e {
                                run::RunError::Step { partial, .. } => (message, Some(partial)),
                                _ => (message, None),
                            }
                        })?;
                    bar.finish_and_clear();
                    Ok(r)
                })
            })
            .collect();
        handles
            .into_iter()
            .map(|h| h.join().unwrap_or_else(|_| Err(("a run panicked".into(), None))))
            .collect()
    });
    // A failed variant (e.g. an unstable k that drives a plant out of its valid model) does
    // not cost the others their results.
    let (results, failures): (Vec<_>, Vec<_>) = results.into_iter().partition(Result::is_ok);
    let results: Vec<RunResult> = results.into_iter().map(Result::unwrap).collect();
    let (failures, partials): (Vec<String>, Vec<Option<Box<RunResult>>>) =
        failures.into_iter().map(|r| r.err().unwrap()).unzip();
    // What a failed run recorded before it failed, for looking at the failure.
    for r in partials.iter().flatten() {
        let rdir = dir.join(&r.name);
        std::fs::create_dir_all(&rdir)?;
        r.write_csv(&rdir.join("signals.csv"))?;
        for fig in plot::FIGURES {
            plot::draw(r, fig, &rdir)?;
        }
        let until = r.rows.last().map_or(0.0, |row| row[0]);
        println!(
            "  {}: FAILED; what it recorded up to t = {until} s is in {}",
            r.name,
            rdir.display()
        );
    }
    for r in &results {
        let rdir = dir.join(&r.name);
        std::fs::create_dir_all(&rdir)?;
        r.write_csv(&rdir.join("signals.csv"))?;
        for fig in plot::FIGURES {
            plot::draw(r, fig, &rdir)?;
        }
        println!(
            "  {}: {} steps of {} s in {:.1} s wall ({:.0}x real time); results in {}",
            r.name,
            r.steps,
            scenario.step,
            r.wall_seconds,
            scenario.duration / r.wall_seconds,
            rdir.display()
        );
    }
    let table = index_table(&scenario, &results);
    std::fs::write(dir.join("indices.md"), &table)?;
    println!("\nError indices (eq. 4.7):\n{table}");
    if failures.is_empty() {
        Ok(())
    } else {
        Err(format!("{} run(s) failed:\n  {}", failures.len(), failures.join("\n  ")).into())
    }
}
