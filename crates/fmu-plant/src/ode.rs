//! The plant as an ordinary differential equation, with exact derivatives: what a Model
//! Exchange interface evaluates, without any FMI in it.
//!
//! Eq. 2.2, `M(q) q̈ + C(q, q̇) q̇ + g(q) + f(q̇) = τ`, with M (armature included), C, g of
//! Appendix A and the friction f of eq. 2.3, in first-order form: state
//! `x = [q; q̇] ∈ R⁸` (joint order q1, q2, q4, q5), input `τ ∈ R⁴`,
//!
//! ```text
//! ẋ = F(x, τ) = [q̇; M(q)⁻¹ (τ − C(q, q̇) q̇ − g(q) − f(q̇))].
//! ```
//!
//! - [`PlantOde::derivatives`] is F, from the same `cft_model::Dynamics` evaluation as the
//!   Co-Simulation integrator's right-hand side ([`PlantModel::ode`] calls the same function):
//!   equal to it bit for bit.
//! - [`PlantOde::event_indicators`]: where the model stops being valid. The Co-Simulation
//!   step refuses a state whose M(q) has no LDLᵀ factor with positive pivots (and a
//!   non-finite one); it has no workspace bound. The indicator is the smallest LDLᵀ pivot of
//!   M(q) minus a margin (0 by default: exactly the refusal's condition),
//!   [`PlantOde::leaves_valid_model`] gives the refusal with the Co-Simulation message.
//! - Exact derivatives by forward-mode automatic differentiation (`cft_model::Dual` through
//!   the same generic code, never finite differences): the directional derivative
//!   `J·v` ([`PlantOde::directional`]), the full Jacobians `A = ∂F/∂x` (8×8) and
//!   `B = ∂F/∂τ` (8×4) ([`PlantOde::jacobian`]), and the adjoint `wᵀ[A B]`
//!   ([`PlantOde::adjoint`]), which uses a different identity: differentiating
//!   `M(q) q̈ = τ − h(q, q̇)` at fixed q̈ gives `∂q̈/∂(q, q̇) = −M⁻¹ ∂τ_ID/∂(q, q̇)` with τ_ID the
//!   inverse dynamics, so `w_q̈ᵀ ∂q̈ = −λᵀ ∂τ_ID` with `λ = M⁻¹ w_q̈` (M is symmetric): one
//!   solve and one dual evaluation of the inverse dynamics, no dual factorisation.
//! - The outputs that are functions of the state ([`OUTPUT_NAMES`]: q, q̇, the tool coordinates
//!   x_c of eq. 4.1, the smallest eigenvalue of M, the total and the kinetic energy) and
//!   their exact Jacobian `∂y/∂x` ([`PlantOde::output_jacobian`], analytic: eq. 4.1's tool
//!   Jacobian, `∂K/∂q = ½ ∇_q(q̇ᵀ M q̇)`, `∂K/∂q̇ = M q̇`, `∂P/∂q = g`, and for a simple
//!   eigenvalue λ of M with unit eigenvector v, `∂λ/∂q = ∇_q(vᵀ M v)`), and its directional
//!   and adjoint products ([`PlantOde::output_directional`], [`PlantOde::output_adjoint`]).
//!   No output depends on τ directly (`∂y/∂τ = 0`). The encoder reading `q_meas` is not
//!   among them: it is quantised (piecewise constant in q) and noisy, not a differentiable
//!   function of x.
//!
//! Everything is fixed size and on the stack; no function allocates.

use cft_model::{Dual, Dynamics, DynamicsError, MassFactor, Parameters, Trig, Vec4};
use nalgebra::{SMatrix, SVector};

use crate::plant::{JOINT_NAMES, OdeError, PlantModel, State, min_eigen};

/// Number of continuous states (q, q̇).
pub const NX: usize = 8;
/// Number of inputs (τ).
pub const NU: usize = 4;
/// Number of event indicators ([`PlantOde::event_indicators`]).
pub const NZ: usize = 1;
/// Number of state-function outputs ([`OUTPUT_NAMES`]).
pub const NY: usize = 15;

/// The outputs of [`PlantOde::outputs`], element by element, by their variable names.
pub const OUTPUT_NAMES: [&str; NY] = [
    "q[1]",
    "q[2]",
    "q[3]",
    "q[4]",
    "qd[1]",
    "qd[2]",
    "qd[3]",
    "qd[4]",
    "x_c[1]",
    "x_c[2]",
    "x_c[3]",
    "x_c[4]",
    "min_eig_M",
    "energy",
    "kinetic_energy",
];

/// ∂F/∂x.
pub type StateMatrix = SMatrix<f64, NX, NX>;
/// ∂F/∂τ.
pub type InputMatrix = SMatrix<f64, NX, NU>;
/// The state-function outputs ([`OUTPUT_NAMES`]).
pub type Outputs = SVector<f64, NY>;
/// ∂y/∂x of the outputs.
pub type OutputMatrix = SMatrix<f64, NY, NX>;

/// Why the ODE interface cannot evaluate at a point.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum EvalError {
    /// The Co-Simulation step's refusal, with its message: M(q) not positive definite
    /// ([`OdeError::NotPositiveDefinite`]), or non-finite dynamics.
    #[error(transparent)]
    Refused(#[from] OdeError),
    /// A value of one joint is NaN or infinite: `what` is "position", "velocity", "torque",
    /// "acceleration" or a derivative.
    #[error("the {what} of joint {joint} is {value}: the model needs finite values")]
    NonFiniteValue { what: &'static str, joint: &'static str, value: f64 },
    /// M(q) is positive definite but its smallest LDLᵀ pivot is within the margin of
    /// [`PlantOde::with_pivot_margin`].
    #[error(
        "the smallest LDLᵀ pivot of the mass matrix M(q) at q = {q:?} is {pivot:.3e}, within \
         the margin {margin:.3e}: the model is close to losing positive definiteness there"
    )]
    PivotMargin { q: [f64; 4], pivot: f64, margin: f64 },
}

/// The linearisation of the plant at one point: `ẋ ≈ F(x₀, τ₀) + A (x − x₀) + B (τ − τ₀)`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Linearisation {
    /// F(x₀, τ₀).
    pub derivatives: State,
    /// A = ∂F/∂x (8×8): `[[0, I], [∂q̈/∂q, ∂q̈/∂q̇]]`.
    pub a: StateMatrix,
    /// B = ∂F/∂τ (8×4): `[[0], [M(q)⁻¹]]`.
    pub b: InputMatrix,
}

/// The plant's ODE for one parameter set (Table B.1 × theta_scale with the armature in
/// effect), prepared for evaluation; `Copy`, fixed size.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PlantOde {
    dynamics: Dynamics,
    params: Parameters,
    pivot_margin: f64,
}

impl PlantOde {
    /// The ODE of the parameters `params` (pivot margin 0).
    pub fn new(params: &Parameters) -> Self {
        PlantOde { dynamics: Dynamics::new(params), params: *params, pivot_margin: 0.0 }
    }

    /// The ODE of a plant instance: its parameters in effect and its prepared `Dynamics`
    /// (the very value its Co-Simulation integrator evaluates).
    pub fn of(plant: &PlantModel) -> Self {
        PlantOde { dynamics: *plant.dynamics(), params: *plant.parameters(), pivot_margin: 0.0 }
    }

    /// The same ODE with the event indicator's margin on the smallest LDLᵀ pivot of M(q)
    /// (mixed units: kg·m² in the rotational block): a positive margin ends a run before
    /// M(q) is close to singular, where the accelerations grow without bound. 0 is the
    /// Co-Simulation refusal's condition.
    pub fn with_pivot_margin(self, margin: f64) -> Self {
        PlantOde { pivot_margin: margin, ..self }
    }

    /// The parameters in effect.
    pub fn parameters(&self) -> &Parameters {
        &self.params
    }

    /// The margin of [`PlantOde::event_indicators`].
    pub fn pivot_margin(&self) -> f64 {
        self.pivot_margin
    }

    /// ẋ = F(x, τ), bit for bit the right-hand side of the Co-Simulation integrator.
    ///
    /// Errors: [`OdeError::NotPositiveDefinite`] (the Co-Simulation refusal, same message)
    /// where M(q) has no factor; [`EvalError::NonFiniteValue`] naming the joint and the
    /// quantity (position, velocity, torque or acceleration) for a NaN or infinite value.
    pub fn derivatives(&self, x: &State, tau: &Vec4) -> Result<State, EvalError> {
        rhs_factored(&self.dynamics, x, tau)
            .map(|(dx, _)| dx)
            .map_err(|e| self.name_the_joint(e, x, tau))
    }

    /// The event indicators at `x`: `z[0]` = the smallest LDLᵀ pivot of M(q) minus the
    /// margin ([`Dynamics::smallest_pivot`]). With margin 0 it is > 0 exactly where
    /// [`PlantOde::derivatives`] (and the Co-Simulation step) accept q, continuous while
    /// M(q) is positive definite and crossing zero where it stops being so.
    ///
    /// Error: [`EvalError::NonFiniteValue`] for a NaN or infinite state component.
    pub fn event_indicators(&self, x: &State) -> Result<[f64; NZ], EvalError> {
        check_state(x)?;
        Ok([self.dynamics.smallest_pivot(&position(x)) - self.pivot_margin])
    }

    /// `Some(refusal)` when x lies outside the valid model: an indicator of
    /// [`PlantOde::event_indicators`] is not > 0. The refusal is the Co-Simulation one
    /// ([`EvalError::Refused`], with the same message) or, for a margin that is
    /// not yet reached by M itself, [`EvalError::PivotMargin`].
    pub fn leaves_valid_model(&self, x: &State) -> Option<EvalError> {
        let z = match self.event_indicators(x) {
            Ok(z) => z,
            Err(e) => return Some(e),
        };
        if z[0] > 0.0 {
            return None;
        }
        let q = position(x);
        Some(match self.dynamics.mass_factor(&q) {
            Err(e) => not_positive_definite(&self.dynamics, e).into(),
            Ok(_) => EvalError::PivotMargin {
                q: q.into(),
                pivot: z[0] + self.pivot_margin,
                margin: self.pivot_margin,
            },
        })
    }

    /// The directional derivative `J·v = A dx + B dτ` at (x, τ), with F(x, τ) (equal to
    /// [`PlantOde::derivatives`] bit for bit): returns `(F, A dx + B dτ)`.
    pub fn directional(
        &self,
        x: &State,
        tau: &Vec4,
        dx: &State,
        dtau: &Vec4,
    ) -> Result<(State, State), EvalError> {
        let seed = |i: usize| Dual::<1>::new(x[i], [dx[i]]);
        let q = SVector::<Dual<1>, 4>::from_fn(|i, _| seed(i));
        let qd = SVector::<Dual<1>, 4>::from_fn(|i, _| seed(4 + i));
        let u = SVector::<Dual<1>, 4>::from_fn(|i, _| Dual::new(tau[i], [dtau[i]]));
        let (qdd, _) = self.accelerations(&q, &qd, &u, x, tau)?;
        let mut f = State::zeros();
        let mut jv = State::zeros();
        for i in 0..4 {
            f[i] = x[4 + i];
            jv[i] = dx[4 + i];
            f[4 + i] = qdd[i].re;
            jv[4 + i] = qdd[i].eps[0];
        }
        Ok((f, jv))
    }

    /// A = ∂F/∂x and B = ∂F/∂τ at (x, τ), with F: the eight directions of x in one dual
    /// evaluation, and B's lower block M(q)⁻¹ by four solves with the factor of M(q).
    pub fn jacobian(&self, x: &State, tau: &Vec4) -> Result<Linearisation, EvalError> {
        let q = SVector::<Dual<NX>, 4>::from_fn(|i, _| Dual::variable(x[i], i));
        let qd = SVector::<Dual<NX>, 4>::from_fn(|i, _| Dual::variable(x[4 + i], 4 + i));
        let u = tau.map(Dual::<NX>::from);
        let (qdd, factor) = self.accelerations(&q, &qd, &u, x, tau)?;
        let mut lin = Linearisation {
            derivatives: State::zeros(),
            a: StateMatrix::zeros(),
            b: InputMatrix::zeros(),
        };
        for i in 0..4 {
            lin.derivatives[i] = x[4 + i];
            lin.derivatives[4 + i] = qdd[i].re;
            lin.a[(i, 4 + i)] = 1.0;
            for j in 0..NX {
                lin.a[(4 + i, j)] = qdd[i].eps[j];
            }
        }
        let factor = factor.value();
        for j in 0..NU {
            let column = factor.solve(&Vec4::from_fn(|i, _| if i == j { 1.0 } else { 0.0 }));
            lin.b.fixed_view_mut::<4, 1>(4, j).copy_from(&column);
        }
        Ok(lin)
    }

    /// The adjoint `wᵀ [A B]` at (x, τ), as the columns `(Aᵀ w, Bᵀ w)`; computed by the
    /// inverse-dynamics identity of the module documentation (not from [`PlantOde::jacobian`]).
    pub fn adjoint(&self, x: &State, tau: &Vec4, w: &State) -> Result<(State, Vec4), EvalError> {
        let (dx, factor) =
            rhs_factored(&self.dynamics, x, tau).map_err(|e| self.name_the_joint(e, x, tau))?;
        let qdd = dx.fixed_rows::<4>(4).into_owned();
        let w_acc = w.fixed_rows::<4>(4).into_owned();
        let lambda = factor.solve(&w_acc);
        let q = SVector::<Dual<NX>, 4>::from_fn(|i, _| Dual::variable(x[i], i));
        let qd = SVector::<Dual<NX>, 4>::from_fn(|i, _| Dual::variable(x[4 + i], 4 + i));
        let tau_id = self.dynamics.inverse_dynamics_real(&q, &qd, &qdd.map(Dual::<NX>::from));
        let mut at_w = State::zeros();
        for j in 0..NX {
            let mut s = 0.0;
            for k in 0..4 {
                s += lambda[k] * tau_id[k].eps[j];
            }
            at_w[j] = -s;
        }
        for i in 0..4 {
            at_w[4 + i] += w[i];
        }
        if let Some(c) = at_w.iter().chain(lambda.iter()).position(|v| !v.is_finite()) {
            return Err(EvalError::NonFiniteValue {
                what: "adjoint derivative",
                joint: JOINT_NAMES[c % 4],
                value: at_w.iter().chain(lambda.iter()).nth(c).copied().unwrap_or(f64::NAN),
            });
        }
        Ok((at_w, lambda))
    }

    /// The state-function outputs at x ([`OUTPUT_NAMES`]), by the functions the plant's
    /// getters use (equal to them bit for bit).
    pub fn outputs(&self, x: &State) -> Outputs {
        let q = position(x);
        let qd = velocity(x);
        let m = self.dynamics.mass_matrix(&Trig::new(&q));
        let kinetic = 0.5 * qd.dot(&(m * qd));
        let x_c = cft_model::tool_coordinates(&q);
        let mut y = Outputs::zeros();
        y.fixed_rows_mut::<4>(0).copy_from(&q);
        y.fixed_rows_mut::<4>(4).copy_from(&qd);
        y.fixed_rows_mut::<4>(8).copy_from(&x_c);
        y[12] = cft_model::smallest_eigenvalue(&m);
        y[13] = kinetic + cft_model::potential_energy(&self.params, &q);
        y[14] = kinetic;
        y
    }

    /// ∂y/∂x of the outputs at x (15×8; ∂y/∂τ = 0). The row of min_eig_M is the derivative
    /// of a simple eigenvalue; where the smallest eigenvalue of M(q) is repeated it is not
    /// differentiable and the row is that of one eigenvector of it.
    pub fn output_jacobian(&self, x: &State) -> OutputMatrix {
        let q = position(x);
        let qd = velocity(x);
        let t = Trig::new(&q);
        let m = self.dynamics.mass_matrix(&t);
        let mut c = OutputMatrix::zeros();
        for i in 0..NX {
            c[(i, i)] = 1.0;
        }
        c.fixed_view_mut::<4, 4>(8, 0).copy_from(&cft_model::tool_jacobian(&q));
        let eig = nalgebra::SymmetricEigen::new(m);
        let smallest = eig.eigenvalues.imin();
        let v: Vec4 = eig.eigenvectors.column(smallest).into_owned();
        let d_eig = self.dynamics.bilinear_gradient_at(&t, &v, &v) / v.norm_squared();
        let d_kin_q = 0.5 * self.dynamics.bilinear_gradient_at(&t, &qd, &qd);
        let d_kin_qd = m * qd;
        let d_pot = self.dynamics.gravity(&t);
        for j in 0..4 {
            c[(12, j)] = d_eig[j];
            c[(13, j)] = d_kin_q[j] + d_pot[j];
            c[(13, 4 + j)] = d_kin_qd[j];
            c[(14, j)] = d_kin_q[j];
            c[(14, 4 + j)] = d_kin_qd[j];
        }
        c
    }

    /// The outputs' directional derivative `(∂y/∂x) dx` at x (`∂y/∂τ = 0`).
    pub fn output_directional(&self, x: &State, dx: &State) -> Outputs {
        self.output_jacobian(x) * dx
    }

    /// The outputs' adjoint `wᵀ ∂y/∂x` at x, as the column `(∂y/∂x)ᵀ w`.
    pub fn output_adjoint(&self, x: &State, w: &Outputs) -> State {
        self.output_jacobian(x).tr_mul(w)
    }

    /// q̈ over dual numbers, with the errors of [`PlantOde::derivatives`].
    fn accelerations<const N: usize>(
        &self,
        q: &SVector<Dual<N>, 4>,
        qd: &SVector<Dual<N>, 4>,
        tau: &SVector<Dual<N>, 4>,
        x: &State,
        tau_re: &Vec4,
    ) -> Result<(SVector<Dual<N>, 4>, MassFactor<Dual<N>>), EvalError> {
        let (qdd, factor) = self.dynamics.forward_dynamics_real(q, qd, tau).map_err(|e| {
            self.name_the_joint(map_dynamics_error(&self.dynamics, e, x), x, tau_re)
        })?;
        for (j, a) in qdd.iter().enumerate() {
            if let Some(&value) = a.eps.iter().find(|v| !v.is_finite()) {
                return Err(EvalError::NonFiniteValue {
                    what: "derivative of the acceleration",
                    joint: JOINT_NAMES[j],
                    value,
                });
            }
        }
        Ok((qdd, factor))
    }

    /// A non-finite evaluation as [`EvalError::NonFiniteValue`] naming the joint (cold path:
    /// the inputs are checked in turn, then the accelerations evaluated without the check).
    #[cold]
    fn name_the_joint(&self, e: OdeError, x: &State, tau: &Vec4) -> EvalError {
        if !matches!(e, OdeError::NonFinite { .. }) {
            return e.into();
        }
        if let Err(named) = check_state(x) {
            return named;
        }
        if let Some(j) = tau.iter().position(|v| !v.is_finite()) {
            return EvalError::NonFiniteValue {
                what: "torque",
                joint: JOINT_NAMES[j],
                value: tau[j],
            };
        }
        let (q, qd) = (position(x), velocity(x));
        let terms = self.dynamics.terms(&q, &qd);
        let qdd = match self.dynamics.mass_factor(&q) {
            Ok(factor) => factor.solve(&(tau - terms.c_qd - terms.g - terms.f)),
            Err(_) => return e.into(),
        };
        match qdd.iter().position(|v| !v.is_finite()) {
            Some(j) => EvalError::NonFiniteValue {
                what: "acceleration",
                joint: JOINT_NAMES[j],
                value: qdd[j],
            },
            None => e.into(),
        }
    }
}

/// The right-hand side and the LDLᵀ factor of M(q): the one evaluation behind both
/// [`PlantOde::derivatives`] and the Co-Simulation integrator ([`PlantModel::ode_factored`]).
#[inline(always)]
pub(crate) fn rhs_factored(
    dynamics: &Dynamics,
    x: &State,
    tau: &Vec4,
) -> Result<(State, MassFactor), OdeError> {
    let q = x.fixed_rows::<4>(0).into_owned();
    let qd = x.fixed_rows::<4>(4).into_owned();
    match dynamics.forward_dynamics_factored(&q, &qd, tau) {
        Ok((qdd, factor)) => {
            let mut dx = State::zeros();
            dx.fixed_rows_mut::<4>(0).copy_from(&qd);
            dx.fixed_rows_mut::<4>(4).copy_from(&qdd);
            Ok((dx, factor))
        }
        Err(DynamicsError::NotPositiveDefinite { min_eigenvalue, q }) => {
            let m = dynamics.mass_matrix(&Trig::new(&Vec4::from(q)));
            let (_, joint) = min_eigen(&m);
            Err(OdeError::NotPositiveDefinite {
                q,
                min_eig: min_eigenvalue,
                joint: JOINT_NAMES[joint],
            })
        }
        Err(DynamicsError::NonFinite { quantity }) => {
            Err(OdeError::NonFinite { quantity, q: q.into(), qd: qd.into() })
        }
    }
}

/// The plant's error for a dynamics error at x (the joint of a lost positive definiteness is
/// the largest component of the eigenvector of the smallest eigenvalue).
#[cold]
fn map_dynamics_error(dynamics: &Dynamics, e: DynamicsError, x: &State) -> OdeError {
    match e {
        DynamicsError::NotPositiveDefinite { .. } => not_positive_definite(dynamics, e),
        DynamicsError::NonFinite { quantity } => {
            OdeError::NonFinite { quantity, q: position(x).into(), qd: velocity(x).into() }
        }
    }
}

#[cold]
fn not_positive_definite(dynamics: &Dynamics, e: DynamicsError) -> OdeError {
    match e {
        DynamicsError::NotPositiveDefinite { min_eigenvalue, q } => {
            let m = dynamics.mass_matrix(&Trig::new(&Vec4::from(q)));
            let (_, joint) = min_eigen(&m);
            OdeError::NotPositiveDefinite { q, min_eig: min_eigenvalue, joint: JOINT_NAMES[joint] }
        }
        DynamicsError::NonFinite { quantity } => {
            OdeError::NonFinite { quantity, q: [f64::NAN; 4], qd: [f64::NAN; 4] }
        }
    }
}

fn check_state(x: &State) -> Result<(), EvalError> {
    match x.iter().position(|v| !v.is_finite()) {
        None => Ok(()),
        Some(c) => Err(EvalError::NonFiniteValue {
            what: if c < 4 { "position" } else { "velocity" },
            joint: JOINT_NAMES[c % 4],
            value: x[c],
        }),
    }
}

#[inline(always)]
fn position(x: &State) -> Vec4 {
    x.fixed_rows::<4>(0).into_owned()
}

#[inline(always)]
fn velocity(x: &State) -> Vec4 {
    x.fixed_rows::<4>(4).into_owned()
}
