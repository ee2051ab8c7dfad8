//! The declared `[min, max]` of every Real and Integer parameter and input of the plant is
//! its domain: each bound and its inner neighbour is accepted, initializes and steps with
//! every output finite; each outer neighbour is refused by the runtime
//! (`fmi_runtime::declared_ranges`, the walk both FMU crates share).
//!
//! Three conditions are joint and FMI 2.0 min/max cannot state them ([`JOINT`]): for those
//! variables a value inside the range may be refused, but only by the step (fmi2Discard,
//! the instance stays usable), never by the setter or at initialization.

use fmi_runtime::declared_ranges::{self, Joint, RefusedAt};
use fmu_plant::PlantModel;

/// The variables (and elements, 0-based) whose domain is a joint condition, and why.
const JOINT: &[Joint] = &[
    Joint {
        variable: "theta_scale",
        elements: 0..12,
        refused_at: RefusedAt::Step,
        why: "the inertial factors: M(q) positive definite depends on them together and on q",
    },
    Joint {
        variable: "tau",
        elements: 0..4,
        refused_at: RefusedAt::Step,
        why: "whether a step under a large torque fits in max_substeps depends on the step size \
              and tolerance (the bound keeps the accelerations finite, not integrable in one step)",
    },
    Joint {
        variable: "max_substeps",
        elements: 0..1,
        refused_at: RefusedAt::Step,
        why: "whether a step fits in it depends on the step size and tolerance",
    },
];

#[test]
fn every_value_within_the_declared_range_is_accepted_and_steps_and_every_other_is_refused_by_the_runtime()
 {
    declared_ranges::check::<PlantModel>(JOINT);
}
