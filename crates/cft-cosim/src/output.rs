//! The output folder of a scenario, `<out>/<scenario name>/`, written so that it is never
//! torn: a master takes the lock `<out>/.<scenario name>.lock` (an advisory lock the system
//! releases when the process ends, however it ends), writes everything into a private
//! staging folder `<out>/.<scenario name>.partial-<pid>/` and, when the runs are done,
//! swaps it in place of the previous results with two renames. A second master on the same
//! `--out` and scenario waits for the first one's lock (and says so); a reader sees the old
//! folder or the new one, never a mix.

use std::fs::{File, TryLockError};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};

use crate::record::IoError;

/// A scenario's output folder being written (see the module documentation).
pub struct OutputDir {
    out: PathBuf,
    final_dir: PathBuf,
    staging: PathBuf,
    committed: bool,
    _lock: File,
}

impl OutputDir {
    /// Creates `out` if needed and takes the scenario's lock, calling `on_wait` with the
    /// lock's path first if another master holds it (and giving up with an `Interrupted`
    /// error if `stop` is raised meanwhile); removes what killed masters left of their
    /// staging folders and makes a fresh one. `name` must be one path component (scenario
    /// names are checked by [`crate::scenario::check_name`]).
    pub fn open(
        out: &Path,
        name: &str,
        stop: &AtomicBool,
        on_wait: impl FnOnce(&Path),
    ) -> Result<OutputDir, IoError> {
        std::fs::create_dir_all(out).map_err(IoError::new("create the output folder", out))?;
        let lock_path = out.join(format!(".{name}.lock"));
        let lock = File::options()
            .create(true)
            .truncate(false)
            .write(true)
            .open(&lock_path)
            .map_err(IoError::new("open the lock file", &lock_path))?;
        let mut on_wait = Some(on_wait);
        loop {
            match lock.try_lock() {
                Ok(()) => break,
                Err(TryLockError::WouldBlock) => {
                    if let Some(f) = on_wait.take() {
                        f(&lock_path);
                    }
                    if stop.load(Ordering::Relaxed) {
                        let source = std::io::Error::from(std::io::ErrorKind::Interrupted);
                        return Err(IoError { op: "wait for the lock", path: lock_path, source });
                    }
                    std::thread::sleep(std::time::Duration::from_millis(100));
                }
                Err(TryLockError::Error(e)) => {
                    return Err(IoError { op: "lock", path: lock_path, source: e });
                }
            }
        }
        // Under the lock no other master writes this scenario: staging and set-aside folders
        // still here belong to masters that were killed.
        let prefixes = [format!(".{name}.partial-"), format!(".{name}.old-")];
        let entries = std::fs::read_dir(out).map_err(IoError::new("list", out))?;
        for entry in entries.flatten() {
            let file_name = entry.file_name();
            let file_name = file_name.to_string_lossy();
            if prefixes.iter().any(|p| file_name.starts_with(p.as_str())) {
                let path = entry.path();
                std::fs::remove_dir_all(&path)
                    .map_err(IoError::new("remove the leftover", &path))?;
            }
        }
        let staging = out.join(format!(".{name}.partial-{}", std::process::id()));
        std::fs::create_dir(&staging).map_err(IoError::new("create the folder", &staging))?;
        Ok(OutputDir {
            out: out.to_owned(),
            final_dir: out.join(name),
            staging,
            committed: false,
            _lock: lock,
        })
    }

    /// The folder being written (becomes [`OutputDir::final_dir`] at commit).
    pub fn staging(&self) -> &Path {
        &self.staging
    }

    /// Where the results will be after [`OutputDir::commit`].
    pub fn final_dir(&self) -> &Path {
        &self.final_dir
    }

    /// Creates and returns the staging folder of run `name`.
    pub fn run_dir(&self, name: &str) -> Result<PathBuf, IoError> {
        let dir = self.staging.join(name);
        std::fs::create_dir_all(&dir).map_err(IoError::new("create the folder", &dir))?;
        Ok(dir)
    }

    /// Puts the staging folder in place of the previous results (then removed) and
    /// releases the lock.
    pub fn commit(mut self) -> Result<PathBuf, IoError> {
        let old = self.out.join(format!(
            ".{}.old-{}",
            self.final_dir.file_name().map(|n| n.to_string_lossy()).unwrap_or_default(),
            std::process::id()
        ));
        let had_old = match std::fs::symlink_metadata(&self.final_dir) {
            Ok(_) => {
                std::fs::rename(&self.final_dir, &old)
                    .map_err(IoError::new("move the previous results aside", &self.final_dir))?;
                true
            }
            Err(_) => false,
        };
        std::fs::rename(&self.staging, &self.final_dir)
            .map_err(IoError::new("move the new results into", &self.final_dir))?;
        self.committed = true;
        if had_old {
            let removed = match std::fs::symlink_metadata(&old) {
                Ok(m) if m.is_dir() => std::fs::remove_dir_all(&old),
                Ok(_) => std::fs::remove_file(&old),
                Err(e) => Err(e),
            };
            removed.map_err(IoError::new("remove the previous results", &old))?;
        }
        Ok(self.final_dir.clone())
    }
}

impl Drop for OutputDir {
    /// Not committed (nothing worth keeping): the staging folder goes, the previous results
    /// stay.
    fn drop(&mut self) {
        if !self.committed {
            let _ = std::fs::remove_dir_all(&self.staging);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    static NO: AtomicBool = AtomicBool::new(false);

    fn scratch(tag: &str) -> PathBuf {
        let dir =
            std::env::temp_dir().join(format!("cft-cosim-output-{tag}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        dir
    }

    #[test]
    fn a_commit_replaces_the_previous_results_whole() {
        let out = scratch("commit");
        for round in 0..2 {
            let o =
                OutputDir::open(&out, "s", &NO, |_| panic!("nobody else holds the lock")).unwrap();
            let run = o.run_dir("v").unwrap();
            std::fs::write(run.join("signals.csv"), format!("round {round}")).unwrap();
            if round == 0 {
                std::fs::write(o.staging().join("only-in-round-0"), "").unwrap();
            }
            assert_eq!(o.commit().unwrap(), out.join("s"));
        }
        assert_eq!(std::fs::read_to_string(out.join("s/v/signals.csv")).unwrap(), "round 1");
        assert!(!out.join("s/only-in-round-0").exists(), "nothing of the older run is mixed in");
        let names: Vec<String> = std::fs::read_dir(&out)
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .collect();
        assert!(names.iter().all(|n| n == "s" || n == ".s.lock"), "{names:?}");
        std::fs::remove_dir_all(&out).unwrap();
    }

    #[test]
    fn an_uncommitted_folder_leaves_the_previous_results_alone() {
        let out = scratch("drop");
        let o = OutputDir::open(&out, "s", &NO, |_| {}).unwrap();
        std::fs::write(o.run_dir("v").unwrap().join("x"), "kept").unwrap();
        o.commit().unwrap();
        let o = OutputDir::open(&out, "s", &NO, |_| {}).unwrap();
        std::fs::write(o.run_dir("v").unwrap().join("x"), "lost").unwrap();
        drop(o);
        assert_eq!(std::fs::read_to_string(out.join("s/v/x")).unwrap(), "kept");
        std::fs::remove_dir_all(&out).unwrap();
    }

    #[test]
    fn an_output_path_that_is_a_file_is_named_in_the_error() {
        let out = scratch("file");
        std::fs::write(&out, "").unwrap();
        let e = OutputDir::open(&out.join("sub"), "s", &NO, |_| {}).err().expect("refused");
        let text = e.to_string();
        assert!(text.contains("create the output folder") && text.contains("sub"), "{text}");
        std::fs::remove_file(&out).unwrap();
    }
}
