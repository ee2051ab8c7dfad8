//! The FMI 3.0 FMUs under test and how a test drives each one ([`CASES3`]), the FMI 3.0
//! counterpart of [`crate::cases`]: the same models, the same settings, through the array
//! variables of FMI 3.0 (`tau` is one variable of four elements).

use crate::fmu3::types::fmi3Warning;
use crate::instance3::Instance3;

/// How the tests drive one FMI 3.0 FMU.
pub struct Case3 {
    /// The model identifier: the archive is `fmi3/<id>.fmu` in [`crate::fmu_dir`].
    pub id: &'static str,
    /// Settings whose value bounds the work of one fmi3DoStep, with the largest value the
    /// fuzzer gives them (see [`crate::cases::Case::work_caps`]).
    pub work_caps: &'static [(&'static str, f64)],
    /// How many random sequences the CI fuzz test runs (sized to the FMU's cost per call).
    pub fuzz_sequences: u64,
    /// Gives instance `k` its own parameters; called in initialization mode.
    pub configure: fn(&Instance3, usize),
    /// Sets the inputs of instance `k` before step `n`.
    pub inputs: fn(&Instance3, usize, usize),
}

impl Case3 {
    /// The loaded FMU (panics with instructions if its archive is missing).
    #[track_caller]
    pub fn fmu(&self) -> &'static crate::fmu3::Fmu3 {
        crate::fmu3::load3(self.id)
    }

    /// Instance `k`: instantiated, configured, initialized at t = 0.
    #[track_caller]
    pub fn start(&self, k: usize) -> Instance3 {
        let inst = Instance3::create(self.fmu(), &format!("{}{k}", self.id));
        inst.initialize_with(0.0, |i| (self.configure)(i, k));
        inst
    }

    /// The communication step size of the modelDescription's DefaultExperiment.
    pub fn step_size(&self) -> f64 {
        self.fmu().md.default_step.unwrap_or(1e-3)
    }
}

/// The plant: instance k is robot 1 + k mod 2, with encoder noise of its own seed, driven
/// by small torques that differ per instance (as [`crate::cases::PLANT`]).
pub const PLANT3: Case3 = Case3 {
    id: "cft_plant",
    work_caps: &[("max_substeps", 2000.0)],
    fuzz_sequences: 5000,
    configure: |i, k| {
        i.set_int32_ok("robot", 1 + (k % 2) as i32);
        i.set_int32_ok("noise_seed", 1 + k as i32);
        i.set_float64_ok("noise_std", &[1e-5; 4]);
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
        let s = i.set_float64(&[i.vr("tau")], &tau);
        assert!(s <= fmi3Warning, "{:?}", i.log().all());
    },
};

/// The controller: instance k is robot 1 + k mod 2 with the weight k = 0.1·k, fed positions
/// that wobble around the start by an instance-dependent phase.
pub const CONTROLLER3: Case3 = Case3 {
    id: "cft_controller",
    work_caps: &[],
    // Instantiation, fmi3Reset and fmi3EnterInitializationMode each sample the desired
    // trajectory at 2000 points: fewer sequences.
    fuzz_sequences: 800,
    configure: |i, k| {
        i.set_int32_ok("robot", 1 + (k % 2) as i32);
        i.set_float64_ok("k", &[0.1 * k as f64]);
    },
    inputs: |i, k, n| {
        let md = &i.fmu.md;
        let mut values = Vec::with_capacity(8);
        for (base, shift) in [("q", 0.0), ("q_other", 1.0)] {
            let var = md.var(base);
            for j in 0..4 {
                let q0 = var.start_number(j).unwrap_or(0.0);
                let phase = 0.01 * n as f64 + k as f64 + (j + 1) as f64 + shift;
                values.push(q0 + 1e-3 * phase.sin());
            }
        }
        let s = i.set_float64(&[md.vr("q"), md.vr("q_other")], &values);
        assert!(s <= fmi3Warning, "{:?}", i.log().all());
    },
};

/// Every FMI 3.0 FMU the generic tests cover.
pub const CASES3: &[&Case3] = &[&PLANT3, &CONTROLLER3];

/// The case of `id`.
#[track_caller]
pub fn case3(id: &str) -> &'static Case3 {
    CASES3
        .iter()
        .copied()
        .find(|c| c.id == id)
        .unwrap_or_else(|| panic!("no FMI 3.0 test case for {id:?}"))
}
