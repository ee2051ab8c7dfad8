//! Properties of the plant linearised along the Table 4.1 trajectory (the analysis of
//! docs/linearisation.md, `examples/eigenvalues`): the structure of A and B, the zero
//! eigenvalue of the q1 position (which nothing in the dynamics depends on), closed-loop
//! stability with the chapter-4 law and where its PD part alone loses it, and agreement of the eigenvalues with those of a finite-difference Jacobian.

#[path = "../examples/eigenvalues/analysis.rs"]
mod analysis;

use cft_control::Config;
use cft_model::{Parameters, Robot, friction_jacobian_diagonal};
use fmu_plant::ode::{PlantOde, StateMatrix};

/// Points per period checked (the example uses 400).
const POINTS: usize = 100;

/// Every operating point of both robots and both readings, with the robot's chapter-4
/// configuration and its plant.
fn for_each_point(
    mut check: impl FnMut(Robot, &Config, &PlantOde, f64, &analysis::OperatingPoint),
) {
    for robot in [Robot::One, Robot::Two] {
        let config = Config::chapter4(robot);
        let ode = PlantOde::new(&Parameters::table_b1(robot));
        for (_, trajectory) in analysis::readings() {
            for n in 0..POINTS {
                let t = trajectory.period() * n as f64 / POINTS as f64;
                let point = analysis::operating_point(&ode, &trajectory, t).unwrap();
                check(robot, &config, &ode, t, &point);
            }
        }
    }
}

#[test]
fn operating_point_is_on_the_trajectory_and_a_b_have_the_mechanical_structure() {
    for_each_point(|robot, _, ode, t, p| {
        let f = ode.derivatives(&p.x, &p.tau).unwrap();
        for j in 0..4 {
            assert!((f[j] - p.desired.qd[j]).abs() < 1e-12, "{robot:?} t={t}: q̇ row {j}");
            let scale = 1.0 + p.desired.qdd[j].abs();
            assert!(
                (f[j + 4] - p.desired.qdd[j]).abs() < 1e-9 * scale,
                "{robot:?} t={t}: q̈ row {j}"
            );
        }
        for i in 0..4 {
            for j in 0..8 {
                let identity = if j == i + 4 { 1.0 } else { 0.0 };
                assert_eq!(p.a[(i, j)], identity, "{robot:?} t={t}: A[{i},{j}]");
            }
            for j in 0..4 {
                assert_eq!(p.b[(i, j)], 0.0, "{robot:?} t={t}: B[{i},{j}]");
            }
            // The prismatic q1 enters neither M, C, g nor f: its column of A is zero.
            assert_eq!(p.a[(i + 4, 0)], 0.0, "{robot:?} t={t}: ∂q̈{i}/∂q1");
        }
    });
}

#[test]
fn open_loop_has_a_zero_eigenvalue_for_the_q1_position() {
    for_each_point(|robot, _, _, t, p| {
        let ev = analysis::eigenvalues(&p.a);
        let scale = ev.iter().map(|l| l.norm()).fold(1.0, f64::max);
        let smallest = ev.iter().map(|l| l.norm()).fold(f64::INFINITY, f64::min);
        assert!(smallest < 1e-12 * scale, "{robot:?} t={t}: smallest |λ| {smallest:e}");
    });
}

#[test]
fn closed_loop_poles_of_the_chapter_4_law_are_in_the_open_left_half_plane() {
    for k in [0.0, 0.1] {
        for_each_point(|robot, config, _, t, p| {
            let law = analysis::law_feedback(config, &analysis::exact_estimate(config), p, k);
            for l in analysis::eigenvalues(&analysis::closed_loop(p, &law)) {
                assert!(l.re < -0.1, "{robot:?} k={k} t={t}: pole {l}");
            }
        });
    }
}

/// For k = 0 and 0.1: the closed loop `closed(config, ode, point, k)` → (A + B K_x, the
/// net damping that the mechanism under test makes negative) has an unstable pole at some
/// point of each robot's path, and only at points where that damping is negative.
fn assert_unstable_only_where_damping_is_negative(
    closed: impl Fn(&Config, &PlantOde, &analysis::OperatingPoint, f64) -> (StateMatrix, f64),
) {
    for k in [0.0, 0.1] {
        let mut unstable = [0usize; 2];
        for_each_point(|robot, config, ode, t, p| {
            let (m, damping) = closed(config, ode, p, k);
            let max_re = analysis::eigenvalues(&m).iter().map(|l| l.re).fold(f64::MIN, f64::max);
            if max_re > 0.0 {
                unstable[robot.number() as usize - 1] += 1;
                assert!(
                    damping < 0.0,
                    "{robot:?} k={k} t={t}: unstable ({max_re}), damping {damping}"
                );
            }
        });
        assert!(unstable.iter().all(|&n| n > 0), "k={k}: unstable points per robot {unstable:?}");
    }
}

/// The PD part alone (no friction estimate) is unstable near the velocity reversals, and
/// only where the plant's friction slope ∂f_j/∂q̇_j undoes the damping (1 + k) K_d,j of
/// some joint: the negative slopes of the identified friction.
#[test]
fn pd_part_alone_is_unstable_only_where_a_friction_slope_undoes_the_damping() {
    assert_unstable_only_where_damping_is_negative(|config, ode, p, k| {
        let slope = friction_jacobian_diagonal(ode.parameters(), &p.desired.qd);
        let least_damping =
            (0..4).map(|j| (1.0 + k) * config.kd[j] + slope[j]).fold(f64::INFINITY, f64::min);
        (analysis::closed_loop(p, &analysis::pd_feedback(config, k)), least_damping)
    });
}

/// With the initial estimate θ̂(0) of §4.1 (+50 % on q1's linear friction, kept by the
/// non-adaptive run) the law over-compensates q1's friction: it is unstable at some points,
/// and only where q1's net damping (1 + k) K_d,1 + ∂f_1/∂q̇_1 − ∂F̂_1/∂q̇_1 is negative.
#[test]
fn law_with_the_initial_estimate_is_unstable_only_where_q1_is_over_compensated() {
    assert_unstable_only_where_damping_is_negative(|config, ode, p, k| {
        let theta0 = analysis::initial_estimate(config);
        let mut estimated = *ode.parameters();
        estimated.set_linear_friction(&theta0.into());
        let slope = friction_jacobian_diagonal(ode.parameters(), &p.desired.qd)[0];
        let slope_hat = friction_jacobian_diagonal(&estimated, &p.desired.qd)[0];
        let damping = (1.0 + k) * config.kd[0] + slope - slope_hat;
        (analysis::closed_loop(p, &analysis::law_feedback(config, &theta0, p, k)), damping)
    });
}

/// A by central differences of `PlantOde::derivatives`.
fn finite_difference_a(ode: &PlantOde, p: &analysis::OperatingPoint) -> StateMatrix {
    let mut a = StateMatrix::zeros();
    for j in 0..8 {
        let h = 1e-7 * p.x[j].abs().max(1.0);
        let (mut plus, mut minus) = (p.x, p.x);
        plus[j] += h;
        minus[j] -= h;
        let d = (ode.derivatives(&plus, &p.tau).unwrap()
            - ode.derivatives(&minus, &p.tau).unwrap())
            / (2.0 * h);
        a.set_column(j, &d);
    }
    a
}

#[test]
fn eigenvalues_agree_with_those_of_a_finite_difference_jacobian() {
    let mut worst: f64 = 0.0;
    for_each_point(|robot, _, ode, t, p| {
        let exact = analysis::eigenvalues(&p.a);
        let fd = analysis::eigenvalues(&finite_difference_a(ode, p));
        let scale = exact.iter().map(|l| l.norm()).fold(1.0, f64::max);
        for l in exact {
            let nearest = fd.iter().map(|m| (l - m).norm()).fold(f64::INFINITY, f64::min);
            worst = worst.max(nearest / scale);
            assert!(nearest < 1e-7 * scale, "{robot:?} t={t}: λ = {l}, nearest FD {nearest:e}");
        }
    });
    eprintln!("largest eigenvalue distance / spectral radius: {worst:e}");
}
