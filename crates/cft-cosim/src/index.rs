//! The error-index tables (eq. 4.7) of a scenario's runs, as Markdown.
//!
//! Two robots: the report's table, one row per run and window with e11, e22, e21, s1, s2,
//! and with exactly two runs a last row per window with the ratio first/second. Any other
//! number of robots: one row per run, window and robot with e_ii, e_sync,i, s_i and
//! q_i − q̄, and per run and window a row with the mean over the robots.

use std::fmt::Write as _;

use crate::run::{INDEX_SIGNALS, ROBOT_SIGNALS, RunResult};
use crate::scenario::Scenario;

/// The index table of `runs` (see the module documentation).
pub fn index_table(scenario: &Scenario, runs: &[RunResult]) -> String {
    if runs.iter().all(|r| r.robots == 2) {
        pair_table(scenario, runs)
    } else {
        robot_table(scenario, runs)
    }
}

fn joint(scenario: &Scenario) -> usize {
    [1, 2, 4, 5][scenario.index_joint - 1]
}

fn pair_table(scenario: &Scenario, runs: &[RunResult]) -> String {
    let mut s = String::new();
    let q = joint(scenario);
    let _ = writeln!(
        s,
        "| run | window [s] | {} |",
        INDEX_SIGNALS.map(|n| format!("{n} (q{q})")).join(" | ")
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

fn robot_table(scenario: &Scenario, runs: &[RunResult]) -> String {
    let mut s = String::new();
    let q = joint(scenario);
    let _ = writeln!(
        s,
        "| run | window [s] | robot | {} |",
        ROBOT_SIGNALS.map(|n| format!("{n} (q{q})")).join(" | ")
    );
    let _ = writeln!(s, "|---|---|---|{}", "---|".repeat(ROBOT_SIGNALS.len()));
    for r in runs {
        for w in &r.indices {
            let window = format!("{}–{}", w.window.from, w.window.to);
            for (i, v) in w.robots.iter().enumerate() {
                let v: Vec<String> = v.iter().map(|x| format!("{x:.4e}")).collect();
                let _ = writeln!(s, "| {} | {window} | {} | {} |", r.name, i + 1, v.join(" | "));
            }
            let n = w.robots.len().max(1) as f64;
            let mean: Vec<String> = (0..ROBOT_SIGNALS.len())
                .map(|k| format!("{:.4e}", w.robots.iter().map(|v| v[k]).sum::<f64>() / n))
                .collect();
            let _ = writeln!(s, "| {} | {window} | mean | {} |", r.name, mean.join(" | "));
        }
    }
    s
}
