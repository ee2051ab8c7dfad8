//! PNG plots of a run, in the style of the report's figures: one panel per signal over time.

use std::path::Path;

use plotters::prelude::*;

use crate::run::RunResult;

/// A figure: a file name, a title and panels, each a label and the series drawn on one axis
/// as (legend, column name).
pub struct Figure {
    pub file: String,
    pub title: String,
    pub panels: Vec<(String, Vec<(String, String)>)>,
}

fn figure(file: &str, title: &str, panels: &[(&str, &[(&str, &str)])]) -> Figure {
    Figure {
        file: file.into(),
        title: title.into(),
        panels: panels
            .iter()
            .map(|(label, series)| {
                (
                    label.to_string(),
                    series.iter().map(|(l, c)| (l.to_string(), c.to_string())).collect(),
                )
            })
            .collect(),
    }
}

/// The report's figures: e11, e22, e21 (Fig. 4.4/5.1), s1, s2 (Fig. 4.5), k (Fig. 4.1),
/// θ̂ of q1's three linear friction parameters (Fig. 4.3); with more than two robots also
/// the synchronization errors e_sync,i and s_i of every robot (`sync_errors_all.png`).
/// Panels whose columns a run does not have are left out.
pub fn figures(robots: usize) -> Vec<Figure> {
    let mut v = vec![
        figure(
            "errors.png",
            "Tracking and synchronization errors, joint q1",
            &[
                ("e11 [m]", &[("e11 = q1,1 - qd", "controller1.e[1]")]),
                ("e22 [m]", &[("e22 = q2,1 - qd", "controller2.e[1]")]),
                ("e21 [m]", &[("e21 = q2,1 - q1,1", "controller2.e_sync[1]")]),
            ],
        ),
        figure(
            "sync_errors.png",
            "Synchronization errors s_i = e_ii + k e_ij, joint q1",
            &[("s1 [m]", &[("s1", "controller1.s[1]")]), ("s2 [m]", &[("s2", "controller2.s[1]")])],
        ),
        figure("k.png", "Weight k", &[("k [-]", &[("k", "controller1.k_now")])]),
        figure(
            "theta_hat.png",
            "Estimated linear friction parameters of q1",
            &[
                (
                    "robot 1",
                    &[
                        ("B_v1 [N s/m]", "controller1.theta_hat[1]"),
                        ("B_f1,1 [N]", "controller1.theta_hat[5]"),
                        ("B_f2,1 [N]", "controller1.theta_hat[9]"),
                    ],
                ),
                (
                    "robot 2",
                    &[
                        ("B_v1 [N s/m]", "controller2.theta_hat[1]"),
                        ("B_f1,1 [N]", "controller2.theta_hat[5]"),
                        ("B_f2,1 [N]", "controller2.theta_hat[9]"),
                    ],
                ),
            ],
        ),
    ];
    if robots > 2 {
        let all = |var: &str| -> Vec<(String, String)> {
            (1..=robots)
                .map(|i| (format!("robot {i}"), format!("controller{i}.{var}[1]")))
                .collect()
        };
        v.push(Figure {
            file: "sync_errors_all.png".into(),
            title: format!("Synchronization errors of all {robots} robots, joint q1"),
            panels: vec![
                ("e_sync,i [m]".into(), all("e_sync")),
                ("s_i [m]".into(), all("s")),
                ("e_ii [m]".into(), all("e")),
            ],
        });
    }
    v
}

fn range(values: impl Iterator<Item = f64>) -> (f64, f64) {
    let (lo, hi) = values
        .filter(|v| v.is_finite())
        .fold((f64::MAX, f64::MIN), |(a, b), v| (a.min(v), b.max(v)));
    if lo > hi {
        return (-1.0, 1.0);
    }
    let pad = ((hi - lo) * 0.05).max(1e-12 * (1.0 + lo.abs()));
    (lo - pad, hi + pad)
}

/// A panel's label and its series, each (legend, recorded values).
type Panel<'a> = (&'a str, Vec<(&'a str, Vec<f64>)>);

/// Draw one figure of a run; panels whose columns are absent are skipped. Returns whether
/// anything was drawn.
pub fn draw(run: &RunResult, fig: &Figure, dir: &Path) -> Result<bool, Box<dyn std::error::Error>> {
    let t = run.time();
    let panels: Vec<Panel<'_>> = fig
        .panels
        .iter()
        .map(|(label, series)| {
            (
                label.as_str(),
                series
                    .iter()
                    .filter_map(|(l, col)| run.column(col).map(|v| (l.as_str(), v)))
                    .collect::<Vec<_>>(),
            )
        })
        .filter(|(_, s)| !s.is_empty())
        .collect();
    if panels.is_empty() || t.len() < 2 {
        return Ok(false);
    }
    let path = dir.join(&fig.file);
    let root =
        BitMapBackend::new(&path, (1000, 260 * panels.len() as u32 + 40)).into_drawing_area();
    root.fill(&WHITE)?;
    let root = root.titled(&format!("{} — {}", fig.title, run.name), ("sans-serif", 20))?;
    let areas = root.split_evenly((panels.len(), 1));
    let (t0, t1) = (t[0], *t.last().unwrap());
    for (area, (label, series)) in areas.iter().zip(&panels) {
        let (lo, hi) = range(series.iter().flat_map(|(_, v)| v.iter().copied()));
        let mut chart = ChartBuilder::on(area)
            .margin(8)
            .x_label_area_size(30)
            .y_label_area_size(80)
            .build_cartesian_2d(t0..t1, lo..hi)?;
        chart
            .configure_mesh()
            .x_desc("time [s]")
            .y_desc(*label)
            .y_label_formatter(&|v| format!("{v:.2e}"))
            .draw()?;
        for (i, (name, v)) in series.iter().enumerate() {
            let color = Palette99::pick(i).to_rgba();
            chart
                .draw_series(LineSeries::new(
                    t.iter().copied().zip(v.iter().copied()),
                    color.stroke_width(1),
                ))?
                .label(*name)
                .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], color));
        }
        chart
            .configure_series_labels()
            .background_style(WHITE.mix(0.8))
            .border_style(BLACK)
            .draw()?;
    }
    root.present()?;
    Ok(true)
}
