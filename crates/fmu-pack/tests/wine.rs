//! The win64 binaries run for real: a Windows build of a small C master
//! (`tests/wine/cosim.c`, built with `zig cc -target x86_64-windows-gnu`) runs 10 s of the
//! 2+2 system (robots 1 and 2, their controllers, defaults, 0.5 ms) from the win64 DLLs of
//! the packaged FMUs under wine, and the same C code built for Linux runs it from the linux64
//! binaries. The two runs must agree:
//!
//! - with an ideal encoder (`encoder_resolution` = 0) to 1e-9 in every joint position over
//!   the 10 s: the closed loop contracts the last-bit differences of the two C runtimes'
//!   `sin`/`cos`;
//! - with the default encoder (quantized positions) over the first second; later a last-bit
//!   difference decides an encoder count and the runs part (printed, not asserted).
//!
//! Wine is Debian's `wine64` (`scripts/setup.sh` installs it), or the program named by
//! `$CFT_WINE`. Without wine the test prints that it was skipped and why. Debian 12's wine
//! 8.0 has no `bcryptprimitives.dll`, which Rust's std imports (`ProcessPrng`): a test-only
//! stand-in (`tests/wine/bcryptprimitives.c`) is built next to the FMU's DLL; real Windows
//! needs none and no FMU ships it.

use fmu_pack::build::{Tools, cross_venv};
use fmu_pack::platform::WIN64;
use std::io::Read;
use std::path::{Path, PathBuf};
use std::process::Command;

fn workspace_root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

fn fmu_dir() -> PathBuf {
    match std::env::var_os("CFT_FMU_DIR") {
        Some(d) => workspace_root().join(d),
        None => workspace_root().join("build/fmus"),
    }
}

/// The wine launcher: `$CFT_WINE`, else `wine64` or `wine` on PATH, else Debian's
/// `/usr/lib/wine/wine64` (the wine64 package alone installs no launcher on PATH).
fn find_wine() -> Option<PathBuf> {
    if let Some(w) = std::env::var_os("CFT_WINE") {
        return Some(PathBuf::from(w));
    }
    let path = std::env::var_os("PATH").unwrap_or_default();
    for dir in std::env::split_paths(&path) {
        for name in ["wine64", "wine"] {
            let p = dir.join(name);
            if p.is_file() {
                return Some(p);
            }
        }
    }
    let debian = PathBuf::from("/usr/lib/wine/wine64");
    debian.is_file().then_some(debian)
}

fn extract(fmu: &Path, entry: &str, to: &Path) {
    let mut zip = zip::ZipArchive::new(std::fs::File::open(fmu).unwrap_or_else(|e| {
        panic!("{}: {e} (run `cargo run -p fmu-pack --release` first)", fmu.display())
    }))
    .unwrap();
    let mut bytes = Vec::new();
    zip.by_name(entry)
        .unwrap_or_else(|e| panic!("{}: {entry}: {e}", fmu.display()))
        .read_to_end(&mut bytes)
        .unwrap();
    std::fs::write(to, bytes).unwrap();
}

fn zig_cc(zig: &Path, args: &[&str]) {
    let out = Command::new(zig).arg("cc").args(args).output().expect("zig runs");
    assert!(out.status.success(), "zig cc {args:?}: {}", String::from_utf8_lossy(&out.stderr));
}

/// The rows the master printed: t, q of both plants, τ of both controllers.
fn rows(stdout: &[u8]) -> Vec<Vec<f64>> {
    String::from_utf8_lossy(stdout)
        .lines()
        .map(|l| l.split_whitespace().map(|x| x.parse::<f64>().expect("a number")).collect())
        .collect()
}

/// Largest |difference| per quantity group (q of both plants, τ of both controllers) over
/// the rows with t ≤ `until`.
fn largest_difference(a: &[Vec<f64>], b: &[Vec<f64>], until: f64) -> (f64, f64) {
    assert_eq!(a.len(), b.len(), "both runs print the same rows");
    let mut q: f64 = 0.0;
    let mut tau: f64 = 0.0;
    for (x, y) in a.iter().zip(b) {
        assert_eq!(x.len(), 17);
        assert_eq!(x[0], y[0], "the rows are at the same times");
        if x[0] > until {
            continue;
        }
        for k in 1..17 {
            assert!(x[k].is_finite() && y[k].is_finite(), "t = {}: column {k}", x[0]);
            let d = (x[k] - y[k]).abs();
            if k <= 8 { q = q.max(d) } else { tau = tau.max(d) }
        }
    }
    (q, tau)
}

#[test]
fn the_win64_binaries_under_wine_run_the_2_plus_2_system_like_linux64() {
    let Some(wine) = find_wine() else {
        eprintln!(
            "SKIPPED: no wine found (CFT_WINE, wine64/wine on PATH, /usr/lib/wine/wine64): the \
             win64 binaries were NOT run. Install Debian's wine64 (bash scripts/setup.sh)."
        );
        return;
    };
    let root = workspace_root();
    let tools = Tools::discover(&cross_venv(&root), &[&WIN64]).expect("zig (scripts/setup.sh)");
    let zig = tools.ziglang.expect("zig").join("zig");

    let work = Path::new(env!("CARGO_TARGET_TMPDIR")).join("wine-cosim");
    let _ = std::fs::remove_dir_all(&work);
    let (win, linux) = (work.join("win64"), work.join("linux64"));
    std::fs::create_dir_all(&win).unwrap();
    std::fs::create_dir_all(&linux).unwrap();
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/wine");
    let cosim_c = src.join("cosim.c").display().to_string();
    let shim_c = src.join("bcryptprimitives.c").display().to_string();
    let exe = win.join("cosim.exe").display().to_string();
    let elf = linux.join("cosim").display().to_string();
    let shim = win.join("bcryptprimitives.dll").display().to_string();
    zig_cc(&zig, &["-target", "x86_64-windows-gnu", "-O2", "-o", &exe, &cosim_c]);
    zig_cc(
        &zig,
        &["-target", "x86_64-windows-gnu", "-O2", "-shared", "-o", &shim, &shim_c, "-ladvapi32"],
    );
    zig_cc(&zig, &["-target", "x86_64-linux-gnu", "-O2", "-o", &elf, &cosim_c, "-ldl"]);

    let (plant, controller) = (&fmu_plant::INTERFACE, &fmu_controller::INTERFACE);
    for (iface, dir, folder, ext) in [
        (plant, &win, "win64", "dll"),
        (controller, &win, "win64", "dll"),
        (plant, &linux, "linux64", "so"),
        (controller, &linux, "linux64", "so"),
    ] {
        let id = iface.model_identifier;
        let fmu = fmu_dir().join(format!("{id}.fmu"));
        extract(&fmu, &format!("binaries/{folder}/{id}.{ext}"), &dir.join(format!("{id}.{ext}")));
    }

    let steps = "20000"; // 10 s at 0.5 ms
    let vrs: Vec<String> = [
        plant.vr("robot"),
        plant.vr("tau"),
        plant.vr("q_meas"),
        plant.vr("q"),
        controller.vr("robot"),
        controller.vr("q"),
        controller.vr("q_other"),
        controller.vr("tau"),
    ]
    .iter()
    .map(u32::to_string)
    .collect();
    let ideal_encoder: Vec<String> =
        (0..4).map(|j| format!("{}=0", plant.vr("encoder_resolution") + j)).collect();
    // Both masters get the libraries as paths: "<id>.dll" beside the .exe (Windows searches
    // the executable's folder; the shim sits there too), "<dir>/<id>.so" for dlopen.
    let run = |program: &Path, runner: Option<&Path>, dir: &Path, extra: &[String]| {
        let lib = |id: &str| match runner {
            Some(_) => format!("{id}.dll"),
            None => dir.join(format!("{id}.so")).display().to_string(),
        };
        let mut cmd = match runner {
            Some(w) => {
                let mut c = Command::new(w);
                c.arg(program)
                    .env("WINEPREFIX", Path::new(env!("CARGO_TARGET_TMPDIR")).join("wineprefix"))
                    .env("WINEDEBUG", "-all");
                c
            }
            None => Command::new(program),
        };
        cmd.current_dir(dir)
            .arg(lib(plant.model_identifier))
            .arg(plant.guid())
            .arg(lib(controller.model_identifier))
            .arg(controller.guid())
            .args([steps, "0.0005", "2000"])
            .args(&vrs)
            .args(extra);
        let started = std::time::Instant::now();
        let out = cmd.output().expect("the master runs");
        assert!(
            out.status.success(),
            "{} failed ({}): {}",
            program.display(),
            out.status,
            String::from_utf8_lossy(&out.stderr)
        );
        eprintln!("{}: {:.1} s wall", program.display(), started.elapsed().as_secs_f64());
        rows(&out.stdout)
    };

    for (what, extra) in [("ideal encoder", &ideal_encoder[..]), ("default encoder", &[][..])] {
        let on_linux = run(Path::new(&elf), None, &linux, extra);
        let on_wine = run(Path::new(&exe), Some(&wine), &win, extra);
        assert_eq!(on_linux.len(), 11, "rows at t = 0, 1, …, 10 s");
        let (q, tau) = largest_difference(&on_linux, &on_wine, 10.0);
        let (q1, tau1) = largest_difference(&on_linux, &on_wine, 1.0);
        eprintln!(
            "{what}: largest |win64 - linux64| over 10 s: q {q:.3e}, tau {tau:.3e}; over the \
             first second: q {q1:.3e}, tau {tau1:.3e}"
        );
        assert!(q1 <= 1e-9, "{what}: q differs by {q1:e} within the first second");
        if what == "ideal encoder" {
            assert!(q <= 1e-9, "{what}: q differs by {q:e} over 10 s");
            assert!(tau <= 1e-6, "{what}: tau differs by {tau:e} N over 10 s");
        }
    }
}
