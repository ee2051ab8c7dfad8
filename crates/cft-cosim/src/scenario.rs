//! Scenario files: what one co-simulation run sets up.
//!
//! A scenario is a TOML file in `scenarios/`. Its four tables `plant1`, `plant2`,
//! `controller1`, `controller2` map FMI variable names of the packaged FMUs (`robot`,
//! `"Kp[1]"`, …) to start values, so a scenario can set anything an FMU exposes and the
//! names are checked against the FMU's own modelDescription. `[[variant]]` entries repeat
//! the run with overrides (e.g. with and without adaptation); `[[window]]` entries are the
//! intervals over which error indices (eq. 4.7) are reported.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use serde::Deserialize;

/// Start values for one FMU instance: FMI variable name → number, boolean or string.
pub type Params = BTreeMap<String, toml::Value>;

/// The four instances of the two-robot system.
#[derive(Clone, Debug, Default, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Setup {
    #[serde(default)]
    pub plant1: Params,
    #[serde(default)]
    pub plant2: Params,
    #[serde(default)]
    pub controller1: Params,
    #[serde(default)]
    pub controller2: Params,
}

impl Setup {
    /// `self` with every value of `over` put on top.
    pub fn overridden_by(&self, over: &Setup) -> Setup {
        let merge = |a: &Params, b: &Params| {
            let mut m = a.clone();
            m.extend(b.iter().map(|(k, v)| (k.clone(), v.clone())));
            m
        };
        Setup {
            plant1: merge(&self.plant1, &over.plant1),
            plant2: merge(&self.plant2, &over.plant2),
            controller1: merge(&self.controller1, &over.controller1),
            controller2: merge(&self.controller2, &over.controller2),
        }
    }
}

/// An interval [from, to] of simulated time over which error indices are computed.
#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Window {
    pub from: f64,
    pub to: f64,
}

/// One repetition of the scenario with overrides.
#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Variant {
    pub name: String,
    #[serde(flatten)]
    pub setup: Setup,
}

/// A scenario file.
#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Scenario {
    pub name: String,
    #[serde(default)]
    pub description: String,
    /// Simulated time [s].
    pub duration: f64,
    /// Communication step [s]; the report's experiments run at 2 kHz.
    #[serde(default = "default_step")]
    pub step: f64,
    /// Write every n-th sample to the CSV (the error indices use every sample).
    #[serde(default = "default_record_every")]
    pub record_every: usize,
    /// The joint (1..4) whose errors the index table reports; the report's tables are for q1.
    #[serde(default = "default_joint")]
    pub index_joint: usize,
    #[serde(default, rename = "window")]
    pub windows: Vec<Window>,
    #[serde(flatten)]
    pub setup: Setup,
    #[serde(default, rename = "variant")]
    pub variants: Vec<Variant>,
}

fn default_step() -> f64 {
    5e-4
}
fn default_record_every() -> usize {
    20
}
fn default_joint() -> usize {
    1
}

#[derive(Debug, thiserror::Error)]
pub enum ScenarioError {
    #[error("cannot read scenario {path}: {source}")]
    Read { path: PathBuf, source: std::io::Error },
    #[error("scenario {path} is not valid: {source}")]
    Parse { path: PathBuf, source: toml::de::Error },
    #[error("scenario {name}: {what}")]
    Invalid { name: String, what: String },
}

impl Scenario {
    pub fn from_file(path: &Path) -> Result<Scenario, ScenarioError> {
        let text = std::fs::read_to_string(path)
            .map_err(|source| ScenarioError::Read { path: path.to_owned(), source })?;
        let s: Scenario = toml::from_str(&text)
            .map_err(|source| ScenarioError::Parse { path: path.to_owned(), source })?;
        s.check()?;
        Ok(s)
    }

    fn check(&self) -> Result<(), ScenarioError> {
        let bad = |what: String| Err(ScenarioError::Invalid { name: self.name.clone(), what });
        if !(self.duration.is_finite() && self.duration > 0.0) {
            return bad(format!("duration must be positive, got {}", self.duration));
        }
        if !(self.step.is_finite() && self.step > 0.0 && self.step <= self.duration) {
            return bad(format!("step must be in (0, duration], got {}", self.step));
        }
        if self.record_every == 0 {
            return bad("record_every must be at least 1".into());
        }
        if !(1..=4).contains(&self.index_joint) {
            return bad(format!("index_joint must be 1..4, got {}", self.index_joint));
        }
        for w in &self.windows {
            if !(w.from < w.to && w.from >= 0.0) {
                return bad(format!("window [{}, {}] is empty or negative", w.from, w.to));
            }
        }
        Ok(())
    }

    /// The runs this scenario makes: the base alone, or one per variant (base + overrides).
    pub fn runs(&self) -> Vec<(String, Setup)> {
        if self.variants.is_empty() {
            vec![(self.name.clone(), self.setup.clone())]
        } else {
            self.variants
                .iter()
                .map(|v| (v.name.clone(), self.setup.overridden_by(&v.setup)))
                .collect()
        }
    }

    /// A copy whose duration is cut to `duration` (windows past it are dropped, windows
    /// cut by it are shortened).
    pub fn shortened(&self, duration: f64) -> Scenario {
        let mut s = self.clone();
        if duration < s.duration {
            s.duration = duration;
            s.windows = s
                .windows
                .iter()
                .filter(|w| w.from < duration)
                .map(|w| Window { from: w.from, to: w.to.min(duration) })
                .collect();
        }
        s
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const TEXT: &str = r#"
        name = "t"
        duration = 10.0
        [plant1]
        robot = 1
        [controller1]
        "Kp[1]" = 1000.0
        [[window]]
        from = 5.0
        to = 10.0
        [[variant]]
        name = "a"
        [variant.controller1]
        "Kp[1]" = 2000.0
        [[variant]]
        name = "b"
    "#;

    #[test]
    fn variants_override_the_base_setup() {
        let s: Scenario = toml::from_str(TEXT).unwrap();
        let runs = s.runs();
        assert_eq!(runs.len(), 2);
        assert_eq!(runs[0].1.controller1["Kp[1]"].as_float(), Some(2000.0));
        assert_eq!(runs[1].1.controller1["Kp[1]"].as_float(), Some(1000.0));
        assert_eq!(runs[1].1.plant1["robot"].as_integer(), Some(1));
    }

    #[test]
    fn shortening_cuts_windows() {
        let s: Scenario = toml::from_str(TEXT).unwrap();
        let short = s.shortened(7.0);
        assert_eq!(short.windows, vec![Window { from: 5.0, to: 7.0 }]);
        assert!(s.shortened(4.0).windows.is_empty());
    }

    #[test]
    fn every_shipped_scenario_parses() {
        let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenarios");
        let mut n = 0;
        for entry in std::fs::read_dir(&dir).unwrap() {
            let path = entry.unwrap().path();
            if path.extension().is_some_and(|e| e == "toml") {
                Scenario::from_file(&path).unwrap();
                n += 1;
            }
        }
        assert!(n >= 1, "no scenario in {}", dir.display());
    }
}
