//! do_step and values_set allocate nothing: a counting global allocator, armed on this
//! thread only, sees no allocation over a run of the chapter 4 controller (eqs. 3.6, 3.15)
//! with changing inputs. Its own test binary, so no other test shares the allocator.

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;
use std::sync::atomic::{AtomicUsize, Ordering};

use cft_model::trajectory::SineTrajectory;
use fmi2_slave::{Experiment, InstanceContext, Model, NoLog};
use fmu_controller::ControllerModel;
use fmu_controller::interface::*;

struct Counting;

static ALLOCATIONS: AtomicUsize = AtomicUsize::new(0);

thread_local! {
    static ARMED: Cell<bool> = const { Cell::new(false) };
}

fn note() {
    if ARMED.try_with(Cell::get).unwrap_or(false) {
        ALLOCATIONS.fetch_add(1, Ordering::Relaxed);
    }
}

// SAFETY: every method forwards to the system allocator with the caller's arguments
// unchanged, so the GlobalAlloc contract holds exactly as it does for `System`; the
// counting touches only an atomic and a const-initialized thread-local Cell (no allocation).
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        note();
        // SAFETY: forwarded unchanged (see the impl's comment).
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        note();
        // SAFETY: forwarded unchanged; `ptr` came from `System` through this allocator.
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        note();
        // SAFETY: forwarded unchanged; `ptr` came from `System` through this allocator.
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

#[test]
fn do_step_and_values_set_do_not_allocate() {
    const H: f64 = 0.5e-3;
    let context = InstanceContext {
        instance_name: "alloc".into(),
        resource_dir: None,
    };
    let mut m = ControllerModel::instantiate(&context).unwrap();
    for p in [0, 4, 8] {
        m.set_real(VR_THETA_REL_ERROR + p, 0.5).unwrap();
    }
    m.set_real(VR_K, 0.1).unwrap();
    let experiment = Experiment {
        start_time: 0.0,
        stop_time: None,
        tolerance: None,
    };
    m.enter_initialization(&experiment, &mut NoLog).unwrap();
    m.exit_initialization(&mut NoLog).unwrap();
    let trajectory = SineTrajectory::table_4_1();
    // Precompute the inputs so that the armed loop does nothing but FMU calls.
    let inputs: Vec<[f64; 4]> = (0..2000)
        .map(|n| trajectory.joint(n as f64 * H).unwrap().q.into())
        .collect();
    let mut tau_sum = 0.0;
    ARMED.with(|a| a.set(true));
    for (n, q) in inputs.iter().enumerate() {
        for (i, &v) in q.iter().enumerate() {
            m.set_real(VR_Q + i as u32, v + 1e-3).unwrap();
            m.set_real(VR_Q_OTHER + i as u32, v - 1e-3).unwrap();
        }
        m.values_set().unwrap();
        tau_sum += m.get_real(VR_TAU);
        m.do_step(n as f64 * H, H, &mut NoLog).unwrap();
    }
    ARMED.with(|a| a.set(false));
    assert!(tau_sum.is_finite());
    assert_eq!(
        ALLOCATIONS.load(Ordering::Relaxed),
        0,
        "allocations in values_set/do_step"
    );
}
