//! The win64 binaries run for real: a Windows build of a small C master
//! (`tests/wine/cosim.c` for FMI 2.0, `tests/wine/cosim3.c` for FMI 3.0, the same master in
//! each standard's calls, built with `zig cc -target x86_64-windows-gnu`) runs 10 s of the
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
//! The FMI 3.0 FMUs (`<fmus>/fmi3/`, `binaries/x86_64-windows`, `binaries/x86_64-linux`: the
//! same files as the FMI 2.0 FMUs' `win64` and `linux64`, which export both APIs) are run the
//! same way, through their fmi3 functions, and must also print, bit for bit, what the FMI 2.0
//! FMUs print on the same platform (the same model code behind both ABIs): FMI 3.0 under wine
//! what FMI 2.0 under wine prints, FMI 3.0 on Linux what FMI 2.0 on Linux prints.
//!
//! Wine is Debian's `wine64` (`scripts/setup.sh` installs it), or the program named by
//! `$CFT_WINE`. Without wine the tests print that they were skipped and why. Debian 12's wine
//! 8.0 has no `bcryptprimitives.dll`, which Rust's std imports (`ProcessPrng`): a test-only
//! stand-in (`tests/wine/bcryptprimitives.c`) is built next to the FMU's DLL; real Windows
//! needs none and no FMU ships it. The runs under wine take one at a time (one wine prefix).

use fmu_pack::build::{Tools, cross_venv};
use fmu_pack::platform::{LINUX64, WIN64};
use std::io::Read;
use std::path::{Path, PathBuf};
use std::process::Command;
use std::sync::Mutex;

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

/// The FMI version of a run: which FMUs, binaries, master and value references.
#[derive(Clone, Copy, PartialEq, Debug)]
enum Fmi {
    Two,
    Three,
}

impl Fmi {
    fn fmu(self, id: &str) -> PathBuf {
        match self {
            Fmi::Two => fmu_dir().join(format!("{id}.fmu")),
            Fmi::Three => fmu_dir().join("fmi3").join(format!("{id}.fmu")),
        }
    }

    /// The binaries' folders under `binaries/`: (win64, linux64).
    fn folders(self) -> (&'static str, &'static str) {
        match self {
            Fmi::Two => (WIN64.fmi2_folder, LINUX64.fmi2_folder),
            Fmi::Three => (WIN64.slices[0].fmi3_tuple, LINUX64.slices[0].fmi3_tuple),
        }
    }

    fn master_source(self) -> &'static str {
        match self {
            Fmi::Two => "cosim.c",
            Fmi::Three => "cosim3.c",
        }
    }

    fn vr(self, iface: &model_description::Interface, name: &str) -> u32 {
        match self {
            Fmi::Two => iface.vr(name),
            Fmi::Three => iface.vr3(name),
        }
    }

    /// The identity model `M`'s archives declare (its table's, with its Model Exchange
    /// declaration if it has one), which the binary checks at instantiation.
    fn token<M: fmi_runtime::Model>(self) -> String {
        match self {
            Fmi::Two => fmi_runtime::guid_of::<M>(),
            Fmi::Three => fmi_runtime::instantiation_token_of::<M>(),
        }
    }

    /// The master's trailing arguments for `encoder_resolution` = 0 on both plants: its four
    /// FMI 2.0 elements, or the FMI 3.0 array (cosim3 sets all four elements).
    fn ideal_encoder(self) -> Vec<String> {
        let plant = &fmu_plant::INTERFACE;
        match self {
            Fmi::Two => {
                (0..4).map(|j| format!("{}=0", plant.vr("encoder_resolution") + j)).collect()
            }
            Fmi::Three => vec![format!("{}=0", plant.vr3("encoder_resolution"))],
        }
    }
}

/// One wine run at a time: the runs share one wine prefix, and the machine's cores.
static WINE_RUNS: Mutex<()> = Mutex::new(());

/// The C master built for Windows and Linux and the packaged binaries of one FMI version
/// beside them, in `<tmp>/<name>/{win64,linux64}`.
struct Harness {
    fmi: Fmi,
    wine: PathBuf,
    win: PathBuf,
    linux: PathBuf,
    exe: PathBuf,
    elf: PathBuf,
}

impl Harness {
    fn prepare(name: &str, fmi: Fmi, wine: &Path) -> Harness {
        let root = workspace_root();
        let tools = Tools::discover(&cross_venv(&root), &[&WIN64]).expect("zig (scripts/setup.sh)");
        let zig = tools.ziglang.expect("zig").join("zig");
        let work = Path::new(env!("CARGO_TARGET_TMPDIR")).join(name);
        let _ = std::fs::remove_dir_all(&work);
        let (win, linux) = (work.join("win64"), work.join("linux64"));
        std::fs::create_dir_all(&win).unwrap();
        std::fs::create_dir_all(&linux).unwrap();
        let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/wine");
        let master_c = src.join(fmi.master_source()).display().to_string();
        let shim_c = src.join("bcryptprimitives.c").display().to_string();
        let (exe, elf) = (win.join("cosim.exe"), linux.join("cosim"));
        let shim = win.join("bcryptprimitives.dll").display().to_string();
        let (exe_s, elf_s) = (exe.display().to_string(), elf.display().to_string());
        zig_cc(&zig, &["-target", "x86_64-windows-gnu", "-O2", "-o", &exe_s, &master_c]);
        zig_cc(
            &zig,
            &[
                "-target",
                "x86_64-windows-gnu",
                "-O2",
                "-shared",
                "-o",
                &shim,
                &shim_c,
                "-ladvapi32",
            ],
        );
        zig_cc(&zig, &["-target", "x86_64-linux-gnu", "-O2", "-o", &elf_s, &master_c, "-ldl"]);
        let (win_folder, linux_folder) = fmi.folders();
        for iface in [&fmu_plant::INTERFACE, &fmu_controller::INTERFACE] {
            let id = iface.model_identifier;
            for (dir, folder, ext) in [(&win, win_folder, "dll"), (&linux, linux_folder, "so")] {
                let entry = format!("binaries/{folder}/{id}.{ext}");
                extract(&fmi.fmu(id), &entry, &dir.join(format!("{id}.{ext}")));
            }
        }
        Harness { fmi, wine: wine.to_path_buf(), win, linux, exe, elf }
    }

    /// The rows the master prints: on Linux from the .so files, or under wine from the DLLs.
    fn run(&self, under_wine: bool, extra: &[String]) -> Vec<Vec<f64>> {
        let (plant, controller) = (&fmu_plant::INTERFACE, &fmu_controller::INTERFACE);
        let fmi = self.fmi;
        let vrs: Vec<String> = [
            fmi.vr(plant, "robot"),
            fmi.vr(plant, "tau"),
            fmi.vr(plant, "q_meas"),
            fmi.vr(plant, "q"),
            fmi.vr(controller, "robot"),
            fmi.vr(controller, "q"),
            fmi.vr(controller, "q_other"),
            fmi.vr(controller, "tau"),
        ]
        .iter()
        .map(u32::to_string)
        .collect();
        // Both masters get the libraries as paths: "<id>.dll" beside the .exe (Windows
        // searches the executable's folder; the shim sits there too), "<dir>/<id>.so" for
        // dlopen.
        let lib = |id: &str| {
            if under_wine {
                format!("{id}.dll")
            } else {
                self.linux.join(format!("{id}.so")).display().to_string()
            }
        };
        let (mut cmd, program, _turn) = if under_wine {
            let mut c = Command::new(&self.wine);
            c.arg(&self.exe)
                .current_dir(&self.win)
                .env("WINEPREFIX", Path::new(env!("CARGO_TARGET_TMPDIR")).join("wineprefix"))
                .env("WINEDEBUG", "-all");
            let turn = WINE_RUNS.lock().unwrap_or_else(|poisoned| poisoned.into_inner());
            (c, &self.exe, Some(turn))
        } else {
            let mut c = Command::new(&self.elf);
            c.current_dir(&self.linux);
            (c, &self.elf, None)
        };
        cmd.arg(lib(plant.model_identifier))
            .arg(fmi.token::<fmu_plant::PlantModel>())
            .arg(lib(controller.model_identifier))
            .arg(fmi.token::<fmu_controller::ControllerModel>())
            .args(["20000", "0.0005", "2000"]) // 10 s at 0.5 ms, a row per second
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
        eprintln!(
            "FMI {fmi:?}, {}: {:.1} s wall",
            if under_wine { "win64 under wine" } else { "linux64" },
            started.elapsed().as_secs_f64()
        );
        let rows = rows(&out.stdout);
        assert_eq!(rows.len(), 11, "rows at t = 0, 1, …, 10 s");
        rows
    }
}

fn wine_or_skip() -> Option<PathBuf> {
    let wine = find_wine();
    if wine.is_none() {
        eprintln!(
            "SKIPPED: no wine found (CFT_WINE, wine64/wine on PATH, /usr/lib/wine/wine64): the \
             win64 binaries were NOT run. Install Debian's wine64 (bash scripts/setup.sh)."
        );
    }
    wine
}

/// The two cases, with the master's trailing arguments for `fmi`.
fn encoders(fmi: Fmi) -> [(&'static str, Vec<String>); 2] {
    [("ideal encoder", fmi.ideal_encoder()), ("default encoder", Vec::new())]
}

/// win64 under wine against linux64, the tolerances of the module documentation.
fn assert_win64_like_linux64(fmi: Fmi, what: &str, on_linux: &[Vec<f64>], on_wine: &[Vec<f64>]) {
    let (q, tau) = largest_difference(on_linux, on_wine, 10.0);
    let (q1, tau1) = largest_difference(on_linux, on_wine, 1.0);
    eprintln!(
        "FMI {fmi:?}, {what}: largest |win64 - linux64| over 10 s: q {q:.3e}, tau {tau:.3e}; \
         over the first second: q {q1:.3e}, tau {tau1:.3e}"
    );
    assert!(q1 <= 1e-9, "FMI {fmi:?}, {what}: q differs by {q1:e} within the first second");
    if what == "ideal encoder" {
        assert!(q <= 1e-9, "FMI {fmi:?}, {what}: q differs by {q:e} over 10 s");
        assert!(tau <= 1e-6, "FMI {fmi:?}, {what}: tau differs by {tau:e} N over 10 s");
    }
}

/// The two runs printed the same rows, bit for bit; else the first value that differs.
fn assert_same_bits(a: &[Vec<f64>], b: &[Vec<f64>], what: &str) {
    assert_eq!(a.len(), b.len(), "{what}: the number of rows");
    for (x, y) in a.iter().zip(b) {
        assert_eq!(x.len(), y.len(), "{what}: the number of columns");
        for (k, (u, v)) in x.iter().zip(y).enumerate() {
            assert!(u.to_bits() == v.to_bits(), "{what}: t = {}, column {k}: {u:e} != {v:e}", x[0]);
        }
    }
}

#[test]
fn the_win64_binaries_under_wine_run_the_2_plus_2_system_like_linux64() {
    let Some(wine) = wine_or_skip() else { return };
    let fmi2 = Harness::prepare("wine-cosim", Fmi::Two, &wine);
    for (what, extra) in encoders(Fmi::Two) {
        let on_linux = fmi2.run(false, &extra);
        let on_wine = fmi2.run(true, &extra);
        assert_win64_like_linux64(Fmi::Two, what, &on_linux, &on_wine);
    }
}

#[test]
fn the_fmi3_win64_binaries_under_wine_run_the_2_plus_2_system_like_fmi3_linux64_and_fmi2_win64() {
    let Some(wine) = wine_or_skip() else { return };
    let fmi3 = Harness::prepare("wine-cosim3", Fmi::Three, &wine);
    let fmi2 = Harness::prepare("wine-cosim3-fmi2", Fmi::Two, &wine);
    for ((what, extra3), (_, extra2)) in encoders(Fmi::Three).into_iter().zip(encoders(Fmi::Two)) {
        let on_linux = fmi3.run(false, &extra3);
        let on_wine = fmi3.run(true, &extra3);
        assert_win64_like_linux64(Fmi::Three, what, &on_linux, &on_wine);
        let fmi2_linux = fmi2.run(false, &extra2);
        assert_same_bits(&on_linux, &fmi2_linux, &format!("{what}: FMI 3.0 = FMI 2.0 on linux64"));
        let fmi2_wine = fmi2.run(true, &extra2);
        assert_same_bits(&on_wine, &fmi2_wine, &format!("{what}: FMI 3.0 = FMI 2.0 under wine"));
    }
}
