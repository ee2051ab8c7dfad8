//! A closed-loop test bench: plants simulated with cft-model's forward dynamics and RK4
//! sub-steps inside each controller sample, τ held over the sample (zero-order hold).

#![allow(dead_code)]

use cft_control::{Controller, Inputs, Outputs};
use cft_model::{Parameters, Vec4};

/// The controller sample period of the report (2 kHz).
pub const H: f64 = 0.5e-3;

/// RK4 sub-steps per controller sample.
pub const SUBSTEPS: usize = 4;

/// One robot's true dynamics.
#[derive(Debug, Clone)]
pub struct Plant {
    pub params: Parameters,
    pub q: Vec4,
    pub qd: Vec4,
}

impl Plant {
    fn accel(&self, q: &Vec4, qd: &Vec4, tau: &Vec4) -> Vec4 {
        cft_model::forward_dynamics(&self.params, q, qd, tau)
            .expect("the mass matrix stays positive definite along the test runs")
    }

    /// Advance the plant by `h` with τ held constant (RK4, `SUBSTEPS` sub-steps).
    pub fn advance(&mut self, tau: &Vec4, h: f64) {
        let dt = h / SUBSTEPS as f64;
        for _ in 0..SUBSTEPS {
            let (q, v) = (self.q, self.qd);
            let a1 = self.accel(&q, &v, tau);
            let (q2, v2) = (q + v * (dt / 2.0), v + a1 * (dt / 2.0));
            let a2 = self.accel(&q2, &v2, tau);
            let (q3, v3) = (q + v2 * (dt / 2.0), v + a2 * (dt / 2.0));
            let a3 = self.accel(&q3, &v3, tau);
            let (q4, v4) = (q + v3 * dt, v + a3 * dt);
            let a4 = self.accel(&q4, &v4, tau);
            self.q = q + (v + v2 * 2.0 + v3 * 2.0 + v4) * (dt / 6.0);
            self.qd = v + (a1 + a2 * 2.0 + a3 * 2.0 + a4) * (dt / 6.0);
        }
    }
}

/// What a run records at every sample.
pub type Observer<'a> = dyn FnMut(usize, f64, &[Outputs], &[Plant]) + 'a;

/// Run robots `plants` with controllers `ctrls` (all-to-all neighbours, so `Mutual` is the
/// report's scheme and a leader–follower pair sees each other) for `n` samples of `h`,
/// calling `observe` with the outputs of every robot and the plant states at every sample
/// (both at t_n, before τ_n is applied).
pub fn run(
    plants: &mut [Plant],
    ctrls: &mut [Controller],
    h: f64,
    n: usize,
    observe: &mut Observer<'_>,
) {
    assert_eq!(plants.len(), ctrls.len());
    let m = plants.len();
    let mut outs: Vec<Outputs> = Vec::with_capacity(m);
    for step in 0..n {
        let t = step as f64 * h;
        outs.clear();
        let qs: Vec<Vec4> = plants.iter().map(|p| p.q).collect();
        let total: Vec4 = qs.iter().sum();
        let mut inputs = Vec::with_capacity(m);
        for (i, ctrl) in ctrls.iter().enumerate() {
            let inp =
                Inputs { q: qs[i], neighbours_sum: total - qs[i], n_neighbours: (m - 1) as u32 };
            outs.push(ctrl.compute(t, &inp));
            inputs.push(inp);
        }
        observe(step, t, &outs, plants);
        for i in 0..m {
            ctrls[i].commit(t, h, &inputs[i], &outs[i]);
            plants[i].advance(&outs[i].tau, h);
        }
    }
}
