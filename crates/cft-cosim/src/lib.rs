//! `cft-cosim`: the two-robot co-simulation master.
//!
//! Loads the packaged `cft_plant.fmu` and `cft_controller.fmu` with the `fmi` crate's FMI 2.0
//! importer, instantiates two plants and two controllers, couples them Gauss–Seidel at the
//! scenario's step (2 kHz by default, see [`run`]), and writes per run a CSV of every
//! output, PNG plots of the report's figures and a table of error indices (eq. 4.7).

pub mod fmu_log;
pub mod plot;
pub mod run;
pub mod scenario;
pub mod slave;

use std::fmt::Write as _;

pub use run::{INDEX_SIGNALS, RunResult, WindowIndices};
pub use scenario::Scenario;

/// The error-index table of a scenario's runs, as Markdown: one row per run and window;
/// with exactly two runs, a last row per window with the ratio first/second.
pub fn index_table(scenario: &Scenario, runs: &[RunResult]) -> String {
    let mut s = String::new();
    let j = scenario.index_joint;
    let _ = writeln!(
        s,
        "| run | window [s] | {} |",
        INDEX_SIGNALS.map(|n| format!("{n} (q{})", [1, 2, 4, 5][j - 1])).join(" | ")
    );
    let _ = writeln!(s, "|---|---|{}", "---|".repeat(INDEX_SIGNALS.len()));
    for r in runs {
        for w in &r.indices {
            let v: Vec<String> = w.values.iter().map(|x| format!("{x:.4e}")).collect();
            let _ = writeln!(
                s,
                "| {} | {}–{} | {} |",
                r.name,
                w.window.from,
                w.window.to,
                v.join(" | ")
            );
        }
    }
    if let [a, b] = runs {
        for (wa, wb) in a.indices.iter().zip(&b.indices) {
            let v: Vec<String> =
                wa.values.iter().zip(&wb.values).map(|(x, y)| format!("{:.3}×", x / y)).collect();
            let _ = writeln!(
                s,
                "| ratio {} / {} | {}–{} | {} |",
                a.name,
                b.name,
                wa.window.from,
                wa.window.to,
                v.join(" | ")
            );
        }
    }
    s
}
