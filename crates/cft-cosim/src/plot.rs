//! PNG plots of a run, in the style of the report's figures: one panel per signal over time.
//!
//! The ticks and their labels come from [`crate::axis`] (round steps, `0` for zero, plain
//! decimals for moderate magnitudes). Errors that fall by decades during a run are drawn a
//! second time on a logarithmic axis ([`Scale::LogEnvelope`]: the largest |value| per slice
//! of the run), where the linear plot shows only the first seconds.
//!
//! The text is drawn with DejaVu Sans, built into the program (`assets/DejaVuSans.ttf`, its
//! licence beside it), registered once per process: no font is looked up on the system. Each
//! figure is drawn into memory and written as PNG with fast compression (the pixels are
//! what counts; the file is a little larger than with the default level).

use std::ops::Range;
use std::path::Path;
use std::sync::OnceLock;

use plotters::coord::ranged1d::{DefaultFormatting, KeyPointHint, Ranged};
use plotters::coord::types::RangedCoordf64;
use plotters::prelude::*;
use plotters::style::SizeDesc;

use crate::axis;
use crate::run::RunResult;

/// How a figure's panels draw their series.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Scale {
    /// The values over time on a linear axis.
    Linear,
    /// The largest |value| over each of [`ENVELOPE_SLICES`] slices of the run, on a log10
    /// axis: how an error falls by decades.
    LogEnvelope,
}

/// Slices of the run over which [`Scale::LogEnvelope`] takes the largest |value|.
pub const ENVELOPE_SLICES: usize = 500;

/// A figure: a file name, a title and panels, each a label and the series drawn on one axis
/// as (legend, column name).
pub struct Figure {
    pub file: String,
    pub title: String,
    pub panels: Vec<(String, Vec<(String, String)>)>,
    pub scale: Scale,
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
        scale: Scale::Linear,
    }
}

/// The same panels as `fig`, as the envelope of |value| on a log axis.
fn envelope(fig: &Figure, file: &str) -> Figure {
    Figure {
        file: file.into(),
        title: format!(
            "{} (largest |value| per 1/{ENVELOPE_SLICES} of the run, log scale)",
            fig.title
        ),
        panels: fig
            .panels
            .iter()
            .map(|(label, series)| (format!("|{}", label.replacen(' ', "| ", 1)), series.clone()))
            .collect(),
        scale: Scale::LogEnvelope,
    }
}

/// The report's figures: e11, e22, e21 (Fig. 4.4/5.1), s1, s2 (Fig. 4.5), k (Fig. 4.1),
/// θ̂ of q1's three linear friction parameters (Fig. 4.3); with more than two robots also
/// the synchronization errors e_sync,i and s_i of every robot (`sync_errors_all.png`).
/// The errors and synchronization errors again as their envelope on a log axis
/// (`errors_log.png`, `sync_errors_log.png`). Panels whose columns a run does not have are
/// left out.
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
    let logs = [envelope(&v[0], "errors_log.png"), envelope(&v[1], "sync_errors_log.png")];
    v.splice(2..2, logs);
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
            scale: Scale::Linear,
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

/// The log10 of the largest |value| over each of `slices` equal slices of the samples
/// (at least one sample each), with the time at the slice's middle; slices whose largest
/// |value| is zero or not finite are left out.
pub fn log_envelope(t: &[f64], v: &[f64], slices: usize) -> (Vec<f64>, Vec<f64>) {
    let n = t.len().min(v.len());
    let per = n.div_ceil(slices.max(1)).max(1);
    let mut times = vec![];
    let mut logs = vec![];
    for start in (0..n).step_by(per) {
        let end = (start + per).min(n);
        let top =
            v[start..end].iter().filter(|x| x.is_finite()).fold(0.0f64, |m, x| m.max(x.abs()));
        if top > 0.0 && top.is_finite() {
            times.push(0.5 * (t[start] + t[end - 1]));
            logs.push(top.log10());
        }
    }
    (times, logs)
}

/// A panel's label and its series, each (legend, times, values).
type Panel<'a> = (&'a str, Vec<(&'a str, Vec<f64>, Vec<f64>)>);

/// Ticks per axis, at most (about).
const MAX_TICKS: usize = 10;

/// The font of every text in the plots, built into the program.
static FONT: &[u8] = include_bytes!("../assets/DejaVuSans.ttf");

/// The family name the plots ask for; [`FONT`] is registered under it.
const FAMILY: &str = "sans-serif";

/// Text sizes are given as the plotting library's size, whose glyphs it draws `size / 1.24`
/// pixels per em with a system font; with the built-in font it draws `size / 1.164` pixels
/// per em (DejaVu Sans' ascent minus descent, (1901 + 483) / 2048 em). Sizes are multiplied
/// by this so that the text keeps its size.
const TEXT_SCALE: f64 = (1901.0 + 483.0) / 2048.0 / 1.24;

/// Register [`FONT`] with the plotting library, once per process.
fn register_font() -> Result<(), String> {
    static REGISTERED: OnceLock<bool> = OnceLock::new();
    let ok = *REGISTERED
        .get_or_init(|| plotters::style::register_font(FAMILY, FontStyle::Normal, FONT).is_ok());
    if ok { Ok(()) } else { Err("the built-in font cannot be read".into()) }
}

/// The size of the tick labels and axis descriptions the plotting library gives a chart by
/// default (12 % of its plotting area's smaller side, at least 12), in its system-font size.
fn label_size(dim: (u32, u32)) -> f64 {
    f64::from(12.percent().max(12).in_pixels(&dim))
}

/// Pixel memory for figures drawn one after another (in one thread): allocated once, at the
/// size of the largest figure so far, so that each later figure costs no new pages. On
/// Linux the memory is asked to be backed by transparent huge pages (2 MiB each), which
/// turns the first touch of a figure's pixels from hundreds of page faults into a few.
pub struct Canvas {
    pixels: Pixels,
}

impl Canvas {
    pub fn new() -> Canvas {
        Canvas { pixels: Pixels::new(0) }
    }

    /// The first `len` bytes, white (0xff), growing the memory if needed.
    fn white(&mut self, len: usize) -> &mut [u8] {
        if self.pixels.len() < len {
            self.pixels = Pixels::new(len);
        }
        let pixels = &mut self.pixels.as_mut_slice()[..len];
        pixels.fill(0xff);
        pixels
    }
}

impl Default for Canvas {
    fn default() -> Self {
        Canvas::new()
    }
}

/// Anonymous memory of a fixed length, aligned to 2 MiB and advised for huge pages.
#[cfg(target_os = "linux")]
struct Pixels {
    /// The mapping (`map_len` bytes from `map`), of which `len` bytes from `start` are used.
    map: *mut libc::c_void,
    map_len: usize,
    start: *mut u8,
    len: usize,
}

#[cfg(target_os = "linux")]
const HUGE_PAGE: usize = 2 << 20;

#[cfg(target_os = "linux")]
impl Pixels {
    fn new(len: usize) -> Pixels {
        if len == 0 {
            return Pixels {
                map: std::ptr::null_mut(),
                map_len: 0,
                start: std::ptr::null_mut(),
                len,
            };
        }
        let map_len = len.next_multiple_of(HUGE_PAGE) + HUGE_PAGE;
        // SAFETY: a new private anonymous mapping; no existing memory is touched.
        let map = unsafe {
            libc::mmap(
                std::ptr::null_mut(),
                map_len,
                libc::PROT_READ | libc::PROT_WRITE,
                libc::MAP_PRIVATE | libc::MAP_ANONYMOUS,
                -1,
                0,
            )
        };
        if map == libc::MAP_FAILED {
            std::alloc::handle_alloc_error(
                std::alloc::Layout::from_size_align(len, 1)
                    .unwrap_or(std::alloc::Layout::new::<u8>()),
            );
        }
        let offset = (map as usize).next_multiple_of(HUGE_PAGE) - map as usize;
        // SAFETY: `offset < HUGE_PAGE` and `offset + len <= map_len`: inside the mapping.
        let start = unsafe { map.cast::<u8>().add(offset) };
        // SAFETY: advice on memory of this mapping only; a refusal (huge pages off) changes
        // nothing but the page size, so its result is ignored.
        unsafe {
            libc::madvise(start.cast(), len.next_multiple_of(HUGE_PAGE), libc::MADV_HUGEPAGE);
        }
        Pixels { map, map_len, start, len }
    }

    fn len(&self) -> usize {
        self.len
    }

    fn as_mut_slice(&mut self) -> &mut [u8] {
        if self.len == 0 {
            return &mut [];
        }
        // SAFETY: `start..start + len` lies inside the mapping, which lives as long as
        // `self`, is readable and writable, and is reached only through `&mut self`.
        unsafe { std::slice::from_raw_parts_mut(self.start, self.len) }
    }
}

#[cfg(target_os = "linux")]
impl Drop for Pixels {
    fn drop(&mut self) {
        if self.map_len > 0 {
            // SAFETY: the mapping made in `new`, unmapped once; no slice of it outlives
            // `self`.
            unsafe {
                libc::munmap(self.map, self.map_len);
            }
        }
    }
}

/// Plain heap memory where huge pages are not asked for.
#[cfg(not(target_os = "linux"))]
struct Pixels(Vec<u8>);

#[cfg(not(target_os = "linux"))]
impl Pixels {
    fn new(len: usize) -> Pixels {
        Pixels(vec![0; len])
    }
    fn len(&self) -> usize {
        self.0.len()
    }
    fn as_mut_slice(&mut self) -> &mut [u8] {
        &mut self.0
    }
}

/// An image of `size` pixels, white, drawn on by `paint` in `canvas`, written to `path` as
/// 8-bit RGB PNG with fast compression and one filter for every row.
fn png<F>(
    canvas: &mut Canvas,
    path: &Path,
    size: (u32, u32),
    paint: F,
) -> Result<(), Box<dyn std::error::Error>>
where
    F: FnOnce(
        DrawingArea<BitMapBackend<'_>, plotters::coord::Shift>,
    ) -> Result<(), Box<dyn std::error::Error>>,
{
    register_font()?;
    // White from the start (the figures' background): filling it again would cost as much
    // as drawing everything else.
    let pixels = canvas.white(size.0 as usize * size.1 as usize * 3);
    {
        let root = BitMapBackend::with_buffer(pixels, size).into_drawing_area();
        paint(root.clone())?;
        root.present()?;
    }
    let file = std::io::BufWriter::new(std::fs::File::create(path)?);
    let mut encoder = ::png::Encoder::new(file, size.0, size.1);
    encoder.set_color(::png::ColorType::Rgb);
    encoder.set_depth(::png::BitDepth::Eight);
    encoder.set_compression(::png::Compression::Fast);
    // One filter for every row: choosing per row (the image library's choice) cost more time
    // than the whole compression.
    encoder.set_filter(::png::FilterType::Sub);
    encoder.set_adaptive_filter(::png::AdaptiveFilterType::NonAdaptive);
    let mut writer = encoder.write_header()?;
    writer.write_image_data(pixels)?;
    writer.finish()?;
    Ok(())
}

/// A text style of `size` (the plotting library's size under its system fonts).
fn text(size: f64) -> TextStyle<'static> {
    (FAMILY, size * TEXT_SCALE).into()
}

/// Draw one figure of a run; panels whose columns are absent are skipped. Returns whether
/// anything was drawn.
pub fn draw(run: &RunResult, fig: &Figure, dir: &Path) -> Result<bool, Box<dyn std::error::Error>> {
    draw_on(&mut Canvas::new(), run, fig, dir)
}

/// [`draw`], with the pixels in `canvas` (reused by the figures a thread draws in turn).
pub fn draw_on(
    canvas: &mut Canvas,
    run: &RunResult,
    fig: &Figure,
    dir: &Path,
) -> Result<bool, Box<dyn std::error::Error>> {
    let t = run.time();
    let panels: Vec<Panel<'_>> = fig
        .panels
        .iter()
        .map(|(label, series)| {
            (
                label.as_str(),
                series
                    .iter()
                    .filter_map(|(l, col)| {
                        let v = run.column(col)?;
                        let (x, y) = match fig.scale {
                            Scale::Linear => (t.clone(), v),
                            Scale::LogEnvelope => log_envelope(&t, &v, ENVELOPE_SLICES),
                        };
                        (!y.is_empty()).then_some((l.as_str(), x, y))
                    })
                    .collect::<Vec<_>>(),
            )
        })
        .filter(|(_, s)| !s.is_empty())
        .collect();
    if panels.is_empty() || t.len() < 2 {
        return Ok(false);
    }
    let size = (1000, 260 * panels.len() as u32 + 40);
    png(canvas, &dir.join(&fig.file), size, |root| draw_panels(root, run, fig, &t, &panels))?;
    Ok(true)
}

/// The panels of a figure on `root`.
fn draw_panels(
    root: DrawingArea<BitMapBackend<'_>, plotters::coord::Shift>,
    run: &RunResult,
    fig: &Figure,
    t: &[f64],
    panels: &[Panel<'_>],
) -> Result<(), Box<dyn std::error::Error>> {
    let root = root.titled(&format!("{} — {}", fig.title, run.name), text(20.0))?;
    let areas = root.split_evenly((panels.len(), 1));
    let (t0, t1) = (t[0], *t.last().unwrap());
    let x_ticks = axis::linear(t0, t1, MAX_TICKS);
    for (area, (label, series)) in areas.iter().zip(panels) {
        let (lo, hi) = range(series.iter().flat_map(|(_, _, v)| v.iter().copied()));
        let y_ticks = match fig.scale {
            Scale::Linear => axis::linear(lo, hi, MAX_TICKS),
            Scale::LogEnvelope => {
                let (lo, hi) = (lo.floor().min(hi.ceil() - 1.0), hi.ceil());
                axis::decades(lo, hi, MAX_TICKS)
            }
        };
        let (lo, hi) = match fig.scale {
            Scale::Linear => (lo, hi),
            Scale::LogEnvelope => (lo.floor().min(hi.ceil() - 1.0), hi.ceil()),
        };
        let x_label = |v: &f64| tick_label(&x_ticks, *v);
        let y_label = |v: &f64| tick_label(&y_ticks, *v);
        let mut chart = ChartBuilder::on(area)
            .margin(8)
            .margin_right(24)
            .x_label_area_size(30)
            .y_label_area_size(80)
            .build_cartesian_2d(Ticked::new(t0..t1, &x_ticks), Ticked::new(lo..hi, &y_ticks))?;
        let labels = text(label_size(chart.plotting_area().dim_in_pixel()));
        chart
            .configure_mesh()
            .label_style(labels.clone())
            .axis_desc_style(labels)
            .x_desc("time [s]")
            .y_desc(*label)
            .x_label_formatter(&x_label)
            .y_label_formatter(&y_label)
            .draw()?;
        for (i, (name, x, v)) in series.iter().enumerate() {
            let color = Palette99::pick(i).to_rgba();
            chart
                .draw_series(LineSeries::new(
                    x.iter().copied().zip(v.iter().copied()),
                    color.stroke_width(1),
                ))?
                .label(*name)
                .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], color));
        }
        chart
            .configure_series_labels()
            .label_font(text(12.0))
            .background_style(WHITE.mix(0.8))
            .border_style(BLACK)
            .draw()?;
    }
    Ok(())
}

/// A linear axis whose ticks are given ([`crate::axis`]) instead of computed by the plotting
/// library; no light grid lines between them.
struct Ticked {
    inner: RangedCoordf64,
    ticks: Vec<f64>,
}

impl Ticked {
    fn new(range: Range<f64>, ticks: &axis::Ticks) -> Ticked {
        Ticked { inner: range.into(), ticks: ticks.values.clone() }
    }
}

impl Ranged for Ticked {
    type FormatOption = DefaultFormatting;
    type ValueType = f64;

    fn map(&self, value: &f64, limit: (i32, i32)) -> i32 {
        self.inner.map(value, limit)
    }

    fn key_points<Hint: KeyPointHint>(&self, hint: Hint) -> Vec<f64> {
        if hint.weight().allow_light_points() { vec![] } else { self.ticks.clone() }
    }

    fn range(&self) -> Range<f64> {
        self.inner.range()
    }
}

/// The label of the tick at `v` (the plotting library asks with the tick values it was
/// given; anything else gets no label).
fn tick_label(ticks: &axis::Ticks, v: f64) -> String {
    ticks.values.iter().position(|x| *x == v).map(|i| ticks.labels[i].clone()).unwrap_or_default()
}

/// Bars of the lateness histogram of a paced run (`realtime.png`): the steps per lateness
/// (in [`crate::realtime::BIN_NS`] bins, grouped to at most 200 bars) on a log axis.
pub fn histogram(
    bins: &[(f64, u64)],
    stats: &crate::realtime::Stats,
    run: &str,
    path: &Path,
) -> Result<(), Box<dyn std::error::Error>> {
    png(&mut Canvas::new(), path, (1000, 420), |root| draw_histogram(root, bins, stats, run))
}

/// The histogram of [`histogram`] on `root`.
fn draw_histogram(
    root: DrawingArea<BitMapBackend<'_>, plotters::coord::Shift>,
    bins: &[(f64, u64)],
    stats: &crate::realtime::Stats,
    run: &str,
) -> Result<(), Box<dyn std::error::Error>> {
    let title = format!(
        "Lateness of the communication steps — {run} (period {:.0} µs, p99 {:.1} µs, max {:.1} µs)",
        stats.period_us, stats.p99_us, stats.max_us
    );
    let root = root.titled(&title, text(18.0))?;
    let top = bins.last().map_or(1.0, |b| b.0) + crate::realtime::BIN_NS as f64 / 1000.0;
    let x_ticks = axis::linear(0.0, top, MAX_TICKS);
    let width = x_ticks.values.windows(2).map(|w| w[1] - w[0]).next().unwrap_or(top) / 20.0;
    let mut bars: Vec<(f64, u64)> = vec![];
    for &(from, count) in bins {
        let slot = (from / width).floor() * width;
        match bars.last_mut() {
            Some(b) if b.0 == slot => b.1 += count,
            _ => bars.push((slot, count)),
        }
    }
    let most = bars.iter().map(|b| b.1).max().unwrap_or(1).max(1) as f64;
    let y_ticks = axis::decades(0.0, most.log10().ceil().max(1.0), MAX_TICKS);
    let y_top = y_ticks.values.last().copied().unwrap_or(1.0).max(most.log10());
    let x_label = |v: &f64| tick_label(&x_ticks, *v);
    let y_label = |v: &f64| tick_label(&y_ticks, *v);
    let mut chart = ChartBuilder::on(&root)
        .margin(10)
        .x_label_area_size(40)
        .y_label_area_size(70)
        .build_cartesian_2d(
            Ticked::new(0.0..top, &x_ticks),
            Ticked::new(0.0..y_top * 1.05, &y_ticks),
        )?;
    let labels = text(label_size(chart.plotting_area().dim_in_pixel()));
    chart
        .configure_mesh()
        .label_style(labels.clone())
        .axis_desc_style(labels)
        .x_desc("lateness against the deadline [µs]")
        .y_desc("steps (log scale)")
        .x_label_formatter(&x_label)
        .y_label_formatter(&y_label)
        .draw()?;
    chart.draw_series(bars.iter().map(|&(x, c)| {
        Rectangle::new([(x, 0.0), (x + width, (c as f64).log10().max(0.02))], BLUE.filled())
    }))?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::fs::File;

    /// A run of one robot's weight k rising from 0.5, 50 samples 1 ms apart.
    fn k_ramp() -> RunResult {
        RunResult {
            name: "k-ramp".into(),
            columns: vec!["controller1.k_now".into()],
            rows: (0..50).map(|i| vec![i as f64 * 1e-3, 0.5 + i as f64 * 0.01]).collect(),
            recorded: 50,
            indices: vec![],
            wall_seconds: 0.0,
            cpu_seconds: None,
            steps: 50,
            robots: 2,
            counted: None,
        }
    }

    /// The pixels of an 8-bit RGB PNG, with its size.
    fn decode(path: &Path) -> ((u32, u32), Vec<u8>) {
        let decoder = ::png::Decoder::new(std::io::BufReader::new(File::open(path).unwrap()));
        let mut reader = decoder.read_info().unwrap();
        let mut pixels = vec![0; reader.output_buffer_size()];
        let info = reader.next_frame(&mut pixels).unwrap();
        assert_eq!(
            (info.color_type, info.bit_depth),
            (::png::ColorType::Rgb, ::png::BitDepth::Eight)
        );
        pixels.truncate(info.buffer_size());
        ((info.width, info.height), pixels)
    }

    #[test]
    fn a_figure_is_written_as_rgb_png_with_its_text_drawn_by_the_built_in_font() {
        let dir = std::env::temp_dir().join(format!("cft-cosim-plot-test-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let fig = figures(2).into_iter().find(|f| f.file == "k.png").unwrap();
        assert!(draw(&k_ramp(), &fig, &dir).unwrap());
        let ((w, h), pixels) = decode(&dir.join("k.png"));
        std::fs::remove_dir_all(&dir).unwrap();
        assert_eq!((w, h), (1000, 260 + 40));
        let dark = |x: u32, y: u32| {
            let i = 3 * (y * w + x) as usize;
            pixels[i..i + 3].iter().all(|&c| c < 128)
        };
        // The background is white where nothing is drawn (the top left corner).
        assert_eq!(&pixels[..3], &[255, 255, 255]);
        // The title, centred in the top band, is drawn: dark glyph pixels, in the middle only.
        let title: Vec<u32> = (0..w).filter(|&x| (0..30).any(|y| dark(x, y))).collect();
        assert!(title.len() > 100, "{} dark columns in the title band", title.len());
        assert!(title[0] > 200 && *title.last().unwrap() < 800, "{title:?}");
        // The tick labels left of the plot (x < 80) are drawn too.
        assert!((40..h - 40).any(|y| (0..80).any(|x| dark(x, y))));
    }
}
