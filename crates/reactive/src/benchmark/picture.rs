//! A picture of one reactive episode: side (x–z) and top (x–y) views of the obstacles, the
//! target, the flange path and the arm's link capsules at the start, along the way and at the
//! end.

use std::path::Path;

use arm::LINKS;
use arm::kinematics::Arm;
use plotters::prelude::*;

use crate::benchmark::scene::{ControllerKind, EpisodeOutcome, Scene, Task};
use files::figure::{
    FAMILY, PlotError, circle, draw_legend, plot_error, register_font, rgb_pixels,
};

/// Pixel size of the picture.
pub const PICTURE_SIZE: (u32, u32) = (1200, 640);

/// Half-extent of each view, m (both views are 1.5 m square).
const VIEW: f64 = 0.75;

/// Every frame's origin at each q of `trace`.
fn frame_origins(trace: &[Vec<f64>]) -> Vec<Vec<nalgebra::Vector3<f64>>> {
    let arm = Arm::kuka_lwr();
    trace
        .iter()
        .map(|q| {
            arm.forward(q)
                .iter()
                .map(|f| f.translation.vector)
                .collect()
        })
        .collect()
}

/// The picture's title: scene, task, method and how the episode ended.
fn title(env: &Scene, task: Task, method: ControllerKind, episode: &EpisodeOutcome) -> String {
    format!(
        "{} ({}, {}): start 0, {}{}, final error {:.3} m",
        env.name,
        match task {
            Task::Position => "3-D",
            Task::Pose => "6-D",
        },
        method.title(),
        if episode.success {
            "success"
        } else {
            "no success"
        },
        if episode.collided { ", collided" } else { "" },
        episode.position_error
    )
}

/// Writes the picture to `path` (PNG, [`PICTURE_SIZE`]); `trace` holds q along the episode.
pub fn arm_episode_png(
    path: &Path,
    env: &Scene,
    task: Task,
    method: ControllerKind,
    episode: &EpisodeOutcome,
    trace: &[Vec<f64>],
    link_radius: f64,
) -> Result<(), PlotError> {
    let tmp = path.with_extension("tmp.png");
    {
        let root = BitMapBackend::new(&tmp, PICTURE_SIZE).into_drawing_area();
        let title = title(env, task, method, episode);
        draw(&root, path, &title, env, trace, link_radius)?;
        root.present().map_err(|e| plot_error(path, e))?;
    }
    std::fs::rename(&tmp, path).map_err(|e| plot_error(path, e))
}

/// The picture `train reactive` writes of an episode (`pictures/<scene>.png`) under `title`, as
/// RGB pixels row by row from the top left:
/// (pixels, width, height). What the Python KukaReach env's `render_mode="rgb_array"` returns.
pub fn arm_episode_rgb(
    title: &str,
    env: &Scene,
    trace: &[Vec<f64>],
    link_radius: f64,
) -> Result<(Vec<u8>, u32, u32), PlotError> {
    rgb_pixels(PICTURE_SIZE, |root, name| {
        draw(root, name, title, env, trace, link_radius)
    })
}

/// Draws the side and top views onto `root`; errors name `path`.
fn draw(
    root: &DrawingArea<BitMapBackend<'_>, plotters::coord::Shift>,
    path: &Path,
    title: &str,
    env: &Scene,
    trace: &[Vec<f64>],
    link_radius: f64,
) -> Result<(), PlotError> {
    register_font();
    let poses = frame_origins(trace);
    {
        root.fill(&WHITE).map_err(|e| plot_error(path, e))?;
        let root = root
            .titled(title, (FAMILY, 20))
            .map_err(|e| plot_error(path, e))?;
        let panels = root.split_evenly((1, 2));
        // (panel, horizontal axis, vertical axis, their names, centre of the view)
        let views = [
            (0usize, 2usize, "x [m]", "z [m]", (0.3, 0.6), "side view"),
            (0, 1, "x [m]", "y [m]", (0.3, 0.0), "top view"),
        ];
        for (panel, (h, v, h_name, v_name, centre, caption)) in panels.iter().zip(views) {
            let mut chart = ChartBuilder::on(panel)
                .caption(caption, (FAMILY, 16))
                .margin(10)
                .x_label_area_size(36)
                .y_label_area_size(48)
                .build_cartesian_2d(
                    (centre.0 - VIEW)..(centre.0 + VIEW),
                    (centre.1 - VIEW)..(centre.1 + VIEW),
                )
                .map_err(|e| plot_error(path, e))?;
            chart
                .configure_mesh()
                .x_desc(h_name)
                .y_desc(v_name)
                .label_style((FAMILY, 12))
                .axis_desc_style((FAMILY, 14))
                .light_line_style(WHITE.mix(0.0))
                .draw()
                .map_err(|e| plot_error(path, e))?;
            let px = |p: &nalgebra::Vector3<f64>| (p[h], p[v]);
            // Pixels per metre of this panel, for capsule widths.
            let plot_px = chart.plotting_area().dim_in_pixel().0 as f64;
            let width = ((2.0 * link_radius) / (2.0 * VIEW) * plot_px).max(2.0) as u32;
            let red = RGBColor(214, 39, 40);
            chart
                .draw_series(env.obstacles.iter().map(|o| {
                    let c = nalgebra::Vector3::from(o.center);
                    Polygon::new(circle(px(&c), o.radius), red.mix(0.55).filled())
                }))
                .map_err(|e| plot_error(path, e))?
                .label("obstacles")
                .legend(move |(x, y)| Circle::new((x + 10, y), 5, red.mix(0.55).filled()));
            let target = nalgebra::Vector3::from(env.target);
            chart
                .draw_series(std::iter::once(Polygon::new(
                    circle(px(&target), 0.03),
                    RGBColor(44, 160, 44).filled(),
                )))
                .map_err(|e| plot_error(path, e))?
                .label("target")
                .legend(|(x, y)| Circle::new((x + 10, y), 5, RGBColor(44, 160, 44).filled()));
            let n = poses.len();
            for (k, frames) in poses.iter().enumerate() {
                let (style, w) = if k == 0 {
                    (RGBColor(150, 150, 150).mix(0.8), width)
                } else if k + 1 == n {
                    (RGBColor(31, 119, 180).mix(0.9), width)
                } else {
                    (RGBColor(31, 119, 180).mix(0.15), 1)
                };
                for (l, &(a, b)) in LINKS.iter().enumerate() {
                    let series = chart
                        .draw_series(LineSeries::new(
                            [px(&frames[a]), px(&frames[b])],
                            style.stroke_width(w),
                        ))
                        .map_err(|e| plot_error(path, e))?;
                    let label = match (k, l) {
                        (0, 0) => Some("start pose"),
                        (k, 0) if k + 1 == n => Some("final pose"),
                        _ => None,
                    };
                    if let Some(label) = label {
                        series.label(label).legend(move |(x, y)| {
                            PathElement::new(vec![(x, y), (x + 20, y)], style.stroke_width(6))
                        });
                    }
                }
            }
            chart
                .draw_series(LineSeries::new(
                    poses.iter().map(|f| px(&f[f.len() - 1])),
                    RGBColor(255, 127, 14).stroke_width(2),
                ))
                .map_err(|e| plot_error(path, e))?
                .label("flange path")
                .legend(|(x, y)| {
                    PathElement::new(
                        vec![(x, y), (x + 20, y)],
                        RGBColor(255, 127, 14).stroke_width(2),
                    )
                });
            draw_legend(&mut chart, 12, SeriesLabelPosition::UpperRight, path)?;
        }
    }
    Ok(())
}
