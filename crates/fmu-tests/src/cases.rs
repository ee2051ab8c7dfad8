//! The FMUs under test and how a test drives each one: [`CASES`] is the one list the
//! generic tests (fuzzing, threads, rollback, memory) iterate over, so covering another FMU
//! is one line there.
//!
//! A [`Case`] says how to give instance `k` of a group its own parameters and how to set
//! its inputs before step `n`, using only variable names of the packaged
//! modelDescription.xml.

use crate::instance::Instance;

/// How the tests drive one FMU.
pub struct Case {
    /// The model identifier: the archive is `<id>.fmu` in [`crate::fmu_dir`].
    pub id: &'static str,
    /// Settings whose value bounds the work of one fmi2DoStep, with the largest value the
    /// fuzzer gives them (a master that asks a plant for 2^31 internal steps per
    /// communication step gets them: that is a request, not an attack).
    pub work_caps: &'static [(&'static str, f64)],
    /// How many random sequences the CI fuzz test runs (sized to the FMU's cost per call).
    pub fuzz_sequences: u64,
    /// Gives instance `k` its own parameters; called in initialization mode.
    pub configure: fn(&Instance, usize),
    /// Sets the inputs of instance `k` before step `n`.
    pub inputs: fn(&Instance, usize, usize),
    /// For a plant: a PD law that holds it at its start for long runs
    /// ([`crate::workload::StepLoop`]); without it a plant falls under gravity.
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

impl Case {
    /// The loaded FMU (panics with instructions if its archive is missing).
    #[track_caller]
    pub fn fmu(&self) -> &'static crate::fmu::Fmu {
        crate::fmu::load(self.id)
    }

    /// Instance `k`: instantiated, configured, initialized at t = 0.
    #[track_caller]
    pub fn start(&self, k: usize) -> Instance {
        let inst = Instance::create(self.fmu(), &format!("{}{k}", self.id));
        inst.initialize_with(0.0, |i| (self.configure)(i, k));
        inst
    }

    /// The communication step size of the modelDescription's DefaultExperiment.
    pub fn step_size(&self) -> f64 {
        self.fmu().md.default_step.unwrap_or(1e-3)
    }
}

/// The plant: instance k is robot 1 + k mod 2, with encoder noise of its own seed, driven
/// by small torques that differ per instance.
pub const PLANT: Case = Case {
    id: "cft_plant",
    work_caps: &[("max_substeps", 2000.0)],
    fuzz_sequences: 3000,
    configure: |i, k| {
        i.set_integer("robot", 1 + (k % 2) as i32);
        i.set_integer("noise_seed", 1 + k as i32);
        for j in 1..=4 {
            i.set_real(&format!("noise_std[{j}]"), 1e-5);
        }
    },
    inputs: |i, k, n| {
        let amplitude = [20.0, 5.0, 5.0, 2.0];
        let vrs: Vec<u32> = (1..=4).map(|j| i.vr(&format!("tau[{j}]"))).collect();
        let tau: Vec<f64> = (0..4)
            .map(|j| {
                amplitude[j]
                    * (1.0 + 0.1 * k as f64)
                    * (0.02 * n as f64 + k as f64 + j as f64).sin()
            })
            .collect();
        assert!(
            i.set_reals(&vrs, &tau) <= fmi_runtime::fmi2::ffi::fmi2Warning,
            "{:?}",
            i.log().all()
        );
    },
    // The PD gains of eqs. 4.3 and 4.4.
    hold: Some(Hold {
        input: "tau",
        position: "q",
        velocity: "qd",
        kp: [1000.0, 1000.0, 12000.0, 12000.0],
        kd: [60.0, 30.0, 300.0, 300.0],
    }),
};

/// The controller: instance k is robot 1 + k mod 2 with the weight k = 0.1·k, fed positions
/// that wobble around the start by an instance-dependent phase.
pub const CONTROLLER: Case = Case {
    id: "cft_controller",
    work_caps: &[],
    // fmi2Instantiate, fmi2Reset and fmi2EnterInitializationMode each validate the
    // configuration, sampling the desired trajectory at 2000 points: fewer, equally long
    // sequences.
    fuzz_sequences: 600,
    configure: |i, k| {
        i.set_integer("robot", 1 + (k % 2) as i32);
        i.set_real("k", 0.1 * k as f64);
    },
    inputs: |i, k, n| {
        let md = &i.fmu.md;
        let mut vrs = Vec::with_capacity(8);
        let mut values = Vec::with_capacity(8);
        for (base, shift) in [("q", 0.0), ("q_other", 1.0)] {
            for j in 1..=4 {
                let var = md.var(&format!("{base}[{j}]"));
                let q0 = var.start_number().unwrap_or(0.0);
                let phase = 0.01 * n as f64 + k as f64 + j as f64 + shift;
                vrs.push(var.vr);
                values.push(q0 + 1e-3 * phase.sin());
            }
        }
        assert!(
            i.set_reals(&vrs, &values) <= fmi_runtime::fmi2::ffi::fmi2Warning,
            "{:?}",
            i.log().all()
        );
    },
    hold: None,
};

/// Every FMU the generic tests cover.
pub const CASES: &[&Case] = &[&PLANT, &CONTROLLER];

/// The case of `id`.
#[track_caller]
pub fn case(id: &str) -> &'static Case {
    [&PLANT, &CONTROLLER]
        .into_iter()
        .find(|c| c.id == id)
        .unwrap_or_else(|| panic!("no test case for {id:?}"))
}
