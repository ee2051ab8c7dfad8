//! One evaluation of the robot dynamics (Appendix A): `forward_dynamics`, `terms`,
//! `mass_matrix` (the reference path) and `Dynamics::forward_dynamics` (the precomputed path
//! the plant integrates), at the Table 4.1 start with a non-zero velocity.

use cft_model::{
    Dynamics, Parameters, Robot, SineTrajectory, Trig, Vec4, coriolis_vector, forward_dynamics,
    friction, mass_matrix, terms,
};
use criterion::{Criterion, criterion_group, criterion_main};
use std::hint::black_box;

fn bench_dynamics(c: &mut Criterion) {
    let p = Parameters::table_b1(Robot::One);
    let q = SineTrajectory::table_4_1().joint(0.0).expect("Table 4.1 start is reachable").q;
    let qd = Vec4::new(0.02, 0.19, -0.05, 0.04);
    let tau = Vec4::new(1.0, 0.5, -2.0, 3.0);
    c.bench_function("forward_dynamics", |b| {
        b.iter(|| forward_dynamics(black_box(&p), black_box(&q), black_box(&qd), black_box(&tau)))
    });
    let fast = Dynamics::new(&p);
    c.bench_function("Dynamics::forward_dynamics", |b| {
        b.iter(|| black_box(&fast).forward_dynamics(black_box(&q), black_box(&qd), black_box(&tau)))
    });
    c.bench_function("terms", |b| b.iter(|| terms(black_box(&p), black_box(&q), black_box(&qd))));
    c.bench_function("coriolis_vector (incl. Trig::new)", |b| {
        b.iter(|| coriolis_vector(black_box(&p), &Trig::new(black_box(&q)), black_box(&qd)))
    });
    c.bench_function("friction", |b| b.iter(|| friction(black_box(&p), black_box(&qd))));
    c.bench_function("mass_matrix (incl. Trig::new)", |b| {
        b.iter(|| mass_matrix(black_box(&p), &Trig::new(black_box(&q))))
    });
}

criterion_group!(benches, bench_dynamics);
criterion_main!(benches);
