//! The CSV's numbers: `cft_cosim::sci::write` against `write!(out, "{x:e}")` (the same text,
//! checked first), over one recorded row's worth of values of the magnitudes a run records.

use criterion::{Criterion, criterion_group, criterion_main};
use std::hint::black_box;
use std::io::Write;

fn values() -> Vec<f64> {
    // Positions, velocities, torques and small errors: 163 numbers, as one row of scenario (b).
    (0..163).map(|i| ((i as f64) * 0.7312).sin() * 10f64.powi(i % 9 - 6)).collect()
}

fn bench_csv_numbers(c: &mut Criterion) {
    let xs = values();
    let mut a = Vec::new();
    let mut b = Vec::new();
    for &x in &xs {
        write!(a, "{x:e}").unwrap();
        cft_cosim::sci::write(&mut b, x);
    }
    assert_eq!(a, b, "the same text");
    let mut out = Vec::with_capacity(8192);
    c.bench_function("row of 163 numbers, core::fmt {:e}", |bench| {
        bench.iter(|| {
            out.clear();
            for &x in black_box(&xs) {
                write!(out, "{x:e}").unwrap();
            }
        })
    });
    c.bench_function("row of 163 numbers, sci::write", |bench| {
        bench.iter(|| {
            out.clear();
            for &x in black_box(&xs) {
                cft_cosim::sci::write(&mut out, x);
            }
        })
    });
}

criterion_group!(benches, bench_csv_numbers);
criterion_main!(benches);
