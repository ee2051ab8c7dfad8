//! Scenario files: what one co-simulation sets up, checked before anything runs.
//!
//! A scenario is a TOML file in `scenarios/`. Instance tables map FMI variable names of the
//! packaged FMUs (`robot`, `"Kp[1]"`, …) to start values, so a scenario can set anything an
//! FMU exposes; the names are checked against the FMU's own modelDescription before a run
//! starts. `[plant]` and `[controller]` hold values for every robot, `[plantN]` and
//! `[controllerN]` (N = 1, 2, …) for robot N, on top. The robots are listed by these tables
//! (N goes up to the highest table number, at least 2), or given by a `[robots]` table:
//!
//! ```toml
//! [robots]
//! count = 8
//! topology = "ring"          # ring | all-to-all (default) | chain | leader-followers
//! leader = 1                 # leader-followers only (default 1)
//! # neighbours = [[2], [1, 3], [2]]   # instead of a topology: robot N's neighbours
//! ```
//!
//! `[[variant]]` entries repeat the run with overrides (e.g. with and without adaptation):
//! `[variant.plant]`, `[variant.controller2]`, … on top of the base, and `[variant.robots]`
//! to change the topology or count. `[[window]]` entries are the intervals over which error
//! indices (eq. 4.7) are reported; they must lie inside the run and hold at least one sample
//! time n·step (a window edge between two samples cuts that sample's hold interval, see
//! `cft_control::error_index`).
//!
//! **Noise seeds.** Every plant draws its measurement noise from its own generator, seeded by
//! its `noise_seed`, so that robots never share a noise sequence (which would cancel in
//! e_sync). Robot N's seed is, by the last layer (base, then variant) that says anything:
//! `noise_seed` of `[plantN]` as written; else `noise_seed = s` of `[plant]` taken as a base,
//! robot N getting s + N − 1 (wrapping around within the 32-bit integers); else N. The same
//! scenario therefore always draws the same noise, and robots draw the same noise only if
//! their `[plantN]` tables say so.
//!
//! A `[report]` section names the report's tables the scenario reproduces (see
//! [`crate::report`]); `cft-cosim` then prints the published values beside the scenario's.
//!
//! The step must divide the duration (t_n = n·h ends exactly at the duration), and names
//! become folder names: the scenario's and the variants' names must each be one path
//! component (see [`check_name`]), variants unique. A scenario file must be a regular file
//! of at most [`MAX_FILE_BYTES`] bytes. Messages quote names and text of the file with
//! control characters escaped ([`escaped`]) and at most [`MAX_QUOTED_CHARS`] of it.

use std::borrow::Cow;
use std::collections::BTreeMap;
use std::io::Read as _;
use std::path::{Path, PathBuf};

use serde::Deserialize;

use crate::topology::Topology;

/// Start values for one FMU instance: FMI variable name → number, boolean or string.
pub type Params = BTreeMap<String, toml::Value>;

/// The start values of one robot's two instances.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Robot {
    pub plant: Params,
    pub controller: Params,
}

/// What one run sets up: the robots (robot i's instances are `plant{i+1}`,
/// `controller{i+1}`) and who sees whom.
#[derive(Clone, Debug, PartialEq)]
pub struct Setup {
    pub robots: Vec<Robot>,
    pub topology: Topology,
}

impl Default for Setup {
    /// The report's two robots with no start values.
    fn default() -> Setup {
        Setup { robots: vec![Robot::default(); 2], topology: Topology::AllToAll }
    }
}

impl Setup {
    /// `n` robots in `topology`, robot i with the start values of robot i mod (the number
    /// of robots here) (the two Table B.1 robots alternate in the report's pair).
    pub fn resized(&self, n: usize, topology: Topology) -> Setup {
        let robots = (0..n).map(|i| self.robots[i % self.robots.len().max(1)].clone()).collect();
        Setup { robots, topology }
    }

    /// Sets `name` = `value` on every controller.
    pub fn set_controllers(&mut self, name: &str, value: toml::Value) {
        for r in &mut self.robots {
            r.controller.insert(name.to_string(), value.clone());
        }
    }

    /// Sets `name` = `value` on every plant.
    pub fn set_plants(&mut self, name: &str, value: toml::Value) {
        for r in &mut self.robots {
            r.plant.insert(name.to_string(), value.clone());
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

/// One repetition of the scenario with overrides, resolved.
#[derive(Clone, Debug, PartialEq)]
pub struct Variant {
    pub name: String,
    pub setup: Setup,
}

/// A scenario file, resolved and checked.
#[derive(Clone, Debug, PartialEq)]
pub struct Scenario {
    pub name: String,
    pub description: String,
    /// Simulated time \[s\]; a whole number of steps.
    pub duration: f64,
    /// Communication step \[s\]; the report's experiments run at 2 kHz.
    pub step: f64,
    /// Write every n-th sample to the CSV (the error indices use every sample).
    pub record_every: usize,
    /// The joint (1..4) whose errors the index table reports; the report's tables are for q1.
    pub index_joint: usize,
    pub windows: Vec<Window>,
    /// The base setup (no variant).
    pub setup: Setup,
    pub variants: Vec<Variant>,
    /// The report's tables this scenario reproduces (`[report]`).
    pub report: Option<crate::report::ReportRef>,
}

/// The most robots a scenario may have.
pub const MAX_ROBOTS: usize = 1024;
/// The most communication steps of one run: t_n = n·h is exact up to 2^53.
pub const MAX_STEPS: u64 = 1 << 53;
/// The most CSV rows one run may record (about 2.6 GB per million rows of a 2-robot run is
/// not the limit; this is: a run that would record more is refused, not started).
pub const MAX_ROWS: u64 = 100_000_000;
/// How closely duration / step must be a whole number (relative).
const WHOLE_STEPS: f64 = 1e-9;
/// Names of the files the master writes next to the variant folders.
pub const RESERVED_NAMES: [&str; 2] = ["indices.md", "index.html"];
/// The longest scenario or variant name, in bytes of UTF-8 (a folder name, with room for the
/// master's staging and lock names beside it within the usual 255-byte limit).
pub const MAX_NAME_BYTES: usize = 100;
/// The largest scenario file the master reads.
pub const MAX_FILE_BYTES: u64 = 4 << 20;
/// The most characters of a name or of the file's text a message quotes.
pub const MAX_QUOTED_CHARS: usize = 80;
/// The plant's variable that seeds its noise generator (see the module documentation).
pub const NOISE_SEED: &str = "noise_seed";

#[derive(Debug, thiserror::Error)]
pub enum ScenarioError {
    #[error("cannot read scenario {}: {what}", escaped(&path.display().to_string()))]
    Read { path: PathBuf, what: String },
    #[error("scenario {} is not valid: {at}: {message}", escaped(&path.display().to_string()))]
    Parse {
        path: PathBuf,
        /// Where: line and column, and the key of that line if it has one.
        at: String,
        /// What the TOML parser says, shortened and escaped.
        message: String,
    },
    #[error("scenario {}: {what}", shortened(name))]
    Invalid { name: String, what: String },
}

/// `text` for the terminal: control characters (newlines, escape sequences, …) escaped as
/// `\u{..}`, everything else as it is.
pub fn escaped(text: &str) -> Cow<'_, str> {
    escape(text, usize::MAX)
}

/// `text` quoted in a message: [`escaped`], and cut after [`MAX_QUOTED_CHARS`] characters
/// (with `…`).
pub fn shortened(text: &str) -> Cow<'_, str> {
    escape(text, MAX_QUOTED_CHARS)
}

fn escape(text: &str, most: usize) -> Cow<'_, str> {
    if text.chars().count() <= most && !text.chars().any(char::is_control) {
        return Cow::Borrowed(text);
    }
    let mut out = String::new();
    for (i, c) in text.chars().enumerate() {
        if i == most {
            out.push('…');
            break;
        }
        if c.is_control() {
            out.extend(c.escape_unicode());
        } else {
            out.push(c);
        }
    }
    Cow::Owned(out)
}

/// The message of a TOML error in `text`: its line and column (and the key written on that
/// line), and the parser's words, shortened; never the whole line.
fn toml_error(text: &str, e: &toml::de::Error) -> (String, String) {
    let message = shortened(e.message().trim()).into_owned();
    let Some(span) = e.span() else { return ("somewhere".into(), message) };
    let start = span.start.min(text.len());
    let before = text.get(..start).unwrap_or(text);
    let line = before.matches('\n').count() + 1;
    let line_start = before.rfind('\n').map_or(0, |i| i + 1);
    let column = text.get(line_start..start).map_or(1, |s| s.chars().count() + 1);
    let line_text = text[line_start..].split('\n').next().unwrap_or("");
    let key = line_text
        .split_once('=')
        .map(|(k, _)| k.trim())
        .filter(|k| !k.is_empty() && !k.starts_with('#'));
    let at = match key {
        Some(k) => format!("line {line}, column {column} (key {})", shortened(k)),
        None => format!("line {line}, column {column}"),
    };
    (at, message)
}

// ---------------------------------------------------------------- the file as written

fn default_step() -> f64 {
    5e-4
}
fn default_record_every() -> usize {
    20
}
fn default_joint() -> usize {
    1
}

#[derive(Clone, Debug, Default, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
struct RobotsTable {
    count: Option<usize>,
    topology: Option<String>,
    leader: Option<usize>,
    neighbours: Option<Vec<Vec<usize>>>,
}

impl RobotsTable {
    fn overridden_by(&self, over: &RobotsTable) -> RobotsTable {
        let topology_given = over.topology.is_some() || over.neighbours.is_some();
        RobotsTable {
            count: over.count.or(self.count),
            topology: if topology_given { over.topology.clone() } else { self.topology.clone() },
            leader: over.leader.or(self.leader),
            neighbours: if topology_given {
                over.neighbours.clone()
            } else {
                self.neighbours.clone()
            },
        }
    }
}

#[derive(Debug, Deserialize)]
struct VariantFile {
    name: String,
    #[serde(default)]
    robots: RobotsTable,
    #[serde(flatten)]
    tables: BTreeMap<String, toml::Value>,
}

#[derive(Debug, Deserialize)]
struct ScenarioFile {
    name: String,
    #[serde(default)]
    description: String,
    duration: f64,
    #[serde(default = "default_step")]
    step: f64,
    #[serde(default = "default_record_every")]
    record_every: usize,
    #[serde(default = "default_joint")]
    index_joint: usize,
    #[serde(default, rename = "window")]
    windows: Vec<Window>,
    #[serde(default)]
    robots: RobotsTable,
    #[serde(default, rename = "variant")]
    variants: Vec<VariantFile>,
    #[serde(default)]
    report: Option<crate::report::ReportRef>,
    #[serde(flatten)]
    tables: BTreeMap<String, toml::Value>,
}

/// The instance tables of the base or of a variant.
#[derive(Debug, Default)]
struct Layer {
    plant: Params,
    controller: Params,
    plants: BTreeMap<usize, Params>,
    controllers: BTreeMap<usize, Params>,
}

impl Layer {
    /// Sorts `tables` into instance tables; `where_` names the place for messages.
    fn from_tables(tables: &BTreeMap<String, toml::Value>, where_: &str) -> Result<Layer, String> {
        let mut layer = Layer::default();
        for (key, value) in tables {
            let toml::Value::Table(t) = value else {
                return Err(format!("{where_}: unknown key {key:?}"));
            };
            let params: Params = t.iter().map(|(k, v)| (k.clone(), v.clone())).collect();
            if params.contains_key("n_neighbours") {
                return Err(format!(
                    "{where_}[{key}]: n_neighbours is set by the master from the topology \
                     (use [robots] topology or neighbours)"
                ));
            }
            let numbered = |prefix: &str| -> Option<usize> {
                let digits = key.strip_prefix(prefix)?;
                let ok = !digits.is_empty()
                    && digits.bytes().all(|b| b.is_ascii_digit())
                    && !digits.starts_with('0');
                if ok { digits.parse().ok() } else { None }
            };
            match key.as_str() {
                "plant" => layer.plant = params,
                "controller" => layer.controller = params,
                _ => {
                    if let Some(n) = numbered("plant") {
                        layer.plants.insert(n, params);
                    } else if let Some(n) = numbered("controller") {
                        layer.controllers.insert(n, params);
                    } else {
                        return Err(format!(
                            "{where_}: unknown table [{key}] (expected plant, controller, \
                             plantN, controllerN, robots, window, variant)"
                        ));
                    }
                }
            }
        }
        Ok(layer)
    }

    fn highest(&self) -> usize {
        let p = self.plants.keys().next_back().copied().unwrap_or(0);
        let c = self.controllers.keys().next_back().copied().unwrap_or(0);
        p.max(c)
    }
}

fn merge(into: &mut Params, over: &Params) {
    into.extend(over.iter().map(|(k, v)| (k.clone(), v.clone())));
}

/// The setup of the base (`variant` None) or of a variant on top of it.
fn resolve(
    base: &Layer,
    base_robots: &RobotsTable,
    variant: Option<(&Layer, &RobotsTable)>,
) -> Result<Setup, String> {
    let spec = match variant {
        Some((_, r)) => base_robots.overridden_by(r),
        None => base_robots.clone(),
    };
    let highest = base.highest().max(variant.map_or(0, |(l, _)| l.highest()));
    let listed = spec.neighbours.as_ref().map_or(0, Vec::len);
    let count = spec.count.unwrap_or(highest.max(listed).max(2));
    if !(1..=MAX_ROBOTS).contains(&count) {
        return Err(format!("robots.count must be 1..={MAX_ROBOTS}, got {count}"));
    }
    if highest > count {
        return Err(format!(
            "there is a table for robot {highest}, but the scenario has {count} robots"
        ));
    }
    let leader = spec.leader.unwrap_or(1);
    if !(1..=count).contains(&leader) {
        return Err(format!("robots.leader must be 1..={count}, got {leader}"));
    }
    let topology = match (&spec.topology, &spec.neighbours) {
        (Some(_), Some(_)) => {
            return Err("robots: give a topology or a neighbours list, not both".into());
        }
        (Some(name), None) => Topology::from_name(name, leader - 1).ok_or_else(|| {
            format!("robots.topology {name:?}: expected one of {}", Topology::NAMES.join(", "))
        })?,
        (None, Some(list)) => {
            if list.len() != count {
                return Err(format!(
                    "robots.neighbours lists {} robots, the scenario has {count}",
                    list.len()
                ));
            }
            let mut zero_based = vec![];
            for (i, ns) in list.iter().enumerate() {
                if let Some(j) = ns.iter().find(|&&j| j == 0 || j > count || j == i + 1) {
                    return Err(format!(
                        "robots.neighbours of robot {}: {j} is not another robot of 1..={count}",
                        i + 1
                    ));
                }
                zero_based.push(ns.iter().map(|j| j - 1).collect());
            }
            Topology::Explicit(zero_based)
        }
        (None, None) => Topology::AllToAll,
    };
    let mut robots = vec![];
    for n in 1..=count {
        let mut r = Robot::default();
        let layers = std::iter::once(base).chain(variant.map(|(l, _)| l));
        for l in layers {
            merge(&mut r.plant, &l.plant);
            if let Some(toml::Value::Integer(base)) = l.plant.get(NOISE_SEED)
                && let Ok(base) = i32::try_from(*base)
            {
                // A group seed is a base: robot n draws its own sequence.
                let seed = base.wrapping_add(n as i32 - 1);
                r.plant.insert(NOISE_SEED.into(), toml::Value::Integer(seed.into()));
            }
            merge(&mut r.controller, &l.controller);
            if let Some(p) = l.plants.get(&n) {
                merge(&mut r.plant, p);
            }
            if let Some(c) = l.controllers.get(&n) {
                merge(&mut r.controller, c);
            }
        }
        robots.push(r);
    }
    Ok(Setup { robots, topology })
}

/// Refuses a name that cannot be one folder name: empty, `.` or `..`, a leading `.` (the
/// master's own temporary and lock files start with one), a path separator, a control
/// character, more than [`MAX_NAME_BYTES`] bytes, or a name the master gives its own files.
pub fn check_name(what: &str, name: &str) -> Result<(), String> {
    let bad =
        |why: &str| Err(format!("{what} \"{}\" cannot be a folder name: {why}", shortened(name)));
    if name.trim().is_empty() {
        return bad("it is empty");
    }
    if name.contains(['/', '\\']) {
        return bad("it contains a path separator");
    }
    if name.starts_with('.') {
        return bad("it starts with '.'");
    }
    if name.chars().any(char::is_control) {
        return bad("it contains a control character");
    }
    if name.len() > MAX_NAME_BYTES {
        return bad(&format!(
            "it is {} bytes long in UTF-8, more than the {MAX_NAME_BYTES} a name may have",
            name.len()
        ));
    }
    if name.trim() != name {
        return bad("it starts or ends with white space");
    }
    if RESERVED_NAMES.iter().any(|r| r.eq_ignore_ascii_case(name)) {
        return bad("the master writes a file of that name next to the variant folders");
    }
    Ok(())
}

impl Scenario {
    /// Reads, parses and checks the scenario file `path` (a regular file of at most
    /// [`MAX_FILE_BYTES`] bytes: a FIFO, a device or a folder is refused without reading it).
    pub fn from_file(path: &Path) -> Result<Scenario, ScenarioError> {
        let text = read_limited(path)
            .map_err(|what| ScenarioError::Read { path: path.to_owned(), what })?;
        Scenario::parse_named(&text, path)
    }

    /// Parses and checks the text of a scenario file.
    pub fn parse(text: &str) -> Result<Scenario, ScenarioError> {
        Scenario::parse_named(text, Path::new("<text>"))
    }

    fn parse_named(text: &str, path: &Path) -> Result<Scenario, ScenarioError> {
        Scenario::from_toml(text).map_err(|e| match e {
            FromTomlError::Toml(source) => {
                let (at, message) = toml_error(text, &source);
                ScenarioError::Parse { path: path.to_owned(), at, message }
            }
            FromTomlError::Invalid(e) => e,
        })
    }

    /// A scenario file's text and document, read (regular files only, at most
    /// [`MAX_FILE_BYTES`]) and parsed as TOML but not yet read as a scenario (e.g. to apply
    /// `--set` overrides to it, [`crate::overrides`]); errors as [`Scenario::from_file`]'s.
    pub fn read_document(path: &Path) -> Result<toml::Table, ScenarioError> {
        let text = read_limited(path)
            .map_err(|what| ScenarioError::Read { path: path.to_owned(), what })?;
        text.parse().map_err(|source| {
            let (at, message) = toml_error(&text, &source);
            ScenarioError::Parse { path: path.to_owned(), at, message }
        })
    }

    /// A scenario file's document (see [`Scenario::read_document`]), read and checked like
    /// a file.
    pub fn from_document(path: &Path, document: toml::Table) -> Result<Scenario, ScenarioError> {
        // Read back through the text path, which places a type error at its key; the line
        // and column are those of the rewritten document, not of the file, so only the key
        // is named.
        let text = toml::to_string(&document).map_err(|e| ScenarioError::Read {
            path: path.to_owned(),
            what: shortened(&e.to_string()).into_owned(),
        })?;
        Scenario::from_toml(&text).map_err(|e| match e {
            FromTomlError::Toml(source) => {
                let (at, message) = toml_error(&text, &source);
                let at = match at.split_once("(key ") {
                    Some((_, key)) => format!("key {}", key.trim_end_matches(')')),
                    None => "somewhere".into(),
                };
                ScenarioError::Parse { path: path.to_owned(), at, message }
            }
            FromTomlError::Invalid(e) => e,
        })
    }

    fn from_toml(text: &str) -> Result<Scenario, FromTomlError> {
        let file: ScenarioFile = toml::from_str(text).map_err(FromTomlError::Toml)?;
        Scenario::from_scenario_file(file)
    }

    fn from_scenario_file(file: ScenarioFile) -> Result<Scenario, FromTomlError> {
        let invalid = |what: String| {
            FromTomlError::Invalid(ScenarioError::Invalid { name: file.name.clone(), what })
        };
        let base = Layer::from_tables(&file.tables, "scenario").map_err(invalid)?;
        let setup = resolve(&base, &file.robots, None).map_err(invalid)?;
        let mut variants = vec![];
        for v in &file.variants {
            let where_ = format!("variant {:?}", v.name);
            let layer = Layer::from_tables(&v.tables, &where_).map_err(invalid)?;
            let setup = resolve(&base, &file.robots, Some((&layer, &v.robots)))
                .map_err(|e| invalid(format!("{where_}: {e}")))?;
            variants.push(Variant { name: v.name.clone(), setup });
        }
        let s = Scenario {
            name: file.name.clone(),
            description: file.description.clone(),
            duration: file.duration,
            step: file.step,
            record_every: file.record_every,
            index_joint: file.index_joint,
            windows: file.windows.clone(),
            setup,
            variants,
            report: file.report.clone(),
        };
        s.check().map_err(FromTomlError::Invalid)?;
        if let Some(r) = &s.report {
            let runs: Vec<String> = s.runs().into_iter().map(|(name, _)| name).collect();
            crate::report::check(r, &runs).map_err(invalid)?;
        }
        Ok(s)
    }

    /// The number of communication steps, duration / step.
    pub fn steps(&self) -> u64 {
        (self.duration / self.step).round() as u64
    }

    /// The checks every scenario passes before it runs (also after `--duration`).
    pub fn check(&self) -> Result<(), ScenarioError> {
        let bad = |what: String| Err(ScenarioError::Invalid { name: self.name.clone(), what });
        if let Err(e) = check_name("the scenario name", &self.name) {
            return bad(e);
        }
        let mut seen: Vec<String> = vec![];
        for v in &self.variants {
            if let Err(e) = check_name("the variant name", &v.name) {
                return bad(e);
            }
            let folded = v.name.to_lowercase();
            if seen.contains(&folded) {
                return bad(format!(
                    "two variants are named {:?} (names must differ, also in upper/lower case: \
                     each variant writes its own folder)",
                    v.name
                ));
            }
            seen.push(folded);
        }
        if !(self.duration.is_finite() && self.duration > 0.0) {
            return bad(format!(
                "duration must be a positive number of seconds, got {}",
                self.duration
            ));
        }
        if !(self.step.is_finite() && self.step > 0.0 && self.step <= self.duration) {
            return bad(format!(
                "step must be in (0, duration] = (0, {}], got {}",
                self.duration, self.step
            ));
        }
        let ratio = self.duration / self.step;
        if ratio > MAX_STEPS as f64 {
            return bad(format!(
                "duration / step = {ratio:e} steps: more than the {MAX_STEPS} a run can count exactly"
            ));
        }
        let steps = ratio.round();
        if (ratio - steps).abs() > WHOLE_STEPS * steps {
            return bad(format!(
                "step {} s does not divide duration {} s ({ratio} steps): the run would end at \
                 {} s or {} s; choose a duration that is a whole number of steps",
                self.step,
                self.duration,
                steps.floor() * self.step,
                steps.ceil() * self.step
            ));
        }
        if self.record_every == 0 {
            return bad("record_every must be at least 1".into());
        }
        let rows = steps / self.record_every as f64 + 1.0;
        if rows > MAX_ROWS as f64 {
            return bad(format!(
                "{steps:e} steps recording every {} would write {rows:e} CSV rows, more than the \
                 {MAX_ROWS} the master allows; raise record_every or shorten the run",
                self.record_every
            ));
        }
        if !(1..=4).contains(&self.index_joint) {
            return bad(format!("index_joint must be 1..4, got {}", self.index_joint));
        }
        let end = steps * self.step;
        for w in &self.windows {
            let grid = cft_control::error_index::Window { t1: w.from, t2: w.to };
            if !(w.from.is_finite() && w.to.is_finite() && w.from >= 0.0 && w.from < w.to) {
                return bad(format!(
                    "window [{}, {}] is empty, negative or not finite",
                    w.from, w.to
                ));
            }
            if w.to > end * (1.0 + WHOLE_STEPS) {
                return bad(format!(
                    "window [{}, {}] ends after the run ({} s): its index would average over \
                     samples that do not exist",
                    w.from, w.to, end
                ));
            }
            if !grid.holds_sample(self.step, steps as u64) {
                return bad(format!(
                    "window [{}, {}] holds no sample time (the samples are at n·{} s, the last \
                     at {} s): its index would only repeat a sample taken before it; make it \
                     contain one",
                    w.from,
                    w.to,
                    self.step,
                    (steps - 1.0) * self.step
                ));
            }
        }
        Ok(())
    }

    /// The runs this scenario makes: the base alone, or one per variant (base + overrides).
    pub fn runs(&self) -> Vec<(String, Setup)> {
        if self.variants.is_empty() {
            vec![(self.name.clone(), self.setup.clone())]
        } else {
            self.variants.iter().map(|v| (v.name.clone(), v.setup.clone())).collect()
        }
    }

    /// A copy whose duration is cut to `duration` (windows that start at or after it are
    /// dropped, windows it cuts end at it). A longer `duration` changes nothing.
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

    /// `--duration`: [`Scenario::shortened`] to `duration`, refused unless `duration` is a
    /// positive number of seconds not longer than the scenario's, and then checked like the
    /// file (the step must divide it).
    pub fn with_duration(&self, duration: f64) -> Result<Scenario, ScenarioError> {
        let bad = |what: String| Err(ScenarioError::Invalid { name: self.name.clone(), what });
        if !(duration.is_finite() && duration > 0.0) {
            return bad(format!("--duration must be a positive number of seconds, got {duration}"));
        }
        if duration > self.duration {
            return bad(format!(
                "--duration {duration} is longer than the scenario's {} s (--duration only \
                 shortens a run; edit the file to lengthen it)",
                self.duration
            ));
        }
        let s = self.shortened(duration);
        match s.check() {
            Err(ScenarioError::Invalid { name, what }) => {
                Err(ScenarioError::Invalid { name, what: format!("--duration {duration}: {what}") })
            }
            other => other.map(|()| s),
        }
    }
}

/// The text of the regular file `path`, at most [`MAX_FILE_BYTES`] bytes, as UTF-8.
fn read_limited(path: &Path) -> Result<String, String> {
    let mut options = std::fs::File::options();
    options.read(true);
    // Opening a FIFO for reading waits for a writer; non-blocking, it returns at once, and
    // the file's type is then checked before anything is read.
    #[cfg(unix)]
    std::os::unix::fs::OpenOptionsExt::custom_flags(&mut options, libc::O_NONBLOCK);
    let file = options.open(path).map_err(|e| e.to_string())?;
    let meta = file.metadata().map_err(|e| e.to_string())?;
    if !meta.is_file() {
        return Err("it is not a regular file (a folder, FIFO, socket or device)".into());
    }
    if meta.len() > MAX_FILE_BYTES {
        return Err(format!(
            "it has {} bytes, more than the {MAX_FILE_BYTES} a scenario file may have",
            meta.len()
        ));
    }
    let mut bytes = Vec::new();
    file.take(MAX_FILE_BYTES + 1).read_to_end(&mut bytes).map_err(|e| e.to_string())?;
    if bytes.len() as u64 > MAX_FILE_BYTES {
        return Err(format!(
            "it has more than the {MAX_FILE_BYTES} bytes a scenario file may have"
        ));
    }
    String::from_utf8(bytes)
        .map_err(|e| format!("it is not UTF-8 text (byte {} is not)", e.utf8_error().valid_up_to()))
}

enum FromTomlError {
    Toml(toml::de::Error),
    Invalid(ScenarioError),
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

    fn invalid(text: &str) -> String {
        match Scenario::parse(text) {
            Err(ScenarioError::Invalid { what, .. }) => what,
            other => panic!("expected a refusal, got {other:?}"),
        }
    }

    #[test]
    fn variants_override_the_base_setup() {
        let s = Scenario::parse(TEXT).unwrap();
        let runs = s.runs();
        assert_eq!(runs.len(), 2);
        assert_eq!(runs[0].1.robots[0].controller["Kp[1]"].as_float(), Some(2000.0));
        assert_eq!(runs[1].1.robots[0].controller["Kp[1]"].as_float(), Some(1000.0));
        assert_eq!(runs[1].1.robots[0].plant["robot"].as_integer(), Some(1));
        assert_eq!(runs[1].1.robots.len(), 2, "a scenario of the report's pair has 2 robots");
        assert!(runs[1].1.robots[1].plant.is_empty());
    }

    #[test]
    fn group_tables_apply_to_every_robot_and_numbered_tables_on_top() {
        let s = Scenario::parse(
            r#"
            name = "g"
            duration = 1.0
            [robots]
            count = 4
            topology = "ring"
            [controller]
            k = 0.1
            [controller3]
            k = 0.2
            [[variant]]
            name = "all"
            robots = { topology = "all-to-all" }
            [variant.controller]
            "Kp[1]" = 5.0
            "#,
        )
        .unwrap();
        assert_eq!(s.setup.robots.len(), 4);
        assert_eq!(s.setup.topology, Topology::Ring);
        let k: Vec<_> = s.setup.robots.iter().map(|r| r.controller["k"].as_float()).collect();
        assert_eq!(k, [Some(0.1), Some(0.1), Some(0.2), Some(0.1)]);
        let v = &s.variants[0].setup;
        assert_eq!(v.topology, Topology::AllToAll);
        assert_eq!(v.robots[2].controller["k"].as_float(), Some(0.2));
        assert_eq!(v.robots[0].controller["Kp[1]"].as_float(), Some(5.0));
    }

    #[test]
    fn the_robot_count_follows_the_highest_table_and_an_explicit_list() {
        let s = Scenario::parse("name = \"n\"\nduration = 1.0\n[plant5]\nrobot = 1\n").unwrap();
        assert_eq!(s.setup.robots.len(), 5);
        let s = Scenario::parse(
            "name = \"n\"\nduration = 1.0\n[robots]\nneighbours = [[2], [1, 3], [2]]\n",
        )
        .unwrap();
        assert_eq!(s.setup.topology, Topology::Explicit(vec![vec![1], vec![0, 2], vec![1]]));
        assert!(
            invalid("name = \"n\"\nduration = 1.0\n[robots]\ncount = 2\n[plant3]\n")
                .contains("robot 3")
        );
        assert!(
            invalid("name = \"n\"\nduration = 1.0\n[robots]\nneighbours = [[1], [1]]\n")
                .contains("robot 1")
        );
        assert!(
            invalid("name = \"n\"\nduration = 1.0\n[robots]\ntopology = \"star\"\n")
                .contains("star")
        );
        assert!(
            invalid("name = \"n\"\nduration = 1.0\n[controller2]\nn_neighbours = 3\n")
                .contains("n_neighbours")
        );
        assert!(invalid("name = \"n\"\nduration = 1.0\n[plants]\nrobot = 1\n").contains("plants"));
    }

    #[test]
    fn shortening_cuts_windows() {
        let s = Scenario::parse(TEXT).unwrap();
        let short = s.shortened(7.0);
        assert_eq!(short.windows, vec![Window { from: 5.0, to: 7.0 }]);
        assert!(s.shortened(4.0).windows.is_empty());
    }

    #[test]
    fn noise_seeds_differ_per_robot_unless_a_robot_table_sets_them() {
        let seeds = |text: &str| -> Vec<Vec<Option<i64>>> {
            let s = Scenario::parse(text).unwrap();
            std::iter::once(&s.setup)
                .chain(s.variants.iter().map(|v| &v.setup))
                .map(|setup| {
                    setup
                        .robots
                        .iter()
                        .map(|r| r.plant.get(NOISE_SEED).and_then(|v| v.as_integer()))
                        .collect()
                })
                .collect()
        };
        // No seed anywhere: the master gives robot N seed N when it runs (`run`).
        let none = "name = \"n\"\nduration = 1.0\n[plant]\n\"noise_std[1]\" = 1e-4\n";
        assert_eq!(seeds(none), [[None, None]]);
        // A group seed is a base; a robot's own table wins; a variant's group seed is a base
        // again, on top of the base's robot table.
        let text = "name = \"n\"\nduration = 1.0\n[robots]\ncount = 3\n[plant]\nnoise_seed = 10\n\
                    [plant3]\nnoise_seed = 5\n[[variant]]\nname = \"a\"\n[[variant]]\nname = \"b\"\n\
                    [variant.plant]\nnoise_seed = 20\n";
        assert_eq!(
            seeds(text),
            [
                vec![Some(10), Some(11), Some(5)],
                vec![Some(10), Some(11), Some(5)],
                vec![Some(20), Some(21), Some(22)]
            ]
        );
        let wraps = "name = \"n\"\nduration = 1.0\n[plant]\nnoise_seed = 2147483647\n";
        assert_eq!(seeds(wraps), [[Some(2147483647), Some(-2147483648)]]);
    }

    #[test]
    fn names_are_measured_in_bytes() {
        assert!(check_name("the name", &"a".repeat(MAX_NAME_BYTES)).is_ok());
        let e = check_name("the name", &"é".repeat(51)).unwrap_err();
        assert!(e.contains("102 bytes"), "{e}");
        let e = check_name("the name", &"é".repeat(200)).unwrap_err();
        assert!(e.chars().count() < 200, "the message quotes the name shortened: {e}");
    }

    #[test]
    fn a_window_must_hold_a_sample_time() {
        let text = |from: &str, to: &str| {
            format!("name = \"w\"\nduration = 0.01\n[[window]]\nfrom = {from}\nto = {to}\n")
        };
        assert!(Scenario::parse(&text("0.005", "0.0051")).is_ok());
        assert!(invalid(&text("0.0051", "0.0052")).contains("holds no sample"));
        // The last time point is no sample: nothing is held after it.
        assert!(invalid(&text("0.00999", "0.01")).contains("holds no sample"));
        assert!(Scenario::parse(&text("0.0095", "0.01")).is_ok());
        let s = Scenario::parse(&text("0.0095", "0.01")).unwrap();
        assert!(s.with_duration(0.0095).is_ok(), "a window cut to nothing is dropped");
    }

    #[test]
    fn messages_escape_control_characters_and_quote_little_of_the_file() {
        let e = Scenario::parse("name = \"a\\u001bb\"\nduration = 1.0\n").unwrap_err().to_string();
        assert!(!e.contains('\u{1b}') && e.contains("a\\u{1b}b"), "{e}");
        let long = "y".repeat(1000);
        let e = Scenario::parse(&format!("name = \"t\"\nduration = 1.0\nstep = \"{long}\"\n"))
            .unwrap_err()
            .to_string();
        assert!(e.contains("line 3") && e.contains("(key step)"), "{e}");
        assert!(e.len() < 300, "{e}");
        assert_eq!(escaped("plain é"), "plain é");
        assert_eq!(escaped("a\nb"), "a\\u{a}b");
        assert_eq!(shortened(&"z".repeat(100)).chars().count(), MAX_QUOTED_CHARS + 1);
    }

    #[test]
    fn every_shipped_scenario_parses() {
        let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenarios");
        let mut n = 0;
        for entry in std::fs::read_dir(&dir).unwrap() {
            let path = entry.unwrap().path();
            if path.extension().is_some_and(|e| e == "toml") {
                Scenario::from_file(&path).unwrap_or_else(|e| panic!("{e}"));
                n += 1;
            }
        }
        assert!(n >= 1, "no scenario in {}", dir.display());
    }
}
