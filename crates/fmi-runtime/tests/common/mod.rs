//! What the test masters of both FMI versions share: the plan and record of the re-entrant
//! logger (a logger that calls back into the instance from inside the FMU's call), and the
//! experiment of a test model's interface.
#![allow(dead_code)] // each test binary uses a different part

use std::cell::{Cell, RefCell};

use fmi_runtime::model_description::DefaultExperiment;

/// What the re-entrant logger does when it is armed: one call back into the instance.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Back {
    Free,
    Step,
    Get,
}

/// The environment of a re-entrant logger: the messages `L` it received, the instance, the
/// armed action and the statuses `S` of the calls it made.
#[derive(Default)]
pub struct Reentry<L, S> {
    pub messages: L,
    pub instance: Cell<usize>,
    pub armed: Cell<Option<Back>>,
    pub statuses: RefCell<Vec<S>>,
}

/// The default experiment of a test model: from 0, no stop time, no tolerance, steps of
/// `step_size`.
pub const fn experiment(step_size: f64) -> DefaultExperiment {
    DefaultExperiment { start_time: 0.0, stop_time: None, tolerance: None, step_size }
}
