//! do_step allocates nothing: a counting global allocator, armed on this thread only, sees
//! no allocation over a closed-loop run (PD with gravity compensation, eqs. 4.3/4.4), with
//! the encoder noise on. Its own test binary, so no other test shares the allocator.

use cft_model::Vec4;
use fmi_runtime::{Experiment, InstanceContext, Model, NoLog};
use fmu_plant::PlantModel;
use fmu_plant::interface::*;

#[global_allocator]
static GLOBAL: alloc_count::Counting = alloc_count::Counting;

#[test]
fn do_step_does_not_allocate() {
    let context = InstanceContext { instance_name: "alloc".into(), resource_dir: None };
    let mut p = PlantModel::instantiate(&context).unwrap();
    for j in 0..4 {
        p.set_real(VR_NOISE_STD + j, 1e-4).unwrap();
    }
    let experiment = Experiment { start_time: 0.0, stop_time: None, tolerance: None };
    p.enter_initialization(&experiment, &mut NoLog).unwrap();
    p.exit_initialization(&mut NoLog).unwrap();
    let kp = Vec4::new(1000.0, 1000.0, 12000.0, 12000.0);
    let kd = Vec4::new(60.0, 30.0, 300.0, 300.0);
    let q_ref = Vec4::from(DEFAULT_Q0) + Vec4::new(0.01, 0.02, 0.02, -0.02);
    let h = 0.5e-3;
    let mut evaluations = 0;

    let ((), allocations) = alloc_count::allocations_in(|| {
        for n in 0..400 {
            let q = Vec4::from_fn(|i, _| p.get_real(VR_Q + i as u32));
            let qd = Vec4::from_fn(|i, _| p.get_real(VR_QD + i as u32));
            let g = cft_model::gravity(p.parameters(), &cft_model::Trig::new(&q));
            let tau = g + kp.component_mul(&(q_ref - q)) - kd.component_mul(&qd);
            for i in 0..4 {
                p.set_real(VR_TAU + i as u32, tau[i]).unwrap();
            }
            p.do_step(n as f64 * h, h, &mut NoLog).unwrap();
            evaluations += p.get_integer(VR_RHS_EVALUATIONS);
            let _ = p.get_real(VR_MIN_EIG_M) + p.get_real(VR_ENERGY) + p.get_real(VR_Q_MEAS);
        }
    });

    let per_step = fmu_plant::interface::DEFAULT_INTEGRATOR.new_stages_per_step() as i32;
    assert!(evaluations >= 400 * per_step, "the loop really stepped");
    assert_eq!(allocations, 0);
}

#[test]
fn the_ode_interface_does_not_allocate() {
    use fmu_plant::State;
    use fmu_plant::ode::PlantOde;
    let ode = PlantOde::new(&cft_model::Parameters::table_b1(cft_model::Robot::Two));
    let x = State::from_fn(|i, _| if i < 4 { DEFAULT_Q0[i] } else { 0.1 * i as f64 - 0.5 });
    let tau = Vec4::new(5.0, -1.0, 2.0, 0.5);
    let w = State::from_fn(|i, _| i as f64);
    let (sum, allocations) = alloc_count::allocations_in(|| {
        let mut sum = 0.0;
        for _ in 0..100 {
            sum += ode.derivatives(&x, &tau).unwrap()[5];
            sum += ode.event_indicators(&x).unwrap()[0];
            sum += ode.directional(&x, &tau, &w, &tau).unwrap().1[6];
            sum += ode.jacobian(&x, &tau).unwrap().a[(5, 2)];
            sum += ode.adjoint(&x, &tau, &w).unwrap().0[3];
            sum += ode.outputs(&x)[13] + ode.output_jacobian(&x)[(12, 3)];
        }
        sum
    });
    assert!(sum.is_finite());
    assert_eq!(allocations, 0);
}
