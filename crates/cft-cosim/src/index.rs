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
        // (An interrupted run's windows are cut where it stopped: only equal windows compare.)
        for (wa, wb) in a.indices.iter().zip(&b.indices).filter(|(x, y)| x.window == y.window) {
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::run::WindowIndices;
    use crate::scenario::Window;

    fn result(name: &str, robots: Vec<[f64; 4]>, window: (f64, f64)) -> RunResult {
        let values = match &robots[..] {
            [a, b, ..] => [a[0], b[0], b[1], a[2], b[2]],
            _ => [f64::NAN; 5],
        };
        RunResult {
            name: name.into(),
            columns: vec![],
            rows: vec![],
            recorded: 0,
            indices: vec![WindowIndices {
                window: Window { from: window.0, to: window.1 },
                values,
                robots: robots.clone(),
            }],
            wall_seconds: 1.0,
            cpu_seconds: None,
            steps: 0,
            robots: robots.len(),
            counted: None,
        }
    }

    fn scenario() -> Scenario {
        Scenario::parse("name = \"t\"\nduration = 1.0\n").unwrap()
    }

    #[test]
    fn two_robots_give_the_reports_table_with_a_ratio_row_for_equal_windows_only() {
        let a = result("a", vec![[1.0, 2.0, 3.0, 0.0], [4.0, 5.0, 6.0, 0.0]], (0.0, 1.0));
        let b = result("b", vec![[2.0, 2.0, 2.0, 0.0], [2.0, 2.0, 2.0, 0.0]], (0.0, 1.0));
        let t = index_table(&scenario(), &[a, b]);
        assert!(t.starts_with("| run | window [s] | e11 (q1) | e22 (q1) | e21 (q1) | s1 (q1) |"));
        assert!(
            t.contains("| a | 0–1 | 1.0000e0 | 4.0000e0 | 5.0000e0 | 3.0000e0 | 6.0000e0 |"),
            "{t}"
        );
        assert!(
            t.contains("| ratio a / b | 0–1 | 0.500× | 2.000× | 2.500× | 1.500× | 3.000× |"),
            "{t}"
        );
        let cut = result("b", vec![[2.0; 4], [2.0; 4]], (0.0, 0.5));
        let a = result("a", vec![[1.0; 4], [1.0; 4]], (0.0, 1.0));
        assert!(!index_table(&scenario(), &[a, cut]).contains("ratio"), "windows differ");
    }

    #[test]
    fn more_robots_give_a_row_per_robot_and_their_mean() {
        let r =
            result("ring", vec![[1.0, 2.0, 3.0, 4.0], [3.0, 4.0, 5.0, 6.0], [5.0; 4]], (0.0, 1.0));
        let t = index_table(&scenario(), &[r]);
        assert!(t.contains("| robot | e_ii (q1) |"), "{t}");
        assert!(t.contains("| ring | 0–1 | 3 | 5.0000e0 |"), "{t}");
        assert!(
            t.contains("| ring | 0–1 | mean | 3.0000e0 | 3.6667e0 | 4.3333e0 | 5.0000e0 |"),
            "{t}"
        );
    }
}
