//! The master runs the FMI 3.0 FMUs (`<fmus>/fmi3/`) exactly as it runs the FMI 2.0 pair:
//! scenario (b), both variants, gives the same error indices and the same recorded signals,
//! bit for bit; and `cft-cosim check --fmi 3` accepts the scenario against the FMI 3.0 FMUs.
//!
//! Needs the packaged FMUs (`cargo run -p fmu-pack --release`, or `$CFT_FMU_DIR`).

use std::path::{Path, PathBuf};

use cft_cosim::run::{Options, run_with};
use cft_cosim::scenario::Window;
use cft_cosim::{RunResult, Scenario};

fn repo_root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

fn fmu_dir() -> PathBuf {
    std::env::var_os("CFT_FMU_DIR")
        .map(|d| repo_root().join(d))
        .unwrap_or_else(|| repo_root().join("build/fmus"))
}

fn path(dir: &Path, name: &str) -> PathBuf {
    let p = dir.join(name);
    assert!(p.is_file(), "{} is missing: run `cargo run -p fmu-pack --release`", p.display());
    p
}

/// Scenario (b), cut to 12 s, with two windows inside it (the file's are at 200 s and later).
fn scenario() -> Scenario {
    let mut s = Scenario::from_file(&repo_root().join("scenarios/b-adaptation.toml"))
        .unwrap()
        .with_duration(12.0)
        .unwrap();
    s.windows = vec![Window { from: 2.0, to: 12.0 }, Window { from: 10.0, to: 12.0 }];
    s
}

fn bits(rows: &[Vec<f64>]) -> Vec<Vec<u64>> {
    rows.iter().map(|r| r.iter().map(|x| x.to_bits()).collect()).collect()
}

#[test]
fn scenario_b_gives_identical_indices_and_signals_with_the_fmi3_fmus() {
    let dir = fmu_dir();
    let plant2 = cft_cosim::fmi2::Fmu::load(&path(&dir, "cft_plant.fmu")).unwrap();
    let controller2 = cft_cosim::fmi2::Fmu::load(&path(&dir, "cft_controller.fmu")).unwrap();
    let plant3 = cft_cosim::fmi3::Fmu::load(&path(&dir, "fmi3/cft_plant.fmu")).unwrap();
    let controller3 = cft_cosim::fmi3::Fmu::load(&path(&dir, "fmi3/cft_controller.fmu")).unwrap();
    let s = scenario();
    let runs = s.runs();
    assert_eq!(runs.len(), 2, "non-adaptive and adaptive");
    for (name, setup) in &runs {
        let r2: RunResult =
            run_with(&s, name, setup, &plant2, &controller2, Options::default()).unwrap();
        let r3: RunResult =
            run_with(&s, name, setup, &plant3, &controller3, Options::default()).unwrap();
        assert_eq!(r3.columns, r2.columns, "{name}: the same outputs in the same order");
        assert_eq!(r3.steps, r2.steps);
        assert_eq!(bits(&r3.rows), bits(&r2.rows), "{name}: every recorded value");
        assert_eq!(r3.indices.len(), 2);
        for (i2, i3) in r2.indices.iter().zip(&r3.indices) {
            let (a, b): (Vec<u64>, Vec<u64>) = (
                i2.values.iter().map(|x| x.to_bits()).collect(),
                i3.values.iter().map(|x| x.to_bits()).collect(),
            );
            assert_eq!(a, b, "{name}: indices over {:?}", i2.window);
            assert!(i2.values.iter().all(|x| x.is_finite() && *x > 0.0), "{name}: {:?}", i2.values);
        }
    }
}

#[test]
fn check_with_fmi_3_accepts_scenario_b_against_the_fmi3_fmus() {
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_cft-cosim"))
        .current_dir(repo_root())
        .args(["check", "scenarios/b-adaptation.toml", "--fmi", "3", "--fmus"])
        .arg(fmu_dir())
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(out.status.success(), "{stdout}{}", String::from_utf8_lossy(&out.stderr));
    assert!(stdout.contains("fmi3"), "{stdout}");
    let bad = std::process::Command::new(env!("CARGO_BIN_EXE_cft-cosim"))
        .args(["check", "scenarios/b-adaptation.toml", "--fmi", "4"])
        .current_dir(repo_root())
        .output()
        .unwrap();
    assert_eq!(bad.status.code(), Some(2), "FMI 4 does not exist");
}
