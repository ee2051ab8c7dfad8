//! The plant's FMU-state bytes: every field of a [`PlantModel`] that is not derived, as
//! little-endian bit patterns, so that a restored instance continues bit for bit.
//!
//! Layout (version 1): the tag `CFTPLNT1`, then the parameters (robot, armature, theta_scale,
//! q0, qd0, encoder resolution and noise, seed, tolerances, max_substeps), the inputs τ, the
//! experiment tolerance, the state x, the integrator's carried step size, the generator
//! state and the outputs. The derived parameters (Table B.1 × theta_scale, armature) are
//! recomputed, deterministically, from the stored ones.

use fmi2_slave::codec::{CodecError, StateReader as Reader, StateWriter as Writer};

use crate::encoder::{Encoder, Rng};
use crate::integrator::DormandPrince;
use crate::plant::{Outputs, PlantModel, Settable, State, derive_parameters};
use cft_model::Vec4;

const TAG: &[u8; 8] = b"CFTPLNT1";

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
    w.f64s(p.tau.as_slice());
    w.option(p.experiment_tolerance);
    w.f64s(p.x.as_slice());
    w.option(p.integrator.carried_step());
    p.rng.state().iter().for_each(|&v| w.u64(v));
    let o = &p.out;
    w.f64s(o.q_meas.as_slice());
    w.f64s(o.x_c.as_slice());
    w.f64(o.min_eig_m);
    w.f64(o.kinetic_energy);
    w.f64(o.potential_energy);
    w.i32(o.rhs_evaluations);
}

pub fn read(bytes: &[u8]) -> Result<PlantModel, ReadError> {
    let mut r = Reader::new(bytes, TAG)?;
    let robot = r.i32()?;
    if robot != 1 && robot != 2 {
        return Err(ReadError::Invalid {
            field: "robot",
            value: robot.to_string(),
        });
    }
    let set = Settable {
        robot,
        armature: r.f64s()?,
        theta_scale: r.f64s()?,
        q0: r.f64s()?,
        qd0: r.f64s()?,
        encoder: Encoder {
            resolution: r.f64s()?,
            noise_std: r.f64s()?,
        },
        noise_seed: r.i32()?,
        rel_tol: r.f64()?,
        abs_tol: r.f64()?,
        max_substeps: r.i32()?,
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
    let integrator = DormandPrince::with_carried_step(r.option("carried step")?);
    let rng_state = [r.u64()?, r.u64()?, r.u64()?, r.u64()?];
    let rng = Rng::from_state(rng_state).ok_or(ReadError::Invalid {
        field: "generator state",
        value: "all zero".into(),
    })?;
    let out = Outputs {
        q_meas: Vec4::from(r.f64s::<4>()?),
        x_c: Vec4::from(r.f64s::<4>()?),
        min_eig_m: r.f64()?,
        kinetic_energy: r.f64()?,
        potential_energy: r.f64()?,
        rhs_evaluations: r.i32()?,
    };
    r.finish()?;
    let params = derive_parameters(&set);
    Ok(PlantModel {
        set,
        tau,
        experiment_tolerance,
        params,
        x,
        integrator,
        rng,
        out,
    })
}
