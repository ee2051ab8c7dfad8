//! One compute + commit of the controller (the per-sample cost inside an FMU doStep).

use std::hint::black_box;

use cft_control::{Config, Controller, Inputs};
use cft_model::Vec4;
use criterion::{Criterion, criterion_group, criterion_main};

fn bench(c: &mut Criterion) {
    let h = 0.5e-3;
    for (name, config) in [
        ("chapter4", Config::default()),
        ("chapter5", Config::chapter5(cft_model::Robot::One)),
        ("all_adaptive", Config::recommendation_6_2(cft_model::Robot::One)),
    ] {
        let mut ctrl = Controller::new(config).unwrap();
        let q0 = ctrl.compute(0.0, &Inputs::alone(Vec4::zeros())).desired.q;
        let mut t: f64 = 0.0;
        c.bench_function(&format!("compute_commit/{name}"), |b| {
            b.iter(|| {
                let wobble = Vec4::repeat(1e-4 * (t * 7.0).sin());
                let inputs = Inputs::with_neighbours(q0 + wobble, &[q0 - wobble]);
                let out = ctrl.compute(black_box(t), black_box(&inputs));
                ctrl.commit(t, h, &inputs, &out);
                t += h;
                black_box(out.tau)
            })
        });
    }
}

criterion_group!(benches, bench);
criterion_main!(benches);
