//! Helpers shared by the controller's `Model`-trait tests (`mod support;` in each file).

use fmi_runtime::{Experiment, Model, ModelError};
use fmu_controller::ControllerModel;

/// An experiment from t = 0 without stop time or tolerance.
pub fn experiment() -> Experiment {
    Experiment { start_time: 0.0, stop_time: None, tolerance: None }
}

/// Set Reals as one fmi2SetReal call does: store every value, then `values_set`.
pub fn set_reals(m: &mut ControllerModel, first: u32, values: &[f64]) -> Result<(), ModelError> {
    for (i, &v) in values.iter().enumerate() {
        m.set_real(first + i as u32, v)?;
    }
    m.values_set()
}
