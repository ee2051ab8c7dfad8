//! The aarch64 Linux binaries run for real: the master built for aarch64 Linux (glibc 2.17,
//! with cargo-zigbuild and zig as fmu-pack builds the FMUs) runs 20 s of scenario (b), both
//! variants, under `qemu-aarch64 -L /usr/aarch64-linux-gnu` (Debian's `qemu-user` and
//! `libc6-arm64-cross`, which `scripts/setup.sh` installs), through the aarch64 binaries:
//!
//! - `--fmi 2` with the FMI 2.0 archives for aarch64 hosts (`<fmus>/aarch64-linux/`, whose
//!   `binaries/linux64/` holds the aarch64 binary: the folder FMI 2.0 importers read there);
//! - `--fmi 3` with the FMI 3.0 archives (`<fmus>/fmi3/`), from which the aarch64 master
//!   picks `binaries/aarch64-linux/`;
//!
//! and the positions `q` of both plants must match the x86_64 master's run of the same
//! scenario (the x86_64 binaries) to 1e-9 at every recorded sample. The scenario's encoders
//! are ideal, so the closed loop contracts the last-bit differences of the two C libraries'
//! `sin`/`cos` instead of turning one into an encoder count. An FMI 3.0 archive without the
//! `aarch64-linux` folder is refused by the aarch64 master with a message naming it: it does
//! not fall back on another platform's binary.
//!
//! Not skipped when a tool is missing: without qemu-aarch64 (or `$CFT_QEMU_AARCH64`), the
//! aarch64 glibc or the cross-build tools the test fails and says what to install. It is
//! skipped, with the reason printed, only where it cannot mean anything: on a host that is
//! not x86_64 Linux.

mod common;

use fmu_pack::build::{Tools, cross_venv};
use fmu_pack::platform::AARCH64_LINUX;
use std::io::{Read, Write};
use std::path::{Path, PathBuf};
use std::process::Command;

/// The scenario, its length and the recording interval (20 steps: 10 ms).
const SCENARIO: &str = "scenarios/b-adaptation.toml";
const DURATION: &str = "20";
const RECORD_EVERY: &str = "record_every=20";
/// The largest difference allowed between the aarch64 and the x86_64 positions.
const Q_TOLERANCE: f64 = 1e-9;
/// The sysroot qemu-aarch64 finds the aarch64 glibc in (Debian's libc6-arm64-cross).
const SYSROOT: &str = "/usr/aarch64-linux-gnu";
const SETUP: &str = "run `bash scripts/setup.sh` (Debian packages qemu-user and \
                     libc6-arm64-cross, the Rust target aarch64-unknown-linux-gnu)";

/// `$CFT_QEMU_AARCH64`, else `qemu-aarch64` on PATH.
fn find_qemu() -> PathBuf {
    if let Some(q) = std::env::var_os("CFT_QEMU_AARCH64") {
        return PathBuf::from(q);
    }
    let path = std::env::var_os("PATH").unwrap_or_default();
    std::env::split_paths(&path)
        .map(|d| d.join("qemu-aarch64"))
        .find(|p| p.is_file())
        .unwrap_or_else(|| panic!("qemu-aarch64 not found on PATH: {SETUP}"))
}

/// Whether this host can run the test at all (it cross-builds from x86_64 Linux).
fn host_can_run() -> bool {
    let ok = cfg!(all(target_os = "linux", target_arch = "x86_64"));
    if !ok {
        println!(
            "skipped: the aarch64 test cross-builds and emulates from an x86_64 Linux host, \
             this is {} {}",
            std::env::consts::OS,
            std::env::consts::ARCH
        );
    }
    ok
}

/// The master built for aarch64 Linux, in its own target directory (kept between runs).
fn aarch64_master() -> PathBuf {
    let root = common::repo_root();
    let tools = Tools::discover(&cross_venv(&root), &[&AARCH64_LINUX])
        .unwrap_or_else(|e| panic!("the cross-build tools: {e}"));
    let zigbuild = tools.cargo_zigbuild.expect("cargo-zigbuild");
    let zig = tools.ziglang.expect("zig").join("zig");
    let target_dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join("aarch64-master");
    let slice = &AARCH64_LINUX.slices[0];
    let status = Command::new(&zigbuild)
        .current_dir(&root)
        .args(["build", "--release", "-p", "cft-cosim", "--bin", "cft-cosim", "--target"])
        .arg(slice.cargo_target)
        .arg("--target-dir")
        .arg(&target_dir)
        .env("CARGO_ZIGBUILD_ZIG_PATH", &zig)
        // Line tables are of no use here; the code is the release code.
        .env("CARGO_PROFILE_RELEASE_DEBUG", "0")
        .status()
        .unwrap_or_else(|e| panic!("{}: {e}", zigbuild.display()));
    assert!(
        status.success(),
        "building cft-cosim for {} failed ({status}); if the target is missing: {SETUP}",
        slice.cargo_target
    );
    let exe = target_dir.join(slice.rust_target).join("release/cft-cosim");
    assert!(exe.is_file(), "{} missing after the build", exe.display());
    exe
}

/// How the master is started: natively (x86_64) or under qemu-aarch64.
enum Master {
    Native,
    Qemu { qemu: PathBuf, exe: PathBuf },
}

impl Master {
    fn command(&self) -> Command {
        match self {
            Master::Native => Command::new(env!("CARGO_BIN_EXE_cft-cosim")),
            Master::Qemu { qemu, exe } => {
                let mut c = Command::new(qemu);
                c.arg("-L").arg(SYSROOT).arg(exe);
                c
            }
        }
    }

    /// Runs the scenario with the FMUs of `fmus` under `--fmi fmi`, into `out`; returns the
    /// master's output on failure.
    fn run(&self, fmus: &Path, fmi: &str, out: &Path) -> Result<(), String> {
        let scenario = common::repo_root().join(SCENARIO);
        let output = self
            .command()
            .arg("run")
            .arg(&scenario)
            .arg("--fmus")
            .arg(fmus)
            .args(["--fmi", fmi, "--duration", DURATION, "--set", RECORD_EVERY, "-q", "--out"])
            .arg(out)
            .output()
            .expect("the master starts");
        if output.status.success() {
            Ok(())
        } else {
            Err(format!(
                "exit {}: {}{}",
                output.status,
                String::from_utf8_lossy(&output.stdout),
                String::from_utf8_lossy(&output.stderr)
            ))
        }
    }
}

/// The columns `plant<i>.q[<j>]` of a run's signals.csv: (time, positions) per row.
fn positions(csv: &Path) -> Vec<(f64, Vec<f64>)> {
    let text = std::fs::read_to_string(csv).unwrap_or_else(|e| panic!("{}: {e}", csv.display()));
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().expect("a header").split(',').collect();
    let columns: Vec<usize> = (0..header.len())
        .filter(|&i| header[i].starts_with("plant") && header[i].contains(".q["))
        .collect();
    assert_eq!(columns.len(), 8, "{}: q[1..4] of two plants in {header:?}", csv.display());
    lines
        .map(|l| {
            let cells: Vec<f64> = l.split(',').map(|c| c.parse().expect("a number")).collect();
            (cells[0], columns.iter().map(|&i| cells[i]).collect())
        })
        .collect()
}

/// The largest |q_aarch64 − q_x86_64| over every sample of both variants, after checking
/// that the two runs recorded the same samples.
fn largest_difference(x86: &Path, arm: &Path) -> f64 {
    let mut largest = 0.0f64;
    for variant in ["adaptive", "non-adaptive"] {
        let csv = |out: &Path| out.join("b-adaptation").join(variant).join("signals.csv");
        let (a, b) = (positions(&csv(x86)), positions(&csv(arm)));
        assert_eq!(a.len(), b.len(), "{variant}: rows");
        assert!(a.len() > 1000, "{variant}: {} rows only", a.len());
        for ((ta, qa), (tb, qb)) in a.iter().zip(&b) {
            assert_eq!(ta, tb, "{variant}: sample times");
            for (x, y) in qa.iter().zip(qb) {
                assert!(x.is_finite() && y.is_finite(), "{variant}: t = {ta}");
                largest = largest.max((x - y).abs());
            }
        }
    }
    largest
}

/// A copy of the FMI 3.0 archive `from` without its `binaries/aarch64-linux/` entries.
fn without_aarch64(from: &Path, to: &Path) {
    let mut zip = zip::ZipArchive::new(std::fs::File::open(from).unwrap()).unwrap();
    let mut out = zip::ZipWriter::new(std::fs::File::create(to).unwrap());
    for i in 0..zip.len() {
        let mut entry = zip.by_index(i).unwrap();
        let name = entry.name().expect("a utf-8 entry name").into_owned();
        if name.starts_with("binaries/aarch64-linux/") || entry.is_dir() {
            continue;
        }
        let mut bytes = Vec::new();
        entry.read_to_end(&mut bytes).unwrap();
        out.start_file(name, zip::write::SimpleFileOptions::default()).unwrap();
        out.write_all(&bytes).unwrap();
    }
    out.finish().unwrap();
}

#[test]
fn the_aarch64_master_and_binaries_under_qemu_match_x86_64_under_fmi2_and_fmi3() {
    if !host_can_run() {
        return;
    }
    let qemu = find_qemu();
    assert!(
        Path::new(SYSROOT).join("lib/ld-linux-aarch64.so.1").is_file(),
        "no aarch64 glibc in {SYSROOT}: {SETUP}"
    );
    let fmus = common::fmu_dir();
    let arm_fmi2 = fmus.join(AARCH64_LINUX.fmi2_archives);
    for id in ["cft_plant", "cft_controller"] {
        assert!(
            arm_fmi2.join(format!("{id}.fmu")).is_file(),
            "{}: no FMI 2.0 archive for aarch64 hosts: run fmu-pack with the platform {}",
            arm_fmi2.display(),
            AARCH64_LINUX.name
        );
    }
    let arm = Master::Qemu { qemu, exe: aarch64_master() };
    let dir = common::scratch_dir("aarch64", "runs");
    for (fmi, arm_fmus) in [("2", &arm_fmi2), ("3", &fmus)] {
        let (x86_out, arm_out) =
            (dir.join(format!("x86_64-{fmi}")), dir.join(format!("arm-{fmi}")));
        Master::Native
            .run(&fmus, fmi, &x86_out)
            .unwrap_or_else(|e| panic!("x86_64, FMI {fmi}: {e}"));
        arm.run(arm_fmus, fmi, &arm_out).unwrap_or_else(|e| panic!("aarch64, FMI {fmi}: {e}"));
        let q = largest_difference(&x86_out, &arm_out);
        println!("FMI {fmi}: largest |q aarch64 - q x86_64| over {DURATION} s: {q:.3e}");
        assert!(q <= Q_TOLERANCE, "FMI {fmi}: aarch64 and x86_64 positions differ by {q:.3e}");
    }

    // The aarch64 master takes aarch64-linux and nothing else from an FMI 3.0 archive.
    let stripped = dir.join("x86-only");
    std::fs::create_dir_all(stripped.join("fmi3")).unwrap();
    for id in ["cft_plant", "cft_controller"] {
        let name = format!("fmi3/{id}.fmu");
        without_aarch64(&fmus.join(&name), &stripped.join(&name));
    }
    let err = arm.run(&stripped, "3", &dir.join("refused")).expect_err("no aarch64 binary");
    assert!(err.contains("binaries/aarch64-linux/"), "{err}");
    let _ = std::fs::remove_dir_all(&dir);
}
