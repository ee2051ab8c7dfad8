//! The co-simulation loop: 2 plants and 2 controllers, Gauss–Seidel at a fixed step.
//!
//! At each communication point t_n the master
//! 1. reads each plant's measured position `q_meas` (the plant's state at t_n),
//! 2. gives controller i its robot's position as `q` and the other robot's as `q_other`,
//! 3. reads each controller's `tau` — a direct-feedthrough output computed from the
//!    positions at t_n (the controller FMU declares that dependency) — and sets it on its
//!    plant, to be held over [t_n, t_n + h),
//! 4. steps all four instances from t_n to t_n + h.
//!
//! So τ over [t_n, t_n + h) is computed from the positions at t_n with no extra delay, as on
//! the report's dSPACE system at 2 kHz. Time is t_n = n·h (no accumulated drift).
//!
//! Error indices (eq. 4.7), (1/(t2 − t1)) ∫ e(τ)² dτ, are accumulated at every sample by the
//! rectangle rule over the samples t_n ∈ [t1, t2), for one joint (the scenario's
//! `index_joint`; the report's tables are for q1).

use std::path::Path;

use crate::scenario::{Params, Scenario, Setup, Window};
use crate::slave::{Fmu, Slave, SlaveError};

/// The signals of the report's error tables, in this order: e11 = q1 − q_d of robot 1,
/// e22 = q2 − q_d of robot 2, e21 = q2 − q1 (robot 2's e_sync), s1, s2 (eqs. 3.3–3.5).
pub const INDEX_SIGNALS: [&str; 5] = ["e11", "e22", "e21", "s1", "s2"];

/// Error indices of one window.
#[derive(Clone, Debug, PartialEq)]
pub struct WindowIndices {
    pub window: Window,
    /// In the order of [`INDEX_SIGNALS`].
    pub values: [f64; 5],
}

/// What one run produced.
pub struct RunResult {
    pub name: String,
    /// `instance.variable` for every recorded Real output, after `time`.
    pub columns: Vec<String>,
    /// Recorded samples (every `record_every`-th), each `[time, columns...]`.
    pub rows: Vec<Vec<f64>>,
    pub indices: Vec<WindowIndices>,
    /// Wall-clock seconds the stepping loop took.
    pub wall_seconds: f64,
    pub steps: usize,
}

impl RunResult {
    /// The recorded series of a column, if it exists.
    pub fn column(&self, name: &str) -> Option<Vec<f64>> {
        let i = self.columns.iter().position(|c| c == name)?;
        Some(self.rows.iter().map(|r| r[i + 1]).collect())
    }

    pub fn time(&self) -> Vec<f64> {
        self.rows.iter().map(|r| r[0]).collect()
    }

    pub fn write_csv(&self, path: &Path) -> std::io::Result<()> {
        use std::io::Write;
        let mut w = std::io::BufWriter::new(std::fs::File::create(path)?);
        write!(w, "time")?;
        for c in &self.columns {
            write!(w, ",{c}")?;
        }
        writeln!(w)?;
        for r in &self.rows {
            let mut first = true;
            for x in r {
                if !first {
                    write!(w, ",")?;
                }
                first = false;
                write!(w, "{x:e}")?;
            }
            writeln!(w)?;
        }
        w.flush()
    }
}

#[derive(Debug, thiserror::Error)]
pub enum RunError {
    #[error(transparent)]
    Slave(#[from] SlaveError),
    /// A call failed during the stepping loop. `partial` holds the rows recorded before `t`
    /// (every `record_every`-th communication point, as in a successful run; no row is added
    /// at `t`, where the instances stepped before the failing one are already at t + h), so
    /// that the run that failed can still be looked at; its `indices` are empty.
    #[error("at t = {t:.6} s: {source}")]
    Step { t: f64, source: SlaveError, partial: Box<RunResult> },
}

impl std::fmt::Debug for RunResult {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("RunResult")
            .field("name", &self.name)
            .field("columns", &self.columns.len())
            .field("rows", &self.rows.len())
            .field("steps", &self.steps)
            .finish_non_exhaustive()
    }
}

fn names(base: &str) -> Vec<String> {
    (1..=4).map(|i| format!("{base}[{i}]")).collect()
}

fn configure(slave: &mut Slave<'_>, params: &Params, stop: f64) -> Result<(), SlaveError> {
    for (name, value) in params {
        slave.set_start(name, value)?;
    }
    slave.setup(stop)?;
    slave.enter_initialization()?;
    Ok(())
}

/// Progress callback: (simulated time, duration).
pub type Progress<'a> = &'a mut dyn FnMut(f64, f64);

/// Run one setup of a scenario with the two FMUs.
pub fn run(
    scenario: &Scenario,
    name: &str,
    setup: &Setup,
    plant: &Fmu,
    controller: &Fmu,
    progress: Progress<'_>,
) -> Result<RunResult, RunError> {
    let h = scenario.step;
    let steps = (scenario.duration / h).round() as usize;
    let stop = steps as f64 * h;

    let mut p1 = plant.instantiate("plant1")?;
    let mut p2 = plant.instantiate("plant2")?;
    let mut c1 = controller.instantiate("controller1")?;
    let mut c2 = controller.instantiate("controller2")?;
    configure(&mut p1, &setup.plant1, stop)?;
    configure(&mut p2, &setup.plant2, stop)?;
    configure(&mut c1, &setup.controller1, stop)?;
    configure(&mut c2, &setup.controller2, stop)?;

    let q_meas = p1.real_vrs(&names("q_meas"))?;
    let plant_tau = p1.real_vrs(&names("tau"))?;
    let mut controller_in = c1.real_vrs(&names("q"))?;
    controller_in.extend(c1.real_vrs(&names("q_other"))?);
    let controller_tau = c1.real_vrs(&names("tau"))?;
    let j = scenario.index_joint;
    let idx_vrs = c1.real_vrs(&[format!("e[{j}]"), format!("e_sync[{j}]"), format!("s[{j}]")])?;

    // Every Real output of every instance is recorded.
    let plant_outputs = plant.real_outputs();
    let controller_outputs = controller.real_outputs();
    let plant_out_vrs = p1.real_vrs(&plant_outputs)?;
    let controller_out_vrs = c1.real_vrs(&controller_outputs)?;
    let mut columns = vec![];
    for inst in ["plant1", "plant2"] {
        columns.extend(plant_outputs.iter().map(|n| format!("{inst}.{n}")));
    }
    for inst in ["controller1", "controller2"] {
        columns.extend(controller_outputs.iter().map(|n| format!("{inst}.{n}")));
    }

    let mut q1 = [0.0; 4];
    let mut q2 = [0.0; 4];
    let mut inputs = [0.0; 8];
    let mut tau = [0.0; 4];
    let mut idx1 = [0.0; 3];
    let mut idx2 = [0.0; 3];
    let mut sums = vec![[0.0f64; 5]; scenario.windows.len()];
    let mut rows = Vec::with_capacity(steps / scenario.record_every + 2);
    let mut pbuf = vec![0.0; plant_out_vrs.len()];
    let mut cbuf = vec![0.0; controller_out_vrs.len()];

    // Inputs must be valid before initialization ends: give the controllers the plants'
    // initial positions (the plants' outputs are available in initialization mode).
    p1.exit_initialization()?;
    p2.exit_initialization()?;
    p1.get_real(&q_meas, &mut q1)?;
    p2.get_real(&q_meas, &mut q2)?;
    set_positions(&mut c1, &controller_in, &q1, &q2, &mut inputs)?;
    set_positions(&mut c2, &controller_in, &q2, &q1, &mut inputs)?;
    c1.exit_initialization()?;
    c2.exit_initialization()?;

    let started = std::time::Instant::now();
    // The stepping loop; a failure leaves the rows recorded so far in `rows`.
    let mut stepping = || -> Result<(), (f64, SlaveError)> {
        for n in 0..=steps {
            let t = n as f64 * h;
            let at = |source| (t, source);
            p1.get_real(&q_meas, &mut q1).map_err(at)?;
            p2.get_real(&q_meas, &mut q2).map_err(at)?;
            set_positions(&mut c1, &controller_in, &q1, &q2, &mut inputs).map_err(at)?;
            set_positions(&mut c2, &controller_in, &q2, &q1, &mut inputs).map_err(at)?;
            c1.get_real(&controller_tau, &mut tau).map_err(at)?;
            p1.set_real(&plant_tau, &tau).map_err(at)?;
            c2.get_real(&controller_tau, &mut tau).map_err(at)?;
            p2.set_real(&plant_tau, &tau).map_err(at)?;

            if !scenario.windows.is_empty() {
                c1.get_real(&idx_vrs, &mut idx1).map_err(at)?;
                c2.get_real(&idx_vrs, &mut idx2).map_err(at)?;
                let sample = [idx1[0], idx2[0], idx2[1], idx1[2], idx2[2]];
                for (w, sum) in scenario.windows.iter().zip(sums.iter_mut()) {
                    if t >= w.from && t < w.to {
                        for (s, e) in sum.iter_mut().zip(sample) {
                            *s += e * e * h;
                        }
                    }
                }
            }
            if n % scenario.record_every == 0 || n == steps {
                let mut row = Vec::with_capacity(columns.len() + 1);
                row.push(t);
                for p in [&mut p1, &mut p2] {
                    p.get_real(&plant_out_vrs, &mut pbuf).map_err(at)?;
                    row.extend_from_slice(&pbuf);
                }
                for c in [&mut c1, &mut c2] {
                    c.get_real(&controller_out_vrs, &mut cbuf).map_err(at)?;
                    row.extend_from_slice(&cbuf);
                }
                rows.push(row);
            }
            if n == steps {
                break;
            }
            for s in [&mut p1, &mut p2, &mut c1, &mut c2] {
                s.do_step(t, h).map_err(at)?;
            }
            if n % 2000 == 0 {
                progress(t, stop);
            }
        }
        Ok(())
    };
    if let Err((t, source)) = stepping() {
        let wall_seconds = started.elapsed().as_secs_f64();
        let steps_done = (t / h).round() as usize;
        let partial = RunResult {
            name: name.to_string(),
            columns,
            rows,
            indices: vec![],
            wall_seconds,
            steps: steps_done,
        };
        return Err(RunError::Step { t, source, partial: Box::new(partial) });
    }
    let wall_seconds = started.elapsed().as_secs_f64();
    progress(stop, stop);
    for s in [&mut p1, &mut p2, &mut c1, &mut c2] {
        s.terminate()?;
    }
    let indices = scenario
        .windows
        .iter()
        .zip(sums)
        .map(|(w, sum)| WindowIndices {
            window: w.clone(),
            values: sum.map(|s| s / (w.to - w.from)),
        })
        .collect();
    Ok(RunResult { name: name.to_string(), columns, rows, indices, wall_seconds, steps })
}

fn set_positions(
    c: &mut Slave<'_>,
    vrs: &[u32],
    own: &[f64; 4],
    other: &[f64; 4],
    buf: &mut [f64; 8],
) -> Result<(), SlaveError> {
    buf[..4].copy_from_slice(own);
    buf[4..].copy_from_slice(other);
    c.set_real(vrs, buf)
}
