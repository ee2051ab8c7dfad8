//! The cost of the exact derivatives of the plant's ODE (`fmu_plant::ode`) against
//! right-hand-side evaluations, measured in one run: one F(x, τ), one directional derivative
//! J·v (one Dual<1> evaluation), the full Jacobian [A B] (one Dual<8> evaluation and four
//! solves), the same by 12 directional derivatives, 8 + 4 = 12 evaluations of F (what a
//! one-sided finite-difference Jacobian would cost; it is not used), and one adjoint wᵀ[A B].
//! The ratios of the medians are printed at the end (read from criterion's estimates of
//! this run).

use std::hint::black_box;

use cft_model::{Parameters, Robot, Vec4};
use criterion::Criterion;
use fmu_plant::State;
use fmu_plant::interface::DEFAULT_Q0;
use fmu_plant::ode::PlantOde;

const RHS: &str = "ode/rhs";
const RHS_12: &str = "ode/rhs_x12";
const DIRECTIONAL: &str = "ode/directional";
const JACOBIAN: &str = "ode/jacobian";
const JACOBIAN_BY_DIRECTIONAL: &str = "ode/jacobian_by_12_directional";
const ADJOINT: &str = "ode/adjoint";

fn benches(c: &mut Criterion) {
    let ode = PlantOde::new(&Parameters::table_b1(Robot::One));
    let mut x = State::zeros();
    for i in 0..4 {
        x[i] = DEFAULT_Q0[i];
    }
    x.fixed_rows_mut::<4>(4).copy_from(&Vec4::new(0.02, 0.19, -0.05, 0.04));
    let tau = Vec4::new(1.0, 0.5, -2.0, 3.0);
    let v = State::from_fn(|i, _| 0.1 * i as f64 - 0.3);
    let dtau = Vec4::new(0.5, -1.0, 0.25, 2.0);
    c.bench_function(RHS, |b| {
        b.iter(|| black_box(&ode).derivatives(black_box(&x), black_box(&tau)))
    });
    c.bench_function(RHS_12, |b| {
        b.iter(|| {
            let mut sum = State::zeros();
            for j in 0..12 {
                let mut xj = *black_box(&x);
                let mut tj = *black_box(&tau);
                if j < 8 {
                    xj[j] += 1e-6
                } else {
                    tj[j - 8] += 1e-6
                }
                sum += black_box(&ode).derivatives(&xj, &tj).unwrap();
            }
            sum
        })
    });
    c.bench_function(DIRECTIONAL, |b| {
        b.iter(|| {
            black_box(&ode).directional(
                black_box(&x),
                black_box(&tau),
                black_box(&v),
                black_box(&dtau),
            )
        })
    });
    c.bench_function(JACOBIAN, |b| {
        b.iter(|| black_box(&ode).jacobian(black_box(&x), black_box(&tau)))
    });
    c.bench_function(JACOBIAN_BY_DIRECTIONAL, |b| {
        b.iter(|| {
            let mut sum = State::zeros();
            for j in 0..12 {
                let e = State::from_fn(|i, _| if i == j { 1.0 } else { 0.0 });
                let u = Vec4::from_fn(|i, _| if i + 8 == j { 1.0 } else { 0.0 });
                sum +=
                    black_box(&ode).directional(black_box(&x), black_box(&tau), &e, &u).unwrap().1;
            }
            sum
        })
    });
    c.bench_function(ADJOINT, |b| {
        b.iter(|| black_box(&ode).adjoint(black_box(&x), black_box(&tau), black_box(&v)))
    });
}

/// The median point estimate criterion wrote for `id` in this run, in ns.
fn median_ns(id: &str) -> Option<f64> {
    let target = std::env::var("CARGO_TARGET_DIR")
        .unwrap_or_else(|_| concat!(env!("CARGO_MANIFEST_DIR"), "/../../target").to_string());
    let path = format!("{target}/criterion/{}/new/estimates.json", id.replace('/', "_"));
    let text = std::fs::read_to_string(&path).ok()?;
    let median = &text[text.find("\"median\"")?..];
    let value = &median[median.find("\"point_estimate\":")? + "\"point_estimate\":".len()..];
    value[..value.find(',')?].trim().parse().ok()
}

fn main() {
    let mut c = Criterion::default().configure_from_args();
    benches(&mut c);
    c.final_summary();
    let m = |id| median_ns(id);
    if let (Some(rhs), Some(rhs12), Some(dir), Some(jac), Some(jac12), Some(adj)) =
        (m(RHS), m(RHS_12), m(DIRECTIONAL), m(JACOBIAN), m(JACOBIAN_BY_DIRECTIONAL), m(ADJOINT))
    {
        println!(
            "medians: rhs {rhs:.1} ns, 12 rhs {rhs12:.1} ns, directional {dir:.1} ns, jacobian {jac:.1} ns, jacobian by 12 directional {jac12:.1} ns, adjoint {adj:.1} ns"
        );
        println!("directional / rhs = {:.2}", dir / rhs);
        println!("jacobian / 12 rhs = {:.2}", jac / rhs12);
        println!("jacobian by 12 directional / 12 rhs = {:.2}", jac12 / rhs12);
        println!("adjoint / rhs = {:.2}", adj / rhs);
    }
}
