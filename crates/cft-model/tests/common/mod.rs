//! Shared test helpers: a small deterministic RNG, random states, a fixed-step RK4 integrator.
#![allow(dead_code)] // every test binary uses a different subset

use cft_model::{DynamicsError, Parameters, Vec4, forward_dynamics};

/// xorshift64* — deterministic, good enough for sampling test states.
pub struct Rng(u64);

impl Rng {
    pub fn new(seed: u64) -> Self {
        Rng(seed.wrapping_mul(0x9E37_79B9_7F4A_7C15) | 1)
    }

    pub fn next_u64(&mut self) -> u64 {
        let mut x = self.0;
        x ^= x >> 12;
        x ^= x << 25;
        x ^= x >> 27;
        self.0 = x;
        x.wrapping_mul(0x2545_F491_4F6C_DD1D)
    }

    /// Uniform in [0, 1).
    pub fn unit(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 / (1u64 << 53) as f64
    }

    /// Uniform in [lo, hi).
    pub fn uniform(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.unit()
    }

    /// A vector with each component uniform in [−r_i, r_i).
    pub fn vec4(&mut self, r: [f64; 4]) -> Vec4 {
        Vec4::new(
            self.uniform(-r[0], r[0]),
            self.uniform(-r[1], r[1]),
            self.uniform(-r[2], r[2]),
            self.uniform(-r[3], r[3]),
        )
    }
}

/// Both robots' published parameters with random θ1..θ12 multipliers, so that identities are
/// not tested at one parameter set only.
pub fn random_inertial_parameters(rng: &mut Rng) -> Parameters {
    let mut p = Parameters::published(if rng.unit() < 0.5 {
        cft_model::Robot::One
    } else {
        cft_model::Robot::Two
    });
    for th in p.theta.iter_mut().take(12) {
        *th *= rng.uniform(0.5, 1.5);
    }
    p
}

/// Parameters with all friction removed (θ13..θ24 = 0, so f ≡ 0).
pub fn without_friction(mut p: Parameters) -> Parameters {
    p.set_linear_friction(&[0.0; 12]);
    p
}

/// One classical RK4 step of q̈ = forward_dynamics(q, q̇, τ(q, q̇)).
pub fn rk4_step(
    p: &Parameters,
    q: &Vec4,
    qd: &Vec4,
    h: f64,
    tau: &dyn Fn(&Vec4, &Vec4) -> Vec4,
) -> Result<(Vec4, Vec4), DynamicsError> {
    let acc = |q: &Vec4, qd: &Vec4| forward_dynamics(p, q, qd, &tau(q, qd));
    let k1q = *qd;
    let k1v = acc(q, qd)?;
    let k2q = qd + k1v * (0.5 * h);
    let k2v = acc(&(q + k1q * (0.5 * h)), &k2q)?;
    let k3q = qd + k2v * (0.5 * h);
    let k3v = acc(&(q + k2q * (0.5 * h)), &k3q)?;
    let k4q = qd + k3v * h;
    let k4v = acc(&(q + k3q * h), &k4q)?;
    Ok((
        q + (k1q + k2q * 2.0 + k3q * 2.0 + k4q) * (h / 6.0),
        qd + (k1v + k2v * 2.0 + k3v * 2.0 + k4v) * (h / 6.0),
    ))
}

/// Central finite difference of a vector function along `dir`.
pub fn central_difference(f: &dyn Fn(&Vec4) -> Vec4, q: &Vec4, dir: &Vec4, h: f64) -> Vec4 {
    (f(&(q + dir * h)) - f(&(q - dir * h))) / (2.0 * h)
}
