//! The controller's FMU-state bytes: every field of a [`ControllerModel`] that is not
//! derived, as little-endian bit patterns, so that a restored instance continues bit for bit.
//!
//! Layout (version 1): the tag `CFTCTRL1`; the settings (every parameter, in the order of
//! [`write_settings`]); the inputs and the last good inputs; the phase (a code and two
//! flags, [`phase_fields`]) and the time; the controller's memories (`cft_control::controller::ControllerState`: both
//! estimator channels, the number of neighbours of the last sample, θ̂, the eq. 4.7
//! accumulators, the last step size and time, the sample count); the shown outputs. The
//! configuration is rebuilt from the settings, and the full sample of the current point
//! (used by the next step only while the inputs are fresh) is recomputed with the pure
//! `Controller::compute`.
//!
//! Reading checks every parameter and input by the same rules as the setters
//! (`ControllerModel::check_values`), so a value outside its domain is refused as it would
//! be by fmi2SetReal/fmi2SetInteger.
//!
//! The fields are written with fmi-runtime's `codec`.

use cft_control::controller::ControllerState;
use cft_control::error_index::AccumulatorSums;
use cft_control::velocity::{ChannelMemory, Estimate};
use cft_control::{ErrorIndices, Window};
use cft_model::Vec4;
use fmi_runtime::codec::{CodecError, StateReader as Reader, StateWriter as Writer};
use nalgebra::SVector;

use crate::model::{ControllerModel, Phase, Sample, Shown};
use crate::settings::{Settings, SettingsError};

const TAG: &[u8; 8] = b"CFTCTRL1";

/// Why bytes are not a controller state.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum ReadError {
    #[error(transparent)]
    Codec(#[from] CodecError),
    #[error("a stored parameter is refused: {0}")]
    Parameter(#[from] SettingsError),
    #[error("a stored parameter is refused: {0}")]
    Value(String),
}

/// Vec4 fields of the controller's state.
trait ReadVec4 {
    fn vec4(&mut self) -> Result<Vec4, CodecError>;
}

impl ReadVec4 for Reader<'_> {
    fn vec4(&mut self) -> Result<Vec4, CodecError> {
        Ok(Vec4::from(self.f64s::<4>()?))
    }
}

/// The settings, in the order [`read_settings`] replays them.
fn write_settings(w: &mut Writer<'_>, s: &Settings) {
    w.i32(s.robot);
    w.f64s(&s.armature);
    w.f64(s.k);
    w.i32(s.k_schedule_n);
    w.f64s(&s.k_schedule_t);
    w.f64s(&s.k_schedule_k);
    w.f64s(&s.kp);
    w.f64s(&s.kd);
    w.f64s(&s.gamma);
    w.f64s(&s.lambda);
    w.f64s(&s.theta_rel_error);
    w.f64s(&s.theta_hat0);
    w.bool(s.theta_hat0_absolute);
    w.i32(s.law);
    w.i32s(&s.joint_mode);
    w.i32(s.coupling);
    w.i32(s.n_neighbours);
    w.i32(s.velocity_estimator);
    w.f64(s.lowpass_cutoff);
    w.f64(s.observer_bandwidth);
    w.i32(s.first_sample);
    w.f64s(&s.x0);
    w.f64s(&s.amplitude);
    w.f64(s.omega);
    w.f64(s.phase);
    w.i32(s.branch);
    w.f64(s.index_from);
    w.f64(s.index_to);
}

fn read_settings(r: &mut Reader<'_>) -> Result<Settings, ReadError> {
    Ok(Settings {
        robot: r.i32()?,
        armature: r.f64s()?,
        k: r.f64()?,
        k_schedule_n: r.i32()?,
        k_schedule_t: r.f64s()?,
        k_schedule_k: r.f64s()?,
        kp: r.f64s()?,
        kd: r.f64s()?,
        gamma: r.f64s()?,
        lambda: r.f64s()?,
        theta_rel_error: r.f64s()?,
        theta_hat0: r.f64s()?,
        theta_hat0_absolute: r.bool("theta_hat0_absolute")?,
        law: r.i32()?,
        joint_mode: r.i32s()?,
        coupling: r.i32()?,
        n_neighbours: r.i32()?,
        velocity_estimator: r.i32()?,
        lowpass_cutoff: r.f64()?,
        observer_bandwidth: r.f64()?,
        first_sample: r.i32()?,
        x0: r.f64s()?,
        amplitude: r.f64s()?,
        omega: r.f64()?,
        phase: r.f64()?,
        branch: r.i32()?,
        index_from: r.f64()?,
        index_to: r.f64()?,
    })
}

fn write_channel(w: &mut Writer<'_>, c: &ChannelMemory) {
    w.f64s(c.last_y.as_slice());
    w.f64s(c.last.pos.as_slice());
    w.f64s(c.last.vel.as_slice());
    w.f64s(c.last.acc.as_slice());
    w.bool(c.started);
}

fn read_channel(r: &mut Reader<'_>) -> Result<ChannelMemory, ReadError> {
    Ok(ChannelMemory {
        last_y: r.vec4()?,
        last: Estimate { pos: r.vec4()?, vel: r.vec4()?, acc: r.vec4()? },
        started: r.bool("channel started")?,
    })
}

fn write_controller(w: &mut Writer<'_>, c: &ControllerState) {
    write_channel(w, &c.own);
    write_channel(w, &c.neighbours);
    w.u64(u64::from(c.n_last));
    w.f64s(c.theta_hat.as_slice());
    let e = &c.errors;
    w.f64(e.window.t1);
    w.f64(e.window.t2);
    w.f64s(e.s.as_slice());
    w.f64s(e.e.as_slice());
    w.f64s(e.e_sync.as_slice());
    w.f64(e.covered);
    w.f64(c.h_last);
    w.f64(c.t_last);
    w.u64(c.samples);
}

fn read_controller(r: &mut Reader<'_>) -> Result<ControllerState, ReadError> {
    let own = read_channel(r)?;
    let neighbours = read_channel(r)?;
    let n = r.u64()?;
    let n_last = u32::try_from(n)
        .map_err(|_| CodecError::Invalid { field: "n_last", value: n.to_string() })?;
    let theta_hat = SVector::<f64, 12>::from(r.f64s::<12>()?);
    let errors = AccumulatorSums {
        window: Window { t1: r.f64()?, t2: r.f64()? },
        s: r.vec4()?,
        e: r.vec4()?,
        e_sync: r.vec4()?,
        covered: r.f64()?,
    };
    Ok(ControllerState {
        own,
        neighbours,
        n_last,
        theta_hat,
        errors,
        h_last: r.f64()?,
        t_last: r.f64()?,
        samples: r.u64()?,
    })
}

fn write_shown(w: &mut Writer<'_>, s: &Shown) {
    for v in [&s.tau, &s.s, &s.sd, &s.e, &s.e_sync, &s.qd_est, &s.friction_hat] {
        w.f64s(v.as_slice());
    }
    w.f64s(s.theta_hat.as_slice());
    w.f64s(s.q_d.as_slice());
    w.f64s(s.qd_d.as_slice());
    w.f64(s.k);
    let i = &s.indices;
    w.f64s(i.s.as_slice());
    w.f64s(i.e.as_slice());
    w.f64s(i.e_sync.as_slice());
    w.f64(i.covered);
}

fn read_shown(r: &mut Reader<'_>) -> Result<Shown, ReadError> {
    Ok(Shown {
        tau: r.vec4()?,
        s: r.vec4()?,
        sd: r.vec4()?,
        e: r.vec4()?,
        e_sync: r.vec4()?,
        qd_est: r.vec4()?,
        friction_hat: r.vec4()?,
        theta_hat: SVector::<f64, 12>::from(r.f64s::<12>()?),
        q_d: r.vec4()?,
        qd_d: r.vec4()?,
        k: r.f64()?,
        indices: ErrorIndices { s: r.vec4()?, e: r.vec4()?, e_sync: r.vec4()?, covered: r.f64()? },
    })
}

/// The phase as stored: a code, "the settings may be inconsistent (rebuild before use)",
/// and "the sample is compute(t, inputs)". (The desired-trajectory sample kept while running
/// is derived: not stored.)
fn phase_fields(p: Phase) -> (i32, bool, bool) {
    match p {
        Phase::Instantiated => (0, true, true),
        Phase::Initializing { stale } => (1, stale, true),
        Phase::Running { sample, .. } => {
            let held = matches!(
                sample,
                Sample::Held | Sample::InputsSet { held: true } | Sample::Refused { held: true }
            );
            (2, false, !held)
        }
    }
}

pub fn write(m: &ControllerModel, out: &mut Vec<u8>) {
    let mut w = Writer::new(out, TAG);
    write_settings(&mut w, &m.set);
    let (code, stale, fresh) = phase_fields(m.phase);
    w.bool(stale);
    for v in [&m.q, &m.q_other, &m.good_q, &m.good_q_other] {
        w.f64s(v.as_slice());
    }
    w.i32(code);
    w.f64(m.t);
    w.bool(fresh);
    write_controller(&mut w, &m.ctrl.state());
    write_shown(&mut w, &m.shown);
}

pub fn read(bytes: &[u8]) -> Result<ControllerModel, ReadError> {
    let mut r = Reader::new(bytes, TAG)?;
    let set = read_settings(&mut r)?;
    let stale = r.bool("stale")?;
    let (q, q_other, good_q, good_q_other) = (r.vec4()?, r.vec4()?, r.vec4()?, r.vec4()?);
    let code = r.i32()?;
    let t = r.f64()?;
    let fresh = r.bool("fresh")?;
    let phase = match code {
        0 => Phase::Instantiated,
        1 => Phase::Initializing { stale },
        2 => Phase::Running {
            sample: if fresh { Sample::Fresh } else { Sample::Held },
            desired: None,
        },
        p => {
            return Err(CodecError::Invalid { field: "phase", value: p.to_string() }.into());
        }
    };
    let state = read_controller(&mut r)?;
    let shown = read_shown(&mut r)?;
    r.finish()?;
    // While the settings are being changed (before initialization ends) they may be
    // inconsistent; `stale` then makes the next use rebuild the controller from them.
    // (The configuration is validated once, in building the controller.)
    let ctrl = match set.controller_with(&state) {
        Ok(c) => c,
        Err(e) if !stale => return Err(e.into()),
        Err(_) => Settings::default().controller_with(&state)?,
    };
    let sample = ctrl.compute(t, &set.inputs(&q, &q_other));
    let m =
        ControllerModel { set, q, q_other, good_q, good_q_other, phase, t, ctrl, sample, shown };
    m.check_values().map_err(ReadError::Value)?;
    Ok(m)
}
