//! Controller configuration: a plain struct with the report's presets.
//!
//! - [`Config::chapter4`] (and `Default` = `chapter4(Robot::One)`): the §4.1 simulation:
//!   K_p = diag(1000, 1000, 12000, 12000) (eq. 4.3), K_d = diag(60, 30, 300, 300)
//!   (eq. 4.4), Γ of eq. 4.5, law 3.6/3.15 ([`Law::Chapter3`]), modes (q1 Adaptive,
//!   q2 ModelBased, q4 Pd, q5 Pd) (ch. 4 introduction), k = 0, θ̂(0) with +50 % error in
//!   B_v1, B_f1,1, B_f2,1 (§4.1), the Table 4.1 trajectory, backward differences (§4.1),
//!   mutual coupling. Use [`KSchedule::fig_4_1`] or [`KSchedule::section_4_2`] for the
//!   k of §4.1 / §4.2.
//! - [`Config::chapter5`]: the §5.3 experiment: K_p = diag(2000, 1000, 12000, 12000)
//!   (5.12), K_d = diag(10, 30, 300, 300) (5.13), Γ of 5.14/5.15 (= eq. 4.5), Λ = 5 for
//!   robot 1 and 2 for robot 2 on every joint (5.16), θ̂(0) = Table B.1 ("initially set as
//!   listed in appendix B"), k = 0 until 600 s then 0.1 (§5.3), same joint modes (only q1
//!   is adaptive, §6.1). Law: [`Law::RobustQddD`] (5.10/5.11). §5.3 says it uses "the
//!   developed adaptation mechanism (5.9)"; 5.9 is a closed-loop equation, not an
//!   adaptation law. The experiment sets Λ, so it adapts with ż (5.7 or 5.11), and §5.1
//!   concludes that the noise in q̈_r "disturb(s) the whole control law" so that "the only
//!   option is to replace q̈_r by q̈_d" (5.10); 5.10/5.11 is the last, final controller of
//!   §5.1, so it is the one taken. Velocities stay backward differences (§5.1: "obtained
//!   by differentiating the position measurements").
//! - [`Config::recommendation_6_2`]: chapter 4 with all four joints adaptive (§6.2).
//!
//! The controller's robot parameters `params` are the "exact" M, C, g of §3.3 and the
//! friction widths θ25..θ32; the true linear friction θ13..θ24 in them is the base of a
//! relative [`InitialEstimate`].

use cft_model::trajectory::SineTrajectory;
use cft_model::{Parameters, Robot, Vec4};
use thiserror::Error;

use crate::adaptation::{InitialEstimate, Theta, gamma_eq_4_5};
use crate::error_index::Window;
use crate::law::{JointMode, Law};
use crate::reference::Coupling;
use crate::schedule::KSchedule;
use crate::velocity::VelocityEstimator;

/// Points per period at which [`Config::validate`] evaluates the desired trajectory.
pub const TRAJECTORY_CHECK_POINTS: usize = 2000;

/// What the velocity and acceleration estimates are at the first sample (no history).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum FirstSample {
    /// The trajectory's q̇_d(t_0), q̈_d(t_0) (n times that for the neighbours' sum): a robot
    /// started on the trajectory sees no start-up transient.
    #[default]
    Trajectory,
    /// Zero.
    Zero,
}

/// The controller configuration.
#[derive(Debug, Clone, PartialEq)]
pub struct Config {
    /// Which robot (selects the Γ and Λ presets; informative otherwise).
    pub robot: Robot,
    /// The controller's model parameters (M, C, g, friction widths, base of θ̂(0)).
    pub params: Parameters,
    /// diag(K_p).
    pub kp: Vec4,
    /// diag(K_d).
    pub kd: Vec4,
    /// diag(Γ) (eq. 4.5); the adaptation rate is Γ⁻¹. All entries must be > 0.
    pub gamma: Theta,
    /// diag(Λ) of ż = ṡ + Λ s (5.5); used by the robust laws only.
    pub lambda: Vec4,
    /// The control law.
    pub law: Law,
    /// Mode of each joint q1, q2, q4, q5.
    pub modes: [JointMode; 4],
    /// The synchronization scheme.
    pub coupling: Coupling,
    /// The weight k(t).
    pub k: KSchedule,
    /// θ̂(0).
    pub theta0: InitialEstimate,
    /// How velocities and accelerations are estimated.
    pub estimator: VelocityEstimator,
    /// Estimates at the first sample.
    pub first_sample: FirstSample,
    /// The window of the error indices (eq. 4.7).
    pub window: Window,
    /// The desired trajectory q_d(t) (Table 4.1 in joint space, cft-model).
    pub trajectory: SineTrajectory,
}

/// Why a configuration was rejected.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum ConfigError {
    #[error("{name}[{index}] = {value} must be finite and >= 0")]
    NegativeOrNonFiniteGain { name: &'static str, index: usize, value: f64 },
    #[error("gamma[{index}] = {value} must be finite and > 0 (its inverse is the adaptation rate)")]
    NonPositiveGamma { index: usize, value: f64 },
    #[error("theta0[{index}] = {value} is not finite")]
    NonFiniteInitialEstimate { index: usize, value: f64 },
    #[error("{name} = {value} Hz must be finite and > 0")]
    NonPositiveFrequency { name: &'static str, value: f64 },
    #[error("error-index window [{t1}, {t2}] must have finite t1 < t2")]
    BadWindow { t1: f64, t2: f64 },
    #[error("the desired trajectory fails at t = {t}: {source}")]
    Trajectory { t: f64, source: cft_model::kinematics::KinematicsError },
}

impl Config {
    /// The chapter 4 simulation set-up for `robot` (see the module documentation).
    pub fn chapter4(robot: Robot) -> Self {
        Self {
            robot,
            params: Parameters::table_b1(robot),
            kp: Vec4::new(1000.0, 1000.0, 12000.0, 12000.0),
            kd: Vec4::new(60.0, 30.0, 300.0, 300.0),
            gamma: gamma_eq_4_5(robot),
            lambda: Vec4::repeat(lambda_eq_5_16(robot)),
            law: Law::Chapter3,
            modes: [JointMode::Adaptive, JointMode::ModelBased, JointMode::Pd, JointMode::Pd],
            coupling: Coupling::Mutual,
            k: KSchedule::constant(0.0),
            theta0: InitialEstimate::section_4_1(),
            estimator: VelocityEstimator::BackwardDifference,
            first_sample: FirstSample::Trajectory,
            window: Window::default(),
            trajectory: SineTrajectory::table_4_1(),
        }
    }

    /// The §5.3 experiment set-up for `robot` (see the module documentation).
    pub fn chapter5(robot: Robot) -> Self {
        Self {
            kp: Vec4::new(2000.0, 1000.0, 12000.0, 12000.0),
            kd: Vec4::new(10.0, 30.0, 300.0, 300.0),
            law: Law::RobustQddD,
            k: KSchedule::section_5_3(),
            theta0: InitialEstimate::exact(),
            ..Self::chapter4(robot)
        }
    }

    /// Chapter 4 with all four joints adaptive (recommendation 6.2).
    pub fn recommendation_6_2(robot: Robot) -> Self {
        Self { modes: [JointMode::Adaptive; 4], ..Self::chapter4(robot) }
    }

    /// The initial estimate θ̂(0) this configuration resolves to.
    pub fn initial_theta_hat(&self) -> Theta {
        self.theta0.resolve(&self.params.linear_friction())
    }

    /// Check gains, rates, frequencies and the window.
    pub fn validate(&self) -> Result<(), ConfigError> {
        for (name, v) in [("kp", &self.kp), ("kd", &self.kd), ("lambda", &self.lambda)] {
            for (index, &value) in v.iter().enumerate() {
                if !(value.is_finite() && value >= 0.0) {
                    return Err(ConfigError::NegativeOrNonFiniteGain { name, index, value });
                }
            }
        }
        for (index, &value) in self.gamma.iter().enumerate() {
            if !(value.is_finite() && value > 0.0) {
                return Err(ConfigError::NonPositiveGamma { index, value });
            }
        }
        for (index, &value) in self.initial_theta_hat().iter().enumerate() {
            if !value.is_finite() {
                return Err(ConfigError::NonFiniteInitialEstimate { index, value });
            }
        }
        let freq = match self.estimator {
            VelocityEstimator::BackwardDifference => None,
            VelocityEstimator::LowPass { cutoff_hz } => Some(("cutoff_hz", cutoff_hz)),
            VelocityEstimator::Observer { bandwidth_hz } => Some(("bandwidth_hz", bandwidth_hz)),
        };
        if let Some((name, value)) = freq
            && !(value.is_finite() && value > 0.0)
        {
            return Err(ConfigError::NonPositiveFrequency { name, value });
        }
        let Window { t1, t2 } = self.window;
        if !(t1.is_finite() && t2 > t1) {
            return Err(ConfigError::BadWindow { t1, t2 });
        }
        // The sine trajectory is periodic: check one period densely.
        let period = self.trajectory.period();
        for i in 0..TRAJECTORY_CHECK_POINTS {
            let t = period * i as f64 / TRAJECTORY_CHECK_POINTS as f64;
            if let Err(source) = self.trajectory.joint(t) {
                return Err(ConfigError::Trajectory { t, source });
            }
        }
        Ok(())
    }
}

/// Λ of eq. 5.16: 5 for robot 1, 2 for robot 2.
pub fn lambda_eq_5_16(robot: Robot) -> f64 {
    match robot {
        Robot::One => 5.0,
        Robot::Two => 2.0,
    }
}

impl Default for Config {
    /// [`Config::chapter4`] for robot 1.
    fn default() -> Self {
        Self::chapter4(Robot::One)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn default_is_the_chapter_4_setup() {
        let c = Config::default();
        assert_eq!(c.kp, Vec4::new(1000.0, 1000.0, 12000.0, 12000.0));
        assert_eq!(c.kd, Vec4::new(60.0, 30.0, 300.0, 300.0));
        assert_eq!(c.law, Law::Chapter3);
        assert_eq!(
            c.modes,
            [JointMode::Adaptive, JointMode::ModelBased, JointMode::Pd, JointMode::Pd]
        );
        assert_eq!(c.k.at(0.0), 0.0);
        assert_eq!(c.k.at(1e4), 0.0);
        assert!(c.validate().is_ok());
    }

    #[test]
    fn chapter5_preset_has_eqs_5_12_to_5_16() {
        for (robot, lambda) in [(Robot::One, 5.0), (Robot::Two, 2.0)] {
            let c = Config::chapter5(robot);
            assert_eq!(c.kp, Vec4::new(2000.0, 1000.0, 12000.0, 12000.0));
            assert_eq!(c.kd, Vec4::new(10.0, 30.0, 300.0, 300.0));
            assert_eq!(c.lambda, Vec4::repeat(lambda));
            assert_eq!(c.gamma, gamma_eq_4_5(robot));
            assert_eq!(c.law, Law::RobustQddD);
            assert_eq!((c.k.at(599.0), c.k.at(600.0)), (0.0, 0.1));
            let theta = c.params.linear_friction();
            assert_eq!(c.initial_theta_hat().as_slice(), &theta);
            assert!(c.validate().is_ok());
        }
    }

    #[test]
    fn invalid_configs_are_rejected_with_the_offending_field() {
        let mut c = Config::default();
        c.gamma[3] = 0.0;
        assert_eq!(c.validate(), Err(ConfigError::NonPositiveGamma { index: 3, value: 0.0 }));
        let mut c = Config::default();
        c.kd[1] = -1.0;
        assert!(matches!(
            c.validate(),
            Err(ConfigError::NegativeOrNonFiniteGain { name: "kd", index: 1, .. })
        ));
        let c = Config {
            estimator: VelocityEstimator::LowPass { cutoff_hz: 0.0 },
            ..Config::default()
        };
        assert!(matches!(c.validate(), Err(ConfigError::NonPositiveFrequency { .. })));
        let c = Config { window: Window { t1: 5.0, t2: 5.0 }, ..Config::default() };
        assert!(matches!(c.validate(), Err(ConfigError::BadWindow { .. })));
    }
}
