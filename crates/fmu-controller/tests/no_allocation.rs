//! do_step and values_set allocate nothing, nor do the sampled controller's setters and
//! time events: a counting global allocator, armed on this thread only, sees no allocation
//! over a run of the chapter 4 controller (eqs. 3.6, 3.15) with changing inputs. Its own
//! test binary, so no other test shares the allocator.

use cft_model::trajectory::SineTrajectory;
use fmi_runtime::{Experiment, InstanceContext, Model, NoLog};
use fmu_controller::interface::*;
use fmu_controller::{ControllerModel, Sampled};

#[global_allocator]
static GLOBAL: alloc_count::Counting = alloc_count::Counting;

#[test]
fn do_step_and_values_set_do_not_allocate() {
    const H: f64 = 0.5e-3;
    let context = InstanceContext { instance_name: "alloc".into(), resource_dir: None };
    let mut m = ControllerModel::instantiate(&context).unwrap();
    for p in [0, 4, 8] {
        m.set_real(VR_THETA_REL_ERROR + p, 0.5).unwrap();
    }
    m.set_real(VR_K, 0.1).unwrap();
    let experiment = Experiment { start_time: 0.0, stop_time: None, tolerance: None };
    m.enter_initialization(&experiment, &mut NoLog).unwrap();
    m.exit_initialization(&mut NoLog).unwrap();
    let trajectory = SineTrajectory::table_4_1();
    // Precompute the inputs so that the armed loop does nothing but FMU calls.
    let inputs: Vec<[f64; 4]> =
        (0..2000).map(|n| trajectory.joint(n as f64 * H).unwrap().q.into()).collect();
    let mut tau_sum = 0.0;
    let ((), allocations) = alloc_count::allocations_in(|| {
        for (n, q) in inputs.iter().enumerate() {
            for (i, &v) in q.iter().enumerate() {
                m.set_real(VR_Q + i as u32, v + 1e-3).unwrap();
                m.set_real(VR_Q_OTHER + i as u32, v - 1e-3).unwrap();
            }
            m.values_set().unwrap();
            tau_sum += m.get_real(VR_TAU);
            m.do_step(n as f64 * H, H, &mut NoLog).unwrap();
        }
    });
    assert!(tau_sum.is_finite());
    assert_eq!(allocations, 0, "allocations in values_set/do_step");
}

#[test]
fn the_sampled_controllers_setters_and_time_events_do_not_allocate() {
    const H: f64 = 0.5e-3;
    let mut s = Sampled::new().unwrap();
    for p in [0, 4, 8] {
        s.set_real(VR_THETA_REL_ERROR + p, 0.5).unwrap();
    }
    s.set_real(VR_K, 0.1).unwrap();
    s.values_set().unwrap();
    let experiment = Experiment { start_time: 0.0, stop_time: None, tolerance: None };
    s.enter_initialization(&experiment, &mut NoLog).unwrap();
    let mut next = s.exit_initialization(&mut NoLog).unwrap();
    let trajectory = SineTrajectory::table_4_1();
    let inputs: Vec<[f64; 4]> =
        (1..2000).map(|n| trajectory.joint(n as f64 * H).unwrap().q.into()).collect();
    let mut tau_sum = 0.0;
    let ((), allocations) = alloc_count::allocations_in(|| {
        for q in &inputs {
            for (i, &v) in q.iter().enumerate() {
                s.set_real(VR_Q + i as u32, v + 1e-3).unwrap();
                s.set_real(VR_Q_OTHER + i as u32, v - 1e-3).unwrap();
            }
            s.values_set().unwrap();
            next = s.time_event(next, &mut NoLog).unwrap();
            tau_sum += s.model().get_real(VR_TAU);
        }
    });
    assert!(tau_sum.is_finite() && tau_sum != 0.0);
    assert_eq!(allocations, 0, "allocations in the sampled setters/time_event");
}
