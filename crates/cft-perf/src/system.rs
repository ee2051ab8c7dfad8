//! The closed loop of N robots (N plants + N controllers) at a fixed communication step,
//! Gauss–Seidel, with exactly the call sequence of `cft_cosim::run::run` for N = 2:
//!
//! 1. read every plant's `q_meas` (its state at t_n);
//! 2. give controller i its own position as `q` and the MEAN of its neighbours' positions
//!    as `q_other` (one fmi2SetReal of 8 values), with `n_neighbours` set at start;
//! 3. read controller i's `tau` (direct feedthrough from the positions at t_n) and set it on
//!    plant i;
//! 4. if the scenario has error-index windows, read `e`, `e_sync`, `s` of the index joint
//!    from every controller and accumulate the squares (eq. 4.7);
//! 5. every `record_every` samples, read every Real output of every instance into a row;
//! 6. step the plants, then the controllers, from t_n = n·h to t_n + h.
//!
//! The loop is generic over [`Participant`], so the same code drives the FMUs through the
//! C ABI ([`crate::slave::FmiSlave`]) and the models directly ([`crate::slave::NativeSlave`]).
//!
//! Neighbours ([`Topology`]): the report's pair is N = 2 (each robot sees the other). For
//! N > 2, `Ring` couples robot i to i ± 1, `AllToAll` to every other robot; the controller
//! FMU takes the mean of the neighbours' positions and their number (`n_neighbours`).

use cft_cosim::scenario::{Params, Scenario, Setup};

use crate::slave::{Participant, SlaveError, real_outputs};

/// Who sees whom.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Topology {
    /// Robot i sees robots i − 1 and i + 1 (mod N).
    Ring,
    /// Every robot sees every other robot.
    AllToAll,
}

impl Topology {
    /// The neighbours of robot `i` of `n` (sorted, without `i`, without repeats).
    pub fn neighbours(self, n: usize, i: usize) -> Vec<usize> {
        let mut v: Vec<usize> = match self {
            Topology::Ring if n > 1 => vec![(i + n - 1) % n, (i + 1) % n],
            Topology::Ring => vec![],
            Topology::AllToAll => (0..n).collect(),
        };
        v.retain(|&j| j != i);
        v.sort_unstable();
        v.dedup();
        v
    }

    pub fn name(self) -> &'static str {
        match self {
            Topology::Ring => "ring",
            Topology::AllToAll => "all-to-all",
        }
    }
}

/// Why a loop run failed.
#[derive(Debug, thiserror::Error)]
pub enum LoopError {
    #[error(transparent)]
    Slave(#[from] SlaveError),
    #[error("at t = {t} s: {source}")]
    Step { t: f64, source: SlaveError },
    #[error(
        "a system needs at least one robot and as many controllers as plants, got {plants} plants and {controllers} controllers"
    )]
    Shape { plants: usize, controllers: usize },
}

/// What one loop run produced.
#[derive(Clone, Debug)]
pub struct LoopResult {
    /// Wall-clock seconds of the stepping loop only (as `cft_cosim::RunResult::wall_seconds`).
    pub wall_seconds: f64,
    /// CPU seconds of the stepping loop ([`crate::thread_cpu_seconds`]); for
    /// [`crate::run_cosim`] of the whole call (instantiation included).
    pub cpu_seconds: f64,
    pub steps: usize,
    /// Simulated seconds.
    pub simulated: f64,
    /// Recorded rows `[t, plant outputs..., controller outputs...]`.
    pub rows: Vec<Vec<f64>>,
    /// Σ of the squared index signals over every sample (only to keep the work of step 4).
    pub index_sums: Vec<f64>,
    /// Right-hand-side evaluations of all plants together, if they were counted.
    pub rhs_evaluations: Option<u64>,
}

impl LoopResult {
    /// Simulated seconds per wall second.
    pub fn real_time_factor(&self) -> f64 {
        self.simulated / self.wall_seconds
    }

    /// Simulated seconds per CPU second.
    pub fn cpu_real_time_factor(&self) -> f64 {
        self.simulated / self.cpu_seconds
    }

    /// CPU seconds per simulated second.
    pub fn cost_per_simulated_second(&self) -> f64 {
        self.cpu_seconds / self.simulated
    }
}

/// The start values of robot `i` (0-based): robots alternate between the scenario's
/// `plant1`/`controller1` and `plant2`/`controller2` tables.
pub fn robot_params(setup: &Setup, i: usize) -> (&Params, &Params) {
    if i.is_multiple_of(2) {
        (&setup.plant1, &setup.controller1)
    } else {
        (&setup.plant2, &setup.controller2)
    }
}

/// Sets the start values, `fmi2SetupExperiment` and enters initialization.
pub fn configure<P: Participant>(p: &mut P, params: &Params, stop: f64) -> Result<(), SlaveError> {
    for (name, value) in params {
        p.set_start(name, value)?;
    }
    p.setup(stop)?;
    p.enter_initialization()
}

/// Builds the N-robot system from a scenario setup: `make_plant(name)` and
/// `make_controller(name)` create one participant each; every controller gets the
/// `n_neighbours` of the topology.
pub fn build<P, C>(
    n: usize,
    topology: Topology,
    setup: &Setup,
    stop: f64,
    mut make_plant: impl FnMut(&str) -> Result<P, SlaveError>,
    mut make_controller: impl FnMut(&str) -> Result<C, SlaveError>,
) -> Result<(Vec<P>, Vec<C>), SlaveError>
where
    P: Participant,
    C: Participant,
{
    let mut plants = Vec::with_capacity(n);
    let mut controllers = Vec::with_capacity(n);
    for i in 0..n {
        let (plant_params, controller_params) = robot_params(setup, i);
        let mut p = make_plant(&format!("plant{}", i + 1))?;
        configure(&mut p, plant_params, stop)?;
        plants.push(p);
        let mut c = make_controller(&format!("controller{}", i + 1))?;
        let mut params = controller_params.clone();
        let neighbours = topology.neighbours(n, i).len();
        params.insert("n_neighbours".into(), toml::Value::Integer(neighbours as i64));
        configure(&mut c, &params, stop)?;
        controllers.push(c);
    }
    Ok((plants, controllers))
}

fn names(base: &str) -> Vec<String> {
    (1..=4).map(|i| format!("{base}[{i}]")).collect()
}

/// Options of one loop run beyond the scenario.
#[derive(Clone, Copy, Debug, Default)]
pub struct LoopOptions {
    /// Read every plant's `rhs_evaluations` after every step (extra calls: not for timing).
    pub count_evaluations: bool,
}

/// Runs the loop over the scenario's duration and step (see the module documentation).
/// `topology` gives the neighbours; the participants come from [`build`].
pub fn run<P: Participant, C: Participant>(
    scenario: &Scenario,
    topology: Topology,
    mut plants: Vec<P>,
    mut controllers: Vec<C>,
    options: LoopOptions,
) -> Result<LoopResult, LoopError> {
    let n = plants.len();
    if n == 0 || controllers.len() != n {
        return Err(LoopError::Shape { plants: n, controllers: controllers.len() });
    }
    let h = scenario.step;
    let steps = (scenario.duration / h).round() as usize;
    let neighbours: Vec<Vec<usize>> = (0..n).map(|i| topology.neighbours(n, i)).collect();

    let q_meas = plants[0].real_vrs(&names("q_meas"))?;
    let plant_tau = plants[0].real_vrs(&names("tau"))?;
    let mut controller_in = controllers[0].real_vrs(&names("q"))?;
    controller_in.extend(controllers[0].real_vrs(&names("q_other"))?);
    let controller_tau = controllers[0].real_vrs(&names("tau"))?;
    let j = scenario.index_joint;
    let idx_vrs =
        controllers[0].real_vrs(&[format!("e[{j}]"), format!("e_sync[{j}]"), format!("s[{j}]")])?;
    let plant_out_vrs = plants[0].real_vrs(&real_outputs(plants[0].interface()))?;
    let controller_out_vrs = controllers[0].real_vrs(&real_outputs(controllers[0].interface()))?;
    let rhs_vr = if options.count_evaluations {
        Some(plants[0].integer_vr("rhs_evaluations")?)
    } else {
        None
    };

    let mut q = vec![[0.0f64; 4]; n];
    let mut inputs = [0.0; 8];
    let mut tau = [0.0; 4];
    let mut idx = [0.0; 3];
    let mut index_sums = vec![0.0; 3 * n];
    let mut rows = Vec::with_capacity(steps / scenario.record_every + 2);
    let row_len = 1 + n * (plant_out_vrs.len() + controller_out_vrs.len());
    let mut pbuf = vec![0.0; plant_out_vrs.len()];
    let mut cbuf = vec![0.0; controller_out_vrs.len()];
    let mut evaluations = 0u64;
    let mut count = [0i32; 1];

    let set_inputs = |c: &mut C, i: usize, q: &[[f64; 4]], inputs: &mut [f64; 8]| {
        inputs[..4].copy_from_slice(&q[i]);
        let others = &neighbours[i];
        let mut mean = [0.0; 4];
        if others.is_empty() {
            mean = q[i];
        } else {
            for &k in others {
                for (m, x) in mean.iter_mut().zip(&q[k]) {
                    *m += x;
                }
            }
            let w = 1.0 / others.len() as f64;
            for m in &mut mean {
                *m *= w;
            }
        }
        inputs[4..].copy_from_slice(&mean);
        c.set_real(&controller_in, inputs)
    };

    for p in &mut plants {
        p.exit_initialization()?;
    }
    for (i, p) in plants.iter_mut().enumerate() {
        p.get_real(&q_meas, &mut q[i])?;
    }
    for (i, c) in controllers.iter_mut().enumerate() {
        set_inputs(c, i, &q, &mut inputs)?;
    }
    for c in &mut controllers {
        c.exit_initialization()?;
    }

    let started = std::time::Instant::now();
    let cpu_started = crate::thread_cpu_seconds();
    for step in 0..=steps {
        let t = step as f64 * h;
        let at = |source| LoopError::Step { t, source };
        for (i, p) in plants.iter_mut().enumerate() {
            p.get_real(&q_meas, &mut q[i]).map_err(at)?;
        }
        for (i, c) in controllers.iter_mut().enumerate() {
            set_inputs(c, i, &q, &mut inputs).map_err(at)?;
        }
        for (c, p) in controllers.iter_mut().zip(plants.iter_mut()) {
            c.get_real(&controller_tau, &mut tau).map_err(at)?;
            p.set_real(&plant_tau, &tau).map_err(at)?;
        }
        if !scenario.windows.is_empty() {
            for (i, c) in controllers.iter_mut().enumerate() {
                c.get_real(&idx_vrs, &mut idx).map_err(at)?;
                for (s, e) in index_sums[3 * i..3 * i + 3].iter_mut().zip(idx) {
                    *s += e * e * h;
                }
            }
        }
        if step % scenario.record_every == 0 || step == steps {
            let mut row = Vec::with_capacity(row_len);
            row.push(t);
            for p in &mut plants {
                p.get_real(&plant_out_vrs, &mut pbuf).map_err(at)?;
                row.extend_from_slice(&pbuf);
            }
            for c in &mut controllers {
                c.get_real(&controller_out_vrs, &mut cbuf).map_err(at)?;
                row.extend_from_slice(&cbuf);
            }
            rows.push(row);
        }
        if step == steps {
            break;
        }
        for p in &mut plants {
            p.do_step(t, h).map_err(at)?;
            if let Some(vr) = rhs_vr {
                p.get_integer(&[vr], &mut count).map_err(at)?;
                evaluations += count[0] as u64;
            }
        }
        for c in &mut controllers {
            c.do_step(t, h).map_err(at)?;
        }
    }
    let cpu_seconds = crate::thread_cpu_seconds() - cpu_started;
    let wall_seconds = started.elapsed().as_secs_f64();
    Ok(LoopResult {
        wall_seconds,
        cpu_seconds,
        steps,
        simulated: steps as f64 * h,
        rows,
        index_sums,
        rhs_evaluations: rhs_vr.map(|_| evaluations),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ring_and_all_to_all_neighbours_exclude_self_and_have_the_expected_count() {
        for n in 2..=9 {
            for i in 0..n {
                let ring = Topology::Ring.neighbours(n, i);
                let all = Topology::AllToAll.neighbours(n, i);
                assert!(!ring.contains(&i) && !all.contains(&i));
                assert_eq!(ring.len(), if n == 2 { 1 } else { 2 }, "ring of {n}");
                assert_eq!(all.len(), n - 1);
                assert!(ring.iter().all(|j| all.contains(j)));
            }
        }
    }

    #[test]
    fn two_robots_see_each_other_in_both_topologies() {
        for t in [Topology::Ring, Topology::AllToAll] {
            assert_eq!(t.neighbours(2, 0), vec![1]);
            assert_eq!(t.neighbours(2, 1), vec![0]);
        }
    }
}
