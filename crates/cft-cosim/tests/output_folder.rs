//! The master's output folder and process behaviour, as a user meets them: the
//! `cft-cosim` binary on a scratch `--out`. It replaces only its own earlier results, cleans
//! up only its own leftovers (never those of a scenario whose name extends this one's), keeps
//! complete results when a later run is cut short, runs no more jobs than CPUs unless asked,
//! and ends quietly when its standard output is a closed pipe.
//!
//! Needs the packaged FMUs (`cargo run -p fmu-pack --release -- --out build/fmus`, or
//! `$CFT_FMU_DIR`).

use std::path::{Path, PathBuf};
use std::process::{Child, Command, Output, Stdio};
use std::time::{Duration, Instant};

mod common;
use common::{fmu_dir, repo_root};

/// A scratch folder: scenario files in it, `out/` and a private `tmp/` (TMPDIR) below it.
struct Scratch {
    dir: PathBuf,
}

impl Scratch {
    fn new(tag: &str) -> Scratch {
        let dir = common::scratch_dir("outdir", tag);
        std::fs::create_dir_all(dir.join("tmp")).unwrap();
        Scratch { dir }
    }

    /// Writes scenario `name` of `duration` s (two robots, `extra` lines appended).
    fn scenario(&self, name: &str, duration: &str, extra: &str) -> PathBuf {
        let path = self.dir.join(format!("{name}.toml"));
        let text = format!(
            "name = \"{name}\"\nduration = {duration}\nrecord_every = 20\n[plant1]\nrobot = 1\n\
             [plant2]\nrobot = 2\n[controller1]\nrobot = 1\n[controller2]\nrobot = 2\n{extra}\n"
        );
        std::fs::write(&path, text).unwrap();
        path
    }

    fn out(&self) -> PathBuf {
        self.dir.join("out")
    }

    fn tmp(&self) -> PathBuf {
        self.dir.join("tmp")
    }

    /// `cft-cosim run <scenario> --quiet` on the scratch `--out`, with `extra` arguments.
    fn command(&self, scenario: &Path, extra: &[&str]) -> Command {
        let mut c = Command::new(env!("CARGO_BIN_EXE_cft-cosim"));
        c.arg("run").arg(scenario).args(extra).arg("--fmus").arg(fmu_dir());
        c.arg("--out").arg(self.out()).arg("--quiet").env("TMPDIR", self.tmp());
        c.env("XDG_CACHE_HOME", self.cache()).env_remove("CFT_COSIM_CACHE");
        c
    }

    /// The scratch binary cache's home (`XDG_CACHE_HOME`).
    fn cache(&self) -> PathBuf {
        self.dir.join("cache")
    }

    /// Every file of the run folder `out/<name>/<name>`, sorted by name, with its bytes.
    fn run_files(&self, name: &str) -> Vec<(String, Vec<u8>)> {
        let dir = self.out().join(name).join(name);
        let mut files: Vec<(String, Vec<u8>)> = std::fs::read_dir(&dir)
            .unwrap()
            .flatten()
            .map(|e| {
                (e.file_name().to_string_lossy().into_owned(), std::fs::read(e.path()).unwrap())
            })
            .collect();
        files.sort();
        files
    }

    /// The names in the binary cache's folder, sorted.
    fn cached(&self) -> Vec<String> {
        let dir = self.cache().join("cft-cosim/binaries");
        let Ok(entries) = std::fs::read_dir(dir) else { return vec![] };
        let mut names: Vec<String> =
            entries.map(|e| e.unwrap().file_name().to_string_lossy().into_owned()).collect();
        names.sort();
        names
    }

    fn run(&self, scenario: &Path) -> Output {
        self.command(scenario, &[]).output().expect("the master starts")
    }

    /// The names in `out/`, sorted.
    fn out_names(&self) -> Vec<String> {
        let Ok(entries) = std::fs::read_dir(self.out()) else { return vec![] };
        let mut names: Vec<String> =
            entries.map(|e| e.unwrap().file_name().to_string_lossy().into_owned()).collect();
        names.sort();
        names
    }
}

impl Drop for Scratch {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.dir);
    }
}

fn text(b: &[u8]) -> String {
    String::from_utf8_lossy(b).into_owned()
}

fn assert_exit(out: &Output, code: i32) {
    assert_eq!(
        out.status.code(),
        Some(code),
        "{:?}\nstdout:\n{}\nstderr:\n{}",
        out.status,
        text(&out.stdout),
        text(&out.stderr)
    );
}

/// Starts a long run of `scenario` and waits until its staging CSV holds a few rows.
fn start_long_run(s: &Scratch, scenario: &Path, name: &str) -> Child {
    let child = s.command(scenario, &[]).stdout(Stdio::piped()).stderr(Stdio::piped()).spawn();
    let child = child.unwrap();
    let staging = format!(".{name}.partial-{}", child.id());
    let csv = s.out().join(staging).join(name).join("signals.csv");
    let started = Instant::now();
    while std::fs::read_to_string(&csv).map_or(0, |t| t.lines().count()) < 5 {
        assert!(started.elapsed() < Duration::from_secs(120), "the run never recorded rows");
        std::thread::sleep(Duration::from_millis(50));
    }
    child
}

fn interrupt(child: Child) -> Output {
    let sent = Command::new("kill").arg("-INT").arg(child.id().to_string()).status();
    assert!(sent.unwrap().success());
    child.wait_with_output().unwrap()
}

/// Regression: `--out D` with a scenario named like a folder of the user replaced that
/// folder and its files, with exit status 0.
#[test]
fn a_folder_of_the_user_named_like_the_scenario_is_refused_before_anything_runs() {
    let s = Scratch::new("foreign");
    let path = s.scenario("thesis", "0.05", "");
    std::fs::create_dir_all(s.out().join("thesis/figures")).unwrap();
    std::fs::write(s.out().join("thesis/figures/plot.svg"), "the user's").unwrap();
    let out = s.run(&path);
    assert_exit(&out, 2);
    let err = text(&out.stderr);
    assert!(err.contains(&s.out().join("thesis").display().to_string()), "{err}");
    assert!(err.contains("refusing to replace") && err.contains(".cft-cosim-result"), "{err}");
    assert_eq!(
        std::fs::read_to_string(s.out().join("thesis/figures/plot.svg")).unwrap(),
        "the user's"
    );
    assert_eq!(s.out_names(), ["thesis"], "nothing was made before the refusal");
    // A file and a symbolic link of that name are refused alike.
    std::fs::rename(s.out().join("thesis"), s.dir.join("thesis")).unwrap();
    std::os::unix::fs::symlink(s.dir.join("thesis"), s.out().join("thesis")).unwrap();
    let out = s.run(&path);
    assert_exit(&out, 2);
    assert!(text(&out.stderr).contains("symbolic link"), "{}", text(&out.stderr));
    assert_eq!(
        std::fs::read_to_string(s.dir.join("thesis/figures/plot.svg")).unwrap(),
        "the user's"
    );
    std::fs::remove_file(s.out().join("thesis")).unwrap();
    std::fs::write(s.out().join("thesis"), "a file").unwrap();
    let out = s.run(&path);
    assert_exit(&out, 2);
    assert_eq!(std::fs::read_to_string(s.out().join("thesis")).unwrap(), "a file");
    assert!(std::fs::read_dir(s.tmp()).unwrap().next().is_none(), "no FMU left unpacked");
    // Its own earlier results it replaces.
    std::fs::remove_file(s.out().join("thesis")).unwrap();
    assert_exit(&s.run(&path), 0);
    assert_exit(&s.run(&path), 0);
    let marker = std::fs::read_to_string(s.out().join("thesis/.cft-cosim-result")).unwrap();
    assert_eq!(marker, "cft-cosim result 1\nscenario thesis\nstate complete\n");
}

/// Regression: the master of scenario `a` removed the live staging folder and the lock of
/// a running scenario `a.partial-1` (which then lost its results), and could not start
/// there again afterwards.
#[test]
fn a_scenario_whose_name_extends_another_keeps_running_while_the_other_starts() {
    let s = Scratch::new("prefix");
    let long = s.scenario("a.partial-1", "1000.0", "");
    let short = s.scenario("a", "0.05", "");
    let child = start_long_run(&s, &long, "a.partial-1");
    let out = s.run(&short);
    assert_exit(&out, 0);
    assert!(s.out().join("a/a/signals.csv").is_file());
    let staging = s.out().join(format!(".a.partial-1.partial-{}", child.id()));
    assert!(staging.join("a.partial-1/signals.csv").is_file(), "the live staging folder stays");
    assert!(s.out().join(".a.partial-1.lock").is_file(), "the live lock stays");
    let out = interrupt(child);
    assert_exit(&out, 130);
    let csv = std::fs::read_to_string(s.out().join("a.partial-1/a.partial-1/signals.csv")).unwrap();
    assert!(csv.lines().count() > 5, "the interrupted run kept what it recorded");
    // And `a` still runs there afterwards.
    assert_exit(&s.run(&short), 0);
    assert_eq!(s.out_names(), [".a.lock", ".a.partial-1.lock", "a", "a.partial-1"]);
}

/// Regression: a run cut short (interrupted, or a run failing) replaced the complete
/// results of the previous run of the scenario with what it recorded.
#[test]
fn an_interrupted_run_leaves_the_previous_complete_results_in_place() {
    let s = Scratch::new("incomplete");
    let path = s.scenario("long", "1000.0", "");
    assert_exit(&s.command(&path, &["--duration", "0.05"]).output().unwrap(), 0);
    let csv = s.out().join("long/long/signals.csv");
    let before = std::fs::read(&csv).unwrap();
    let out = interrupt(start_long_run(&s, &path, "long"));
    assert_exit(&out, 130);
    assert!(std::fs::read(&csv).unwrap() == before, "the complete results stay");
    let stdout = text(&out.stdout);
    assert!(stdout.contains(&s.out().join("long").display().to_string()), "{stdout}");
    let cut = s.out().join(".long.incomplete/long");
    assert!(stdout.contains(&cut.display().to_string()), "says where this run's are:\n{stdout}");
    let rows = std::fs::read_to_string(cut.join("signals.csv")).unwrap().lines().count();
    assert!(rows > 5, "{rows} lines");
    let marker = std::fs::read_to_string(s.out().join(".long.incomplete/.cft-cosim-result"));
    assert!(marker.unwrap().ends_with("state incomplete\n"));
    // The next complete run replaces both.
    assert_exit(&s.command(&path, &["--duration", "0.05"]).output().unwrap(), 0);
    assert_eq!(s.out_names(), [".long.lock", "long"]);
}

/// Regression: `--jobs` defaulted to the number of runs, each job unpacking its own FMUs.
#[test]
fn jobs_default_to_the_number_of_cpus() {
    let s = Scratch::new("jobs");
    let cpus = std::thread::available_parallelism().map_or(1, |n| n.get());
    let variants: String =
        (0..cpus + 3).map(|i| format!("[[variant]]\nname = \"v{i}\"\n")).collect();
    let path = s.scenario("j", "20.0", &variants);
    // Each job is a thread of the master while the runs go. The count most often seen (the
    // figures at the end of each run are drawn in short-lived threads of their own, so the
    // largest count says less).
    let usual_threads = |extra: &[&str]| {
        let mut child =
            s.command(&path, extra).stdout(Stdio::null()).stderr(Stdio::piped()).spawn().unwrap();
        let tasks = format!("/proc/{}/task", child.id());
        let mut seen = std::collections::BTreeMap::<usize, usize>::new();
        while child.try_wait().unwrap().is_none() {
            if let Ok(entries) = std::fs::read_dir(&tasks) {
                *seen.entry(entries.count()).or_default() += 1;
            }
            std::thread::sleep(Duration::from_millis(2));
        }
        assert_eq!(child.wait().unwrap().code(), Some(0));
        seen.into_iter().max_by_key(|&(_, times)| times).map_or(0, |(count, _)| count)
    };
    let more = (cpus + 3).to_string();
    let with_more_jobs = usual_threads(&["--jobs", &more]);
    let by_default = usual_threads(&[]);
    assert!(
        with_more_jobs >= cpus + 3,
        "{with_more_jobs} threads with --jobs {more}: the count means something"
    );
    assert!(
        by_default + 3 <= with_more_jobs,
        "{by_default} threads by default against {with_more_jobs} with --jobs {more} \
         ({cpus} CPU(s))"
    );
    let help = Command::new(env!("CARGO_BIN_EXE_cft-cosim")).args(["run", "--help"]).output();
    assert!(text(&help.unwrap().stdout).contains("default: the number of CPUs"));
}

/// Runs the master with `args` and its standard output a pipe whose reading end is closed.
fn with_closed_stdout(s: &Scratch, mut c: Command) -> Output {
    let (reader, writer) = std::io::pipe().unwrap();
    drop(reader);
    let out = c.stdout(writer).stderr(Stdio::piped()).env("TMPDIR", s.tmp()).output().unwrap();
    let err = text(&out.stderr);
    assert!(!err.contains("panicked") && !err.contains("Broken pipe"), "{err}");
    out
}

/// Regression: `cft-cosim list | head -1` panicked ("failed printing to stdout: Broken
/// pipe").
#[test]
fn a_closed_standard_output_ends_no_subcommand_with_a_panic() {
    let s = Scratch::new("pipe");
    let bin = env!("CARGO_BIN_EXE_cft-cosim");
    let scenarios = repo_root().join("scenarios");
    let mut list = Command::new(bin);
    list.arg("list").arg(&scenarios);
    assert_exit(&with_closed_stdout(&s, list), 0);
    let mut check = Command::new(bin);
    check.arg("check").arg(scenarios.join("b-adaptation.toml")).arg("--fmus").arg(fmu_dir());
    assert_exit(&with_closed_stdout(&s, check), 0);
    for args in [&["--help"][..], &["--version"], &["run", "--help"]] {
        let mut c = Command::new(bin);
        c.args(args);
        assert_exit(&with_closed_stdout(&s, c), 0);
    }
    // A run goes on to the end and keeps its results (without --quiet it prints more).
    let path = s.scenario("p", "0.05", "[[window]]\nfrom = 0.0\nto = 0.05\n");
    let mut run = Command::new(bin);
    run.arg("run").arg(&path).arg("--fmus").arg(fmu_dir()).arg("--out").arg(s.out());
    assert_exit(&with_closed_stdout(&s, run), 0);
    assert!(s.out().join("p/p/signals.csv").is_file() && s.out().join("p/indices.md").is_file());
    assert!(std::fs::read_dir(s.tmp()).unwrap().next().is_none(), "no FMU left unpacked");
}

/// Regression: the master printed an FMU's log messages with `eprintln!`, which panics on a
/// closed standard error, inside the FMU's call of the logger. A scenario the FMU refuses
/// (its k schedule does not increase: an error the controller logs in the rule check's
/// preflight) must still end with exit status 2.
#[test]
fn a_closed_standard_error_ends_no_run_with_a_panic() {
    let s = Scratch::new("stderr");
    let path = s.scenario(
        "e",
        "0.05",
        "[[variant]]\nname = \"v\"\n[variant.controller1]\nk_schedule_n = 2\n\
         \"k_schedule_t[1]\" = 1.0\n\"k_schedule_t[2]\" = 1.0\n",
    );
    for version in ["2", "3"] {
        let (reader, writer) = std::io::pipe().unwrap();
        drop(reader);
        let mut run = Command::new(env!("CARGO_BIN_EXE_cft-cosim"));
        run.arg("run").arg(&path).args(["--fmi", version, "--fmus"]).arg(fmu_dir());
        run.arg("--out").arg(s.out()).env("TMPDIR", s.tmp());
        let out = run.stdout(Stdio::null()).stderr(writer).output().unwrap();
        assert_eq!(out.status.code(), Some(2), "FMI {version}: {:?}", out.status);
    }
}

#[test]
fn a_run_with_and_without_the_binary_cache_writes_identical_results() {
    let s = Scratch::new("cache");
    let path = s.scenario("cached", "0.05", "");
    let run = |cache: bool| {
        let mut c = s.command(&path, &[]);
        if !cache {
            c.env("CFT_COSIM_CACHE", "off");
        }
        assert_exit(&c.output().unwrap(), 0);
        s.run_files("cached")
    };
    let without = run(false);
    assert_eq!(s.cached(), Vec::<String>::new(), "switched off, the cache is not even created");
    let stored = run(true);
    let names = s.cached();
    assert_eq!(names.iter().filter(|n| n.ends_with(".so")).count(), 2, "{names:?}");
    assert_eq!(names.iter().filter(|n| n.ends_with(".entry")).count(), 2, "{names:?}");
    let binary = s
        .cache()
        .join("cft-cosim/binaries")
        .join(names.iter().find(|n| n.ends_with(".so")).unwrap());
    let modified = std::fs::metadata(&binary).unwrap().modified().unwrap();
    let hit = run(true);
    assert_eq!(s.cached(), names, "a second run stores nothing new");
    assert_eq!(std::fs::metadata(&binary).unwrap().modified().unwrap(), modified);
    assert!(without.len() > 5 && without.iter().any(|(n, _)| n == "signals.csv"));
    for (a, b) in [(&without, &stored), (&without, &hit)] {
        assert_eq!(a.len(), b.len());
        for ((na, ba), (nb, bb)) in a.iter().zip(b) {
            assert_eq!(na, nb);
            assert!(ba == bb, "{na} differs with the cache");
        }
    }
    assert!(std::fs::read_dir(s.tmp()).unwrap().next().is_none(), "no FMU left unpacked");
}

#[cfg(unix)]
#[test]
fn a_cache_folder_writable_by_others_is_not_used_and_the_run_says_so() {
    use std::os::unix::fs::PermissionsExt;
    let s = Scratch::new("cache-open");
    let path = s.scenario("open", "0.01", "");
    assert_exit(&s.run(&path), 0);
    let dir = s.cache().join("cft-cosim/binaries");
    let before = s.cached();
    // A planted file that would be a hit if the folder were trusted.
    std::fs::set_permissions(&dir, std::fs::Permissions::from_mode(0o777)).unwrap();
    let mut c = Command::new(env!("CARGO_BIN_EXE_cft-cosim"));
    c.arg("run").arg(&path).arg("--fmus").arg(fmu_dir()).arg("--out").arg(s.out());
    c.env("TMPDIR", s.tmp()).env("XDG_CACHE_HOME", s.cache()).env_remove("CFT_COSIM_CACHE");
    let out = c.output().unwrap();
    assert_exit(&out, 0);
    let err = text(&out.stderr);
    assert_eq!(err.matches("not using the binary cache").count(), 1, "{err}");
    assert!(err.contains("writable by its group or others"), "{err}");
    assert_eq!(s.cached(), before, "nothing is written into it");
    // Quiet, it says nothing.
    assert_exit(&s.run(&path), 0);
    std::fs::set_permissions(&dir, std::fs::Permissions::from_mode(0o700)).unwrap();
}
