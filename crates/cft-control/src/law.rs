//! The control laws: eq. 3.6 (chapter 3) and the noise-robust variants of §5.1
//! (eqs. 5.6, 5.8, 5.10), with per-joint modes that express the chapter-4 set-up.
//!
//! All laws share the form
//!
//! ```text
//! τ = M(q) a + C(q, v) v' + g(q) + W(v_f)·θ̂ − K_d ṡ − K_p s
//! ```
//!
//! with M, C, g from `cft-model` for the controller's parameters (assumed exact, §3.3),
//! W the friction regressor of eq. 3.11 with the robot's widths θ25..θ32, and
//! (a, v, v', v_f, adaptation error) chosen by [`Law`]:
//!
//! | law | a | C(q, v)·v' | F̂ and W at | adaptation error |
//! |---|---|---|---|---|
//! | `Chapter3` (3.6, 3.15) | q̈_r | C(q, q̇)·q̇_r | q̇ | ṡ |
//! | `RobustQr` (5.5–5.7) | q̈_r | C(q, q̇_r)·q̇_r | q̇_r | ż = ṡ + Λ s |
//! | `RobustQd` (5.8) | q̈_r | C(q, q̇_d)·q̇_d | q̇_d | ż |
//! | `RobustQddD` (5.10, 5.11) | q̈_d | C(q, q̇_r)·q̇_r | q̇_r | ż |
//! | `RobustQdQddD` (5.8 with 5.10) | q̈_d | C(q, q̇_d)·q̇_d | q̇_d | ż |
//!
//! Here q̇ is the estimated own velocity and q̇_r, q̈_r the reference of eq. 3.2; the
//! adaptation itself is in [`crate::adaptation`]. 5.8 states only the torque; its adaptation
//! is taken as 5.7 with W(q̇_d), the noise-free choice the section argues for.
//!
//! Per-joint modes ([`JointMode`]); row j of τ is
//! - `Adaptive`: the full row above; θ̂ of joint j evolves (3.15/5.7/5.11).
//! - `ModelBased`: the same row with θ̂ of joint j frozen at its initial value (chapter 4's
//!   q2: "a model feedback controller ... assumed to be exact", i.e. θ̂(0) = θ).
//! - `Pd`: τ_j = g_j(q) − K_d,j ṡ_j − K_p,j s_j, PD with gravity compensation. This is what
//!   "a PD controller controls the q4 and q5 directions" (ch. 4) is taken to mean: q4 and
//!   q5 carry the arm's weight, and with the eq. 4.3 gain K_p = 12000 a pure PD would sit
//!   at a static offset g_j/K_p,j from the trajectory, while with gravity compensation
//!   s = 0 is the equilibrium of the regulation problem (Takegaki–Arimoto) and only the
//!   inertia and friction terms act as disturbances. The test
//!   `pd_joints_track_with_gravity_compensation_and_sag_without` shows the difference on the
//!   Table 4.1 path with the eq. 4.3/4.4 gains (its figures: docs/reproduction.md, "PD with
//!   gravity compensation").
//! - `PurePd`: τ_j = −K_d,j ṡ_j − K_p,j s_j (for comparison).
//!
//! Coupling through the model rows: the vector M a + C v' is formed with all four joints'
//! a and v' (the references of PD joints included, they are known signals), and then the
//! rows of PD joints are dropped. So an adaptive or model-based joint keeps the exact
//! inertial coupling to the PD joints' reference motion, and a PD joint receives no model
//! feed-forward at all (no inertia, Coriolis or friction term; only gravity for `Pd`).

use cft_model::{Dynamics, Regressor, Trig, Vec4};

use crate::reference::{Desired, Reference};

/// Which control law (chapter 3 or one of the noise-robust variants of §5.1).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Law {
    /// Eq. 3.6 with adaptation 3.15.
    #[default]
    Chapter3,
    /// Eqs. 5.6 and 5.7: q̇_r in C, F̂ and W; adaptation with ż = ṡ + Λ s (5.5).
    RobustQr,
    /// Eq. 5.8: q̇_d in C, F̂ and W; adaptation with ż.
    RobustQd,
    /// Eqs. 5.10 and 5.11: q̈_d instead of q̈_r, q̇_r in C, F̂ and W; adaptation with ż.
    RobustQddD,
    /// Eq. 5.8 combined with 5.10: q̈_d, and q̇_d in C, F̂ and W; adaptation with ż.
    RobustQdQddD,
}

/// How joint j is controlled (see the module documentation).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum JointMode {
    /// Full model row, θ̂_j adapted.
    Adaptive,
    /// Full model row, θ̂_j frozen at its initial value.
    ModelBased,
    /// PD with gravity compensation: τ_j = g_j − K_d ṡ_j − K_p s_j.
    Pd,
    /// Pure PD: τ_j = −K_d ṡ_j − K_p s_j.
    PurePd,
}

impl JointMode {
    /// Does the joint's row use the model (inertia, Coriolis, friction)?
    pub fn uses_model(self) -> bool {
        matches!(self, Self::Adaptive | Self::ModelBased)
    }
}

/// The signals a law substitutes into the common form (see the table in the module doc).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LawSignals {
    /// The acceleration multiplying M: q̈_r or q̈_d.
    pub acc: Vec4,
    /// The velocity in C's argument.
    pub c_arg: Vec4,
    /// The velocity C multiplies.
    pub c_vec: Vec4,
    /// The velocity of F̂ and W.
    pub friction_vel: Vec4,
    /// Adapt with ż = ṡ + Λ s (true) or with ṡ (false).
    pub adapt_with_z: bool,
}

impl Law {
    /// The signals of this law, from the estimated own velocity `qd`, the reference and
    /// the desired trajectory.
    pub fn signals(self, qd: &Vec4, r: &Reference, d: &Desired) -> LawSignals {
        let (acc, c_arg, c_vec, friction_vel, adapt_with_z) = match self {
            Law::Chapter3 => (r.qdd, *qd, r.qd, *qd, false),
            Law::RobustQr => (r.qdd, r.qd, r.qd, r.qd, true),
            Law::RobustQd => (r.qdd, d.qd, d.qd, d.qd, true),
            Law::RobustQddD => (d.qdd, r.qd, r.qd, r.qd, true),
            Law::RobustQdQddD => (d.qdd, d.qd, d.qd, d.qd, true),
        };
        LawSignals { acc, c_arg, c_vec, friction_vel, adapt_with_z }
    }
}

/// τ and its parts at one sample.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Torque {
    /// The applied τ.
    pub tau: Vec4,
    /// M a + C v' as applied (zero in the rows of PD joints).
    pub feedforward: Vec4,
    /// g(q) as applied (zero in the rows of `PurePd` joints).
    pub gravity: Vec4,
    /// F̂ = W θ̂ as applied (zero in the rows of PD joints).
    pub friction_hat: Vec4,
    /// The regressor W(v_f) (eq. 3.11), all rows.
    pub regressor: Regressor,
}

/// The gains of the feedback part.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Gains {
    /// diag(K_p).
    pub kp: Vec4,
    /// diag(K_d).
    pub kd: Vec4,
}

/// Evaluate the law at measured position `q`.
pub fn torque(
    model: &Dynamics,
    modes: &[JointMode; 4],
    gains: &Gains,
    q: &Vec4,
    signals: &LawSignals,
    r: &Reference,
    theta_hat: &nalgebra::SVector<f64, 12>,
) -> Torque {
    let trig = Trig::new(q);
    // M(q) a + C(q, c_arg) c_vec and g(q) from one evaluation of the inertia series.
    let (ff_all, g) = model.inverse_terms(&trig, &signals.c_arg, &signals.acc, &signals.c_vec);
    let w = model.friction_regressor(&signals.friction_vel);
    let f_all = w * theta_hat;
    let mut out = Torque {
        tau: Vec4::zeros(),
        feedforward: Vec4::zeros(),
        gravity: Vec4::zeros(),
        friction_hat: Vec4::zeros(),
        regressor: w,
    };
    for j in 0..4 {
        let mode = modes[j];
        if mode.uses_model() {
            out.feedforward[j] = ff_all[j];
            out.friction_hat[j] = f_all[j];
        }
        if mode != JointMode::PurePd {
            out.gravity[j] = g[j];
        }
        out.tau[j] = out.feedforward[j] + out.gravity[j] + out.friction_hat[j]
            - gains.kd[j] * r.sd[j]
            - gains.kp[j] * r.s[j];
    }
    out
}
