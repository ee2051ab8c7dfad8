//! The cost of one plant communication step (h = 0.5 ms, default settings, closed in the
//! PD controller of eqs. 4.3/4.4 so that the arm moves as in the accuracy test) and of one
//! `cft_model::forward_dynamics` evaluation, measured in one run; the ratio of the two
//! medians is printed at the end (read from criterion's estimates of this run).

use std::hint::black_box;

use cft_model::Vec4;
use criterion::Criterion;
use fmi_runtime::{Experiment, InstanceContext, Model, NoLog};
use fmu_plant::PlantModel;
use fmu_plant::interface::*;

const H: f64 = 0.5e-3;
const DO_STEP: &str = "plant/do_step_0.5ms";
const FORWARD_DYNAMICS: &str = "plant/forward_dynamics";

fn initialized() -> PlantModel {
    let context = InstanceContext { instance_name: "bench".into(), resource_dir: None };
    let mut p = PlantModel::instantiate(&context).unwrap();
    let experiment = Experiment { start_time: 0.0, stop_time: None, tolerance: None };
    p.enter_initialization(&experiment, &mut NoLog).unwrap();
    p.exit_initialization(&mut NoLog).unwrap();
    p
}

fn benches(c: &mut Criterion) {
    let kp = Vec4::new(1000.0, 1000.0, 12000.0, 12000.0);
    let kd = Vec4::new(60.0, 30.0, 300.0, 300.0);
    let q_ref = Vec4::from(DEFAULT_Q0) + Vec4::new(0.01, 0.02, 0.02, -0.02);
    let start = initialized();
    // Cycle through the 2 s closed-loop response of the accuracy test.
    let mut p = start.clone();
    let mut n = 0u32;
    c.bench_function(DO_STEP, |b| {
        b.iter(|| {
            if n == 4000 {
                p = start.clone();
                n = 0;
            }
            let q = p.q();
            let qd = p.qd();
            let g = cft_model::gravity(p.parameters(), &cft_model::Trig::new(&q));
            let tau = g + kp.component_mul(&(q_ref - q)) - kd.component_mul(&qd);
            for i in 0..4 {
                p.set_real(VR_TAU + i as u32, tau[i]).unwrap();
            }
            p.do_step(f64::from(n) * H, H, &mut NoLog).unwrap();
            n += 1;
            black_box(p.get_real(VR_Q));
        })
    });

    let params = *start.parameters();
    let q = Vec4::from(DEFAULT_Q0);
    let qd = Vec4::new(0.01, 0.1, 0.3, -0.3);
    let tau = Vec4::new(5.0, 1.0, 2.0, -1.0);
    c.bench_function(FORWARD_DYNAMICS, |b| {
        b.iter(|| {
            cft_model::forward_dynamics(
                black_box(&params),
                black_box(&q),
                black_box(&qd),
                black_box(&tau),
            )
        })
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
    if let (Some(step), Some(fd)) = (median_ns(DO_STEP), median_ns(FORWARD_DYNAMICS)) {
        println!(
            "median do_step (h = 0.5 ms) = {:.3} µs, median forward_dynamics = {:.1} ns, ratio = {:.1}",
            step / 1e3,
            fd,
            step / fd
        );
    }
}
