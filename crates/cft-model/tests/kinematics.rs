//! Eq. 4.1 and its inverse, eq. 2.1, and the Table 4.1 trajectory in joint space.

mod common;

use cft_model::parameters::{D, DS, L2, L4, L5, L6};
use cft_model::trajectory::{TABLE_4_1_AMPLITUDE, TABLE_4_1_X0};
use cft_model::{
    Branch, KinematicsError, SineTrajectory, Vec4, constrained_coordinates, joint_coordinates,
    joint_derivatives, tool_coordinates, tool_jacobian,
};
use common::Rng;
use std::f64::consts::PI;

fn wrap(a: f64) -> f64 {
    (a + PI).rem_euclid(2.0 * PI) - PI
}

#[test]
fn inverse_kinematics_round_trips_on_both_branches() {
    let mut rng = Rng::new(51);
    for k in 0..2000 {
        let q5 = rng.uniform(0.05, PI - 0.05) * if k % 2 == 0 { -1.0 } else { 1.0 };
        let q = Vec4::new(rng.uniform(-0.5, 0.5), rng.uniform(-3.0, 3.0), rng.uniform(-PI, PI), q5);
        let branch = Branch::of(&q);
        let x = tool_coordinates(&q);
        let back = joint_coordinates(&x, branch).expect("a tool point of the model is reachable");
        assert!((back[0] - q[0]).abs() < 1e-12 && (back[1] - q[1]).abs() < 1e-12);
        assert!(
            wrap(back[2] - q[2]).abs() < 1e-9 && (back[3] - q[3]).abs() < 1e-9,
            "{q} -> {back}"
        );
        // the other branch reaches the same tool point
        let other = match branch {
            Branch::Q5Negative => Branch::Q5Positive,
            Branch::Q5Positive => Branch::Q5Negative,
        };
        let mirror = joint_coordinates(&x, other).unwrap();
        assert!((mirror[3] + q[3]).abs() < 1e-9);
        assert!((tool_coordinates(&mirror) - x).abs().max() < 1e-12);
    }
}

#[test]
fn table_4_1_start_gives_the_reported_joint_configuration() {
    let x0 = Vec4::from(TABLE_4_1_X0);
    let lower = joint_coordinates(&x0, Branch::Q5Negative).unwrap();
    let upper = joint_coordinates(&x0, Branch::Q5Positive).unwrap();
    println!(
        "Table 4.1 start: q5<0 branch {:.4?}, q5>0 branch {:.4?}",
        lower.as_slice(),
        upper.as_slice()
    );
    let expect_lower = Vec4::new(-0.0800, 0.0, -0.2439, -1.1989);
    let expect_upper = Vec4::new(-0.0800, 0.0, -1.4428, 1.1989);
    assert!((lower - expect_lower).abs().max() < 1e-4, "{lower}");
    assert!((upper - expect_upper).abs().max() < 1e-4, "{upper}");
    assert_eq!(SineTrajectory::table_4_1().joint(0.0).unwrap().q, lower);
}

#[test]
fn table_4_1_sine_is_reachable_over_a_full_period_but_one_minus_cosine_is_not() {
    let traj = SineTrajectory::table_4_1();
    for k in 0..=2000 {
        let t = traj.period() * f64::from(k) / 2000.0;
        assert!(traj.joint(t).is_ok(), "t = {t}");
    }
    // x0 + A(1 − cos ωt) leaves the workspace near t = 15.7 s (docs/repairs.md)
    let a = Vec4::from(TABLE_4_1_AMPLITUDE);
    let x = Vec4::from(TABLE_4_1_X0) + a * (1.0 - (0.2f64 * 15.7).cos());
    match joint_coordinates(&x, Branch::Q5Negative) {
        Err(KinematicsError::OutOfReach { rho, .. }) => assert!(rho > 2.0),
        other => panic!("expected OutOfReach, got {other:?}"),
    }
}

#[test]
fn trajectory_derivatives_match_finite_differences() {
    let mut rng = Rng::new(53);
    let mut traj = SineTrajectory::table_4_1();
    let mut worst: f64 = 0.0;
    for k in 0..200 {
        traj.branch = if k % 2 == 0 { Branch::Q5Negative } else { Branch::Q5Positive };
        traj.phase = rng.uniform(0.0, 1.0);
        let t = rng.uniform(0.0, traj.period());
        let h = 1e-4;
        let s = traj.joint(t).unwrap();
        let (a, b) = (traj.joint(t + h).unwrap(), traj.joint(t - h).unwrap());
        let qd_fd = (a.q - b.q) / (2.0 * h);
        let qdd_fd = (a.q - s.q * 2.0 + b.q) / (h * h);
        let qdd_fd2 = (a.qd - b.qd) / (2.0 * h);
        let e1 = (qd_fd - s.qd).abs().max();
        let e2 = (qdd_fd - s.qdd).abs().max().min((qdd_fd2 - s.qdd).abs().max());
        worst = worst.max(e1.max(e2));
        assert!(e1 < 1e-8, "q̇ at t = {t}: {} vs {}", s.qd, qd_fd);
        assert!((qdd_fd2 - s.qdd).abs().max() < 1e-8, "q̈ at t = {t}: {} vs {}", s.qdd, qdd_fd2);
        assert!((qdd_fd - s.qdd).abs().max() < 1e-5, "q̈ at t = {t}: {} vs {}", s.qdd, qdd_fd);
        // and the joint velocities map back to the tool velocities
        let tool = traj.tool(t);
        assert!((tool_jacobian(&s.q) * s.qd - tool.xd).abs().max() < 1e-13);
    }
    println!("largest |trajectory derivative − finite difference|: {worst:.2e}");
}

#[test]
fn tool_jacobian_and_joint_derivatives_are_consistent() {
    let mut rng = Rng::new(57);
    for _ in 0..500 {
        let q = Vec4::new(
            rng.uniform(-0.5, 0.5),
            rng.uniform(-3.0, 3.0),
            rng.uniform(-PI, PI),
            rng.uniform(0.1, 3.0),
        );
        let dir = rng.vec4([1.0; 4]);
        let fd = common::central_difference(&tool_coordinates, &q, &dir, 1e-6);
        assert!((tool_jacobian(&q) * dir - fd).abs().max() < 1e-9);
        let xd = tool_jacobian(&q) * dir;
        let (qd, _) = joint_derivatives(&q, &xd, &Vec4::zeros()).unwrap();
        assert!((qd - dir).abs().max() < 1e-9 * (1.0 + 1.0 / q[3].sin().abs()));
    }
    let stretched = Vec4::new(0.0, 0.0, 0.3, 0.0);
    assert!(matches!(
        joint_derivatives(&stretched, &Vec4::repeat(0.1), &Vec4::zeros()),
        Err(KinematicsError::Singular { .. })
    ));
}

#[test]
fn tool_point_of_eq_4_1_is_the_end_of_the_reconstructed_linkage() {
    // Linkage of the reconstruction behind M: slider q3 (eq. 2.1) on the horizontal through
    // the link-4 pivot, link 4 (length L4, angle q4 from the vertical), link 5 (L5, angle
    // q4+q5), link 6 (L6, parallel to link 4 since q7 = π − q4). The tool is the end of link 6.
    let mut rng = Rng::new(59);
    for _ in 0..500 {
        let q = rng.vec4([0.5, 3.0, PI, PI]);
        let cc = constrained_coordinates(&q);
        assert_eq!(cc.q6, -q[3]);
        assert_eq!(cc.q7, PI - q[2]);
        let (q4, q45) = (q[2], q[2] + q[3]);
        // link directions as (radial, height) unit vectors at angle φ from the vertical
        let dir = |phi: f64| (-phi.sin(), phi.cos());
        let link6 = dir(PI - cc.q7); // q7 = π − q4: link 6 parallel to link 4
        let mut radial = cc.q3;
        let mut height = 0.0;
        for (len, d) in [(L4, dir(q4)), (L5, dir(q45)), (L6, link6)] {
            radial += len * d.0;
            height += len * d.1;
        }
        let x = tool_coordinates(&q);
        assert!((x[0] - (L2 - height)).abs() < 1e-14, "x_c1 {} vs {}", x[0], L2 - height);
        assert!((x[1] - (radial - DS)).abs() < 1e-14, "x_c2 {} vs {}", x[1], radial - DS);
        assert_eq!(x[3], q[0] - DS);
        // and the slider of eq. 2.1 is the simplified q3 = d + L4(sin(q4+q5) + sin q4)
        assert!((cc.q3 - (D + L4 * (q45.sin() + q4.sin()))).abs() < 1e-15);
    }
}
