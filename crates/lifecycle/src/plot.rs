//! PNG figures with plotters and the bundled DejaVu Sans (`register_font`), so they render the same on any
//! machine: training curves (mean ± std over seeds vs env steps, a
//! horizontal reference line) and a top-down picture of one PuckHit episode.

use std::path::Path;

use env::puck_hit::EnvConfig;
use plotters::prelude::*;

use files::figure::rgb_pixels;
pub(crate) use files::figure::{FAMILY, circle, register_font};

use crate::error::TrainError;

/// Draws a chart's legend in the style of every figure.
pub(crate) fn draw_legend<'a, 'b: 'a, CT: CoordTranslate>(
    chart: &mut ChartContext<'a, BitMapBackend<'b>, CT>,
    size: u32,
    position: SeriesLabelPosition,
    path: &Path,
) -> Result<(), TrainError> {
    Ok(files::figure::draw_legend(chart, size, position, path)?)
}

/// Pixel size of the training-curve figures.
pub const CURVE_SIZE: (u32, u32) = (960, 600);

/// Pixel width of the episode picture (its height follows the table's aspect ratio).
pub const EPISODE_WIDTH: u32 = 1000;

/// One method's curve: the mean over seeds at each x, and the standard deviation.
#[derive(Debug, Clone, PartialEq)]
pub struct Curve {
    /// Legend entry.
    pub label: String,
    /// Env steps of each point.
    pub x: Vec<f64>,
    /// Mean over seeds.
    pub mean: Vec<f64>,
    /// Standard deviation over seeds (0 for one seed).
    pub std: Vec<f64>,
}

/// A horizontal reference line (the prior).
#[derive(Debug, Clone, PartialEq)]
pub struct Reference {
    /// Legend entry.
    pub label: String,
    /// Its height.
    pub value: f64,
}

/// Colours by member order (matplotlib's tab10, which readers know from the paper's figures).
const PALETTE: [RGBColor; 10] = [
    RGBColor(31, 119, 180),
    RGBColor(255, 127, 14),
    RGBColor(44, 160, 44),
    RGBColor(214, 39, 40),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
    RGBColor(227, 119, 194),
    RGBColor(127, 127, 127),
    RGBColor(188, 189, 34),
    RGBColor(23, 190, 207),
];

/// A figure that could not be drawn or written.
pub(crate) fn plot_error(
    path: &Path,
    source: impl std::error::Error + Send + Sync + 'static,
) -> TrainError {
    files::figure::plot_error(path, source).into()
}

/// The y range covering every band and the reference, with a 5 % margin.
/// The y extent of the curves (mean ± std) and the reference, padded 5 %; with `late`, of each
/// curve's mean over its last quarter only.
fn y_range(curves: &[Curve], reference: Option<&Reference>, late: bool) -> (f64, f64) {
    let mut lo = f64::INFINITY;
    let mut hi = f64::NEG_INFINITY;
    for c in curves {
        let skip = if late { c.mean.len() * 3 / 4 } else { 0 };
        for (m, s) in c.mean.iter().zip(&c.std).skip(skip) {
            if m.is_finite() {
                let s = if s.is_finite() && !late { *s } else { 0.0 };
                lo = lo.min(m - s);
                hi = hi.max(m + s);
            }
        }
    }
    if let Some(r) = reference.filter(|r| r.value.is_finite()) {
        lo = lo.min(r.value);
        hi = hi.max(r.value);
    }
    if !lo.is_finite() {
        return (0.0, 1.0);
    }
    let pad = ((hi - lo) * 0.05).max(1e-6 * hi.abs().max(1.0));
    (lo - pad, hi + pad)
}

/// An env-step tick: 1.5M, 250k or 800, by the axis' extent.
fn steps_label(x: f64, x_max: f64) -> String {
    if x_max >= 2e6 {
        format!("{:.1}M", x / 1e6)
    } else if x_max >= 2e5 {
        format!("{:.2}M", x / 1e6)
    } else if x_max >= 2e3 {
        format!("{:.0}k", x / 1e3)
    } else {
        format!("{x:.0}")
    }
}

/// A tick value with `digits` decimals, never "-0.0".
fn tick(v: f64, digits: usize) -> String {
    let s = format!("{v:.digits$}");
    match s.strip_prefix('-') {
        Some(rest) if rest.chars().all(|c| c == '0' || c == '.') => rest.to_string(),
        _ => s,
    }
}

/// Decimals for ticks over a range of this extent.
fn decimals(extent: f64) -> usize {
    match extent {
        e if e >= 50.0 => 0,
        e if e >= 5.0 => 1,
        e if e >= 0.5 => 2,
        _ => 3,
    }
}

/// Writes a training-curve figure to `path` (PNG, [`CURVE_SIZE`]): one line per curve with its
/// ±std band, the reference as a dashed horizontal line, labelled axes and a legend at
/// `legend`. With `late` the y axis spans only the curves' means over their last quarter (and
/// the reference), and points outside it are drawn on its frame: the zoom on where methods end
/// when their first fits are orders of magnitude lower. The file is written under a
/// temporary name and renamed, so it is never half-written.
pub fn curves_png(
    path: &Path,
    title: &str,
    y_label: &str,
    curves: &[Curve],
    reference: Option<&Reference>,
    legend: SeriesLabelPosition,
    late: bool,
) -> Result<(), TrainError> {
    register_font();
    let x_max = curves
        .iter()
        .flat_map(|c| c.x.iter().copied())
        .fold(1.0, f64::max);
    let (y0, y1) = y_range(curves, reference, late);
    // Points outside the axis (only with `late`) sit on its frame.
    let clamp = |y: f64| y.clamp(y0, y1);
    let tmp = path.with_extension("tmp.png");
    {
        let root = BitMapBackend::new(&tmp, CURVE_SIZE).into_drawing_area();
        root.fill(&WHITE).map_err(|e| plot_error(path, e))?;
        let mut chart = ChartBuilder::on(&root)
            .caption(title, (FAMILY, 24))
            .margin(16)
            .x_label_area_size(48)
            .y_label_area_size(80)
            .build_cartesian_2d(0.0..x_max, y0..y1)
            .map_err(|e| plot_error(path, e))?;
        chart
            .configure_mesh()
            .x_desc("environment steps")
            .y_desc(y_label)
            .x_label_formatter(&|x| steps_label(*x, x_max))
            .y_label_formatter(&|y| tick(*y, decimals(y1 - y0)))
            .label_style((FAMILY, 14))
            .axis_desc_style((FAMILY, 16))
            .light_line_style(WHITE.mix(0.0))
            .draw()
            .map_err(|e| plot_error(path, e))?;
        for (k, c) in curves.iter().enumerate() {
            let colour = PALETTE[k % PALETTE.len()];
            let pts: Vec<(f64, f64, f64)> =
                c.x.iter()
                    .zip(&c.mean)
                    .zip(&c.std)
                    .filter(|((_, m), _)| m.is_finite())
                    .map(|((x, m), s)| (*x, *m, if s.is_finite() { *s } else { 0.0 }))
                    .collect();
            if pts.iter().any(|p| p.2 > 0.0) {
                let band: Vec<(f64, f64)> = pts
                    .iter()
                    .map(|p| (p.0, clamp(p.1 + p.2)))
                    .chain(pts.iter().rev().map(|p| (p.0, clamp(p.1 - p.2))))
                    .collect();
                chart
                    .draw_series(std::iter::once(Polygon::new(
                        band,
                        colour.mix(0.2).filled(),
                    )))
                    .map_err(|e| plot_error(path, e))?;
            }
            chart
                .draw_series(LineSeries::new(
                    pts.iter().map(|p| (p.0, clamp(p.1))),
                    colour.stroke_width(2),
                ))
                .map_err(|e| plot_error(path, e))?
                .label(c.label.clone())
                .legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + 24, y)], colour.stroke_width(2))
                });
        }
        if let Some(r) = reference.filter(|r| r.value.is_finite()) {
            chart
                .draw_series(DashedLineSeries::new(
                    [(0.0, r.value), (x_max, r.value)],
                    10,
                    6,
                    BLACK.stroke_width(2),
                ))
                .map_err(|e| plot_error(path, e))?
                .label(r.label.clone())
                .legend(|(x, y)| {
                    PathElement::new(vec![(x, y), (x + 24, y)], BLACK.stroke_width(2))
                });
        }
        draw_legend(&mut chart, 14, legend, path)?;
        root.present().map_err(|e| plot_error(path, e))?;
    }
    std::fs::rename(&tmp, path).map_err(|e| plot_error(path, e))
}

/// Performance profiles: for each member, the fraction of its runs whose score exceeds each
/// threshold (a step curve), with `x_label` naming the score.
pub fn profiles_png(
    path: &Path,
    title: &str,
    x_label: &str,
    thresholds: &[f64],
    profiles: &[(String, Vec<f64>)],
) -> Result<(), TrainError> {
    register_font();
    let (x0, x1) = match (thresholds.first(), thresholds.last()) {
        (Some(&a), Some(&b)) if b > a => (a, b),
        (Some(&a), _) => (a - 1.0, a + 1.0),
        _ => (0.0, 1.0),
    };
    let tmp = path.with_extension("tmp.png");
    {
        let root = BitMapBackend::new(&tmp, CURVE_SIZE).into_drawing_area();
        root.fill(&WHITE).map_err(|e| plot_error(path, e))?;
        let mut chart = ChartBuilder::on(&root)
            .caption(title, (FAMILY, 24))
            .margin(16)
            .x_label_area_size(48)
            .y_label_area_size(80)
            .build_cartesian_2d(x0..x1, 0.0..1.05)
            .map_err(|e| plot_error(path, e))?;
        chart
            .configure_mesh()
            .x_desc(x_label)
            .y_desc("fraction of runs above τ")
            .x_label_formatter(&|x| tick(*x, decimals(x1 - x0)))
            .y_label_formatter(&|y| tick(*y, 2))
            .label_style((FAMILY, 14))
            .axis_desc_style((FAMILY, 16))
            .light_line_style(WHITE.mix(0.0))
            .draw()
            .map_err(|e| plot_error(path, e))?;
        for (k, (label, fractions)) in profiles.iter().enumerate() {
            let colour = PALETTE[k % PALETTE.len()];
            // A step curve: each fraction holds until the next threshold.
            let pts: Vec<(f64, f64)> = thresholds
                .windows(2)
                .zip(fractions)
                .flat_map(|(w, &f)| [(w[0], f), (w[1], f)])
                .collect();
            chart
                .draw_series(LineSeries::new(pts, colour.stroke_width(2)))
                .map_err(|e| plot_error(path, e))?
                .label(label.clone())
                .legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + 24, y)], colour.stroke_width(2))
                });
        }
        draw_legend(&mut chart, 14, SeriesLabelPosition::LowerLeft, path)?;
        root.present().map_err(|e| plot_error(path, e))?;
    }
    std::fs::rename(&tmp, path).map_err(|e| plot_error(path, e))
}

/// The paths of one episode seen from above, in metres on the table plane.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct EpisodeTrace {
    /// End-effector (x, y) at each control step.
    pub ee: Vec<(f64, f64)>,
    /// Puck (x, y) at each control step.
    pub puck: Vec<(f64, f64)>,
    /// End-effector (x, y) at steps where it touched the table.
    pub contacts: Vec<(f64, f64)>,
    /// The target.
    pub target: (f64, f64),
}

/// Writes a top-down picture of one episode (PNG, [`EPISODE_WIDTH`] wide): the table and its
/// rims, the target region and target, the end-effector and puck paths with their start and end
/// positions, and red dots where the end effector touched the table.
pub fn episode_png(
    path: &Path,
    title: &str,
    env: &EnvConfig,
    trace: &EpisodeTrace,
) -> Result<(), TrainError> {
    let size = episode_size(env);
    let tmp = path.with_extension("tmp.png");
    {
        let root = BitMapBackend::new(&tmp, size).into_drawing_area();
        draw_episode(&root, path, title, env, trace)?;
        root.present().map_err(|e| plot_error(path, e))?;
    }
    std::fs::rename(&tmp, path).map_err(|e| plot_error(path, e))
}

/// The picture's size in pixels for `env`'s table: [`EPISODE_WIDTH`] wide, equal scales.
fn episode_size(env: &EnvConfig) -> (u32, u32) {
    let (hl, hw, rim) = (0.5 * env.table_length, 0.5 * env.table_width, env.rim_width);
    let (x0, x1) = (-hl - rim - 0.05, hl + rim + 0.05);
    let (y0, y1) = (-hw - rim - 0.05, hw + rim + 0.05);
    let (label_w, label_h, caption, margin) = (60u32, 44u32, 40u32, 12u32);
    let plot_w = EPISODE_WIDTH - label_w - 2 * margin;
    let plot_h = (plot_w as f64 * (y1 - y0) / (x1 - x0)).round() as u32;
    (EPISODE_WIDTH, plot_h + label_h + caption + 2 * margin)
}

/// The top-down picture of [`episode_png`] as RGB pixels, row by row from the top left: (pixels,
/// width, height). What the Python package's `render_mode="rgb_array"` returns.
pub fn episode_rgb(
    title: &str,
    env: &EnvConfig,
    trace: &EpisodeTrace,
) -> Result<(Vec<u8>, u32, u32), TrainError> {
    rgb_pixels(episode_size(env), |root, name| {
        draw_episode(root, name, title, env, trace)
    })
}

/// Draws the picture of [`episode_png`] onto `root`; errors name `path`.
fn draw_episode(
    root: &DrawingArea<BitMapBackend<'_>, plotters::coord::Shift>,
    path: &Path,
    title: &str,
    env: &EnvConfig,
    trace: &EpisodeTrace,
) -> Result<(), TrainError> {
    register_font();
    let (hl, hw, rim) = (0.5 * env.table_length, 0.5 * env.table_width, env.rim_width);
    let (x0, x1) = (-hl - rim - 0.05, hl + rim + 0.05);
    let (y0, y1) = (-hw - rim - 0.05, hw + rim + 0.05);
    let (label_h, label_w, margin) = (44u32, 60u32, 12u32);
    root.fill(&WHITE).map_err(|e| plot_error(path, e))?;
    let mut chart = ChartBuilder::on(root)
        .caption(title, (FAMILY, 20))
        .margin(margin)
        .x_label_area_size(label_h)
        .y_label_area_size(label_w)
        .build_cartesian_2d(x0..x1, y0..y1)
        .map_err(|e| plot_error(path, e))?;
    chart
        .configure_mesh()
        .x_desc("x [m]")
        .y_desc("y [m]")
        .x_label_formatter(&|v| tick(*v, 1))
        .y_label_formatter(&|v| tick(*v, 1))
        .label_style((FAMILY, 13))
        .axis_desc_style((FAMILY, 15))
        .disable_mesh()
        .draw()
        .map_err(|e| plot_error(path, e))?;
    let rims = RGBColor(90, 90, 90);
    let rect = |a: (f64, f64), b: (f64, f64), s: ShapeStyle| Rectangle::new([a, b], s);
    chart
        .draw_series([
            rect((-hl - rim, -hw - rim), (hl + rim, hw + rim), rims.filled()),
            rect((-hl, -hw), (hl, hw), RGBColor(222, 236, 247).filled()),
        ])
        .map_err(|e| plot_error(path, e))?;
    let t = &env.target;
    chart
        .draw_series(std::iter::once(rect(
            (t.x[0], t.y[0]),
            (t.x[1], t.y[1]),
            RGBColor(44, 160, 44).mix(0.15).filled(),
        )))
        .map_err(|e| plot_error(path, e))?
        .label("target region")
        .legend(|(x, y)| {
            Rectangle::new(
                [(x, y - 5), (x + 20, y + 5)],
                RGBColor(44, 160, 44).mix(0.3).filled(),
            )
        });
    let green = RGBColor(44, 160, 44);
    chart
        .draw_series(std::iter::once(Polygon::new(
            circle(trace.target, env.puck_radius),
            green.filled(),
        )))
        .map_err(|e| plot_error(path, e))?
        .label("target")
        .legend(move |(x, y)| Circle::new((x + 10, y), 5, green.filled()));
    let paths = [
        (&trace.puck, RGBColor(31, 119, 180), "puck", env.puck_radius),
        (
            &trace.ee,
            RGBColor(255, 127, 14),
            "end effector",
            env.ee_radius,
        ),
    ];
    for (pts, colour, label, radius) in paths {
        chart
            .draw_series(LineSeries::new(pts.iter().copied(), colour.stroke_width(2)))
            .map_err(|e| plot_error(path, e))?
            .label(label)
            .legend(move |(x, y)| {
                PathElement::new(vec![(x, y), (x + 20, y)], colour.stroke_width(2))
            });
        if let (Some(&first), Some(&last)) = (pts.first(), pts.last()) {
            chart
                .draw_series([
                    Polygon::new(circle(first, radius), colour.mix(0.35).filled()),
                    Polygon::new(circle(last, radius), colour.filled()),
                ])
                .map_err(|e| plot_error(path, e))?;
        }
    }
    if !trace.contacts.is_empty() {
        chart
            .draw_series(
                trace
                    .contacts
                    .iter()
                    .map(|&p| Circle::new(p, 3, RGBColor(214, 39, 40).filled())),
            )
            .map_err(|e| plot_error(path, e))?
            .label("table contact")
            .legend(|(x, y)| Circle::new((x + 10, y), 4, RGBColor(214, 39, 40).filled()));
    }
    draw_legend(&mut chart, 13, SeriesLabelPosition::UpperLeft, path)?;
    Ok(())
}
