//! The FMUs under test and how a test drives each one, per FMI version: `CASES` of
//! [`fmi2`] and of [`fmi3`] are the lists the generic tests (fuzzing, threads, rollback,
//! memory) iterate over, so covering another FMU is one line there. The two versions drive
//! the same models with the same settings; FMI 3.0 through its array variables (`tau` is one
//! variable of four elements).
//!
//! A [`Case`] says how to give instance `k` of a group its own parameters and how to set
//! its inputs before step `n`, using only variable names of the packaged
//! modelDescription.xml.

use crate::fmu::Fmi;
use crate::instance::Instance;

/// How the tests drive one FMU of version `V`.
pub struct Case<V: Fmi> {
    /// The model identifier: the archive is `<id>.fmu` in the version's folder
    /// ([`Fmi::path`]).
    pub id: &'static str,
    /// Settings whose value bounds the work of one step, with the largest value the
    /// fuzzer gives them (a master that asks a plant for 2^31 internal steps per
    /// communication step gets them: that is a request, not an attack).
    pub work_caps: &'static [(&'static str, f64)],
    /// How many random sequences the CI fuzz test runs (sized to the FMU's cost per call).
    pub fuzz_sequences: u64,
    /// Gives instance `k` its own parameters; called in initialization mode.
    pub configure: fn(&Instance<V>, usize),
    /// Sets the inputs of instance `k` before step `n`.
    pub inputs: fn(&Instance<V>, usize, usize),
    /// For a plant: a PD law that holds it at its start for long runs
    /// ([`crate::workload::StepLoop`], FMI 2.0); without it a plant falls under gravity.
    pub hold: Option<Hold>,
}

/// `input[j] = kp[j]·(position[j](0) − position[j]) − kd[j]·velocity[j]`, j = 1…4.
pub struct Hold {
    pub input: &'static str,
    pub position: &'static str,
    pub velocity: &'static str,
    pub kp: [f64; 4],
    pub kd: [f64; 4],
}

impl<V: Fmi> Case<V> {
    /// The loaded FMU (panics with instructions if its archive is missing).
    #[track_caller]
    pub fn fmu(&self) -> &'static crate::fmu::Fmu<V> {
        crate::fmu::load::<V>(self.id)
    }

    /// Instance `k`: instantiated, configured, initialized at t = 0.
    #[track_caller]
    pub fn start(&self, k: usize) -> Instance<V> {
        let inst = Instance::create(self.fmu(), &format!("{}{k}", self.id));
        inst.initialize_with(0.0, |i| (self.configure)(i, k));
        inst
    }

    /// The communication step size of the modelDescription's DefaultExperiment.
    pub fn step_size(&self) -> f64 {
        self.fmu().md.default_step.unwrap_or(1e-3)
    }
}

/// The case of `id` among `cases`.
#[track_caller]
pub fn case<V: Fmi>(cases: &[&'static Case<V>], id: &str) -> &'static Case<V> {
    cases
        .iter()
        .copied()
        .find(|c| c.id == id)
        .unwrap_or_else(|| panic!("no {} test case for {id:?}", V::NAME))
}

/// The plant of version `V`: instance k is robot 1 + k mod 2, with encoder noise of its own
/// seed, driven by small torques that differ per instance; `fuzz_sequences` and `hold` as
/// the version's case says.
const fn plant<V: Fmi>(fuzz_sequences: u64, hold: Option<Hold>) -> Case<V> {
    Case {
        id: "cft_plant",
        work_caps: &[("max_substeps", 2000.0)],
        fuzz_sequences,
        configure: |i, k| {
            V::set_integer_ok(i, "robot", 1 + (k % 2) as i32);
            V::set_integer_ok(i, "noise_seed", 1 + k as i32);
            i.set_reals_ok(&[("noise_std", 4)], &[1e-5; 4]);
        },
        inputs: |i, k, n| {
            let amplitude = [20.0, 5.0, 5.0, 2.0];
            let tau: Vec<f64> = (0..4)
                .map(|j| {
                    amplitude[j]
                        * (1.0 + 0.1 * k as f64)
                        * (0.02 * n as f64 + k as f64 + j as f64).sin()
                })
                .collect();
            i.set_reals_ok(&[("tau", 4)], &tau);
        },
        hold,
    }
}

/// The controller of version `V`: instance k is robot 1 + k mod 2 with the weight
/// k = 0.1·k, fed positions (`q`, `q_other`) that wobble around the start by an
/// instance-dependent phase; `fuzz_sequences` as the version's case says.
const fn controller<V: Fmi>(fuzz_sequences: u64) -> Case<V> {
    Case {
        id: "cft_controller",
        work_caps: &[],
        fuzz_sequences,
        configure: |i, k| {
            V::set_integer_ok(i, "robot", 1 + (k % 2) as i32);
            i.set_reals_ok(&[("k", 1)], &[0.1 * k as f64]);
        },
        inputs: |i, k, n| {
            let mut values = Vec::with_capacity(8);
            for (base, shift) in [("q", 0.0), ("q_other", 1.0)] {
                for j in 0..4 {
                    let q0 = V::element_start(&i.fmu.md, base, j).unwrap_or(0.0);
                    let phase = 0.01 * n as f64 + k as f64 + (j + 1) as f64 + shift;
                    values.push(q0 + 1e-3 * phase.sin());
                }
            }
            i.set_reals_ok(&[("q", 4), ("q_other", 4)], &values);
        },
        hold: None,
    }
}

/// The FMI 2.0 FMUs.
pub mod fmi2 {
    use super::{Case, Hold};
    use crate::fmi2::Fmi2;

    /// The plant (`super::plant`), with the PD gains of eqs. 4.3 and 4.4 to hold it.
    pub const PLANT: Case<Fmi2> = super::plant(
        3000,
        Some(Hold {
            input: "tau",
            position: "q",
            velocity: "qd",
            kp: [1000.0, 1000.0, 12000.0, 12000.0],
            kd: [60.0, 30.0, 300.0, 300.0],
        }),
    );

    /// The controller (`super::controller`). fmi2Instantiate, fmi2Reset and
    /// fmi2EnterInitializationMode each validate the configuration, sampling the desired
    /// trajectory at 2000 points: fewer, equally long sequences.
    pub const CONTROLLER: Case<Fmi2> = super::controller(600);

    /// Every FMI 2.0 FMU the generic tests cover.
    pub const CASES: &[&Case<Fmi2>] = &[&PLANT, &CONTROLLER];
}

/// The FMI 3.0 FMUs.
pub mod fmi3 {
    use super::Case;
    use crate::fmi3::Fmi3;

    /// The plant (`super::plant`).
    pub const PLANT: Case<Fmi3> = super::plant(5000, None);

    /// The controller (`super::controller`). Instantiation, fmi3Reset and
    /// fmi3EnterInitializationMode each sample the desired trajectory at 2000 points: fewer
    /// sequences.
    pub const CONTROLLER: Case<Fmi3> = super::controller(800);

    /// Every FMI 3.0 FMU the generic tests cover.
    pub const CASES: &[&Case<Fmi3>] = &[&PLANT, &CONTROLLER];
}
