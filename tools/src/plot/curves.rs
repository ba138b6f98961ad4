//! Curve figures: a run's learning curves and the sweep's figures.

use std::path::{Path, PathBuf};

use plotters::coord::Shift;
use plotters::prelude::*;

use super::DrawResult;
use super::*;

/// One line of a curve figure, with an optional ± band.
#[derive(Debug, Clone)]
pub struct Series {
    /// Legend.
    pub label: String,
    /// (x, y) points.
    pub points: Vec<(f64, f64)>,
    /// Half-width of the band at each point.
    pub band: Option<Vec<f64>>,
    /// Colour index.
    pub color: usize,
}

/// A curve figure.
#[derive(Debug, Clone)]
pub struct Curves {
    /// Caption.
    pub title: String,
    /// x axis label.
    pub x_label: String,
    /// y axis label.
    pub y_label: String,
    /// y range.
    pub y_max: f64,
    /// x range.
    pub x_max: f64,
    /// A logarithmic x axis from this value (decades labelled 1e3, 1e4, …) instead of a linear
    /// one from 0.
    pub log_x_from: Option<f64>,
    /// The lines.
    pub series: Vec<Series>,
    /// Marks (x, y) drawn as `*` (significance stars).
    pub stars: Vec<(f64, f64, usize)>,
    /// Moving-average window, in points: each line is drawn faint as measured and, over it,
    /// averaged over this many points (≤ 1: as measured only).
    pub smooth: usize,
}

fn draw_curves<DB: DrawingBackend>(root: &DrawingArea<DB, Shift>, c: &Curves) -> DrawResult {
    root.fill(&WHITE).map_err(err)?;
    draw_curves_on(root, c)
}

/// Stacked panels sharing one x axis range; the first panel's title is the figure's.
fn draw_panels<DB: DrawingBackend>(root: &DrawingArea<DB, Shift>, panels: &[Curves]) -> DrawResult {
    root.fill(&WHITE).map_err(err)?;
    let areas = root.split_evenly((panels.len().max(1), 1));
    for (area, c) in areas.iter().zip(panels) {
        draw_curves_on(area, c)?;
    }
    Ok(())
}

/// Linear x ticks in thousands once the axis reaches 10,000 ("25k", "100k"): short labels
/// that fit at the right edge.
fn steps_label(x: f64) -> String {
    if x.abs() >= 10_000.0 || (x != 0.0 && x.abs() >= 1_000.0 && x % 1_000.0 == 0.0) {
        let k = x / 1_000.0;
        if k.fract().abs() < 1e-9 {
            format!("{k:.0}k")
        } else {
            format!("{k:.1}k")
        }
    } else {
        format!("{x:.0}")
    }
}

/// The centred moving average over `w` points (fewer at the ends).
fn moving_average(points: &[(f64, f64)], w: usize) -> Vec<(f64, f64)> {
    let half = w / 2;
    (0..points.len())
        .map(|i| {
            let lo = i.saturating_sub(half);
            let hi = (i + half + 1).min(points.len());
            let ys = &points[lo..hi];
            (
                points[i].0,
                ys.iter().map(|p| p.1).sum::<f64>() / ys.len() as f64,
            )
        })
        .collect()
}

fn draw_curves_on<DB: DrawingBackend>(root: &DrawingArea<DB, Shift>, c: &Curves) -> DrawResult {
    // On a log axis every x is drawn as its decade exponent.
    let fx = |x: f64| match c.log_x_from {
        Some(lo) => x.max(lo).log10(),
        None => x,
    };
    let (x0, x1) = match c.log_x_from {
        Some(lo) => (lo.log10(), c.x_max.max(lo * 10.0).log10()),
        None => (0.0, c.x_max.max(1.0)),
    };
    let y_max = c.y_max.max(1e-9);
    // Every drawn y stays inside the plot.
    let fy = |y: f64| y.clamp(0.0, y_max);
    let mut builder = ChartBuilder::on(root);
    if !c.title.is_empty() {
        builder.caption(&c.title, ("sans-serif", 18));
    }
    let mut chart = builder
        .margin(12)
        .margin_right(28)
        .x_label_area_size(40)
        .y_label_area_size(50)
        .build_cartesian_2d(x0..x1, 0f64..y_max)
        .map_err(err)?;
    let decades = (x1 - x0).round() as usize + 1;
    let log_label = |x: &f64| format!("1e{}", x.round());
    let linear_label = |x: &f64| steps_label(*x);
    // Counts (skills, zones) get whole-number ticks; shares keep their decimals.
    let y_label = |y: &f64| {
        if y_max >= 5.0 {
            format!("{y:.0}")
        } else {
            format!("{y:.1}")
        }
    };
    let mut mesh = chart.configure_mesh();
    mesh.y_label_formatter(&y_label);
    mesh.x_desc(&c.x_label)
        .y_desc(&c.y_label)
        .light_line_style(RGBColor(235, 235, 235))
        .label_style(("sans-serif", 12));
    if c.log_x_from.is_some() {
        mesh.x_labels(decades).x_label_formatter(&log_label);
    } else {
        mesh.x_label_formatter(&linear_label);
    }
    mesh.draw().map_err(err)?;
    // Lines are drawn segment by segment: a wide polyline's joins at steep zigzags (a raw
    // evaluation curve) are mitred into spikes far outside the plot on the bitmap backend.
    fn segments<'a>(
        points: &'a [(f64, f64)],
        style: ShapeStyle,
        map: impl Fn((f64, f64)) -> (f64, f64) + 'a,
    ) -> impl Iterator<Item = PathElement<(f64, f64)>> + 'a {
        points
            .windows(2)
            .map(move |w| PathElement::new(vec![map(w[0]), map(w[1])], style))
    }
    let map = |(x, y): (f64, f64)| (fx(x), fy(y));
    for s in &c.series {
        let col = color(s.color);
        if let Some(band) = &s.band {
            let upper = s.points.iter().zip(band).map(|(p, b)| map((p.0, p.1 + b)));
            let lower = s
                .points
                .iter()
                .zip(band)
                .rev()
                .map(|(p, b)| map((p.0, p.1 - b)));
            chart
                .draw_series(std::iter::once(Polygon::new(
                    upper.chain(lower).collect::<Vec<_>>(),
                    col.mix(0.10).filled(),
                )))
                .map_err(err)?;
        }
        let line = if c.smooth > 1 && s.points.len() > 2 {
            chart
                .draw_series(segments(&s.points, col.mix(0.3).stroke_width(1), map))
                .map_err(err)?;
            moving_average(&s.points, c.smooth)
        } else {
            s.points.clone()
        };
        chart
            .draw_series(segments(&line, col.stroke_width(2), map))
            .map_err(err)?
            .label(s.label.clone())
            .legend(move |(x, y)| PathElement::new([(x, y), (x + 16, y)], col.stroke_width(2)));
    }
    chart
        .draw_series(c.stars.iter().map(|&(x, y, k)| {
            let x = fx(x);
            Text::new("*", (x, y), ("sans-serif", 16).into_font().color(&color(k)))
        }))
        .map_err(err)?;
    legend(&mut chart, SeriesLabelPosition::UpperLeft, 12)
}

/// Writes a curve figure as `stem.png` and `stem.svg`.
pub fn curve_figure(stem: &Path, c: &Curves) -> Result<Vec<PathBuf>, String> {
    png_and_svg!(stem, (800, 500), draw_curves, c)
}

/// One evaluation row of a run's learning curve.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CurvePoint {
    /// Env steps.
    pub env_steps: f64,
    /// Skills chained.
    pub skills: f64,
    /// Max zone.
    pub zone: f64,
}

/// Writes stacked curve panels (one x range) as `stem.png` and `stem.svg`.
pub fn panels_figure(stem: &Path, panels: &[Curves]) -> Result<Vec<PathBuf>, String> {
    let h = 60 + 300 * panels.len().max(1) as u32;
    png_and_svg!(stem, (800, h), draw_panels, panels)
}

/// The learning-curve panels of one run: the skills its chained evaluation reached and, with
/// zones (the maze), the highest zone; each as measured at every evaluation, faint, and as a
/// moving average over a twentieth of the run.
pub fn learning_curves(
    points: &[CurvePoint],
    skills_total: usize,
    zones: Option<u8>,
    title: String,
) -> Vec<Curves> {
    let x_max = points.last().map_or(1.0, |p| p.env_steps);
    let smooth = (points.len() / 20).max(1) | 1;
    let legend = |what: &str| {
        if smooth > 1 {
            format!("{what} (faint: each evaluation; line: mean of {smooth})")
        } else {
            what.to_owned()
        }
    };
    let panel = |title: String, y_label: String, y_max: f64, series: Series| Curves {
        title,
        x_label: "env steps".into(),
        y_label,
        y_max,
        x_max,
        log_x_from: None,
        series: vec![series],
        stars: Vec::new(),
        smooth,
    };
    let mut panels = vec![panel(
        title,
        format!("skills chained (of {skills_total})"),
        skills_total as f64 * 1.08 + 0.2,
        Series {
            label: legend("skills the chained evaluation reached"),
            points: points.iter().map(|p| (p.env_steps, p.skills)).collect(),
            band: None,
            color: 0,
        },
    )];
    // The first evaluation that chained every skill, which the average would hide.
    if let Some(p) = points.iter().find(|p| p.skills >= skills_total as f64) {
        panels[0].series.push(Series {
            label: format!("first full chain ({})", steps_label(p.env_steps)),
            points: vec![
                (p.env_steps, 0.0),
                (p.env_steps, skills_total as f64 * 1.08),
            ],
            band: None,
            color: 2,
        });
    }
    if let Some(z) = zones {
        panels.push(panel(
            String::new(),
            format!("highest zone (of {z})"),
            f64::from(z) * 1.08,
            Series {
                label: legend("highest zone of the chained evaluation"),
                points: points.iter().map(|p| (p.env_steps, p.zone)).collect(),
                band: None,
                color: 1,
            },
        ));
    }
    panels
}

/// Go-Explore's robustification (Backplay) budget on Fetch, in env steps (frames): the
/// reference the paper's Figure 7 sets DCIL against.
pub const BACKPLAY_FETCH_STEPS: f64 = 7.5e8;

/// The paper's Figure 7 at `stem` (PNG and SVG): the share of runs that have chained the whole
/// task against env steps on a log axis, mean ± std over the runs (each run 0 before its first
/// full chain, 1 from it on; `first[r]` is run r's env step of it, `None` for a run that never
/// chained), up to `max_steps`, with Backplay's budget beside it.
pub fn figure_7(
    stem: &Path,
    first: &[Option<u64>],
    max_steps: u64,
    label: &str,
) -> Result<Vec<PathBuf>, String> {
    const POINTS: u32 = 120;
    let (lo, hi) = (1e3f64, 1e9f64);
    let mut grid: Vec<f64> = (0..=POINTS)
        .map(|k| lo * (hi / lo).powf(f64::from(k) / f64::from(POINTS)))
        .filter(|&x| x < max_steps as f64)
        .collect();
    // The curve ends at the budget.
    grid.push(max_steps as f64);
    let n = first.len().max(1) as f64;
    let (points, band): (Vec<(f64, f64)>, Vec<f64>) = grid
        .iter()
        .map(|&x| {
            let p = first
                .iter()
                .filter(|c| c.is_some_and(|c| c as f64 <= x))
                .count() as f64
                / n;
            // The population std of 0/1 values with mean p.
            ((x, p), (p * (1.0 - p)).sqrt())
        })
        .unzip();
    curve_figure(
        stem,
        &Curves {
            title: format!(
                "Fetch: share of runs that chained the whole task ({} runs, mean ± std)",
                first.len()
            ),
            x_label: "env steps (log)".into(),
            y_label: "share of runs chained".into(),
            y_max: 1.1,
            x_max: hi,
            log_x_from: Some(lo),
            series: vec![
                Series {
                    label: format!("{label}, {} runs", first.len()),
                    points,
                    band: Some(band),
                    color: 0,
                },
                Series {
                    label:
                        "Backplay: Go-Explore's robustification budget (7.5e8), the paper's Fig. 7"
                            .into(),
                    points: vec![(BACKPLAY_FETCH_STEPS, 0.0), (BACKPLAY_FETCH_STEPS, 1.0)],
                    band: None,
                    color: 3,
                },
            ],
            stars: Vec::new(),
            smooth: 0,
        },
    )
}
