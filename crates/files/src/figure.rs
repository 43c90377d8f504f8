//! The figures' common parts: the bundled font (DejaVu Sans, assets/DejaVuSans.LICENSE), so that
//! a figure renders the same on any machine, the legend style, circles, and the error a figure
//! fails with.

use std::path::{Path, PathBuf};
use std::sync::Once;

use plotters::prelude::*;
use plotters::style::FontStyle;

/// A figure that could not be drawn or written, with plotters' (or the file system's) error.
#[derive(Debug, thiserror::Error)]
#[error("plot {path}: {source}")]
pub struct PlotError {
    /// The figure.
    pub path: PathBuf,
    /// plotters' error.
    pub source: Box<dyn std::error::Error + Send + Sync>,
}

/// A [`PlotError`] for the figure `path`.
pub fn plot_error(
    path: &Path,
    source: impl std::error::Error + Send + Sync + 'static,
) -> PlotError {
    PlotError {
        path: path.to_path_buf(),
        source: Box::new(source),
    }
}

static FONT: &[u8] = include_bytes!("../assets/DejaVuSans.ttf");
/// The bundled font's family name.
pub const FAMILY: &str = "sans-serif";

/// Registers the bundled font (once per process).
pub fn register_font() {
    static ONCE: Once = Once::new();
    ONCE.call_once(|| {
        plotters::style::register_font(FAMILY, FontStyle::Normal, FONT)
            .unwrap_or_else(|_| panic!("the bundled DejaVu Sans parses"));
    });
}

/// Draws a chart's legend in the style of every figure here (bundled font at `size`, a light box).
pub fn draw_legend<'a, 'b: 'a, CT: CoordTranslate>(
    chart: &mut ChartContext<'a, BitMapBackend<'b>, CT>,
    size: u32,
    position: SeriesLabelPosition,
    path: &Path,
) -> Result<(), PlotError> {
    chart
        .configure_series_labels()
        .label_font((FAMILY, size))
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .position(position)
        .draw()
        .map_err(|e| plot_error(path, e))
}

/// A circle of radius `r` around `c` as a 48-gon, in data coordinates (discs stay round on
/// equal-scale axes).
pub fn circle(c: (f64, f64), r: f64) -> Vec<(f64, f64)> {
    (0..48)
        .map(|k| {
            let t = k as f64 / 48.0 * std::f64::consts::TAU;
            (c.0 + r * t.cos(), c.1 + r * t.sin())
        })
        .collect()
}

/// A figure of `size` drawn by `draw` into memory, as RGB pixels row by row from the top left:
/// (pixels, width, height), what a Gymnasium env's `render_mode="rgb_array"` returns. `draw`
/// gets the drawing area and the name its errors give (`rgb_array`).
pub fn rgb_pixels<E: From<PlotError>>(
    size: (u32, u32),
    draw: impl FnOnce(&DrawingArea<BitMapBackend<'_>, plotters::coord::Shift>, &Path) -> Result<(), E>,
) -> Result<(Vec<u8>, u32, u32), E> {
    let (w, h) = size;
    let mut pixels = vec![0u8; (w * h * 3) as usize];
    let name = Path::new("rgb_array");
    {
        let root = BitMapBackend::with_buffer(&mut pixels, size).into_drawing_area();
        draw(&root, name)?;
        root.present().map_err(|e| plot_error(name, e))?;
    }
    Ok((pixels, w, h))
}
