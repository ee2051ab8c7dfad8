//! The parameter values as the master set them ([`Settings`]), their checks, and their
//! translation into a `cft_control::Config` ([`Settings::to_config`]).
//!
//! Single values are checked when they are set (the domain rules of the bindings in
//! `interface.rs`: e.g. `Lambda[j]` must be −1 or >= 0, `omega` > 0); what involves several parameters (the k
//! schedule, the error-index window, the reachability of the desired trajectory, checked by
//! `Config::validate` over one period) is checked when the configuration is built, at
//! fmi2ExitInitializationMode. Every error names the FMI variable (`Gamma[5]`,
//! `k_schedule_t[3]`, …).
//!
//! The defaults are cft-control's `Config::chapter4` (eqs. 4.3–4.5, Table 4.1, chapter 4
//! joint modes, backward differences, k = 0, mutual coupling) with one deliberate
//! difference: θ̂(0) is exact (`theta_rel_error` = 0), where `Config::chapter4` has the
//! +50 % error of §4.1 in B_v1, B_f1,1, B_f2,1; a scenario sets `theta_rel_error[1, 5, 9]`
//! = 0.5 for §4.1. The error-index window defaults to [0, f64::MAX] (the XML cannot hold ∞).

use cft_control::adaptation::gamma_eq_4_5;
use cft_control::config::lambda_eq_5_16;
use cft_control::controller::ControllerState;
use cft_control::{
    Config, ConfigError, Controller, InitialEstimate, JointMode, KSchedule, ScheduleError, Theta,
    VelocityEstimator, Window,
};
use cft_model::trajectory::{SineTrajectory, TABLE_4_1_AMPLITUDE, TABLE_4_1_OMEGA, TABLE_4_1_X0};
use cft_model::{Parameters, Robot, Vec4};

use crate::interface::*;

/// Why a parameter value or combination is refused; always names the FMI variable.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum SettingsError {
    /// The k schedule given by k_schedule_n, k_schedule_t, k_schedule_k.
    #[error("k schedule (k_schedule_n = {n}): {name}: {source}")]
    Schedule { n: usize, name: String, source: ScheduleError },
    /// The configuration check of cft-control.
    #[error("{names}: {source}")]
    Config { names: String, source: ConfigError },
    /// An enumeration parameter holds a code that stands for nothing.
    #[error("{name} = {code} is not one of its codes")]
    Code { name: String, code: i32 },
}

/// Every parameter of the FMU, as set.
#[derive(Debug, Clone, PartialEq)]
pub struct Settings {
    pub robot: i32,
    pub armature: [f64; 4],
    pub k: f64,
    pub k_schedule_n: i32,
    pub k_schedule_t: [f64; K_SCHEDULE_LEN],
    pub k_schedule_k: [f64; K_SCHEDULE_LEN],
    pub kp: [f64; 4],
    pub kd: [f64; 4],
    pub gamma: [f64; 12],
    pub lambda: [f64; 4],
    pub theta_rel_error: [f64; 12],
    pub theta_hat0: [f64; 12],
    pub theta_hat0_absolute: bool,
    pub law: i32,
    pub joint_mode: [i32; 4],
    pub coupling: i32,
    pub n_neighbours: i32,
    pub velocity_estimator: i32,
    pub lowpass_cutoff: f64,
    pub observer_bandwidth: f64,
    pub first_sample: i32,
    pub x0: [f64; 4],
    pub amplitude: [f64; 4],
    pub omega: f64,
    pub phase: f64,
    pub branch: i32,
    pub index_from: f64,
    pub index_to: f64,
}

impl Default for Settings {
    /// The start values of the variable table.
    fn default() -> Self {
        Settings {
            robot: 1,
            armature: [-1.0; 4],
            k: 0.0,
            k_schedule_n: 0,
            k_schedule_t: [0.0; K_SCHEDULE_LEN],
            k_schedule_k: [0.0; K_SCHEDULE_LEN],
            kp: DEFAULT_KP,
            kd: DEFAULT_KD,
            gamma: [0.0; 12],
            lambda: [-1.0; 4],
            theta_rel_error: [0.0; 12],
            theta_hat0: [0.0; 12],
            theta_hat0_absolute: false,
            law: 1,
            joint_mode: DEFAULT_JOINT_MODE,
            coupling: 1,
            n_neighbours: 1,
            velocity_estimator: 1,
            lowpass_cutoff: DEFAULT_LOWPASS_CUTOFF,
            observer_bandwidth: DEFAULT_OBSERVER_BANDWIDTH,
            first_sample: 1,
            x0: TABLE_4_1_X0,
            amplitude: TABLE_4_1_AMPLITUDE,
            omega: TABLE_4_1_OMEGA,
            phase: 0.0,
            branch: 1,
            index_from: 0.0,
            index_to: DEFAULT_INDEX_TO,
        }
    }
}

fn name(base: &str, i: usize) -> String {
    format!("{base}[{}]", i + 1)
}

/// The typed value of an enumeration parameter's code, or the refusal naming the variable
/// (the declared `[min, max]` of every such parameter is exactly its codes, checked by the
/// runtime before a value is stored, so the refusal is for direct callers and restored
/// states that bypass it).
fn coded<T: Copy>(
    codes: &[(i32, T)],
    name: impl Fn() -> String,
    code: i32,
) -> Result<T, SettingsError> {
    decode(codes, code).ok_or_else(|| SettingsError::Code { name: name(), code })
}

impl Settings {
    /// The robot whose Table B.1 column the controller's model uses.
    pub fn robot(&self) -> Robot {
        // `robot` is 1 or 2 (its declared range, checked when set and when restored).
        Robot::from_number(self.robot.into()).unwrap_or(Robot::One)
    }

    /// The controller's model: Table B.1 of `robot`, with the armature in effect.
    pub fn parameters(&self) -> Parameters {
        let mut p = Parameters::table_b1(self.robot());
        for (a, &setting) in p.armature.iter_mut().zip(&self.armature) {
            if setting >= 0.0 {
                *a = setting;
            }
        }
        p
    }

    /// Γ in effect: `Gamma`, with eq. 4.5 where it is 0.
    pub fn gamma_used(&self) -> Theta {
        let preset = gamma_eq_4_5(self.robot());
        Theta::from_fn(|p, _| if self.gamma[p] > 0.0 { self.gamma[p] } else { preset[p] })
    }

    /// Λ in effect: `Lambda`, with eq. 5.16 where it is −1.
    pub fn lambda_used(&self) -> Vec4 {
        let preset = lambda_eq_5_16(self.robot());
        Vec4::from_fn(|j, _| if self.lambda[j] >= 0.0 { self.lambda[j] } else { preset })
    }

    /// The initial estimate as cft-control takes it.
    pub fn initial_estimate(&self) -> InitialEstimate {
        if self.theta_hat0_absolute {
            InitialEstimate::Absolute(self.theta_hat0)
        } else {
            InitialEstimate::Relative(self.theta_rel_error)
        }
    }

    /// θ̂(0) in effect.
    pub fn theta_hat0_used(&self) -> Theta {
        self.initial_estimate().resolve(&self.parameters().linear_friction())
    }

    /// The kind of estimator `velocity_estimator` names.
    pub fn estimator_kind(&self) -> Result<EstimatorKind, SettingsError> {
        coded(VELOCITY_ESTIMATOR_CODES, || "velocity_estimator".into(), self.velocity_estimator)
    }

    /// The estimator of `velocity_estimator`, with its frequency parameter.
    pub fn estimator(&self) -> Result<VelocityEstimator, SettingsError> {
        Ok(match self.estimator_kind()? {
            EstimatorKind::BackwardDifference => VelocityEstimator::BackwardDifference,
            EstimatorKind::LowPass => VelocityEstimator::LowPass { cutoff_hz: self.lowpass_cutoff },
            EstimatorKind::Observer => {
                VelocityEstimator::Observer { bandwidth_hz: self.observer_bandwidth }
            }
        })
    }

    /// The k schedule: the constant `k` when `k_schedule_n` is 0, else the first
    /// `k_schedule_n` breakpoints.
    pub fn k_schedule(&self) -> Result<KSchedule, SettingsError> {
        let n = self.k_schedule_n.clamp(0, K_SCHEDULE_LEN as i32) as usize;
        if n == 0 {
            return Ok(KSchedule::constant(self.k));
        }
        KSchedule::piecewise(&self.k_schedule_t[..n], &self.k_schedule_k[..n]).map_err(|source| {
            let name = match &source {
                ScheduleError::NotFinite { index, .. }
                | ScheduleError::NotIncreasing { index, .. } => name("k_schedule_t", *index),
                _ => "k_schedule_t, k_schedule_k".to_string(),
            };
            SettingsError::Schedule { n, name, source }
        })
    }

    /// The desired trajectory of Table 4.1 with these parameters.
    pub fn trajectory(&self) -> Result<SineTrajectory, SettingsError> {
        Ok(SineTrajectory {
            x0: Vec4::from(self.x0),
            amplitude: Vec4::from(self.amplitude),
            omega: self.omega,
            phase: self.phase,
            branch: coded(BRANCH_CODES, || "branch".into(), self.branch)?,
        })
    }

    /// The cft-control configuration, checked by `Config::validate`.
    pub fn to_config(&self) -> Result<Config, SettingsError> {
        let config = self.assemble()?;
        config.validate().map_err(|source| self.refusal(source))?;
        Ok(config)
    }

    /// A controller at its initial state for these parameters: the configuration is
    /// validated once (by `Controller::new`).
    pub fn controller(&self) -> Result<Controller, SettingsError> {
        Controller::new(self.assemble()?).map_err(|source| self.refusal(source))
    }

    /// A controller for these parameters with the memories `state`: the configuration is
    /// validated once (by `Controller::from_state`).
    pub fn controller_with(&self, state: &ControllerState) -> Result<Controller, SettingsError> {
        Controller::from_state(self.assemble()?, state).map_err(|source| self.refusal(source))
    }

    /// The configuration of these parameters, not yet checked by `Config::validate` (the k
    /// schedule is, being built): what a controller built from them holds
    /// ([`Controller::config`]).
    pub fn assemble(&self) -> Result<Config, SettingsError> {
        let mut modes = [JointMode::Adaptive; 4];
        for (j, (mode, &code)) in modes.iter_mut().zip(&self.joint_mode).enumerate() {
            *mode = coded(JOINT_MODE_CODES, || name("joint_mode", j), code)?;
        }
        Ok(Config {
            robot: self.robot(),
            params: self.parameters(),
            kp: Vec4::from(self.kp),
            kd: Vec4::from(self.kd),
            gamma: self.gamma_used(),
            lambda: self.lambda_used(),
            law: coded(LAW_CODES, || "law".into(), self.law)?,
            modes,
            coupling: coded(COUPLING_CODES, || "coupling".into(), self.coupling)?,
            k: self.k_schedule()?,
            theta0: self.initial_estimate(),
            estimator: self.estimator()?,
            first_sample: coded(FIRST_SAMPLE_CODES, || "first_sample".into(), self.first_sample)?,
            window: Window { t1: self.index_from, t2: self.index_to },
            trajectory: self.trajectory()?,
        })
    }

    /// A refusal of `Config::validate`, naming the FMI variables behind it.
    pub fn refusal(&self, source: ConfigError) -> SettingsError {
        SettingsError::Config { names: self.names_of(&source), source }
    }

    /// The FMI variables behind a `ConfigError`.
    fn names_of(&self, e: &ConfigError) -> String {
        match e {
            ConfigError::NegativeOrNonFiniteGain { name: field, index, .. } => {
                let base = match *field {
                    "kp" => "Kp",
                    "kd" => "Kd",
                    "lambda" => "Lambda",
                    other => other,
                };
                name(base, *index)
            }
            ConfigError::NonPositiveGamma { index, .. } => name("Gamma", *index),
            ConfigError::NonFiniteInitialEstimate { index, .. } => {
                if self.theta_hat0_absolute {
                    name("theta_hat0", *index)
                } else {
                    name("theta_rel_error", *index)
                }
            }
            ConfigError::NonPositiveFrequency { .. } => match self.estimator_kind() {
                Ok(EstimatorKind::LowPass) => "lowpass_cutoff".into(),
                _ => "observer_bandwidth".into(),
            },
            ConfigError::BadWindow { .. } => "index_from, index_to".into(),
            ConfigError::Trajectory { .. } => {
                "x0, amplitude, omega, phase, branch (the desired trajectory \
                leaves the workspace)"
                    .into()
            }
        }
    }

    /// The Inputs of cft-control for own position `q` and neighbours' mean `q_other`.
    pub fn inputs(&self, q: &Vec4, q_other: &Vec4) -> cft_control::Inputs {
        let n = self.n_neighbours.max(0) as u32;
        cft_control::Inputs {
            q: *q,
            neighbours_sum: if n == 0 { Vec4::zeros() } else { q_other * f64::from(n) },
            n_neighbours: n,
        }
    }
}

const _: () =
    assert!(K_SCHEDULE_LEN == 16, "the variable table declares 16 k schedule breakpoints");

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_code_that_stands_for_nothing_is_refused_naming_the_variable_not_read_as_a_default() {
        let bad = |edit: fn(&mut Settings)| {
            let mut s = Settings::default();
            edit(&mut s);
            s.assemble().map(|_| ()).unwrap_err().to_string()
        };
        assert_eq!(bad(|s| s.law = 6), "law = 6 is not one of its codes");
        assert_eq!(bad(|s| s.joint_mode[2] = 0), "joint_mode[3] = 0 is not one of its codes");
        assert_eq!(bad(|s| s.coupling = 4), "coupling = 4 is not one of its codes");
        assert_eq!(
            bad(|s| s.velocity_estimator = -1),
            "velocity_estimator = -1 is not one of its codes"
        );
        assert_eq!(bad(|s| s.first_sample = 3), "first_sample = 3 is not one of its codes");
        assert_eq!(bad(|s| s.branch = 0), "branch = 0 is not one of its codes");
    }

    #[test]
    fn the_default_codes_give_the_chapter_4_configuration() {
        let c = Settings::default().assemble().unwrap();
        assert_eq!(c.law, cft_control::Law::Chapter3);
        assert_eq!(c.coupling, cft_control::Coupling::Mutual);
        assert_eq!(c.estimator, VelocityEstimator::BackwardDifference);
        assert_eq!(c.first_sample, cft_control::FirstSample::Trajectory);
        assert_eq!(c.trajectory.branch, cft_model::kinematics::Branch::Q5Negative);
        assert_eq!(c.modes, DEFAULT_JOINT_MODE.map(|m| decode(JOINT_MODE_CODES, m).unwrap()));
    }
}
