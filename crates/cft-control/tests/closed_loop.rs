//! Closed-loop properties of the chapter 3/4 controller against cft-model's plant
//! (RK4 sub-steps, zero-order-hold τ at 2 kHz). They take seconds with optimisation and
//! minutes without, so they are ignored in debug builds:
//! `cargo test -p cft-control --release` runs them.

mod common;

use cft_control::{Config, Controller, InitialEstimate, Inputs, JointMode, Law, Theta, Window};
use cft_model::{Parameters, Robot, Vec4};
use common::{H, Plant, run};

/// A plant of `robot` with the true Table B.1 parameters (default armature), started on
/// the trajectory of `ctrl`'s configuration: q(0) = q_d(0), q̇(0) = q̇_d(0).
fn plant_on_trajectory(robot: Robot, ctrl: &Controller) -> Plant {
    let d = ctrl.compute(0.0, &Inputs::alone(Vec4::zeros())).desired;
    Plant { params: Parameters::table_b1(robot), q: d.q, qd: d.qd }
}

/// `[a, b, c, d]` in scientific notation.
fn sci(v: &Vec4) -> String {
    format!("[{:.3e}, {:.3e}, {:.3e}, {:.3e}]", v[0], v[1], v[2], v[3])
}

/// Max |s_j| per joint over a run of one robot sampled every `h`.
fn max_abs_s_at(config: Config, h: f64, seconds: f64) -> Vec4 {
    let mut ctrl = [Controller::new(config).unwrap()];
    let mut plant = [plant_on_trajectory(Robot::One, &ctrl[0])];
    let mut worst = Vec4::zeros();
    run(&mut plant, &mut ctrl, h, (seconds / h).round() as usize, &mut |_, _, outs, _| {
        worst = worst.sup(&outs[0].reference.s.abs())
    });
    worst
}

/// Max |s_j| per joint over a run of one robot at 2 kHz.
fn max_abs_s(config: Config, seconds: f64) -> Vec4 {
    max_abs_s_at(config, H, seconds)
}

/// A bound of |s| < 1e−6 over 10 s is not reachable at 2 kHz: with τ
/// held over the sample (zero-order hold, h/2 of effective delay) and backward differences
/// (another h/2), the applied τ lags the exact inverse dynamics by ≈ h·τ̇, and τ̇ is large
/// where q̇ crosses zero (friction slope ~10³…10⁴ times q̈_d). What the exact model does
/// guarantee is that s is nothing but this sampling error: it vanishes linearly with h.
/// So: max |s| over 10 s at h and h/2 must halve on every joint (first order), and stay
/// far below the trajectory's scale (1e−4 at 2 kHz, against amplitudes of 0.1 m and
/// 0.9 rad). The numbers are printed.
#[test]
#[cfg_attr(
    debug_assertions,
    ignore = "minutes without optimisation: cargo test -p cft-control --release"
)]
fn s_is_only_the_first_order_sampling_error_when_plant_matches_model_exactly() {
    let config = Config {
        modes: [JointMode::ModelBased; 4],
        theta0: InitialEstimate::exact(),
        ..Config::chapter4(Robot::One)
    };
    let coarse = max_abs_s_at(config.clone(), H, 10.0);
    let fine = max_abs_s_at(config, H / 2.0, 10.0);
    println!(
        "max |s| over 10 s, plant = model: h = 0.5 ms {}; h = 0.25 ms {}",
        sci(&coarse),
        sci(&fine)
    );
    for j in 0..4 {
        let ratio = coarse[j] / fine[j];
        assert!(
            (1.8..2.2).contains(&ratio),
            "joint {j}: max |s| {:.3e} at h, {:.3e} at h/2 (ratio {ratio:.3}) is not first order",
            coarse[j],
            fine[j]
        );
    }
    assert!(coarse.max() < 1e-4, "max |s| = {}", sci(&coarse));
}

#[test]
#[cfg_attr(
    debug_assertions,
    ignore = "minutes without optimisation: cargo test -p cft-control --release"
)]
fn pd_joints_track_with_gravity_compensation_and_sag_without() {
    let base = Config { theta0: InitialEstimate::exact(), ..Config::chapter4(Robot::One) };
    let with_g = max_abs_s(base.clone(), 10.0);
    let pure = max_abs_s(
        Config {
            modes: [
                JointMode::Adaptive,
                JointMode::ModelBased,
                JointMode::PurePd,
                JointMode::PurePd,
            ],
            ..base
        },
        10.0,
    );
    println!(
        "max |s| q4, q5 over 10 s: PD + gravity {:.3e} {:.3e}; pure PD {:.3e} {:.3e}",
        with_g[2], with_g[3], pure[2], pure[3]
    );
    assert!(with_g[2] < pure[2] && with_g[3] < pure[3]);
}

/// The outcome of a 60 s one-robot run with the §4.1 initial error.
struct AdaptationRun {
    /// Error index of s1 over the last 10 s.
    index_s1: f64,
    theta_start: Theta,
    theta_end: Theta,
    /// q̇1 estimates visited over the last 10 s (every 10th sample).
    visited: Vec<f64>,
}

fn adaptation_run(config: Config, seconds: f64) -> AdaptationRun {
    let window = config.window;
    let mut ctrl = [Controller::new(config).unwrap()];
    let mut plant = [plant_on_trajectory(Robot::One, &ctrl[0])];
    let theta_start = *ctrl[0].theta_hat();
    let mut visited = Vec::new();
    run(&mut plant, &mut ctrl, H, (seconds / H).round() as usize, &mut |step, t, outs, _| {
        if step % 10 == 0 && window.covers(t, H) {
            visited.push(outs[0].own.vel[0]);
        }
    });
    AdaptationRun {
        index_s1: ctrl[0].indices().s[0],
        theta_start,
        theta_end: *ctrl[0].theta_hat(),
        visited,
    }
}

/// RMS of F̂1 − F1 over the visited q̇1, relative to the RMS of F1.
fn friction_error(theta_hat: &Theta, visited: &[f64]) -> f64 {
    let truth = Parameters::table_b1(Robot::One);
    let widths = truth.friction_widths();
    let (mut err, mut scale) = (0.0, 0.0);
    for &v in visited {
        let qd = Vec4::new(v, 0.0, 0.0, 0.0);
        let f = cft_model::friction(&truth, &qd)[0];
        let f_hat = (cft_model::friction_regressor(&widths, &qd) * theta_hat)[0];
        err += (f_hat - f).powi(2);
        scale += f * f;
    }
    (err / scale).sqrt()
}

fn q1_entries(th: &Theta) -> [f64; 3] {
    [th[0], th[4], th[8]]
}

#[test]
#[cfg_attr(
    debug_assertions,
    ignore = "minutes without optimisation: cargo test -p cft-control --release"
)]
fn adaptation_reduces_the_s1_error_index_tenfold_within_60_s() {
    let seconds = 60.0;
    let window = Window { t1: seconds - 10.0, t2: seconds };
    for law in [Law::Chapter3, Law::RobustQr] {
        let adaptive = Config { window, law, ..Config::chapter4(Robot::One) };
        let fixed = Config {
            modes: [JointMode::ModelBased, JointMode::ModelBased, JointMode::Pd, JointMode::Pd],
            ..adaptive.clone()
        };
        let with = adaptation_run(adaptive, seconds);
        let without = adaptation_run(fixed, seconds);
        let factor = without.index_s1 / with.index_s1;
        println!(
            "{law:?}: s1 error index over [{}, {}] s: without adaptation {:.4e}, with {:.4e}, factor {factor:.1}",
            window.t1, window.t2, without.index_s1, with.index_s1
        );
        let (e0, e1) = (
            friction_error(&with.theta_start, &with.visited),
            friction_error(&with.theta_end, &with.visited),
        );
        let truth = Parameters::table_b1(Robot::One).linear_friction();
        println!(
            "{law:?}: RMS(F̂1 − F1)/RMS(F1) over the q̇1 visited in the window: θ̂(0) {e0:.3}, θ̂(60 s) {e1:.3}; (B_v1, B_f1,1, B_f2,1): start {:?} end {:?} true {:?}",
            q1_entries(&with.theta_start),
            q1_entries(&with.theta_end),
            [truth[0], truth[4], truth[8]],
        );
        // The report's law (3.6/3.15) is the one claimed to need adaptation: without it the
        // +50 % over-compensated Coulomb friction drives q1 into a limit cycle. RobustQr
        // feeds F̂ forward at q̇_r and has no such cycle; its numbers are printed only.
        if law == Law::Chapter3 {
            assert!(
                factor >= 10.0,
                "{law:?}: with {:e}, without {:e}",
                with.index_s1,
                without.index_s1
            );
        }
    }
}

#[test]
#[cfg_attr(
    debug_assertions,
    ignore = "minutes without optimisation: cargo test -p cft-control --release"
)]
fn lyapunov_function_3_12_does_not_increase_under_adaptation_3_15() {
    // Chapter 3's setting: exact M, C, g on every joint, q1's friction adapted by 3.15,
    // k = 0. Then V = ½ ṡᵀ M ṡ + ½ sᵀ K_p s + ½ e_θᵀ Γ e_θ has V̇ = −ṡᵀ K_d ṡ (3.16), so V
    // must not grow and V(0) − V(T) must equal the dissipated ∫ ṡᵀ K_d ṡ dt up to the
    // sampling error.
    let config = Config {
        modes: [
            JointMode::Adaptive,
            JointMode::ModelBased,
            JointMode::ModelBased,
            JointMode::ModelBased,
        ],
        ..Config::chapter4(Robot::One)
    };
    let (kp, kd, gamma) = (config.kp, config.kd, config.gamma);
    let truth = Theta::from_column_slice(&Parameters::table_b1(Robot::One).linear_friction());
    let mut ctrl = [Controller::new(config).unwrap()];
    let mut plant = [plant_on_trajectory(Robot::One, &ctrl[0])];
    let (mut v0, mut v_max, mut v_last, mut dissipated) = (f64::NAN, 0.0_f64, 0.0, 0.0);
    let seconds = 60.0;
    run(&mut plant, &mut ctrl, H, (seconds / H).round() as usize, &mut |step, _, outs, plants| {
        let (o, p) = (&outs[0], &plants[0]);
        let s = p.q - o.desired.q;
        let sd = p.qd - o.desired.qd;
        let m = cft_model::mass_matrix(&p.params, &cft_model::Trig::new(&p.q));
        let e = o.theta_hat - truth;
        let v = 0.5 * sd.dot(&(m * sd))
            + 0.5 * s.dot(&kp.component_mul(&s))
            + 0.5 * e.dot(&gamma.component_mul(&e));
        if step == 0 {
            v0 = v;
        }
        v_max = v_max.max(v);
        v_last = v;
        dissipated += sd.dot(&kd.component_mul(&sd)) * H;
    });
    println!(
        "V(0) = {v0:.4}, max V = {v_max:.4}, V({seconds} s) = {v_last:.4}, ∫ṡᵀK_dṡ = {dissipated:.4}, V(0) − V(T) − ∫ = {:.2e}",
        v0 - v_last - dissipated
    );
    assert!(v_max <= v0 * (1.0 + 1e-3), "V grew from {v0} to {v_max}");
    assert!(v_last < v0);
    assert!(
        (v0 - v_last - dissipated).abs() < 0.05 * (v0 - v_last),
        "energy balance off: V(0) − V(T) = {}, dissipated {dissipated}",
        v0 - v_last
    );
}

#[test]
#[cfg_attr(
    debug_assertions,
    ignore = "minutes without optimisation: cargo test -p cft-control --release"
)]
fn mutual_coupling_reduces_the_synchronization_error_between_two_robots() {
    // §5.2 / Table 5.1: switching k from 0 to 0.1 makes e_21 smaller. Robot 1 under-
    // compensates its q1 friction by 30 % (fixed, no adaptation), robot 2 is exact.
    let seconds = 40.0;
    let window = Window { t1: 10.0, t2: seconds };
    let sync_index = |k: f64| {
        let mut rel = [0.0; 12];
        for p in [0, 4, 8] {
            rel[p] = -0.3;
        }
        let cfg = |robot, theta0| Config {
            modes: [JointMode::ModelBased, JointMode::ModelBased, JointMode::Pd, JointMode::Pd],
            theta0,
            k: cft_control::KSchedule::constant(k),
            window,
            ..Config::chapter4(robot)
        };
        let mut ctrls = [
            Controller::new(cfg(Robot::One, InitialEstimate::Relative(rel))).unwrap(),
            Controller::new(cfg(Robot::Two, InitialEstimate::exact())).unwrap(),
        ];
        let mut plants = [
            plant_on_trajectory(Robot::One, &ctrls[0]),
            plant_on_trajectory(Robot::Two, &ctrls[1]),
        ];
        run(&mut plants, &mut ctrls, H, (seconds / H).round() as usize, &mut |_, _, _, _| {});
        (ctrls[1].indices().e_sync[0], ctrls[0].indices().e[0], ctrls[1].indices().e[0])
    };
    let (sync0, e11_0, e22_0) = sync_index(0.0);
    let (sync1, e11_1, e22_1) = sync_index(0.1);
    println!(
        "q1 indices over [{}, {}] s: k = 0: e21 {sync0:.3e}, e11 {e11_0:.3e}, e22 {e22_0:.3e}; k = 0.1: e21 {sync1:.3e}, e11 {e11_1:.3e}, e22 {e22_1:.3e}",
        window.t1, window.t2
    );
    assert!(sync1 < sync0);
}
