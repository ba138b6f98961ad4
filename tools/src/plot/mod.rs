//! Pictures, with plotters, as PNG and SVG, from plain data: the maze with the demonstration,
//! the skills and the chained trajectory (the paper's training-run figure, [`maze`]), Fetch's
//! views ([`fetch`]), and curve figures (learning curves, the sweep's figures, [`curves`]).
//! This file holds what they share: colours, the font, legends and keys, errors.
//!
//! Text is drawn with DejaVu Sans compiled into the tool, so a PNG has its labels on a machine
//! without any system font.

use std::path::{Path, PathBuf};

use plotters::coord::Shift;
use plotters::prelude::*;

const PALETTE: [RGBColor; 6] = [
    RGBColor(31, 119, 180),
    RGBColor(255, 127, 14),
    RGBColor(44, 160, 44),
    RGBColor(214, 39, 40),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
];

fn color(i: usize) -> RGBColor {
    PALETTE[i % PALETTE.len()]
}

fn register_font() {
    static ONCE: std::sync::Once = std::sync::Once::new();
    ONCE.call_once(|| {
        // DejaVu Sans is a valid TrueType font; a failure would only lose the labels.
        let _ = plotters::style::register_font(
            "sans-serif",
            FontStyle::Normal,
            dejavu::sans::regular(),
        );
    });
}

type DrawResult = Result<(), String>;

/// The series' legend box, in one style for every figure.
fn legend<'a, DB, CT>(
    chart: &mut ChartContext<'a, DB, CT>,
    at: SeriesLabelPosition,
    font: u32,
) -> DrawResult
where
    DB: DrawingBackend + 'a,
    CT: plotters::coord::CoordTranslate,
{
    chart
        .configure_series_labels()
        .position(at)
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .label_font(("sans-serif", font))
        .draw()
        .map_err(err)
}

/// A drawing error as the figures report it.
pub fn err<E: std::fmt::Display>(e: E) -> String {
    format!("drawing failed: {e}")
}

/// At most this many frames in an animation, whatever the run's length (a long run's GIF
/// takes more states per frame).
pub const MAX_FRAMES: usize = 300;
/// At most this many points of a drawn path (a long demonstration is thinned for drawing).
pub const MAX_PATH_POINTS: usize = 4_000;

/// Every `k`-th point of `points` with the last kept, so at most about `max` remain.
pub fn thin<T: Copy>(points: &[T], max: usize) -> Vec<T> {
    let k = points.len().div_ceil(max.max(1)).max(1);
    let mut out: Vec<T> = points.iter().step_by(k).copied().collect();
    if let Some(&last) = points.last()
        && !(points.len() - 1).is_multiple_of(k)
    {
        out.push(last);
    }
    out
}

/// One entry of a legend drawn outside a plot.
enum Key {
    Line(RGBColor),
    Disk(RGBAColor),
    Arrow(RGBColor),
}

/// A legend strip of `entries` in two columns, below a plot.
fn draw_key<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    entries: &[(Key, &str)],
) -> DrawResult {
    let (w, _) = area.dim_in_pixel();
    let col_w = (w as i32 - 80) / 2;
    let font = ("sans-serif", 13).into_font();
    for (k, (key, label)) in entries.iter().enumerate() {
        let x = 50 + (k as i32 % 2) * col_w;
        let y = 18 + (k as i32 / 2) * 24;
        match key {
            Key::Line(c) => area.draw(&PathElement::new([(x, y), (x + 24, y)], c.stroke_width(2))),
            Key::Disk(c) => area.draw(&Circle::new((x + 12, y), 7, c.filled())),
            Key::Arrow(c) => area
                .draw(&PathElement::new(
                    [(x + 4, y + 5), (x + 20, y - 5)],
                    c.stroke_width(2),
                ))
                .and_then(|()| area.draw(&Circle::new((x + 4, y + 5), 3, c.filled()))),
        }
        .map_err(err)?;
        area.draw(&Text::new(label.to_string(), (x + 32, y - 7), font.clone()))
            .map_err(err)?;
    }
    Ok(())
}

/// Why a drawing stopped: a signal (Ctrl-C, SIGTERM) asked the tool to stop.
pub const SKIPPED: &str = "stopped by a signal";

/// Draws one figure into `stem.png` and `stem.svg` (the same drawing code on both backends).
macro_rules! png_and_svg {
    ($stem:expr, $size:expr, $draw:ident, $arg:expr) => {{
        register_font();
        let (png, svg) = ($stem.with_extension("png"), $stem.with_extension("svg"));
        let at = |e: String| format!("{}: {e}", $stem.display());
        {
            let root = BitMapBackend::new(&png, $size).into_drawing_area();
            $draw(&root, $arg).map_err(at)?;
            root.present().map_err(|e| at(err(e)))?;
        }
        {
            let root = SVGBackend::new(&svg, $size).into_drawing_area();
            $draw(&root, $arg).map_err(at)?;
            root.present().map_err(|e| at(err(e)))?;
        }
        Ok(vec![png, svg])
    }};
}

/// A figure an environment draws itself (its own file in `envs/`): drawn on any backend.
pub trait Drawing {
    /// Draws the figure on `root`.
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), String>;
}

fn draw_drawing<DB: DrawingBackend, D: Drawing>(
    root: &DrawingArea<DB, Shift>,
    d: &D,
) -> DrawResult {
    d.draw(root)
}

/// Writes `drawing` as `stem.png` and `stem.svg`, `size` pixels.
pub fn figure_of<D: Drawing>(
    stem: &Path,
    size: (u32, u32),
    drawing: &D,
) -> Result<Vec<PathBuf>, String> {
    png_and_svg!(stem, size, draw_drawing, drawing)
}

mod curves;
#[cfg(feature = "fetch")]
mod fetch;
mod maze;

pub use curves::*;
#[cfg(feature = "fetch")]
pub use fetch::*;
pub use maze::*;
