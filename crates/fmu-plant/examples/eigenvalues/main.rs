//! The eigenvalues of the linearised plant along one period of the Table 4.1 trajectory,
//! for both robots and both readings of its frequency, open loop and closed loop
//! (docs/linearisation.md).
//!
//! `cargo run --release -p fmu-plant --example eigenvalues -- OUT_DIR [K]` writes
//! `OUT_DIR/eigenvalues.csv` (columns `t, robot, reading, loop, index, re, im`; `loop` is
//! `open`, `pd`, `law` or `law0`, see [`analysis`]; 400 points per period) and prints a summary per
//! robot, reading and loop: the range of the real parts, the fastest |λ|, the smallest
//! damping ratio of the complex pairs, and the largest computed torque |τ₀| per joint. K is the coupling weight k (default 0).

mod analysis;

use std::fmt::Write as _;
use std::path::PathBuf;

use cft_control::Config;
use cft_model::{Parameters, Robot};
use fmu_plant::ode::PlantOde;
use nalgebra::Complex;

const POINTS: usize = 400;

/// Range of the real parts, the largest modulus, the smallest damping ratio −Re λ / |λ|
/// of the eigenvalues with Im λ ≠ 0.
struct Summary {
    re_min: f64,
    re_max: f64,
    modulus_max: f64,
    zeta_min: f64,
    wn_of_zeta_min: f64,
}

impl Summary {
    fn new() -> Self {
        Summary {
            re_min: f64::INFINITY,
            re_max: f64::NEG_INFINITY,
            modulus_max: 0.0,
            zeta_min: f64::INFINITY,
            wn_of_zeta_min: f64::NAN,
        }
    }

    fn add(&mut self, ev: &[Complex<f64>]) {
        for l in ev {
            self.re_min = self.re_min.min(l.re);
            self.re_max = self.re_max.max(l.re);
            self.modulus_max = self.modulus_max.max(l.norm());
            if l.im != 0.0 && -l.re / l.norm() < self.zeta_min {
                self.zeta_min = -l.re / l.norm();
                self.wn_of_zeta_min = l.norm();
            }
        }
    }
}

fn main() {
    let mut args = std::env::args().skip(1);
    let out = PathBuf::from(args.next().expect("usage: eigenvalues OUT_DIR [K]"));
    let k: f64 = args.next().map_or(0.0, |s| s.parse().expect("K is a number"));
    std::fs::create_dir_all(&out).expect("OUT_DIR can be created");
    let mut csv = String::from("t,robot,reading,loop,index,re,im\n");
    println!("k = {k}");
    println!(
        "{:>5} {:>9} {:>5} {:>12} {:>12} {:>10} {:>8} {:>10}",
        "robot", "reading", "loop", "min Re", "max Re", "max |λ|", "min ζ", "ωn at ζ"
    );
    for robot in [Robot::One, Robot::Two] {
        let config = Config::chapter4(robot);
        let ode = PlantOde::new(&Parameters::table_b1(robot));
        let pd = analysis::pd_feedback(&config, k);
        let exact = analysis::exact_estimate(&config);
        let initial = analysis::initial_estimate(&config);
        for (reading, trajectory) in analysis::readings() {
            let mut tau_max = [0.0f64; 4];
            let mut summaries = [Summary::new(), Summary::new(), Summary::new(), Summary::new()];
            for n in 0..POINTS {
                let t = trajectory.period() * n as f64 / POINTS as f64;
                let point = analysis::operating_point(&ode, &trajectory, t)
                    .expect("the plant evaluates along the Table 4.1 path");
                for (m, tau) in tau_max.iter_mut().zip(point.tau.iter()) {
                    *m = m.max(tau.abs());
                }
                let law = analysis::law_feedback(&config, &exact, &point, k);
                let law0 = analysis::law_feedback(&config, &initial, &point, k);
                let loops = [
                    ("open", analysis::eigenvalues(&point.a)),
                    ("pd", analysis::eigenvalues(&analysis::closed_loop(&point, &pd))),
                    ("law", analysis::eigenvalues(&analysis::closed_loop(&point, &law))),
                    ("law0", analysis::eigenvalues(&analysis::closed_loop(&point, &law0))),
                ];
                for ((name, ev), summary) in loops.iter().zip(&mut summaries) {
                    summary.add(ev);
                    for (i, l) in ev.iter().enumerate() {
                        writeln!(
                            csv,
                            "{t},{},{reading},{name},{i},{:?},{:?}",
                            robot.number(),
                            l.re,
                            l.im
                        )
                        .expect("writing to a String");
                    }
                }
            }
            println!("robot {} {reading}: max |τ₀| per joint {tau_max:.1?}", robot.number());
            for (name, s) in ["open", "pd", "law", "law0"].iter().zip(&summaries) {
                println!(
                    "{:>5} {:>9} {:>5} {:>12.4e} {:>12.4e} {:>10.1} {:>8.4} {:>10.1}",
                    robot.number(),
                    reading,
                    name,
                    s.re_min,
                    s.re_max,
                    s.modulus_max,
                    s.zeta_min,
                    s.wn_of_zeta_min
                );
            }
        }
    }
    let path = out.join("eigenvalues.csv");
    std::fs::write(&path, csv).expect("the CSV can be written");
    println!("wrote {}", path.display());
}
