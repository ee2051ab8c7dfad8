//! The plant's ODE interface (`fmu_plant::ode`): the right-hand side is the Co-Simulation
//! integrator's bit for bit, the event indicator is its refusal's condition, and the exact
//! derivatives (forward-mode AD and the adjoint identity) agree with central finite
//! differences, with each other and with the full Jacobian, at random states of both robots.
//!
//! Finite differences: central, F'(x)e_j ≈ (F(x + h e_j) − F(x − h e_j)) / 2h, at two steps
//! h = ε^{1/3}·max(1, |x_j|) ≈ 6e-6·max(1, |x_j|) (the step that balances the O(h²)
//! truncation against the O(ε/h) rounding) and h/2. A column counts as well conditioned when
//! the two differences agree to 1e-8 of the column's size (their difference estimates the
//! truncation error of the finer one; the identified tanh friction, |w| up to 170 s/rad,
//! makes it large within a few mm/s of zero velocity); there the exact derivative must agree
//! with the finer difference to 1e-6 relative, in the maximum norm of the column.

use cft_model::{Parameters, Robot, Vec4};
use fmi_runtime::{Experiment, InstanceContext, Model, NoLog};
use fmu_plant::interface::*;
use fmu_plant::ode::{EvalError, NX, NY, PlantOde};
use fmu_plant::{OdeError, PlantModel, State};

/// A small deterministic generator (splitmix64) for the random states.
struct Uniform(u64);

impl Uniform {
    fn next(&mut self, lo: f64, hi: f64) -> f64 {
        self.0 = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        z ^= z >> 31;
        lo + (hi - lo) * ((z >> 11) as f64 / (1u64 << 53) as f64)
    }
}

/// Random (x, τ) where M(q) is positive definite with a margin: q1 on the rail, q2 a full
/// turn, q4, q5 over the arm's range, velocities up to 1 m/s or rad/s, torques up to 20.
fn random_points(ode: &PlantOde, n: usize, seed: u64) -> Vec<(State, Vec4)> {
    let mut rng = Uniform(seed);
    let mut points = Vec::new();
    while points.len() < n {
        let mut x = State::zeros();
        x[0] = rng.next(-0.5, 0.5);
        x[1] = rng.next(-3.1, 3.1);
        x[2] = rng.next(-1.2, 0.2);
        x[3] = rng.next(-1.5, 1.5);
        for i in 4..8 {
            x[i] = rng.next(-1.0, 1.0);
        }
        let tau = Vec4::from_fn(|_, _| rng.next(-20.0, 20.0));
        if ode.event_indicators(&x).unwrap()[0] > 1e-2 {
            points.push((x, tau));
        }
    }
    points
}

fn odes() -> Vec<(String, PlantOde)> {
    let mut out = Vec::new();
    for robot in [Robot::One, Robot::Two] {
        out.push((
            format!("robot {}", robot.number()),
            PlantOde::new(&Parameters::table_b1(robot)),
        ));
        out.push((
            format!("robot {} without armature", robot.number()),
            PlantOde::new(&Parameters::published(robot)),
        ));
    }
    out
}

fn initialized(robot: i32) -> PlantModel {
    let context = InstanceContext { instance_name: "ode".into(), resource_dir: None };
    let mut p = PlantModel::instantiate(&context).unwrap();
    p.set_integer(VR_ROBOT, robot).unwrap();
    let experiment = Experiment { start_time: 0.0, stop_time: None, tolerance: None };
    p.enter_initialization(&experiment, &mut NoLog).unwrap();
    p.exit_initialization(&mut NoLog).unwrap();
    p
}

fn bits(v: &State) -> [u64; 8] {
    std::array::from_fn(|i| v[i].to_bits())
}

/// The column `j` of ∂F/∂(x, τ) (j < 8: x_j, else τ_{j−8}) by central differences with step h.
fn central(ode: &PlantOde, x: &State, tau: &Vec4, j: usize, h: f64) -> State {
    let (mut xp, mut xm, mut tp, mut tm) = (*x, *x, *tau, *tau);
    if j < NX {
        xp[j] += h;
        xm[j] -= h;
    } else {
        tp[j - NX] += h;
        tm[j - NX] -= h;
    }
    let fp = ode.derivatives(&xp, &tp).unwrap();
    let fm = ode.derivatives(&xm, &tm).unwrap();
    (fp - fm) / (2.0 * h)
}

fn step_for(value: f64) -> f64 {
    f64::EPSILON.cbrt() * value.abs().max(1.0)
}

/// The exact column `j` of [A B].
fn exact_column(ode: &PlantOde, x: &State, tau: &Vec4, j: usize) -> State {
    let lin = ode.jacobian(x, tau).unwrap();
    if j < NX { lin.a.column(j).into_owned() } else { lin.b.column(j - NX).into_owned() }
}

#[test]
fn derivatives_equal_the_co_simulation_right_hand_side_bit_for_bit() {
    for robot in [1, 2] {
        let mut plant = initialized(robot);
        let ode = PlantOde::of(&plant);
        for (x, tau) in random_points(&ode, 200, 7 + robot as u64) {
            let cs = plant.ode(&x, &tau).unwrap();
            assert_eq!(bits(&ode.derivatives(&x, &tau).unwrap()), bits(&cs));
            let (f, _) = ode.directional(&x, &tau, &State::zeros(), &Vec4::zeros()).unwrap();
            assert_eq!(bits(&f), bits(&cs), "the value part of the dual evaluation");
            assert_eq!(bits(&ode.jacobian(&x, &tau).unwrap().derivatives), bits(&cs));
        }
        // What the integrator evaluated last in a step is F at the step's end state.
        let tau = Vec4::new(3.0, -1.0, 2.0, 0.5);
        for i in 0..4 {
            plant.set_real(VR_TAU + i, tau[i as usize]).unwrap();
        }
        for n in 0..20 {
            plant.do_step(f64::from(n) * 5e-4, 5e-4, &mut NoLog).unwrap();
            let stage = plant.last_stage().unwrap().derivative;
            assert_eq!(bits(&stage), bits(&ode.derivatives(plant.state(), &tau).unwrap()));
        }
    }
}

#[test]
fn jacobian_matches_central_differences_at_random_states_of_both_robots() {
    let mut worst = 0.0f64;
    let (mut accepted, mut total) = (0, 0);
    for (name, ode) in odes() {
        for (x, tau) in random_points(&ode, 60, 11) {
            for j in 0..NX + 4 {
                let value = if j < NX { x[j] } else { tau[j - NX] };
                let h = step_for(value);
                let coarse = central(&ode, &x, &tau, j, h);
                let fine = central(&ode, &x, &tau, j, h / 2.0);
                let exact = exact_column(&ode, &x, &tau, j);
                // The upper block of [A B] is [0 I 0] exactly.
                for i in 0..4 {
                    let expected = if j == 4 + i { 1.0 } else { 0.0 };
                    assert_eq!(exact[i], expected);
                }
                let lower = |v: &State| v.fixed_rows::<4>(4).into_owned();
                let size = lower(&fine).amax();
                total += 1;
                if size == 0.0 {
                    // ∂q̈/∂q1 = 0: nothing depends on the rail position.
                    assert!(lower(&exact).amax() == 0.0, "{name}, column {j}: {exact}");
                    accepted += 1;
                    continue;
                }
                if (lower(&coarse) - lower(&fine)).amax() > 1e-8 * size {
                    continue; // not well conditioned at this state
                }
                accepted += 1;
                let rel = (lower(&exact) - lower(&fine)).amax() / size;
                worst = worst.max(rel);
                assert!(
                    rel <= 1e-6,
                    "{name}, x = {x}, tau = {tau}, column {j}: relative error {rel:e}"
                );
            }
        }
    }
    println!(
        "max relative error of the exact Jacobian against central differences: {worst:.2e} \
         ({accepted} of {total} columns well conditioned)"
    );
    assert!(accepted * 10 >= total * 9, "only {accepted} of {total} columns were compared");
}

#[test]
fn directional_derivatives_are_the_jacobian_times_the_direction() {
    for (name, ode) in odes() {
        let mut rng = Uniform(5);
        for (x, tau) in random_points(&ode, 40, 3) {
            let dx = State::from_fn(|_, _| rng.next(-1.0, 1.0));
            let dtau = Vec4::from_fn(|_, _| rng.next(-1.0, 1.0));
            let (_, jv) = ode.directional(&x, &tau, &dx, &dtau).unwrap();
            let lin = ode.jacobian(&x, &tau).unwrap();
            let expected = lin.a * dx + lin.b * dtau;
            let scale = (lin.a.abs() * dx.abs() + lin.b.abs() * dtau.abs()).amax();
            assert!(
                (jv - expected).amax() <= 1e-13 * scale,
                "{name}: {jv} vs {expected} (scale {scale})"
            );
            // Every column of the full Jacobian is a directional derivative along a unit vector.
            for j in 0..NX {
                let e = State::from_fn(|i, _| if i == j { 1.0 } else { 0.0 });
                let (_, col) = ode.directional(&x, &tau, &e, &Vec4::zeros()).unwrap();
                let scale = lin.a.column(j).amax().max(f64::MIN_POSITIVE);
                assert!((col - lin.a.column(j)).amax() <= 1e-14 * scale, "{name}, column {j}");
            }
            for j in 0..4 {
                let e = Vec4::from_fn(|i, _| if i == j { 1.0 } else { 0.0 });
                let (_, col) = ode.directional(&x, &tau, &State::zeros(), &e).unwrap();
                let scale = lin.b.column(j).amax();
                assert!((col - lin.b.column(j)).amax() <= 1e-14 * scale, "{name}, column {j}");
            }
        }
    }
}

#[test]
fn adjoint_is_the_transpose_of_the_directional_derivative() {
    let mut worst = 0.0f64;
    for (name, ode) in odes() {
        let mut rng = Uniform(17);
        for (x, tau) in random_points(&ode, 40, 23) {
            let w = State::from_fn(|_, _| rng.next(-1.0, 1.0));
            let (at_w, bt_w) = ode.adjoint(&x, &tau, &w).unwrap();
            // wᵀ (J v) for the unit directions v: the transpose of the directional derivative.
            for j in 0..NX + 4 {
                let (dx, dtau) = if j < NX {
                    (State::from_fn(|i, _| if i == j { 1.0 } else { 0.0 }), Vec4::zeros())
                } else {
                    (State::zeros(), Vec4::from_fn(|i, _| if i == j - NX { 1.0 } else { 0.0 }))
                };
                let (_, jv) = ode.directional(&x, &tau, &dx, &dtau).unwrap();
                let forward = w.dot(&jv);
                let adjoint = if j < NX { at_w[j] } else { bt_w[j - NX] };
                let scale = w.abs().dot(&jv.abs()).max(f64::MIN_POSITIVE);
                let rel = (forward - adjoint).abs() / scale;
                worst = worst.max(rel);
                assert!(rel <= 1e-12, "{name}, direction {j}: {forward} vs {adjoint}");
            }
        }
    }
    println!("max |wᵀ(J e_j) − (wᵀJ)_j| / (|w|ᵀ|J e_j|): {worst:.2e}");
}

#[test]
fn output_jacobian_matches_central_differences() {
    let mut worst = 0.0f64;
    for (name, ode) in odes() {
        for (x, _) in random_points(&ode, 30, 31) {
            let c = ode.output_jacobian(&x);
            let mut fd = c;
            for j in 0..NX {
                let h = step_for(x[j]) / 2.0;
                let (mut xp, mut xm) = (x, x);
                xp[j] += h;
                xm[j] -= h;
                fd.set_column(j, &((ode.outputs(&xp) - ode.outputs(&xm)) / (2.0 * h)));
            }
            // Row by row, relative to the row's largest entry (the rows mix m, rad, J).
            for i in 0..NY {
                let scale = c.row(i).amax();
                let err = (fd.row(i) - c.row(i)).amax();
                if scale == 0.0 {
                    assert!(err <= 1e-9, "{name}, output {i}");
                    continue;
                }
                worst = worst.max(err / scale);
                assert!(err <= 1e-6 * scale, "{name}, output {i}: {fd} vs {c}");
            }
        }
    }
    println!("max relative error of the output Jacobian against central differences: {worst:.2e}");
}

#[test]
fn output_adjoint_is_the_transpose_of_the_output_directional_derivative() {
    let ode = PlantOde::new(&Parameters::table_b1(Robot::Two));
    let mut rng = Uniform(41);
    for (x, _) in random_points(&ode, 20, 43) {
        let dx = State::from_fn(|_, _| rng.next(-1.0, 1.0));
        let w = fmu_plant::ode::Outputs::from_fn(|_, _| rng.next(-1.0, 1.0));
        let forward = w.dot(&ode.output_directional(&x, &dx));
        let adjoint = ode.output_adjoint(&x, &w).dot(&dx);
        let c = ode.output_jacobian(&x);
        let scale = w.abs().dot(&(c.abs() * dx.abs()));
        assert!((forward - adjoint).abs() <= 1e-13 * scale, "{forward} vs {adjoint}");
    }
}

#[test]
fn outputs_equal_the_plant_getters_bit_for_bit() {
    for robot in [1, 2] {
        let mut plant = initialized(robot);
        for i in 0..4 {
            plant.set_real(VR_TAU + i, [5.0, 1.0, -3.0, 2.0][i as usize]).unwrap();
        }
        for n in 0..10 {
            plant.do_step(f64::from(n) * 5e-4, 5e-4, &mut NoLog).unwrap();
        }
        let y = PlantOde::of(&plant).outputs(plant.state());
        let vrs: Vec<u32> = (0..4)
            .map(|i| VR_Q + i)
            .chain((0..4).map(|i| VR_QD + i))
            .chain((0..4).map(|i| VR_X_C + i))
            .chain([VR_MIN_EIG_M, VR_ENERGY, VR_KINETIC_ENERGY])
            .collect();
        for (k, vr) in vrs.iter().enumerate() {
            assert_eq!(y[k].to_bits(), plant.get_real(*vr).to_bits(), "output {k}");
        }
    }
}

#[test]
fn the_event_indicator_is_positive_exactly_where_the_co_simulation_accepts_the_state() {
    let mut refused = 0;
    for robot in [Robot::One, Robot::Two] {
        // Zero armature: M(q) is indefinite in much of the workspace.
        let ode = PlantOde::new(&Parameters::published(robot));
        let mut rng = Uniform(99);
        for _ in 0..2000 {
            let x = State::from_fn(
                |i, _| if i < 4 { rng.next(-3.0, 3.0) } else { rng.next(-1.0, 1.0) },
            );
            let tau = Vec4::zeros();
            let z = ode.event_indicators(&x).unwrap()[0];
            match ode.derivatives(&x, &tau) {
                Ok(_) => {
                    assert!(z > 0.0, "{x}: {z}");
                    assert!(ode.leaves_valid_model(&x).is_none());
                }
                Err(e) => {
                    refused += 1;
                    assert!(z <= 0.0, "{x}: {z}");
                    assert!(
                        matches!(e, EvalError::Refused(OdeError::NotPositiveDefinite { .. })),
                        "{e}"
                    );
                    let message = ode.leaves_valid_model(&x).unwrap().to_string();
                    assert_eq!(message, e.to_string());
                    assert!(message.contains("not positive definite"), "{message}");
                }
            }
        }
    }
    assert!(refused > 100, "the sample reached the invalid region ({refused} states)");
}

#[test]
fn a_pivot_margin_ends_the_valid_model_before_the_mass_matrix_is_singular() {
    let ode = PlantOde::new(&Parameters::table_b1(Robot::One));
    let x = State::from_fn(|i, _| if i < 4 { DEFAULT_Q0[i] } else { 0.0 });
    let z = ode.event_indicators(&x).unwrap()[0];
    assert!(z > 0.0 && ode.leaves_valid_model(&x).is_none());
    let tight = ode.with_pivot_margin(2.0 * z);
    assert!((tight.event_indicators(&x).unwrap()[0] + z).abs() <= 1e-12 * z);
    let refusal = tight.leaves_valid_model(&x).unwrap();
    assert!(matches!(refusal, EvalError::PivotMargin { .. }), "{refusal}");
}

#[test]
fn the_event_indicator_changes_continuously_up_to_the_loss_of_positive_definiteness() {
    // Along a line in q4 from a valid to an invalid configuration (zero armature, robot 2):
    // the indicator falls to zero without a jump where the refusal starts.
    let ode = PlantOde::new(&Parameters::published(Robot::Two));
    let at = |s: f64| {
        let mut x = State::zeros();
        x[2] = -0.2 + s;
        x[3] = -1.2;
        x
    };
    let (mut lo, mut hi) = (0.0, 0.0);
    let valid = |s: f64| ode.event_indicators(&at(s)).unwrap()[0] > 0.0;
    let mut s = 0.0;
    while valid(s) == valid(0.0) && s < 6.3 {
        lo = s;
        s += 0.01;
        hi = s;
    }
    assert!(valid(lo) != valid(hi), "the line crosses the boundary");
    for _ in 0..60 {
        let mid = 0.5 * (lo + hi);
        if valid(mid) == valid(lo) { lo = mid } else { hi = mid }
    }
    let z = |s: f64| ode.event_indicators(&at(s)).unwrap()[0];
    assert!(z(lo).abs() < 1e-9 && z(hi).abs() < 1e-9, "{} {}", z(lo), z(hi));
}

#[test]
fn non_finite_values_are_errors_naming_the_joint() {
    let ode = PlantOde::new(&Parameters::table_b1(Robot::One));
    let x0 = State::from_fn(|i, _| if i < 4 { DEFAULT_Q0[i] } else { 0.0 });
    let mut x = x0;
    x[6] = f64::NAN;
    let e = ode.derivatives(&x, &Vec4::zeros()).unwrap_err();
    assert_eq!(e.to_string(), "the velocity of joint q4 is NaN: the model needs finite values");
    assert_eq!(ode.event_indicators(&x).unwrap_err().to_string(), e.to_string());
    assert!(ode.jacobian(&x, &Vec4::zeros()).is_err());
    assert!(ode.adjoint(&x, &Vec4::zeros(), &State::zeros()).is_err());
    let mut x = x0;
    x[1] = f64::INFINITY;
    let e = ode.derivatives(&x, &Vec4::zeros()).unwrap_err();
    assert!(matches!(e, EvalError::NonFiniteValue { what: "position", joint: "q2", .. }), "{e}");
    let tau = Vec4::new(0.0, 0.0, 0.0, f64::NEG_INFINITY);
    let e = ode.directional(&x0, &tau, &State::zeros(), &Vec4::zeros()).unwrap_err();
    assert!(matches!(e, EvalError::NonFiniteValue { what: "torque", joint: "q5", .. }), "{e}");
    // Finite inputs whose accelerations overflow.
    let e = ode.derivatives(&x0, &Vec4::new(0.0, f64::MAX, -f64::MAX, f64::MAX)).unwrap_err();
    assert!(matches!(e, EvalError::NonFiniteValue { what: "acceleration", .. }), "{e}");
    // A direction that is not finite.
    let dx = State::from_fn(|i, _| if i == 5 { f64::INFINITY } else { 0.0 });
    let e = ode.directional(&x0, &Vec4::zeros(), &dx, &Vec4::zeros()).unwrap_err();
    assert!(
        matches!(e, EvalError::NonFiniteValue { what: "derivative of the acceleration", .. }),
        "{e}"
    );
}
