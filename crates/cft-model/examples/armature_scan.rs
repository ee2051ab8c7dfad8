//! Reproduces the armature numbers of the crate documentation: the smallest eigenvalue of M(q)
//! along the Table 4.1 sine path (q5 < 0 branch, one full period) and over a box of ±δ rad
//! on q2, q4, q5 around it, for a given armature, and the smallest armature on q4/q5 that
//! gives a margin of 0.05 for a range of q2 armatures.
//!
//! Run: `cargo run --release -p cft-model --example armature_scan`

use cft_model::{Parameters, Robot, SineTrajectory, Trig, Vec4, mass_matrix, smallest_eigenvalue};

/// Smallest eigenvalue of M over the path (`delta` = 0) or the path ± `delta` box.
fn min_eig(p: &Parameters, path: &[Vec4], delta: f64, n: usize) -> (f64, Vec4) {
    let mut best = (f64::INFINITY, Vec4::zeros());
    let offsets: Vec<f64> = if delta == 0.0 {
        vec![0.0]
    } else {
        (0..n).map(|i| -delta + 2.0 * delta * i as f64 / (n - 1) as f64).collect()
    };
    for q in path {
        for &d2 in &offsets {
            for &d4 in &offsets {
                for &d5 in &offsets {
                    let qq = q + Vec4::new(0.0, d2, d4, d5);
                    let e = smallest_eigenvalue(&mass_matrix(p, &Trig::new(&qq)));
                    if e < best.0 {
                        best = (e, qq);
                    }
                }
            }
        }
    }
    best
}

fn main() {
    let traj = SineTrajectory::table_4_1();
    let n_path = 2000;
    let path: Vec<Vec4> = (0..=n_path)
        .map(|k| traj.joint(traj.period() * k as f64 / n_path as f64).unwrap().q)
        .collect();
    let lo = path.iter().fold(Vec4::repeat(f64::INFINITY), |a, q| a.inf(q));
    let hi = path.iter().fold(Vec4::repeat(f64::NEG_INFINITY), |a, q| a.sup(q));
    println!("Table 4.1 path, q5<0 branch: min q = {:.4?}", lo.as_slice());
    println!("                             max q = {:.4?}", hi.as_slice());
    let coarse: Vec<Vec4> = path.iter().step_by(10).copied().collect();
    let delta = 0.2;
    for robot in [Robot::One, Robot::Two] {
        let published = Parameters::published(robot);
        let default = Parameters::table_b1(robot);
        let start = traj.joint(0.0).unwrap().q;
        println!("\n{robot:?}: default armature {:?}", default.armature);
        for (name, p) in [("armature 0", published), ("default", default)] {
            let e0 = smallest_eigenvalue(&mass_matrix(&p, &Trig::new(&start)));
            let (ep, qp) = min_eig(&p, &path, 0.0, 1);
            let (eb, qb) = min_eig(&p, &coarse, delta, 9);
            println!(
                "  {name:10}: start {e0:+.4}, path {ep:+.4} at {:.3?}, path±{delta} {eb:+.4} at {:.3?}",
                qp.as_slice(),
                qb.as_slice()
            );
        }
        let (ef, qf) = min_eig(&default, &path, delta, 11);
        println!(
            "  default, fine grid (every path point, 11^3 offsets): {ef:+.4} at {:.3?}",
            qf.as_slice()
        );
        let upper = SineTrajectory { branch: cft_model::Branch::Q5Positive, ..traj };
        let upath: Vec<Vec4> =
            (0..=200).map(|k| upper.joint(upper.period() * k as f64 / 200.0).unwrap().q).collect();
        println!(
            "  q5>0 branch path (for information): armature 0 {:+.4}, default {:+.4}",
            min_eig(&published, &upath, 0.0, 1).0,
            min_eig(&default, &upath, 0.0, 1).0
        );
        // Whole configuration space (q2, q4, q5 on a 2π grid), for information.
        let n = 72;
        let grid: Vec<f64> = (0..n)
            .map(|k| -std::f64::consts::PI + std::f64::consts::TAU * k as f64 / n as f64)
            .collect();
        for (name, p) in [("armature 0", published), ("default", default)] {
            let mut worst = (f64::INFINITY, Vec4::zeros());
            for &a in &grid {
                for &b in &grid {
                    for &c in grid.iter().step_by(6) {
                        let q = Vec4::new(0.0, c, a, b);
                        let e = smallest_eigenvalue(&mass_matrix(&p, &Trig::new(&q)));
                        if e < worst.0 {
                            worst = (e, q);
                        }
                    }
                }
            }
            println!(
                "  whole configuration space, {name}: smallest eigenvalue {:+.4} at {:.3?}",
                worst.0,
                worst.1.as_slice()
            );
        }
        // Smallest q4/q5 armature (step 0.05) with margin 0.05 for each q2 armature.
        for a2 in [0.0, 0.7] {
            let mut found = None;
            for k in 0..=30 {
                let a45 = 0.05 * f64::from(k);
                let p = Parameters { armature: [0.0, a2, a45, a45], ..published };
                if min_eig(&p, &coarse, delta, 9).0 >= 0.05 {
                    found = Some(a45);
                    break;
                }
            }
            println!(
                "  q2 armature {a2:.2}: smallest q4/q5 armature with margin 0.05 over path±{delta}: {found:?}"
            );
        }
    }
}
