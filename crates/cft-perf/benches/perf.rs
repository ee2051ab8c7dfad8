//! Criterion benches, all measured in one run (docs/performance.md):
//!
//! - `dynamics/*`: one evaluation of `cft_model::forward_dynamics` and of the precomputed
//!   `cft_model::Dynamics` against the C code
//!   generated from the symbolic model (tools/dynamics_codegen.py, `-O2`), and the pieces of
//!   the Rust evaluation;
//! - `plant/*`: one plant communication step (h = 0.5 ms, default tolerances, the PD loop of
//!   the accuracy test) and one forward-dynamics evaluation at the same kind of state;
//! - `cosim_1s/*`: 1 s simulated (2000 steps) of the 2+2 system of scenario (b) through
//!   the master's one loop (`cft_cosim::run::run_with`): as the `cft-cosim` binary runs it
//!   (CSV streamed), through FMI in memory with loggingOn on and off, and natively (skipped
//!   with a message when the packaged FMUs are missing).
//!
//! Time is the calling thread's CPU time (`clock_gettime(CLOCK_THREAD_CPUTIME_ID)`), not
//! wall time: the machine is shared, and a thread waiting for a core is not computing.
//! Ratios of medians of this run are printed at the end.

use std::hint::black_box;

use cft_model::{Parameters, Robot, SineTrajectory, Trig, Vec4};
use cft_perf::csym::{self, Variant};
use cft_perf::{Fmus, LoopOptions, Topology, first_setup, fmu_dir, run_cosim, run_fmi, run_native};
use criterion::measurement::{Measurement, ValueFormatter};
use criterion::{Criterion, Throughput};
use fmi_runtime::{Experiment, InstanceContext, Model, NoLog};
use fmu_plant::PlantModel;
use fmu_plant::integrator::Integrator;
use fmu_plant::interface::{DEFAULT_INTEGRATOR, DEFAULT_Q0, VR_Q, VR_TAU};

/// The calling thread's CPU time, in ns.
struct CpuTime;

struct NsFormatter;

impl ValueFormatter for NsFormatter {
    fn scale_values(&self, typical: f64, values: &mut [f64]) -> &'static str {
        let (factor, unit) = if typical < 1e3 {
            (1.0, "ns")
        } else if typical < 1e6 {
            (1e-3, "µs")
        } else if typical < 1e9 {
            (1e-6, "ms")
        } else {
            (1e-9, "s")
        };
        for v in values {
            *v *= factor;
        }
        unit
    }

    fn scale_throughputs(
        &self,
        typical: f64,
        throughput: &Throughput,
        values: &mut [f64],
    ) -> &'static str {
        let (n, unit) = match throughput {
            Throughput::Elements(n) => (*n as f64, "elem/s"),
            Throughput::Bytes(n) | Throughput::BytesDecimal(n) => (*n as f64, "B/s"),
            _ => (1.0, "1/s"),
        };
        let _ = typical;
        for v in values {
            *v = n * 1e9 / *v;
        }
        unit
    }

    fn scale_for_machines(&self, _values: &mut [f64]) -> &'static str {
        "ns"
    }
}

impl Measurement for CpuTime {
    type Intermediate = f64;
    type Value = f64;

    fn start(&self) -> f64 {
        cft_perf::thread_cpu_seconds()
    }

    fn end(&self, started: f64) -> f64 {
        1e9 * (cft_perf::thread_cpu_seconds() - started)
    }

    fn add(&self, a: &f64, b: &f64) -> f64 {
        a + b
    }

    fn zero(&self) -> f64 {
        0.0
    }

    fn to_f64(&self, v: &f64) -> f64 {
        *v
    }

    fn formatter(&self) -> &dyn ValueFormatter {
        &NsFormatter
    }
}

type C = Criterion<CpuTime>;

const H: f64 = 0.5e-3;

/// A state along the Table 4.1 motion with non-zero velocity (the cft-model bench's).
fn moving_state() -> (Parameters, Vec4, Vec4, Vec4) {
    let p = Parameters::table_b1(Robot::One);
    let q = SineTrajectory::table_4_1().joint(0.37).expect("Table 4.1 is reachable").q;
    (p, q, Vec4::new(0.02, 0.19, -0.05, 0.04), Vec4::new(1.0, 0.5, -2.0, 3.0))
}

fn dynamics(c: &mut C) {
    let (p, q, qd, tau) = moving_state();
    let mut g = c.benchmark_group("dynamics");
    g.bench_function("rust_forward_dynamics", |b| {
        b.iter(|| {
            cft_model::forward_dynamics(
                black_box(&p),
                black_box(&q),
                black_box(&qd),
                black_box(&tau),
            )
        })
    });
    g.bench_function("c_cse_trig_forward_dynamics", |b| {
        b.iter(|| {
            csym::forward_dynamics(
                Variant::Trig,
                black_box(&p),
                black_box(&q),
                black_box(&qd),
                black_box(&tau),
            )
        })
    });
    g.bench_function("c_cse_poly_forward_dynamics", |b| {
        b.iter(|| {
            csym::forward_dynamics(
                Variant::Poly,
                black_box(&p),
                black_box(&q),
                black_box(&qd),
                black_box(&tau),
            )
        })
    });
    g.bench_function("prototype_exp_friction_forward_dynamics", |b| {
        b.iter(|| {
            cft_perf::proto::forward_dynamics_exp_friction(
                black_box(&p),
                black_box(&q),
                black_box(&qd),
                black_box(&tau),
            )
        })
    });
    let fast = cft_model::Dynamics::new(&p);
    g.bench_function("rust_dynamics_struct_forward_dynamics", |b| {
        b.iter(|| black_box(&fast).forward_dynamics(black_box(&q), black_box(&qd), black_box(&tau)))
    });
    g.bench_function("rust_dynamics_struct_new", |b| {
        b.iter(|| cft_model::Dynamics::new(black_box(&p)))
    });
    g.bench_function("rust_dynamics_struct_mass_matrix_incl_trig", |b| {
        b.iter(|| black_box(&fast).mass_matrix(&Trig::new(black_box(&q))))
    });
    g.bench_function("rust_dynamics_struct_coriolis_vector_incl_trig", |b| {
        b.iter(|| black_box(&fast).coriolis_vector(&Trig::new(black_box(&q)), black_box(&qd)))
    });
    g.bench_function("rust_dynamics_struct_coriolis_times_incl_trig", |b| {
        b.iter(|| {
            black_box(&fast).coriolis_times(
                &Trig::new(black_box(&q)),
                black_box(&qd),
                black_box(&tau),
            )
        })
    });
    g.bench_function("rust_dynamics_struct_friction", |b| {
        b.iter(|| black_box(&fast).friction(black_box(&qd)))
    });
    g.bench_function("rust_terms_and_solve_without_checks", |b| {
        b.iter(|| {
            cft_model::terms(black_box(&p), black_box(&q), black_box(&qd))
                .accelerations(&q, black_box(&tau))
        })
    });
    g.bench_function("rust_terms", |b| {
        b.iter(|| cft_model::terms(black_box(&p), black_box(&q), black_box(&qd)))
    });
    g.bench_function("rust_trig_new", |b| b.iter(|| Trig::new(black_box(&q))));
    g.bench_function("rust_mass_matrix_incl_trig", |b| {
        b.iter(|| cft_model::mass_matrix(black_box(&p), &Trig::new(black_box(&q))))
    });
    g.bench_function("rust_coriolis_vector_incl_trig", |b| {
        b.iter(|| {
            cft_model::coriolis_vector(black_box(&p), &Trig::new(black_box(&q)), black_box(&qd))
        })
    });
    g.bench_function("rust_gravity_incl_trig", |b| {
        b.iter(|| cft_model::gravity(black_box(&p), &Trig::new(black_box(&q))))
    });
    g.bench_function("rust_friction", |b| {
        b.iter(|| cft_model::friction(black_box(&p), black_box(&qd)))
    });
    let m = cft_model::mass_matrix(&p, &Trig::new(&q));
    g.bench_function("rust_cholesky_solve", |b| {
        b.iter(|| nalgebra::Cholesky::new(black_box(m)).map(|ch| ch.solve(black_box(&tau))))
    });
    g.bench_function("rust_smallest_eigenvalue", |b| {
        b.iter(|| cft_model::smallest_eigenvalue(black_box(&m)))
    });
    g.bench_function("rust_parameters_is_finite", |b| b.iter(|| black_box(&p).is_finite()));
    g.bench_function("libm_tanh_x8", |b| {
        b.iter(|| {
            let x = black_box(&qd);
            let mut s = 0.0;
            for k in 0..8 {
                s += (x[k % 4] * (50.0 + k as f64)).tanh();
            }
            s
        })
    });
    g.bench_function("exp_form_tanh_x8", |b| {
        // 1 − 2/(1 + e^{2x}) (the report's printed form, R9): exact ±1 in the limits, no NaN.
        b.iter(|| {
            let x = black_box(&qd);
            let mut s = 0.0;
            for k in 0..8 {
                let y = x[k % 4] * (50.0 + k as f64);
                s += 1.0 - 2.0 / (1.0 + (2.0 * y).exp());
            }
            s
        })
    });
    g.finish();
}

fn initialized_plant() -> PlantModel {
    let context = InstanceContext { instance_name: "bench".into(), resource_dir: None };
    let mut p = PlantModel::instantiate(&context).expect("the plant instantiates");
    let experiment = Experiment { start_time: 0.0, stop_time: None, tolerance: None };
    p.enter_initialization(&experiment, &mut NoLog).expect("initialization");
    p.exit_initialization(&mut NoLog).expect("initialization");
    p
}

fn plant(c: &mut C) {
    let mut g = c.benchmark_group("plant");
    // The 2 s PD response of the accuracy test (eqs. 4.3/4.4), cycled.
    let kp = Vec4::new(1000.0, 1000.0, 12000.0, 12000.0);
    let kd = Vec4::new(60.0, 30.0, 300.0, 300.0);
    let q_ref = Vec4::from(DEFAULT_Q0) + Vec4::new(0.01, 0.02, 0.02, -0.02);
    let start = initialized_plant();
    let mut p = start.clone();
    let mut n = 0u32;
    g.bench_function("do_step_0.5ms_pd_loop", |b| {
        b.iter(|| {
            if n == 4000 {
                p = start.clone();
                n = 0;
            }
            let (q, qd) = (p.q(), p.qd());
            let grav = cft_model::gravity(p.parameters(), &Trig::new(&q));
            let tau = grav + kp.component_mul(&(q_ref - q)) - kd.component_mul(&qd);
            for i in 0..4 {
                p.set_real(VR_TAU + i as u32, tau[i]).expect("tau is an input");
            }
            p.do_step(f64::from(n) * H, H, &mut NoLog).expect("the step succeeds");
            n += 1;
            black_box(p.get_real(VR_Q))
        })
    });
    // The same plant, moving steadily along Table 4.1 (one internal step per call): tau is
    // the inverse dynamics of the trajectory, so the plant follows it open loop for a while;
    // restarted every 0.5 s.
    let trajectory = SineTrajectory::table_4_1();
    let params = *start.parameters();
    let mut p = start.clone();
    let mut n = 0u32;
    g.bench_function("do_step_0.5ms_table_4_1", |b| {
        b.iter(|| {
            if n == 1000 {
                p = start.clone();
                n = 0;
            }
            let t = f64::from(n) * H;
            let s = trajectory.joint(t).expect("reachable");
            let tau = cft_model::inverse_dynamics(&params, &s.q, &s.qd, &s.qdd);
            for i in 0..4 {
                p.set_real(VR_TAU + i as u32, tau[i]).expect("tau is an input");
            }
            p.do_step(t, H, &mut NoLog).expect("the step succeeds");
            n += 1;
            black_box(p.get_real(VR_Q))
        })
    });
    // The plant's integrator (its default pair and tolerances) and right-hand side alone,
    // driven like `do_step_0.5ms_table_4_1`, but with the first stage evaluated afresh in
    // every call (do_step derives it from the previous step) and without the encoder.
    let settings = start.settings();
    let mut x = *start.state();
    let mut integrator = Integrator::new(DEFAULT_INTEGRATOR);
    let mut n = 0u32;
    g.bench_function("integrate_only_0.5ms_table_4_1", |b| {
        b.iter(|| {
            if n == 1000 {
                x = *start.state();
                integrator = Integrator::new(DEFAULT_INTEGRATOR);
                n = 0;
            }
            let t = f64::from(n) * H;
            let s = trajectory.joint(t).expect("reachable");
            let tau = cft_model::inverse_dynamics(&params, &s.q, &s.qd, &s.qdd);
            integrator
                .integrate(|_, y| start.ode(y, &tau), t, t + H, &mut x, None, &settings)
                .expect("the step succeeds");
            n += 1;
            black_box(x[0])
        })
    });
    // One evaluation of the plant's right-hand side (what do_step evaluates 3–4 times).
    let mut x = *start.state();
    x.fixed_rows_mut::<4>(4).copy_from(&Vec4::new(0.01, 0.1, 0.3, -0.3));
    let tau = Vec4::new(5.0, 1.0, 2.0, -1.0);
    g.bench_function("plant_ode", |b| b.iter(|| start.ode(black_box(&x), black_box(&tau))));
    g.finish();
}

fn cosim(c: &mut C) {
    let dir = fmu_dir();
    let Ok(fmus) = Fmus::load(&dir) else {
        eprintln!(
            "cosim_1s: no packaged FMUs in {} (cargo run -p fmu-pack --release, or set CFT_FMU_DIR): skipped",
            dir.display()
        );
        return;
    };
    let sc = cft_perf::scenario("b-adaptation.toml", 1.0).expect("scenario b parses");
    let setup = first_setup(&sc);
    let mut g = c.benchmark_group("cosim_1s");
    g.sample_size(10);
    g.bench_function("cosim_run_run", |b| b.iter(|| run_cosim(&fmus, &sc, &setup).expect("runs")));
    g.bench_function("fmi_loop_logging_off", |b| {
        b.iter(|| {
            run_fmi(&fmus, &sc, &setup, 2, Topology::Ring, false, LoopOptions::default())
                .expect("runs")
        })
    });
    g.bench_function("fmi_loop_logging_on", |b| {
        b.iter(|| {
            run_fmi(&fmus, &sc, &setup, 2, Topology::Ring, true, LoopOptions::default())
                .expect("runs")
        })
    });
    g.bench_function("native", |b| {
        b.iter(|| run_native(&sc, &setup, 2, Topology::Ring, LoopOptions::default()).expect("runs"))
    });
    g.finish();
}

/// The median point estimate criterion wrote for `group/id` in this run, in ns.
fn median_ns(group: &str, id: &str) -> Option<f64> {
    let target = std::env::var("CARGO_TARGET_DIR")
        .unwrap_or_else(|_| concat!(env!("CARGO_MANIFEST_DIR"), "/../../target").to_string());
    let path = format!("{target}/criterion/{group}/{id}/new/estimates.json");
    let text = std::fs::read_to_string(&path).ok()?;
    let median = &text[text.find("\"median\"")?..];
    let value = &median[median.find("\"point_estimate\":")? + "\"point_estimate\":".len()..];
    value[..value.find(',')?].trim().parse().ok()
}

fn ratio(label: &str, (ga, a): (&str, &str), (gb, b): (&str, &str)) {
    if let (Some(x), Some(y)) = (median_ns(ga, a), median_ns(gb, b)) {
        println!("{label}: {x:.1} ns / {y:.1} ns = {:.3}", x / y);
    }
}

fn main() {
    let mut c = Criterion::default().with_measurement(CpuTime).configure_from_args();
    dynamics(&mut c);
    plant(&mut c);
    cosim(&mut c);
    c.final_summary();
    println!("\nratios of the medians of this run (CPU time):");
    let fd = ("dynamics", "rust_forward_dynamics");
    ratio("Rust forward_dynamics / C CSE (trig)", fd, ("dynamics", "c_cse_trig_forward_dynamics"));
    ratio("Rust forward_dynamics / C CSE (poly)", fd, ("dynamics", "c_cse_poly_forward_dynamics"));
    let sfd = ("dynamics", "rust_dynamics_struct_forward_dynamics");
    ratio("Rust forward_dynamics / Dynamics::forward_dynamics", fd, sfd);
    ratio(
        "C CSE (poly) / Dynamics::forward_dynamics",
        ("dynamics", "c_cse_poly_forward_dynamics"),
        sfd,
    );
    ratio(
        "C CSE (trig) / Dynamics::forward_dynamics",
        ("dynamics", "c_cse_trig_forward_dynamics"),
        sfd,
    );
    let pfd = ("plant", "plant_ode");
    ratio("plant do_step (PD loop) / one RHS evaluation", ("plant", "do_step_0.5ms_pd_loop"), pfd);
    ratio(
        "plant do_step (Table 4.1) / one RHS evaluation",
        ("plant", "do_step_0.5ms_table_4_1"),
        pfd,
    );
    ratio(
        "plant do_step (Table 4.1) / integrate only",
        ("plant", "do_step_0.5ms_table_4_1"),
        ("plant", "integrate_only_0.5ms_table_4_1"),
    );
    ratio(
        "Rust forward_dynamics / prototype (exp-form friction)",
        fd,
        ("dynamics", "prototype_exp_friction_forward_dynamics"),
    );
    ratio(
        "Rust forward_dynamics / terms + solve without checks",
        fd,
        ("dynamics", "rust_terms_and_solve_without_checks"),
    );
    ratio(
        "libm tanh / exp form (8 each)",
        ("dynamics", "libm_tanh_x8"),
        ("dynamics", "exp_form_tanh_x8"),
    );
    let native = ("cosim_1s", "native");
    ratio("FMI cosim_run_run / native", ("cosim_1s", "cosim_run_run"), native);
    ratio("FMI loop, logging off / native", ("cosim_1s", "fmi_loop_logging_off"), native);
    ratio("FMI loop, logging on / native", ("cosim_1s", "fmi_loop_logging_on"), native);
    if let Some(ns) = median_ns("cosim_1s", "native") {
        println!("native real-time factor (CPU): {:.1}", 1e9 / ns);
    }
    if let Some(ns) = median_ns("cosim_1s", "cosim_run_run") {
        println!("cft_cosim::run::run real-time factor (CPU): {:.1}", 1e9 / ns);
    }
}
