//! The exact Jacobians of the plant's ODE (`fmu_plant::ode`) at given points, for a
//! comparison with an independent model (the sympy model's symbolic derivatives, in the
//! Python tests).
//!
//! Reads one point per line from standard input, whitespace-separated:
//! `robot a1 a2 a4 a5 q1 q2 q4 q5 qd1 qd2 qd4 qd5 tau1 tau2 tau4 tau5` (robot 1 or 2, Table
//! B.1; `a` the armature, a negative value for the robot's default). Writes one JSON object
//! per line: `armature` (in effect), `f` = F(x, τ) (8), `a` = ∂F/∂x (8×8, rows), `b` =
//! ∂F/∂τ (8×4), `c` = ∂y/∂x of the outputs (15×8, in the order of `ode::OUTPUT_NAMES`),
//! `y` = the outputs, or `error` with the message.

use std::fmt::Write as _;
use std::io::BufRead;

use cft_model::{Parameters, Robot, Vec4};
use fmu_plant::State;
use fmu_plant::ode::PlantOde;

fn list(values: impl IntoIterator<Item = f64>) -> String {
    let items: Vec<String> = values.into_iter().map(|v| format!("{v:?}")).collect();
    format!("[{}]", items.join(","))
}

fn rows<const R: usize, const C: usize>(m: &nalgebra::SMatrix<f64, R, C>) -> String {
    let rows: Vec<String> = (0..R).map(|i| list(m.row(i).iter().copied())).collect();
    format!("[{}]", rows.join(","))
}

fn point(line: &str) -> Result<String, String> {
    let v: Vec<f64> = line
        .split_whitespace()
        .map(|s| s.parse::<f64>().map_err(|e| format!("{s:?}: {e}")))
        .collect::<Result<_, _>>()?;
    if v.len() != 17 {
        return Err(format!("expected 17 numbers, got {}", v.len()));
    }
    let robot = Robot::from_number(v[0] as i64).ok_or("robot must be 1 or 2")?;
    let mut params = Parameters::table_b1(robot);
    for j in 0..4 {
        if v[1 + j] >= 0.0 {
            params.armature[j] = v[1 + j];
        }
    }
    let x = State::from_fn(|i, _| v[5 + i]);
    let tau = Vec4::from_fn(|i, _| v[13 + i]);
    let ode = PlantOde::new(&params);
    let lin = ode.jacobian(&x, &tau).map_err(|e| e.to_string())?;
    let mut out = String::new();
    write!(
        out,
        "{{\"armature\":{},\"f\":{},\"a\":{},\"b\":{},\"c\":{},\"y\":{}}}",
        list(params.armature),
        list(lin.derivatives.iter().copied()),
        rows(&lin.a),
        rows(&lin.b),
        rows(&ode.output_jacobian(&x)),
        list(ode.outputs(&x).iter().copied())
    )
    .map_err(|e| e.to_string())?;
    Ok(out)
}

fn main() {
    for line in std::io::stdin().lock().lines() {
        let line = line.expect("standard input is readable");
        if line.trim().is_empty() {
            continue;
        }
        match point(&line) {
            Ok(json) => println!("{json}"),
            Err(e) => println!("{{\"error\":{:?}}}", e),
        }
    }
}
