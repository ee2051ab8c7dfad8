//! Each operation of the restore bench (`benches/restore.rs`) `N` times, each in a function
//! of its own, for instruction counts with callgrind (inclusive cost of each function / N):
//!
//! ```text
//! cargo build -p fmu-controller --release --example restore_cost
//! valgrind --tool=callgrind --callgrind-out-file=cg.restore target/release/examples/restore_cost
//! callgrind_annotate --inclusive=yes cg.restore | grep restore_cost::
//! ```

use std::hint::black_box;

use cft_model::Vec4;
use fmi_runtime::{Experiment, InstanceContext, Model, NoLog};
use fmu_controller::ControllerModel;
use fmu_controller::interface::*;

const H: f64 = 0.5e-3;
const N: u32 = 20;

fn context() -> InstanceContext {
    InstanceContext { instance_name: "cost".into(), resource_dir: None }
}

#[inline(never)]
fn do_steps(m: &mut ControllerModel, from: u32) {
    let q = Vec4::from(DEFAULT_Q0);
    for n in from..from + N {
        for i in 0..4 {
            m.set_real(VR_Q + i as u32, q[i]).unwrap();
            m.set_real(VR_Q_OTHER + i as u32, q[i]).unwrap();
        }
        m.values_set().unwrap();
        m.do_step(f64::from(n) * H, H, &mut NoLog).unwrap();
    }
}

#[inline(never)]
fn set_fmu_states(instance: &mut ControllerModel, saved: &ControllerModel) {
    for _ in 0..N {
        black_box(saved).validate_state().unwrap();
        instance.clone_from(black_box(saved));
    }
}

#[inline(never)]
fn deserialize_fmu_states(bytes: &[u8]) {
    for _ in 0..N {
        let m = ControllerModel::deserialize(black_box(bytes)).unwrap();
        m.validate_state().unwrap();
        black_box(m);
    }
}

#[inline(never)]
fn instantiations() {
    for _ in 0..N {
        black_box(ControllerModel::instantiate(&context()).unwrap());
    }
}

fn main() {
    let mut m = ControllerModel::instantiate(&context()).unwrap();
    let experiment = Experiment { start_time: 0.0, stop_time: None, tolerance: None };
    m.enter_initialization(&experiment, &mut NoLog).unwrap();
    m.exit_initialization(&mut NoLog).unwrap();
    do_steps(&mut m, 0);
    let saved = m.clone();
    let mut bytes = vec![];
    saved.serialize(&mut bytes);
    do_steps(&mut m, N);
    set_fmu_states(&mut m, &saved);
    deserialize_fmu_states(&bytes);
    instantiations();
    println!("{N} of each operation done");
}
