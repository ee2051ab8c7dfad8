//! `cft-cosim linearize`: the linearisation of a Model Exchange FMU at an operating point,
//! from its directional derivatives through the FMI 2.0 API (§2.1.9,
//! `fmi2GetDirectionalDerivative`), so that it works on any FMI 2.0 FMU that declares
//! `<ModelExchange providesDirectionalDerivative="true">`, not only on this project's plant.
//!
//! At the point (x₀, u₀) — parameters, states and continuous inputs given by name, the
//! others at their start values — the FMU's ODE ẋ = F(x, u), y = G(x, u) gives
//!
//! ```text
//! A = ∂F/∂x (n×n),  B = ∂F/∂u (n×m),  C = ∂G/∂x (p×n),  D = ∂G/∂u (p×m),
//! ```
//!
//! one column per seed (a unit vector on one known): n + m directional derivatives of the
//! n derivatives and the p outputs. The states and derivatives are those of
//! `<ModelStructure><Derivatives>` (in the order of the state vector), the inputs the
//! continuous Real inputs, the outputs those asked for (by default the outputs that are
//! states: for the CFT plant the measured positions q and the velocities qd).
//!
//! The calls: fmi2Instantiate (fmi2ModelExchange), fmi2SetupExperiment, the parameters,
//! fmi2EnterInitializationMode, fmi2ExitInitializationMode, fmi2NewDiscreteStates until no
//! new discrete states are needed, fmi2EnterContinuousTimeMode, fmi2SetTime, the inputs,
//! fmi2GetContinuousStates, the given states, fmi2SetContinuousStates, fmi2GetDerivatives,
//! then the directional derivatives; fmi2Terminate, fmi2FreeInstance. Every refusal of the
//! FMU ends the linearisation with its message.

use std::ffi::{CString, c_int, c_void};
use std::path::Path;

use crate::fmi::{RawInstance, Status};
use crate::fmu_archive;
use crate::fmu_log::LogContext;
use crate::loaded::{self, file_uri, symbol};
use crate::model_description::{Causality, ModelDescription, Type, Variable};

/// A value of the operating point, by name.
#[derive(Clone, Debug, PartialEq)]
pub struct Setting {
    pub name: String,
    pub value: f64,
}

/// The operating point: `settings` name parameters (set before initialization), states
/// and continuous inputs; `time` is the time of the evaluation.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Point {
    pub settings: Vec<Setting>,
    pub time: f64,
}

/// The linearisation at one point: row-major matrices with their row and column names.
#[derive(Clone, Debug, PartialEq)]
pub struct Linearization {
    pub states: Vec<String>,
    pub inputs: Vec<String>,
    pub outputs: Vec<String>,
    /// x₀, u₀ and F(x₀, u₀).
    pub x: Vec<f64>,
    pub u: Vec<f64>,
    pub dx: Vec<f64>,
    /// A (n×n), B (n×m), C (p×n), D (p×m), each a list of rows.
    pub a: Vec<Vec<f64>>,
    pub b: Vec<Vec<f64>>,
    pub c: Vec<Vec<f64>>,
    pub d: Vec<Vec<f64>>,
}

impl Linearization {
    /// The eigenvalues of A, as (real, imaginary) pairs sorted by real part.
    pub fn eigenvalues(&self) -> Vec<(f64, f64)> {
        let n = self.states.len();
        let a = nalgebra::DMatrix::from_fn(n, n, |i, j| self.a[i][j]);
        let mut e: Vec<(f64, f64)> = a.complex_eigenvalues().iter().map(|z| (z.re, z.im)).collect();
        e.sort_by(|p, q| p.0.total_cmp(&q.0).then(p.1.total_cmp(&q.1)));
        e
    }
}

/// `fmi2EventInfo`.
#[repr(C)]
#[derive(Default)]
struct EventInfo {
    new_discrete_states_needed: c_int,
    terminate_simulation: c_int,
    nominals_changed: c_int,
    values_changed: c_int,
    next_event_time_defined: c_int,
    next_event_time: f64,
}

type Vr = u32;

/// The fmi2 functions a linearisation calls (fmi2FunctionTypes.h).
struct Api {
    instantiate: unsafe extern "C" fn(
        *const std::ffi::c_char,
        c_int,
        *const std::ffi::c_char,
        *const std::ffi::c_char,
        *const crate::fmi2::Callbacks,
        c_int,
        c_int,
    ) -> RawInstance,
    free_instance: unsafe extern "C" fn(RawInstance),
    setup_experiment: unsafe extern "C" fn(RawInstance, c_int, f64, f64, c_int, f64) -> Status,
    enter_initialization_mode: unsafe extern "C" fn(RawInstance) -> Status,
    exit_initialization_mode: unsafe extern "C" fn(RawInstance) -> Status,
    terminate: unsafe extern "C" fn(RawInstance) -> Status,
    set_real: unsafe extern "C" fn(RawInstance, *const Vr, usize, *const f64) -> Status,
    set_integer: unsafe extern "C" fn(RawInstance, *const Vr, usize, *const c_int) -> Status,
    new_discrete_states: unsafe extern "C" fn(RawInstance, *mut EventInfo) -> Status,
    enter_continuous_time_mode: unsafe extern "C" fn(RawInstance) -> Status,
    set_time: unsafe extern "C" fn(RawInstance, f64) -> Status,
    get_continuous_states: unsafe extern "C" fn(RawInstance, *mut f64, usize) -> Status,
    set_continuous_states: unsafe extern "C" fn(RawInstance, *const f64, usize) -> Status,
    get_derivatives: unsafe extern "C" fn(RawInstance, *mut f64, usize) -> Status,
    get_directional_derivative: unsafe extern "C" fn(
        RawInstance,
        *const Vr,
        usize,
        *const Vr,
        usize,
        *const f64,
        *mut f64,
    ) -> Status,
}

impl Api {
    fn load(library: &libloading::Library) -> Result<Api, String> {
        // SAFETY: each type is the one fmi2FunctionTypes.h declares for its name (the
        // callbacks struct and the event info have the header's layout).
        unsafe {
            Ok(Api {
                instantiate: symbol(library, "fmi2Instantiate")?,
                free_instance: symbol(library, "fmi2FreeInstance")?,
                setup_experiment: symbol(library, "fmi2SetupExperiment")?,
                enter_initialization_mode: symbol(library, "fmi2EnterInitializationMode")?,
                exit_initialization_mode: symbol(library, "fmi2ExitInitializationMode")?,
                terminate: symbol(library, "fmi2Terminate")?,
                set_real: symbol(library, "fmi2SetReal")?,
                set_integer: symbol(library, "fmi2SetInteger")?,
                new_discrete_states: symbol(library, "fmi2NewDiscreteStates")?,
                enter_continuous_time_mode: symbol(library, "fmi2EnterContinuousTimeMode")?,
                set_time: symbol(library, "fmi2SetTime")?,
                get_continuous_states: symbol(library, "fmi2GetContinuousStates")?,
                set_continuous_states: symbol(library, "fmi2SetContinuousStates")?,
                get_derivatives: symbol(library, "fmi2GetDerivatives")?,
                get_directional_derivative: symbol(library, "fmi2GetDirectionalDerivative")?,
            })
        }
    }
}

/// The continuous states of an FMU, in the order of the state vector.
struct States {
    vrs: Vec<Vr>,
    names: Vec<String>,
    /// The value references of their derivatives.
    derivatives: Vec<Vr>,
}

/// The states and their derivatives, from `<ModelStructure><Derivatives>`.
fn states_of(md: &ModelDescription) -> Result<States, String> {
    let by_index = |i: u32, what: &str| -> Result<&Variable, String> {
        (i as usize)
            .checked_sub(1)
            .and_then(|k| md.variables.get(k))
            .ok_or_else(|| format!("{what} {i} is not the index of a ScalarVariable"))
    };
    let (mut states, mut names, mut derivatives) = (vec![], vec![], vec![]);
    for &index in &md.derivatives {
        let derivative = by_index(index, "a <Derivatives> <Unknown index>")?;
        let of = derivative.derivative.ok_or_else(|| {
            format!("{} is listed as a derivative but has no derivative attribute", derivative.name)
        })?;
        let state = by_index(of, &format!("the derivative attribute of {}", derivative.name))?;
        states.push(state.value_reference);
        names.push(state.name.clone());
        derivatives.push(derivative.value_reference);
    }
    Ok(States { vrs: states, names, derivatives })
}

/// A Model Exchange instance of an FMI 2.0 FMU in continuous-time mode at an operating
/// point: what a linearisation (and `cft-perf`'s cost of a derivative) calls. Freed when
/// dropped.
pub struct Instance {
    api: Api,
    c: RawInstance,
    // The instance's log environment and callbacks, which the FMU may use until it is
    // freed (dropped after it, in Drop).
    context: Box<LogContext>,
    callbacks: Option<Box<crate::fmi2::Callbacks>>,
    /// The states and their derivatives.
    pub states: Vec<String>,
    pub state_vrs: Vec<Vr>,
    pub derivative_vrs: Vec<Vr>,
    /// The continuous Real inputs.
    pub inputs: Vec<String>,
    pub input_vrs: Vec<Vr>,
    /// x₀ and u₀.
    pub x: Vec<f64>,
    pub u: Vec<f64>,
}

impl Drop for Instance {
    fn drop(&mut self) {
        // SAFETY: the live instance, freed once; nothing uses it afterwards.
        unsafe {
            (self.api.terminate)(self.c);
            (self.api.free_instance)(self.c);
        }
        self.callbacks = None;
    }
}

impl Instance {
    /// The loaded FMU instantiated for Model Exchange, initialized with the parameters of `point`, in continuous-time mode at its
    /// time with its states and inputs (the others at their start values).
    pub fn at(loaded: &loaded::Loaded, point: &Point) -> Result<Instance, String> {
        let md = &loaded.md;
        let me = md.model_exchange.as_ref().ok_or(
            "the FMU declares no <ModelExchange>: a linearisation needs its model equations",
        )?;
        if !me.provides_directional_derivatives {
            return Err("the FMU's <ModelExchange> does not declare \
                        providesDirectionalDerivative: its exact derivatives are not available"
                .into());
        }
        if me.model_identifier != md.model_identifier {
            return Err(format!(
                "the Model Exchange modelIdentifier {:?} differs from the Co-Simulation one \
                 {:?}: this master loads one binary per archive",
                me.model_identifier, md.model_identifier
            ));
        }
        let api = Api::load(&loaded.library)?;
        let States { vrs: state_vrs, names: states, derivatives: derivative_vrs } = states_of(md)?;
        let find = |name: &str| md.variables.iter().find(|v| v.name == name);
        let inputs: Vec<&Variable> = md
            .variables
            .iter()
            .filter(|v| {
                v.ty == Type::Float64
                    && v.causality == Causality::Input
                    && v.variability == "continuous"
            })
            .collect();
        // Where each setting goes: a parameter before initialization, a state, an input.
        let mut x_given: Vec<(usize, f64)> = vec![];
        let mut u_given: Vec<(Vr, f64)> = vec![];
        let mut parameters: Vec<(&Variable, f64)> = vec![];
        for s in &point.settings {
            if !s.value.is_finite() {
                return Err(format!("{} = {} is not finite", s.name, s.value));
            }
            let v = find(&s.name).ok_or_else(|| format!("the FMU has no variable {}", s.name))?;
            if let Some(k) = states.iter().position(|st| *st == s.name) {
                x_given.push((k, s.value));
            } else if inputs.iter().any(|i| i.name == s.name) {
                u_given.push((v.value_reference, s.value));
            } else if v.causality == Causality::Parameter {
                parameters.push((v, s.value));
            } else {
                return Err(format!(
                    "{} is neither a state, a continuous input nor a parameter of the FMU",
                    s.name
                ));
            }
        }
        let context = LogContext::new("linearize");
        let environment = std::ptr::from_ref::<LogContext>(&context).cast_mut().cast::<c_void>();
        let callbacks = crate::fmi2::callbacks(environment);
        let name = CString::new("linearize").expect("no NUL");
        let token = CString::new(md.token.as_str()).map_err(|e| e.to_string())?;
        let resources =
            CString::new(file_uri(&loaded.unpacked.resources)).map_err(|e| e.to_string())?;
        // SAFETY: C strings and the callbacks struct, alive for the call; the callbacks and
        // the log context stay alive (in the Instance) until fmi2FreeInstance.
        let c = unsafe {
            (api.instantiate)(
                name.as_ptr(),
                0, // fmi2ModelExchange
                token.as_ptr(),
                resources.as_ptr(),
                &*callbacks,
                0,
                0,
            )
        };
        if c.is_null() {
            let why = context.take_last().unwrap_or_else(|| "no reason logged".into());
            return Err(format!("fmi2Instantiate (fmi2ModelExchange) returned NULL: {why}"));
        }
        let input_vrs: Vec<Vr> = inputs.iter().map(|v| v.value_reference).collect();
        let mut instance = Instance {
            api,
            c,
            context,
            callbacks: Some(callbacks),
            states,
            state_vrs,
            derivative_vrs,
            inputs: inputs.iter().map(|v| v.name.clone()).collect(),
            u: inputs_now(&u_given, &input_vrs, md),
            input_vrs,
            x: vec![],
        };
        instance.initialize(point.time, &parameters, &u_given, &x_given)?;
        Ok(instance)
    }

    /// Ok for status OK and Warning; else the FMU's last message.
    fn check(&self, function: &str, status: Status) -> Result<(), String> {
        match status {
            0 | 1 => Ok(()),
            s => {
                let why = self.context.take_last().unwrap_or_else(|| "no reason logged".into());
                Err(format!("{function} returned status {s}: {why}"))
            }
        }
    }

    fn initialize(
        &mut self,
        time: f64,
        parameters: &[(&Variable, f64)],
        u_given: &[(Vr, f64)],
        x_given: &[(usize, f64)],
    ) -> Result<(), String> {
        let (api, c) = (&self.api, self.c);
        // SAFETY (every call below): `c` is the live instance; every array has the length
        // passed with it.
        unsafe {
            self.check("fmi2SetupExperiment", (api.setup_experiment)(c, 0, 0.0, time, 0, 0.0))?;
            for (v, x) in parameters {
                let vr = v.value_reference;
                if v.ty == Type::Float64 {
                    self.check("fmi2SetReal", (api.set_real)(c, &vr, 1, x))?;
                } else if x.fract() == 0.0 && x.abs() <= f64::from(c_int::MAX) {
                    let i = *x as c_int;
                    self.check("fmi2SetInteger", (api.set_integer)(c, &vr, 1, &i))?;
                } else {
                    return Err(format!("{} = {x}: an Integer parameter takes an integer", v.name));
                }
            }
            self.check("fmi2EnterInitializationMode", (api.enter_initialization_mode)(c))?;
            self.check("fmi2ExitInitializationMode", (api.exit_initialization_mode)(c))?;
            let mut info = EventInfo { new_discrete_states_needed: 1, ..EventInfo::default() };
            let mut iterations = 0;
            while info.new_discrete_states_needed != 0 {
                info = EventInfo::default();
                self.check("fmi2NewDiscreteStates", (api.new_discrete_states)(c, &mut info))?;
                if info.terminate_simulation != 0 {
                    let why = self.context.take_last().unwrap_or_default();
                    return Err(format!("the FMU ends the simulation at the point: {why}"));
                }
                iterations += 1;
                if iterations > 100 {
                    return Err("the event iteration at the point does not end".into());
                }
            }
            self.check("fmi2EnterContinuousTimeMode", (api.enter_continuous_time_mode)(c))?;
            self.check("fmi2SetTime", (api.set_time)(c, time))?;
            for (vr, u) in u_given {
                self.check("fmi2SetReal", (api.set_real)(c, vr, 1, u))?;
            }
            let n = self.states.len();
            let mut x = vec![0.0; n];
            self.check(
                "fmi2GetContinuousStates",
                (api.get_continuous_states)(c, x.as_mut_ptr(), n),
            )?;
            for &(k, value) in x_given {
                x[k] = value;
            }
            self.x = x;
        }
        let x = self.x.clone();
        self.set_states(&x)
    }

    /// fmi2SetContinuousStates.
    pub fn set_states(&mut self, x: &[f64]) -> Result<(), String> {
        // SAFETY: the live instance and `x.len()` values.
        let s = unsafe { (self.api.set_continuous_states)(self.c, x.as_ptr(), x.len()) };
        self.check("fmi2SetContinuousStates", s)
    }

    /// fmi2GetDerivatives into `dx`.
    pub fn derivatives(&mut self, dx: &mut [f64]) -> Result<(), String> {
        // SAFETY: the live instance and room for `dx.len()` values.
        let s = unsafe { (self.api.get_derivatives)(self.c, dx.as_mut_ptr(), dx.len()) };
        self.check("fmi2GetDerivatives", s)
    }

    /// fmi2GetDirectionalDerivative: `Σ_j ∂unknowns/∂knowns_j · seed_j` into `out`.
    pub fn directional(
        &mut self,
        unknowns: &[Vr],
        knowns: &[Vr],
        seed: &[f64],
        out: &mut [f64],
    ) -> Result<(), String> {
        assert!(seed.len() == knowns.len() && out.len() == unknowns.len());
        // SAFETY: the live instance; the four arrays have the lengths passed.
        let s = unsafe {
            (self.api.get_directional_derivative)(
                self.c,
                unknowns.as_ptr(),
                unknowns.len(),
                knowns.as_ptr(),
                knowns.len(),
                seed.as_ptr(),
                out.as_mut_ptr(),
            )
        };
        self.check("fmi2GetDirectionalDerivative", s)
    }

    /// The matrix ∂unknowns/∂knowns, one directional derivative per known (its column).
    pub fn jacobian(&mut self, unknowns: &[Vr], knowns: &[Vr]) -> Result<Vec<Vec<f64>>, String> {
        let mut columns = Vec::with_capacity(knowns.len());
        for &k in knowns {
            let mut out = vec![0.0; unknowns.len()];
            self.directional(unknowns, &[k], &[1.0], &mut out)?;
            columns.push(out);
        }
        Ok((0..unknowns.len()).map(|r| columns.iter().map(|col| col[r]).collect()).collect())
    }
}

/// Linearises the FMI 2.0 Model Exchange FMU at `path` at `point`, with the outputs
/// `outputs` (element names; empty: the outputs that are states).
pub fn linearize_fmi2(
    path: &Path,
    point: &Point,
    outputs: &[String],
) -> Result<Linearization, String> {
    let loaded = loaded::load(path, fmu_archive::Version::Fmi2, None).map_err(|e| e.to_string())?;
    let md = &loaded.md;
    let output_vars: Vec<&Variable> = if outputs.is_empty() {
        let state_vrs = states_of(md)?.vrs;
        md.variables
            .iter()
            .filter(|v| v.ty == Type::Float64 && v.causality == Causality::Output)
            .filter(|v| state_vrs.contains(&v.value_reference))
            .collect()
    } else {
        outputs
            .iter()
            .map(|name| match md.variables.iter().find(|v| v.name == *name) {
                Some(v) if v.ty == Type::Float64 && v.causality == Causality::Output => Ok(v),
                Some(v) => {
                    Err(format!("{name} is not a Real output (its causality is {:?})", v.causality))
                }
                None => Err(format!("the FMU has no variable {name}")),
            })
            .collect::<Result<_, _>>()?
    };
    let mut i = Instance::at(&loaded, point)?;
    let mut dx = vec![0.0; i.states.len()];
    i.derivatives(&mut dx)?;
    let output_vrs: Vec<Vr> = output_vars.iter().map(|v| v.value_reference).collect();
    let (states, inputs) = (i.state_vrs.clone(), i.input_vrs.clone());
    let derivatives = i.derivative_vrs.clone();
    Ok(Linearization {
        a: i.jacobian(&derivatives, &states)?,
        b: i.jacobian(&derivatives, &inputs)?,
        c: i.jacobian(&output_vrs, &states)?,
        d: i.jacobian(&output_vrs, &inputs)?,
        outputs: output_vars.iter().map(|v| v.name.clone()).collect(),
        states: i.states.clone(),
        inputs: i.inputs.clone(),
        x: i.x.clone(),
        u: i.u.clone(),
        dx,
    })
}

/// u₀: the given inputs, the others at their start values.
fn inputs_now(given: &[(Vr, f64)], vrs: &[Vr], md: &ModelDescription) -> Vec<f64> {
    vrs.iter()
        .map(|vr| {
            given.iter().rev().find(|(g, _)| g == vr).map(|&(_, u)| u).unwrap_or_else(|| {
                md.variables
                    .iter()
                    .find(|v| v.value_reference == *vr && v.ty == Type::Float64)
                    .and_then(|v| v.start.as_deref())
                    .and_then(crate::model_description::parse_f64)
                    .unwrap_or(0.0)
            })
        })
        .collect()
}

/// A matrix as CSV: a header of the column names, one line per row with its name first.
pub fn matrix_csv(rows: &[String], columns: &[String], m: &[Vec<f64>]) -> String {
    let mut out = String::from("row");
    for c in columns {
        out.push(',');
        out.push_str(c);
    }
    out.push('\n');
    for (name, row) in rows.iter().zip(m) {
        out.push_str(name);
        for x in row {
            out.push(',');
            out.push_str(&format!("{x:e}"));
        }
        out.push('\n');
    }
    out
}
