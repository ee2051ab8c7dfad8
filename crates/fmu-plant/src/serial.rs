//! The plant's FMU-state bytes: every field of a [`PlantModel`] that is not derived, as
//! little-endian bit patterns, so that a restored instance continues bit for bit.
//!
//! Layout (version 2): the tag `CFTPLNT2`, then the parameters (robot, armature, theta_scale,
//! q0, qd0, encoder resolution and noise, seed, tolerances, max_substeps, integrator), the
//! inputs τ, the experiment tolerance, the state x, the integrator's carried step size, the
//! previous step's last stage (a flag, the derivative and the τ it was evaluated with), the
//! generator state and the stored outputs (q_meas, rhs_evaluations). The derived parameters
//! (Table B.1 × theta_scale, armature) and the LDLᵀ factor of M(q) kept with the last
//! stage are recomputed, deterministically, from the stored values.

use fmi_runtime::codec::{CodecError, StateReader as Reader, StateWriter as Writer};

use crate::encoder::{Encoder, Rng};
use crate::integrator::{Integrator, Method};
use crate::plant::{LastStage, Outputs, PlantModel, Settable, State, derive_parameters};
use cft_model::{Dynamics, Vec4};

const TAG: &[u8; 8] = b"CFTPLNT2";

/// Why bytes are not a plant state.
pub type ReadError = CodecError;

pub fn write(p: &PlantModel, out: &mut Vec<u8>) {
    let mut w = Writer::new(out, TAG);
    let s = &p.set;
    w.i32(s.robot);
    w.f64s(&s.armature);
    w.f64s(&s.theta_scale);
    w.f64s(&s.q0);
    w.f64s(&s.qd0);
    w.f64s(&s.encoder.resolution);
    w.f64s(&s.encoder.noise_std);
    w.i32(s.noise_seed);
    w.f64(s.rel_tol);
    w.f64(s.abs_tol);
    w.i32(s.max_substeps);
    w.i32(s.integrator.number());
    w.f64s(p.tau.as_slice());
    w.option(p.experiment_tolerance);
    w.f64s(p.x.as_slice());
    w.option(p.integrator.carried_step());
    w.bool(p.last_stage.is_some());
    if let Some(stage) = &p.last_stage {
        w.f64s(stage.derivative.as_slice());
        w.f64s(stage.tau.as_slice());
    }
    p.rng.state().iter().for_each(|&v| w.u64(v));
    let o = &p.out;
    w.f64s(o.q_meas.as_slice());
    w.i32(o.rhs_evaluations);
}

pub fn read(bytes: &[u8]) -> Result<PlantModel, ReadError> {
    let mut r = Reader::new(bytes, TAG)?;
    let robot = r.i32()?;
    if robot != 1 && robot != 2 {
        return Err(ReadError::Invalid { field: "robot", value: robot.to_string() });
    }
    let set = Settable {
        robot,
        armature: r.f64s()?,
        theta_scale: r.f64s()?,
        q0: r.f64s()?,
        qd0: r.f64s()?,
        encoder: Encoder { resolution: r.f64s()?, noise_std: r.f64s()? },
        noise_seed: r.i32()?,
        rel_tol: r.f64()?,
        abs_tol: r.f64()?,
        max_substeps: r.i32()?,
        integrator: {
            let n = r.i32()?;
            Method::from_number(n)
                .ok_or(ReadError::Invalid { field: "integrator", value: n.to_string() })?
        },
    };
    let invalid = |field: &'static str, value: String| Err(ReadError::Invalid { field, value });
    if set.rel_tol.is_nan() || set.rel_tol <= 0.0 {
        return invalid("rel_tol", set.rel_tol.to_string());
    }
    if set.abs_tol.is_nan() || set.abs_tol < 0.0 {
        return invalid("abs_tol", set.abs_tol.to_string());
    }
    if set.max_substeps < 1 {
        return invalid("max_substeps", set.max_substeps.to_string());
    }
    let tau = Vec4::from(r.f64s::<4>()?);
    let experiment_tolerance = r.option("experiment tolerance")?;
    let x = State::from(r.f64s::<8>()?);
    let integrator = Integrator::with_carried_step(set.integrator, r.option("carried step")?);
    let params = derive_parameters(&set);
    let dynamics = Dynamics::new(&params);
    let last_stage = if r.bool("last stage flag")? {
        let derivative = State::from(r.f64s::<8>()?);
        let tau = Vec4::from(r.f64s::<4>()?);
        let q = x.fixed_rows::<4>(0).into_owned();
        let factor = dynamics
            .mass_factor(&q)
            .map_err(|e| ReadError::Invalid { field: "last stage", value: e.to_string() })?;
        Some(LastStage { derivative, tau, factor })
    } else {
        None
    };
    let rng_state = [r.u64()?, r.u64()?, r.u64()?, r.u64()?];
    let rng = Rng::from_state(rng_state)
        .ok_or(ReadError::Invalid { field: "generator state", value: "all zero".into() })?;
    let out = Outputs { q_meas: Vec4::from(r.f64s::<4>()?), rhs_evaluations: r.i32()? };
    r.finish()?;
    Ok(PlantModel {
        set,
        tau,
        experiment_tolerance,
        params,
        dynamics,
        x,
        integrator,
        last_stage,
        rng,
        out,
        jacobians: std::cell::Cell::new(None),
    })
}
