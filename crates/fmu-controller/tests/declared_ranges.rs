//! The declared `[min, max]` of every Real and Integer parameter and input of the controller
//! is its domain: each bound and its inner neighbour is accepted, initializes and steps with
//! every output finite; each outer neighbour is refused by the runtime
//! (`fmi_runtime::declared_ranges`, the walk both FMU crates share).
//!
//! What involves several parameters at once cannot be stated by FMI 2.0 min/max ([`JOINT`]):
//! for those variables a value inside the range may be refused, but only at
//! fmi2ExitInitializationMode by `Config::validate`, with a message naming the variable.

use fmi_runtime::declared_ranges::{self, Joint, RefusedAt};
use fmu_controller::ControllerModel;

/// The variables (and elements, 0-based) whose domain is a joint condition, and why.
const JOINT: &[Joint] = &[
    Joint {
        variable: "x0",
        elements: 0..2,
        refused_at: RefusedAt::ExitInitialization,
        why: "the desired tool path must stay in reach of the arm (eq. 4.1)",
    },
    Joint {
        variable: "amplitude",
        elements: 0..2,
        refused_at: RefusedAt::ExitInitialization,
        why: "the desired tool path must stay in reach of the arm (eq. 4.1)",
    },
    Joint {
        variable: "k_schedule_n",
        elements: 0..1,
        refused_at: RefusedAt::ExitInitialization,
        why: "the breakpoint times in use must increase strictly",
    },
];

#[test]
fn every_value_within_the_declared_range_is_accepted_and_steps_and_every_other_is_refused_by_the_runtime()
 {
    declared_ranges::check::<ControllerModel>(JOINT);
}
