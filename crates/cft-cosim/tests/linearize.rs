//! `cft-cosim linearize` against the plant itself: A and B read through
//! fmi2GetDirectionalDerivative of the packaged FMU are the plant's exact Jacobians
//! (`fmu_plant::ode::PlantOde::jacobian`, computed in the test from the model crate) and agree
//! with central differences of the plant's right-hand side; C and D of the measured
//! positions are [I 0] and 0; the command writes the matrices and the eigenvalues, and
//! refuses an FMU without Model Exchange naming why.

mod common;

use std::process::Command;

use cft_cosim::linearize::{Point, Setting, linearize_fmi2};
use fmi_runtime::Model;
use fmu_plant::ode::PlantOde;
use fmu_plant::{INTERFACE, PlantModel, State};

/// An operating point of robot `robot` near the Table 4.1 start, moving, with torques.
fn point(robot: i32) -> (Point, State, [f64; 4]) {
    let q0 = fmu_plant::interface::DEFAULT_Q0;
    let x =
        State::from([q0[0] + 0.05, q0[1] - 0.1, q0[2] + 0.2, q0[3] - 0.15, 0.1, -0.2, 0.3, -0.4]);
    let tau = [3.0, -1.0, 0.5, 0.25];
    let mut settings = vec![Setting { name: "robot".into(), value: f64::from(robot) }];
    for k in 0..4 {
        settings.push(Setting { name: format!("q[{}]", k + 1), value: x[k] });
        settings.push(Setting { name: format!("qd[{}]", k + 1), value: x[4 + k] });
        settings.push(Setting { name: format!("tau[{}]", k + 1), value: tau[k] });
    }
    (Point { settings, time: 0.0 }, x, tau)
}

fn ode(robot: i32) -> PlantOde {
    let mut plant = PlantModel::new();
    plant.set_integer(INTERFACE.vr("robot"), robot).unwrap();
    PlantOde::of(&plant)
}

#[test]
fn a_and_b_through_the_fmi_api_are_the_plants_exact_jacobians_and_agree_with_central_differences() {
    let fmu = common::fmu_dir().join("cft_plant.fmu");
    for robot in [1, 2] {
        let (p, x, tau) = point(robot);
        let lin = linearize_fmi2(&fmu, &p, &[]).expect("the plant linearises");
        assert_eq!(lin.states.len(), 8);
        assert_eq!(lin.inputs, ["tau[1]", "tau[2]", "tau[3]", "tau[4]"]);
        assert_eq!(lin.x, x.as_slice());
        assert_eq!(lin.u, tau);
        let model = ode(robot);
        let exact = model.jacobian(&x, &tau.into()).unwrap();
        assert_eq!(lin.dx, exact.derivatives.as_slice(), "F(x0, u0)");
        let h = 1e-6;
        for j in 0..12 {
            let f = |sign: f64| {
                let (mut xs, mut us) = (x, tau);
                if j < 8 {
                    xs[j] += sign * h;
                } else {
                    us[j - 8] += sign * h;
                }
                model.derivatives(&xs, &us.into()).unwrap()
            };
            let (plus, minus) = (f(1.0), f(-1.0));
            for r in 0..8 {
                let (through_fmi, reference) = if j < 8 {
                    (lin.a[r][j], exact.a[(r, j)])
                } else {
                    (lin.b[r][j - 8], exact.b[(r, j - 8)])
                };
                assert!(
                    (through_fmi - reference).abs() <= 1e-12 * (1.0 + reference.abs()),
                    "robot {robot}, ({r}, {j}): {through_fmi} against {reference}"
                );
                let central = (plus[r] - minus[r]) / (2.0 * h);
                let scale = exact.a.row(r).abs().max().max(exact.b.row(r).abs().max()).max(1.0);
                assert!(
                    (through_fmi - central).abs() <= 1e-6 * scale,
                    "robot {robot}, ({r}, {j}): {through_fmi} against central {central}"
                );
            }
        }
        // The default outputs are those that are states: y = x, so C = I and D = 0.
        assert_eq!(lin.outputs, lin.states);
        for r in 0..8 {
            for j in 0..8 {
                assert_eq!(lin.c[r][j], if r == j { 1.0 } else { 0.0 });
            }
            assert!(lin.d[r].iter().all(|&d| d == 0.0));
        }
        // The eigenvalues are those of the model's A.
        let mut expected: Vec<(f64, f64)> =
            exact.a.complex_eigenvalues().iter().map(|z| (z.re, z.im)).collect();
        expected.sort_by(|p, q| p.0.total_cmp(&q.0).then(p.1.total_cmp(&q.1)));
        for (got, want) in lin.eigenvalues().iter().zip(&expected) {
            let tol = 1e-8 * (1.0 + want.0.hypot(want.1));
            assert!(
                (got.0 - want.0).abs() <= tol && (got.1 - want.1).abs() <= tol,
                "{got:?} {want:?}"
            );
        }
    }
}

#[test]
fn the_positions_alone_give_c_and_d_of_the_measured_outputs() {
    let fmu = common::fmu_dir().join("cft_plant.fmu");
    let (p, _, _) = point(2);
    let outputs: Vec<String> = (1..=4).map(|k| format!("q[{k}]")).collect();
    let lin = linearize_fmi2(&fmu, &p, &outputs).unwrap();
    assert_eq!(lin.c.len(), 4);
    for (r, row) in lin.c.iter().enumerate() {
        assert_eq!(row.iter().filter(|&&c| c != 0.0).count(), 1);
        assert_eq!(row[r], 1.0);
    }
    let refused = linearize_fmi2(&fmu, &p, &["q_meas[1]".to_string(), "nope".to_string()]);
    assert!(refused.unwrap_err().contains("no variable nope"));
}

#[test]
fn the_command_writes_the_matrices_and_refuses_an_fmu_without_model_exchange() {
    let dir = common::scratch_dir("linearize", "out");
    let fmus = common::fmu_dir();
    let out = Command::new(env!("CARGO_BIN_EXE_cft-cosim"))
        .args(["linearize", "--at", "robot=2", "--at", "tau[2]=-1.5", "--out"])
        .arg(&dir)
        .arg("--fmu")
        .arg(fmus.join("cft_plant.fmu"))
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(text.contains("A = ∂ẋ/∂x (8 × 8)") && text.contains("eigenvalues of A"), "{text}");
    for (file, lines, columns) in
        [("A.csv", 9, 9), ("B.csv", 9, 5), ("C.csv", 9, 9), ("D.csv", 9, 5)]
    {
        let csv = std::fs::read_to_string(dir.join(file)).unwrap();
        assert_eq!(csv.lines().count(), lines, "{file}");
        assert!(csv.lines().all(|l| l.split(',').count() == columns), "{file}");
    }
    let eig = std::fs::read_to_string(dir.join("eigenvalues.csv")).unwrap();
    assert_eq!(eig.lines().count(), 9);
    assert!(std::fs::read_to_string(dir.join("point.csv")).unwrap().contains("tau[2],-1.5e0"));
    let controller = Command::new(env!("CARGO_BIN_EXE_cft-cosim"))
        .arg("linearize")
        .arg("--fmu")
        .arg(fmus.join("cft_controller.fmu"))
        .output()
        .unwrap();
    assert_eq!(controller.status.code(), Some(2));
    let why = String::from_utf8_lossy(&controller.stderr);
    assert!(why.contains("declares no <ModelExchange>"), "{why}");
    let _ = std::fs::remove_dir_all(&dir);
}
