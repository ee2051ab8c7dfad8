//! `cft-cosim`: the co-simulation master of N CFT robots.
//!
//! Loads the packaged `cft_plant.fmu` and `cft_controller.fmu` (FMI 2.0, [`fmi2`], or with
//! `--fmi 3` the FMI 3.0 ones of `<fmus>/fmi3/`, [`fmi3`]),
//! instantiates one plant and one controller per robot, couples them Gauss–Seidel at the
//! scenario's step (2 kHz by default, see [`run`]) with each controller seeing the mean of its
//! neighbours ([`topology`], eq. 4.6), and writes per run a CSV of every output (streamed),
//! PNG plots of the report's figures and a table of error indices (eq. 4.7), into an output
//! folder that is swapped in whole ([`output`]).

pub mod axis;
pub mod binary_cache;
pub mod declared;
pub mod fmi;
pub mod fmi2;
pub mod fmi3;
pub mod fmu_archive;
pub mod fmu_log;
pub mod index;
pub mod interrupt;
pub mod linearize;
pub mod loaded;
pub mod model_description;
pub mod output;
pub mod overrides;
pub mod page;
pub mod participant;
pub mod plot;
pub mod realtime;
pub mod record;
pub mod report;
pub mod run;
pub mod scenario;
pub mod sci;
pub mod timing;
pub mod topology;

/// The FMI 2.0 participant under its former name.
pub use fmi2 as slave;
pub use index::index_table;
pub use participant::{Component, Kind, Participant, SlaveError};
pub use run::{INDEX_SIGNALS, ROBOT_SIGNALS, RunResult, WindowIndices};
pub use scenario::Scenario;
pub use topology::Topology;
