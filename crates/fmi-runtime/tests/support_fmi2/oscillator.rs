//! A test model: a damped mass–spring oscillator `m·ẍ = F − k·x − d·ẋ`, stepped with
//! `n_sub` semi-implicit Euler substeps per communication step. It has a variable of every
//! kind the runtime distinguishes (fixed and tunable parameters, an input, outputs, a local,
//! a constant, strings) and switches that make `do_step` discard, fail or panic.

use fmi_runtime::model_description::{
    Capabilities, Initial, Interface, STANDARD_LOG_CATEGORIES, Start, Var, Variability,
};
use fmi_runtime::{Experiment, InstanceContext, Log, Model, ModelError};

pub const INTERFACE: Interface = Interface {
    model_name: "Oscillator",
    model_identifier: "oscillator",
    description: "damped oscillator for the fmi-runtime FMI 2.0 tests",
    author: "",
    version: "1",
    units: &[],
    log_categories: STANDARD_LOG_CATEGORIES,
    default_experiment: super::common::experiment(0.01),
    capabilities: Capabilities::RUNTIME,
    step_refusals: &[],
    variables: &[
        Var::real("x0").fixed_parameter().start(Start::Real(&[1.0])),
        Var::real("v0").fixed_parameter().start(Start::Real(&[0.0])),
        Var::real("k").fixed_parameter().start(Start::Real(&[4.0])).min(0.0),
        Var::real("d").tunable_parameter().start(Start::Real(&[0.1])).min(0.0).max(10.0),
        Var::real("F").input().start(Start::Real(&[0.0])),
        Var::real("s").array(2).output(),
        Var::real("energy"),
        Var::real("m")
            .variability(Variability::Constant)
            .initial(Initial::Exact)
            .start(Start::Real(&[1.0])),
        Var::real("tolerance_seen").output(),
        Var::integer("n_sub").fixed_parameter().start(Start::Integer(&[4])).min(1.0).max(1000.0),
        Var::integer("steps").output(),
        Var::boolean("discard").input().start(Start::Boolean(&[false])),
        Var::boolean("fail").input().start(Start::Boolean(&[false])),
        Var::boolean("explode").input().start(Start::Boolean(&[false])),
        Var::boolean("at_rest").output(),
        Var::string("label").fixed_parameter().start(Start::String(&["osc"])),
        Var::string("note").tunable_parameter().start(Start::String(&[""])),
        Var::string("resources").output(),
    ],
};

pub const X0: u32 = INTERFACE.vr("x0");
pub const V0: u32 = INTERFACE.vr("v0");
pub const K: u32 = INTERFACE.vr("k");
pub const D: u32 = INTERFACE.vr("d");
pub const F: u32 = INTERFACE.vr("F");
pub const S: u32 = INTERFACE.vr("s");
pub const ENERGY: u32 = INTERFACE.vr("energy");
pub const M: u32 = INTERFACE.vr("m");
pub const TOLERANCE_SEEN: u32 = INTERFACE.vr("tolerance_seen");
pub const N_REAL: usize = INTERFACE.count(fmi_runtime::model_description::BaseType::Real);
pub const N_SUB: u32 = INTERFACE.vr("n_sub");
pub const STEPS: u32 = INTERFACE.vr("steps");
pub const DISCARD: u32 = INTERFACE.vr("discard");
pub const FAIL: u32 = INTERFACE.vr("fail");
pub const EXPLODE: u32 = INTERFACE.vr("explode");
pub const AT_REST: u32 = INTERFACE.vr("at_rest");
pub const LABEL: u32 = INTERFACE.vr("label");
pub const NOTE: u32 = INTERFACE.vr("note");
pub const RESOURCES: u32 = INTERFACE.vr("resources");

/// The largest |F| the model accepts (a domain the table does not declare).
pub const F_LIMIT: f64 = 1e301;

#[derive(Clone, Debug, PartialEq)]
pub struct Oscillator {
    reals: [f64; N_REAL],
    ints: [i32; 2],
    bools: [bool; 4],
    strings: [String; 3],
}

impl Oscillator {
    fn update_outputs(&mut self) {
        let (x, v) = (self.reals[S as usize], self.reals[S as usize + 1]);
        let (k, m) = (self.reals[K as usize], self.reals[M as usize]);
        self.reals[ENERGY as usize] = 0.5 * m * v * v + 0.5 * k * x * x;
        self.bools[AT_REST as usize] = x.abs() < 1e-2 && v.abs() < 1e-2;
    }
}

impl Model for Oscillator {
    const INTERFACE: &'static Interface = &INTERFACE;

    fn instantiate(context: &InstanceContext) -> Result<Self, ModelError> {
        let mut m = Oscillator {
            reals: [0.0; N_REAL],
            ints: [0; 2],
            bools: [false; 4],
            strings: Default::default(),
        };
        for (var, element, vr) in INTERFACE.scalars() {
            let i = vr as usize;
            let e = element as usize;
            match var.start {
                Start::Real(v) => m.reals[i] = v[e.min(v.len() - 1)],
                Start::Integer(v) => m.ints[i] = v[e.min(v.len() - 1)],
                Start::Boolean(v) => m.bools[i] = v[e.min(v.len() - 1)],
                Start::String(v) => m.strings[i] = v[e.min(v.len() - 1)].to_string(),
                Start::None => {}
            }
        }
        m.strings[RESOURCES as usize] = context
            .resource_dir
            .as_ref()
            .map(|p| p.to_string_lossy().into_owned())
            .unwrap_or_default();
        Ok(m)
    }

    fn get_real(&self, vr: u32) -> f64 {
        self.reals[vr as usize]
    }
    fn get_integer(&self, vr: u32) -> i32 {
        self.ints[vr as usize]
    }
    fn get_boolean(&self, vr: u32) -> bool {
        self.bools[vr as usize]
    }
    fn get_string(&self, vr: u32) -> &str {
        &self.strings[vr as usize]
    }

    fn set_real(&mut self, vr: u32, value: f64) -> Result<(), ModelError> {
        // A domain of the model that the table does not declare: the runtime must put back
        // what the call stored before and leave the instance usable.
        if vr == F && value.abs() > F_LIMIT {
            return Err(ModelError::Error(format!("|F| must not exceed {F_LIMIT:e}")));
        }
        self.reals[vr as usize] = value;
        Ok(())
    }
    fn set_integer(&mut self, vr: u32, value: i32) -> Result<(), ModelError> {
        self.ints[vr as usize] = value;
        Ok(())
    }
    fn set_boolean(&mut self, vr: u32, value: bool) -> Result<(), ModelError> {
        self.bools[vr as usize] = value;
        Ok(())
    }
    fn set_string(&mut self, vr: u32, value: &str) -> Result<(), ModelError> {
        if vr == LABEL && value.is_empty() {
            return Err(ModelError::Error("label must not be empty".into()));
        }
        self.strings[vr as usize] = value.to_string();
        Ok(())
    }

    fn enter_initialization(
        &mut self,
        experiment: &Experiment,
        log: &mut dyn Log,
    ) -> Result<(), ModelError> {
        self.reals[TOLERANCE_SEEN as usize] = experiment.tolerance.unwrap_or(-1.0);
        log.model(&format!("initializing from t = {}", experiment.start_time));
        Ok(())
    }

    fn exit_initialization(&mut self, _log: &mut dyn Log) -> Result<(), ModelError> {
        self.reals[S as usize] = self.reals[X0 as usize];
        self.reals[S as usize + 1] = self.reals[V0 as usize];
        self.update_outputs();
        Ok(())
    }

    fn do_step(&mut self, t: f64, h: f64, log: &mut dyn Log) -> Result<(), ModelError> {
        if self.bools[EXPLODE as usize] {
            panic!("explode was set at t = {t}");
        }
        if self.bools[FAIL as usize] {
            return Err(ModelError::Error(format!("fail was set at t = {t}")));
        }
        if self.bools[DISCARD as usize] {
            return Err(ModelError::Discard(format!("discard was set at t = {t}")));
        }
        let note = &self.strings[NOTE as usize];
        if !note.is_empty() {
            log.warning(note);
        }
        if log.model_enabled() {
            log.model(&format!("step from {t} by {h}"));
        }
        let n = self.ints[N_SUB as usize];
        let dt = h / f64::from(n);
        let (k, d, m, force) = (
            self.reals[K as usize],
            self.reals[D as usize],
            self.reals[M as usize],
            self.reals[F as usize],
        );
        let (mut x, mut v) = (self.reals[S as usize], self.reals[S as usize + 1]);
        for _ in 0..n {
            v += dt * (force - k * x - d * v) / m;
            x += dt * v;
        }
        self.reals[S as usize] = x;
        self.reals[S as usize + 1] = v;
        self.ints[STEPS as usize] += 1;
        self.update_outputs();
        Ok(())
    }

    fn serialize(&self, out: &mut Vec<u8>) {
        for x in self.reals {
            out.extend_from_slice(&x.to_bits().to_le_bytes());
        }
        for i in self.ints {
            out.extend_from_slice(&i.to_le_bytes());
        }
        out.extend(self.bools.map(u8::from));
        for s in &self.strings {
            out.extend_from_slice(&(s.len() as u32).to_le_bytes());
            out.extend_from_slice(s.as_bytes());
        }
    }

    /// The setters' rule, for restored states: the label is not empty.
    fn validate_state(&self) -> Result<(), ModelError> {
        if self.strings[LABEL as usize].is_empty() {
            return Err(ModelError::Error("label must not be empty".into()));
        }
        Ok(())
    }

    fn deserialize(bytes: &[u8]) -> Result<Self, ModelError> {
        let bad =
            || ModelError::Error(format!("{} bytes are not an oscillator state", bytes.len()));
        let mut at = 0;
        let mut take = |n: usize| -> Result<&[u8], ModelError> {
            let s = bytes.get(at..at + n).ok_or_else(bad)?;
            at += n;
            Ok(s)
        };
        let mut m = Oscillator {
            reals: [0.0; N_REAL],
            ints: [0; 2],
            bools: [false; 4],
            strings: Default::default(),
        };
        for x in &mut m.reals {
            *x = f64::from_bits(u64::from_le_bytes(take(8)?.try_into().map_err(|_| bad())?));
        }
        for i in &mut m.ints {
            *i = i32::from_le_bytes(take(4)?.try_into().map_err(|_| bad())?);
        }
        for b in &mut m.bools {
            *b = match take(1)?[0] {
                0 => false,
                1 => true,
                _ => return Err(bad()),
            };
        }
        for s in &mut m.strings {
            let n = u32::from_le_bytes(take(4)?.try_into().map_err(|_| bad())?) as usize;
            *s = String::from_utf8(take(n)?.to_vec()).map_err(|_| bad())?;
        }
        if at != bytes.len() {
            return Err(bad());
        }
        Ok(m)
    }
}
