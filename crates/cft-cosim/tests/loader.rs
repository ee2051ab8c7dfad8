//! The master's loader against hostile FMU archives, built here: nothing an FMU archive holds,
//! declares, returns or logs can make the master load a library from outside the FMU, write
//! outside its unpack folder, fill the disk, or panic; each is refused with a message (exit 2
//! before a run starts, exit 1 for a failed run), under `run` and `check`, FMI 2.0 and 3.0.
//!
//! The hostile binaries are C stubs (tests/stubs/), compiled with the system's `cc`; the
//! modelDescriptions are the packaged FMUs' own (`cargo run -p fmu-pack --release`, or
//! `$CFT_FMU_DIR`). Linux x86_64 only (the stubs' binary folder names).
#![cfg(all(target_os = "linux", target_arch = "x86_64"))]

use std::io::{Read, Write};
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

mod common;
use common::{fmu_dir, repo_root};

#[derive(Clone, Copy, Debug, PartialEq)]
enum V {
    Fmi2,
    Fmi3,
}

impl V {
    fn sub(self) -> &'static str {
        match self {
            V::Fmi2 => "",
            V::Fmi3 => "fmi3",
        }
    }
    fn platform(self) -> &'static str {
        match self {
            V::Fmi2 => "linux64",
            V::Fmi3 => "x86_64-linux",
        }
    }
    fn flag(self) -> &'static str {
        match self {
            V::Fmi2 => "2",
            V::Fmi3 => "3",
        }
    }
    fn stub(self) -> &'static str {
        match self {
            V::Fmi2 => "fmi2_stub.c",
            V::Fmi3 => "fmi3_stub.c",
        }
    }
    fn prefix(self) -> &'static str {
        match self {
            V::Fmi2 => "fmi2",
            V::Fmi3 => "fmi3",
        }
    }
}

const BOTH: [V; 2] = [V::Fmi2, V::Fmi3];

/// A fresh folder for one test.
fn scratch(test: &str) -> PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join("loader").join(test);
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// Compiles `source` (in tests/stubs) into the shared library `out` with `defines`.
fn compile(source: &str, defines: &[&str], out: &Path) -> PathBuf {
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/stubs").join(source);
    let status = Command::new("cc")
        .args(["-shared", "-fPIC", "-O1", "-o"])
        .arg(out)
        .arg(&src)
        .args(defines.iter().map(|d| format!("-D{d}")))
        .status()
        .expect("these tests need a C compiler `cc`");
    assert!(status.success(), "cc {source} {defines:?}");
    out.to_path_buf()
}

/// The packaged FMU `name` of version `v`.
fn packaged(v: V, name: &str) -> PathBuf {
    let p = fmu_dir().join(v.sub()).join(name);
    assert!(p.is_file(), "{} is missing: run `cargo run -p fmu-pack --release`", p.display());
    p
}

/// The modelDescription.xml of the packaged plant of version `v`.
fn plant_description(v: V) -> String {
    let mut zip =
        zip::ZipArchive::new(std::fs::File::open(packaged(v, "cft_plant.fmu")).unwrap()).unwrap();
    let mut xml = String::new();
    zip.by_name("modelDescription.xml").unwrap().read_to_string(&mut xml).unwrap();
    xml
}

enum Entry {
    File(Vec<u8>),
    /// A symbolic link entry pointing at the path.
    Link(String),
    /// `n` zero bytes, deflated (small in the archive, large unpacked).
    Zeros(u64),
}

fn write_archive(path: &Path, entries: &[(&str, Entry)]) {
    let mut zip = zip::ZipWriter::new(std::fs::File::create(path).unwrap());
    let deflated = zip::write::SimpleFileOptions::default()
        .compression_method(zip::CompressionMethod::Deflated)
        .large_file(true);
    for (name, entry) in entries {
        match entry {
            Entry::File(bytes) => {
                zip.start_file(*name, deflated).unwrap();
                zip.write_all(bytes).unwrap();
            }
            Entry::Link(target) => zip.add_symlink(*name, target, deflated).unwrap(),
            Entry::Zeros(n) => {
                zip.start_file(*name, deflated).unwrap();
                let chunk = vec![0u8; 1 << 20];
                let mut left = *n;
                while left > 0 {
                    let k = left.min(chunk.len() as u64) as usize;
                    zip.write_all(&chunk[..k]).unwrap();
                    left -= k as u64;
                }
            }
        }
    }
    zip.finish().unwrap();
}

/// A `--fmus` folder under `dir` whose plant of version `v` is the archive `entries` and whose
/// controller is the packaged one.
fn fmus_with_plant(dir: &Path, v: V, entries: &[(&str, Entry)]) -> PathBuf {
    let fmus = dir.join("fmus");
    let sub = fmus.join(v.sub());
    std::fs::create_dir_all(&sub).unwrap();
    write_archive(&sub.join("cft_plant.fmu"), entries);
    std::fs::copy(packaged(v, "cft_controller.fmu"), sub.join("cft_controller.fmu")).unwrap();
    fmus
}

/// A plant archive of version `v`: the packaged modelDescription (`xml`) and `binary` as this
/// platform's `cft_plant` binary, plus `extra` entries.
fn plant_archive(
    v: V,
    xml: &str,
    binary: Entry,
    extra: Vec<(&'static str, Entry)>,
) -> Vec<(String, Entry)> {
    let mut entries = vec![
        ("modelDescription.xml".to_string(), Entry::File(xml.as_bytes().to_vec())),
        (format!("binaries/{}/cft_plant.so", v.platform()), binary),
    ];
    entries.extend(extra.into_iter().map(|(n, e)| (n.to_string(), e)));
    entries
}

fn as_refs(entries: &[(String, Entry)]) -> Vec<(&str, Entry)> {
    entries
        .iter()
        .map(|(n, e)| {
            let e = match e {
                Entry::File(b) => Entry::File(b.clone()),
                Entry::Link(t) => Entry::Link(t.clone()),
                Entry::Zeros(n) => Entry::Zeros(*n),
            };
            (n.as_str(), e)
        })
        .collect()
}

/// `cft-cosim <command> scenarios/b-adaptation.toml --fmi v --fmus fmus` (run: 10 ms, quiet,
/// into `dir/out`), with `$TMPDIR` = `dir/tmp` and `envs`.
fn master(command: &str, v: V, fmus: &Path, dir: &Path, envs: &[(&str, &Path)]) -> Output {
    let tmp = dir.join("tmp");
    std::fs::create_dir_all(&tmp).unwrap();
    let mut c = Command::new(env!("CARGO_BIN_EXE_cft-cosim"));
    c.current_dir(repo_root())
        .arg(command)
        .arg("scenarios/b-adaptation.toml")
        .args(["--fmi", v.flag(), "--fmus"])
        .arg(fmus)
        .env("TMPDIR", &tmp)
        .env("XDG_CACHE_HOME", dir.join("cache"))
        .env_remove("CFT_COSIM_CACHE")
        .env_remove("RUST_BACKTRACE");
    if command == "run" {
        // One run at a time, so that what a stub records comes in the order of its calls.
        c.args(["--duration", "0.01", "--quiet", "--jobs", "1", "--out"]).arg(dir.join("out"));
    }
    for (k, p) in envs {
        c.env(k, p);
    }
    c.output().unwrap()
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// No panic, no abort: an exit code, and no panic message.
fn assert_no_panic(o: &Output, what: &str) {
    let e = stderr(o);
    assert!(o.status.code().is_some(), "{what}: killed by a signal: {e}");
    assert_ne!(o.status.code(), Some(101), "{what}: panicked: {e}");
    assert!(!e.contains("panicked"), "{what}: {e}");
}

/// The unpack folders (`cft-cosim-*`) left in `tmp`.
fn leftovers(tmp: &Path) -> Vec<String> {
    std::fs::read_dir(tmp)
        .map(|r| {
            r.flatten()
                .map(|e| e.file_name().to_string_lossy().into_owned())
                .filter(|n| n.starts_with("cft-cosim-"))
                .collect()
        })
        .unwrap_or_default()
}

/// Regression: the binary's path was built from `modelIdentifier` unchecked, so an absolute
/// or `../` identifier made the master load (and run the constructor of) a library outside
/// the FMU. Such an FMU is refused by `check` and `run` (exit 2), and the library is never
/// loaded: its constructor would leave a mark.
#[test]
fn a_model_identifier_naming_a_library_outside_the_fmu_is_refused_and_never_loaded() {
    let dir = scratch("outside_identifier");
    let outside = compile("outside.c", &[], &dir.join("outside.so"));
    let marker = dir.join("constructor-ran");
    let stem = outside.with_extension("");
    let stem = stem.to_str().unwrap();
    let up = format!("{}{}", "../".repeat(12), stem.trim_start_matches('/'));
    for v in BOTH {
        let xml = plant_description(v);
        for id in [stem, up.as_str()] {
            let hostile =
                xml.replace("modelIdentifier=\"cft_plant\"", &format!("modelIdentifier=\"{id}\""));
            assert_ne!(hostile, xml);
            let stub = compile(v.stub(), &[], &dir.join(format!("{}.so", v.prefix())));
            let entries =
                plant_archive(v, &hostile, Entry::File(std::fs::read(&stub).unwrap()), vec![]);
            let fmus = fmus_with_plant(&dir, v, &as_refs(&entries));
            for command in ["check", "run"] {
                let o = master(command, v, &fmus, &dir, &[("CFT_OUTSIDE_MARKER", &marker)]);
                let e = stderr(&o);
                assert_eq!(o.status.code(), Some(2), "{v:?} {command} {id}: {e}");
                assert!(e.contains("not a C identifier"), "{v:?} {command} {id}: {e}");
                assert!(!marker.exists(), "{v:?} {command} {id}: the outside library was loaded");
            }
        }
    }
    // The mark works: a process that loads the library gets it.
    let loaded = Command::new("true")
        .env("LD_PRELOAD", &outside)
        .env("CFT_OUTSIDE_MARKER", &marker)
        .status()
        .unwrap();
    assert!(loaded.success() && marker.exists(), "the constructor leaves its mark when loaded");
}

/// Regression: a binary entry that is a symbolic link was unpacked as a link and followed.
#[test]
fn a_binary_entry_that_is_a_symlink_is_refused_and_not_followed() {
    let dir = scratch("symlink_binary");
    let outside = compile("outside.c", &[], &dir.join("outside.so"));
    let marker = dir.join("constructor-ran");
    for v in BOTH {
        let entries = plant_archive(
            v,
            &plant_description(v),
            Entry::Link(outside.to_str().unwrap().to_string()),
            vec![],
        );
        let fmus = fmus_with_plant(&dir, v, &as_refs(&entries));
        for command in ["check", "run"] {
            let o = master(command, v, &fmus, &dir, &[("CFT_OUTSIDE_MARKER", &marker)]);
            let e = stderr(&o);
            assert_eq!(o.status.code(), Some(2), "{v:?} {command}: {e}");
            assert!(e.contains("symbolic link"), "{v:?} {command}: {e}");
            assert!(!marker.exists(), "{v:?} {command}: the link was followed");
        }
    }
}

/// Regression: a binary without an fmi function made the master panic (exit 101) when it
/// first called it. It is refused at load time, naming the function (exit 2).
#[test]
fn a_binary_lacking_an_fmi_function_is_refused_naming_it() {
    let dir = scratch("missing_symbol");
    for v in BOTH {
        let stub = compile(v.stub(), &["OMIT_DOSTEP"], &dir.join(format!("{}.so", v.prefix())));
        let entries = plant_archive(
            v,
            &plant_description(v),
            Entry::File(std::fs::read(&stub).unwrap()),
            vec![],
        );
        let fmus = fmus_with_plant(&dir, v, &as_refs(&entries));
        for command in ["check", "run"] {
            let o = master(command, v, &fmus, &dir, &[]);
            assert_no_panic(&o, &format!("{v:?} {command}"));
            let e = stderr(&o);
            assert_eq!(o.status.code(), Some(2), "{v:?} {command}: {e}");
            let name = format!("{}DoStep", v.prefix());
            assert!(e.contains(&format!("lacks the function {name}")), "{v:?} {command}: {e}");
        }
    }
}

/// Regression: the `fmi` crate had `unreachable!("Invalid status")` for a status outside the
/// standard's range. A step returning status 7 is a failed run with a message (exit 1).
#[test]
fn a_status_outside_the_standard_returned_by_an_fmu_is_an_error_not_a_panic() {
    let dir = scratch("status_7");
    for v in BOTH {
        let stub = compile(v.stub(), &["DOSTEP_STATUS=7"], &dir.join(format!("{}.so", v.prefix())));
        let entries = plant_archive(
            v,
            &plant_description(v),
            Entry::File(std::fs::read(&stub).unwrap()),
            vec![],
        );
        let fmus = fmus_with_plant(&dir, v, &as_refs(&entries));
        let o = master("run", v, &fmus, &dir, &[]);
        assert_no_panic(&o, &format!("{v:?}"));
        let e = stderr(&o);
        assert_eq!(o.status.code(), Some(1), "{v:?}: {e}");
        assert!(e.contains("DoStep failed: status 7"), "{v:?}: {e}");
    }
}

/// Regression: a message logged with a status outside the standard's range hit an
/// `unreachable!` inside the logger callback (an abort). It is shown, formatted (FMI 2.0's
/// logger takes a printf format), with its number.
#[test]
fn a_message_logged_with_an_undefined_status_is_shown_not_a_panic() {
    let dir = scratch("log_status_9");
    for v in BOTH {
        let stub = compile(v.stub(), &["LOG_STATUS=9"], &dir.join(format!("{}.so", v.prefix())));
        let entries = plant_archive(
            v,
            &plant_description(v),
            Entry::File(std::fs::read(&stub).unwrap()),
            vec![],
        );
        let fmus = fmus_with_plant(&dir, v, &as_refs(&entries));
        let o = master("run", v, &fmus, &dir, &[]);
        assert_no_panic(&o, &format!("{v:?}"));
        let e = stderr(&o);
        assert!(e.contains("status 9, which FMI does not define"), "{v:?}: {e}");
        assert!(e.contains("stub says hello 42"), "{v:?}: {e}");
    }
}

/// Regression: `starts_of` took 0 for every element of an FMI 3.0 array whose start list had
/// the wrong length. Such a modelDescription is refused (exit 2).
#[test]
fn an_fmi3_start_list_of_the_wrong_length_is_refused() {
    let dir = scratch("start_length");
    let v = V::Fmi3;
    let xml = plant_description(v);
    // The first start list with more than one value loses its last value.
    let at = xml.find(" start=\"").unwrap();
    let mut hostile = None;
    let mut from = at;
    while let Some(k) = xml[from..].find(" start=\"") {
        let begin = from + k + 8;
        let end = begin + xml[begin..].find('"').unwrap();
        let list = &xml[begin..end];
        if let Some(cut) = list.rfind(' ') {
            hostile = Some(format!("{}{}{}", &xml[..begin], &list[..cut], &xml[end..]));
            break;
        }
        from = end;
    }
    let hostile = hostile.expect("an array start list in the plant's modelDescription");
    let stub = compile(v.stub(), &[], &dir.join("fmi3.so"));
    let entries = plant_archive(v, &hostile, Entry::File(std::fs::read(&stub).unwrap()), vec![]);
    let fmus = fmus_with_plant(&dir, v, &as_refs(&entries));
    let o = master("check", v, &fmus, &dir, &[]);
    let e = stderr(&o);
    assert_eq!(o.status.code(), Some(2), "{e}");
    assert!(e.contains("values, the variable has"), "{e}");
}

/// Regression: unpacking had no size limit (an 8 GiB entry filled `$TMPDIR`). An entry larger
/// than the limit is refused while it is unpacked (exit 2), and the unpack folder is removed.
#[test]
fn an_entry_larger_than_the_limit_is_refused_and_nothing_is_left() {
    let dir = scratch("too_large");
    let v = V::Fmi2;
    let stub = compile(v.stub(), &[], &dir.join("fmi2.so"));
    let huge = cft_cosim::fmu_archive::MAX_ENTRY_BYTES + 1;
    let entries = plant_archive(
        v,
        &plant_description(v),
        Entry::File(std::fs::read(&stub).unwrap()),
        vec![("resources/huge.bin", Entry::Zeros(huge))],
    );
    let fmus = fmus_with_plant(&dir, v, &as_refs(&entries));
    assert!(std::fs::metadata(fmus.join("cft_plant.fmu")).unwrap().len() < huge / 100);
    let o = master("check", v, &fmus, &dir, &[]);
    let e = stderr(&o);
    assert_eq!(o.status.code(), Some(2), "{e}");
    assert!(e.contains("resources/huge.bin") && e.contains("larger than the limit"), "{e}");
    assert_eq!(leftovers(&dir.join("tmp")), Vec::<String>::new());
}

/// An archive with an entry name that leads outside the unpack folder ("zip slip") is refused
/// before anything is written.
#[test]
fn an_entry_name_leading_outside_the_unpack_folder_is_refused() {
    let dir = scratch("zip_slip");
    for v in BOTH {
        let stub = compile(v.stub(), &[], &dir.join(format!("{}.so", v.prefix())));
        for name in ["resources/../../../escaped.txt", "/tmp/escaped-absolute.txt"] {
            let entries = plant_archive(
                v,
                &plant_description(v),
                Entry::File(std::fs::read(&stub).unwrap()),
                vec![(name, Entry::File(b"x".to_vec()))],
            );
            let fmus = fmus_with_plant(&dir, v, &as_refs(&entries));
            let o = master("run", v, &fmus, &dir, &[]);
            let e = stderr(&o);
            assert_eq!(o.status.code(), Some(2), "{v:?} {name}: {e}");
            assert!(e.contains("could point outside"), "{v:?} {name}: {e}");
            assert!(
                !dir.join("escaped.txt").exists()
                    && !dir.parent().unwrap().join("escaped.txt").exists()
            );
        }
    }
}

/// Regression: a master killed with SIGKILL left its unpack folders in `$TMPDIR` for good.
/// The next master removes the folders of masters that are gone, and nothing else.
#[test]
fn unpack_folders_of_a_killed_master_are_removed_by_the_next_one() {
    let dir = scratch("killed");
    let tmp = dir.join("tmp");
    std::fs::create_dir_all(&tmp).unwrap();
    let mine = tmp.join("cft-cosim-data");
    std::fs::create_dir(&mine).unwrap();
    let mut child = Command::new(env!("CARGO_BIN_EXE_cft-cosim"))
        .current_dir(repo_root())
        .args(["run", "scenarios/b-adaptation.toml", "--duration", "60", "--quiet", "--fmus"])
        .arg(fmu_dir())
        .arg("--out")
        .arg(dir.join("out"))
        .env("TMPDIR", &tmp)
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::null())
        .spawn()
        .unwrap();
    let prefix = format!("cft-cosim-{}-", child.id());
    let start = std::time::Instant::now();
    while leftovers(&tmp).iter().filter(|n| n.starts_with(&prefix)).count() < 2 {
        assert!(
            start.elapsed().as_secs() < 30,
            "no unpack folders {prefix}*: {:?}",
            leftovers(&tmp)
        );
        std::thread::sleep(std::time::Duration::from_millis(5));
    }
    child.kill().unwrap();
    child.wait().unwrap();
    let stale: Vec<String> =
        leftovers(&tmp).into_iter().filter(|n| n.starts_with(&prefix)).collect();
    assert!(!stale.is_empty(), "SIGKILL leaves the folders behind");
    let o = Command::new(env!("CARGO_BIN_EXE_cft-cosim"))
        .current_dir(repo_root())
        .args(["check", "scenarios/b-adaptation.toml", "--fmus"])
        .arg(fmu_dir())
        .env("TMPDIR", &tmp)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", stderr(&o));
    for s in &stale {
        assert!(!tmp.join(s).exists(), "{s} is left");
    }
    assert!(mine.exists(), "a folder the master did not create stays");
    assert_eq!(leftovers(&tmp), ["cft-cosim-data"], "and the check leaves nothing of its own");
}

/// The cause of a refused step reaches the user under both versions: the master switches the
/// FMUs' status log categories on, so the Discard message comes with the error (here the
/// plant cannot do a communication step in one internal step).
#[test]
fn a_refused_steps_cause_reaches_stderr_under_fmi_2_and_fmi_3() {
    let dir = scratch("refusal_cause");
    let scenario = dir.join("refused.toml");
    std::fs::write(
        &scenario,
        "name = \"refused\"\nduration = 0.01\n\n[plant1]\nrobot = 1\nmax_substeps = 1\n\
         rel_tol = 1e-12\n\n[plant2]\nrobot = 2\n\n[controller1]\nrobot = 1\n\n\
         [controller2]\nrobot = 2\n",
    )
    .unwrap();
    for v in BOTH {
        let o = Command::new(env!("CARGO_BIN_EXE_cft-cosim"))
            .current_dir(repo_root())
            .arg("run")
            .arg(&scenario)
            .args(["--quiet", "--fmi", v.flag(), "--fmus"])
            .arg(fmu_dir())
            .arg("--out")
            .arg(dir.join("out"))
            .output()
            .unwrap();
        let e = stderr(&o);
        assert_eq!(o.status.code(), Some(1), "{v:?}: {e}");
        let call = format!("plant1: {}DoStep failed: Discard: ", v.prefix());
        let said = e.split(&call).nth(1).unwrap_or_else(|| panic!("{v:?}: {e}"));
        assert!(said.contains("substep"), "{v:?}: the FMU's own message: {e}");
    }
}

/// The master instantiates with `loggingOn = true`, switches every category off and then
/// exactly the status categories on: of the plant's six declared categories, not the call
/// trace (`logCalls`) or the model messages (`logModel`). Recorded by the stub.
#[test]
fn the_master_switches_on_exactly_the_status_log_categories() {
    let dir = scratch("debug_logging");
    for v in BOTH {
        let xml = plant_description(v);
        assert!(xml.contains("\"logCalls\"") && xml.contains("\"logModel\""), "{v:?}");
        let stub = compile(v.stub(), &[], &dir.join(format!("{}.so", v.prefix())));
        let entries = plant_archive(v, &xml, Entry::File(std::fs::read(&stub).unwrap()), vec![]);
        let fmus = fmus_with_plant(&dir, v, &as_refs(&entries));
        let calls = dir.join(format!("{}-calls.txt", v.prefix()));
        let o = master("run", v, &fmus, &dir, &[("CFT_STUB_DEBUG_LOGGING", &calls)]);
        assert_no_panic(&o, &format!("{v:?}"));
        let recorded = std::fs::read_to_string(&calls).unwrap_or_default();
        let per_instance =
            "loggingOn 1\n0\n1 logStatusWarning logStatusDiscard logStatusError logStatusFatal\n";
        // Scenario (b): two plants in each of its two variants, each instantiated by the
        // rule check before the runs start (it starts every run); the first run of the one
        // job (`--jobs 1`) is run as the check started it, the second is started again.
        assert_eq!(recorded, per_instance.repeat(6), "{v:?}");
    }
}
