//! What an FMU-state restore of the controller costs beside one communication step: the
//! model's part of fmi2SetFMUstate / fmi3SetFMUState (`Model::validate_state` of the saved
//! state, then `clone_from` into the instance, as the runtime does), of
//! fmi2DeSerializeFMUstate (`Model::deserialize`, then `validate_state`), of
//! fmi2Instantiate / fmi2Reset (`Model::instantiate`), and one `do_step` of 0.5 ms with the
//! inputs set (the default configuration, robot 1, k = 0).
//!
//! `cargo bench -p fmu-controller --bench restore` (results in docs/performance.md).

use std::hint::black_box;

use cft_model::Vec4;
use criterion::Criterion;
use fmi_runtime::{Experiment, InstanceContext, Model, NoLog};
use fmu_controller::ControllerModel;
use fmu_controller::interface::*;

const H: f64 = 0.5e-3;

fn context() -> InstanceContext {
    InstanceContext { instance_name: "bench".into(), resource_dir: None }
}

/// An initialized controller after `steps` steps with the inputs at the start.
fn running(steps: u32) -> ControllerModel {
    let mut m = ControllerModel::instantiate(&context()).unwrap();
    let experiment = Experiment { start_time: 0.0, stop_time: None, tolerance: None };
    m.enter_initialization(&experiment, &mut NoLog).unwrap();
    m.exit_initialization(&mut NoLog).unwrap();
    for n in 0..steps {
        m.do_step(f64::from(n) * H, H, &mut NoLog).unwrap();
    }
    m
}

fn benches(c: &mut Criterion) {
    let saved = running(100);
    let mut bytes = vec![];
    saved.serialize(&mut bytes);

    let mut m = saved.clone();
    let q = Vec4::from(DEFAULT_Q0);
    let mut n = 100u32;
    c.bench_function("controller/do_step_0.5ms", |b| {
        b.iter(|| {
            if n == 2100 {
                m = saved.clone();
                n = 100;
            }
            for i in 0..4 {
                m.set_real(VR_Q + i as u32, q[i]).unwrap();
                m.set_real(VR_Q_OTHER + i as u32, q[i]).unwrap();
            }
            m.values_set().unwrap();
            m.do_step(f64::from(n) * H, H, &mut NoLog).unwrap();
            n += 1;
            black_box(m.get_real(VR_TAU));
        })
    });

    let mut instance = running(0);
    c.bench_function("controller/set_fmu_state", |b| {
        b.iter(|| {
            black_box(&saved).validate_state().unwrap();
            instance.clone_from(black_box(&saved));
        })
    });

    c.bench_function("controller/deserialize_fmu_state", |b| {
        b.iter(|| {
            let m = ControllerModel::deserialize(black_box(&bytes)).unwrap();
            m.validate_state().unwrap();
            black_box(m)
        })
    });

    c.bench_function("controller/instantiate", |b| {
        b.iter(|| black_box(ControllerModel::instantiate(&context()).unwrap()))
    });
}

fn main() {
    let mut c = Criterion::default()
        .warm_up_time(std::time::Duration::from_secs(1))
        .measurement_time(std::time::Duration::from_secs(3))
        .configure_from_args();
    benches(&mut c);
    c.final_summary();
}
