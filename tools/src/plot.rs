//! Pictures, with plotters, as PNG and SVG, from plain data: the maze with the demonstration,
//! the skills and the chained trajectory (the paper's training-run figure), and curve figures
//! (learning curves, the sweep's figures).
//!
//! Text is drawn with DejaVu Sans compiled into the tool, so a PNG has its labels on a machine
//! without any system font.

use std::path::{Path, PathBuf};

use dcil_core::Skill;
use dcil_maze::dynamics as maze;
use dcil_maze::policy::{GOAL, STATE};
use plotters::coord::Shift;
use plotters::prelude::*;

/// Everything on the maze figure.
#[derive(Debug, Clone, Default)]
pub struct MazeScene {
    /// The demonstration, if known.
    pub demo: Vec<[f32; STATE]>,
    /// The skills: goal disks to scale, starts with their heading.
    pub skills: Vec<Skill<STATE, GOAL>>,
    /// The chained run of the policy.
    pub trajectory: Vec<[f32; STATE]>,
    /// The caption.
    pub title: String,
}

#[cfg(feature = "fetch")]
/// Everything on the Fetch figure: paths of the gripper and the box, demonstrated and chained,
/// the skills' goals and the target compartment (centre, half-size), in world metres.
#[derive(Debug, Clone, Default)]
pub struct FetchScene {
    /// The demonstrated gripper path.
    pub demo_gripper: Vec<[f32; 3]>,
    /// The demonstrated box path.
    pub demo_box: Vec<[f32; 3]>,
    /// The chained policy's gripper path.
    pub run_gripper: Vec<[f32; 3]>,
    /// The chained policy's box path.
    pub run_box: Vec<[f32; 3]>,
    /// The skills' goals: gripper xyz and the grasp flag.
    pub goals: Vec<[f32; 4]>,
    /// The target compartment.
    pub compartment: ([f32; 3], [f32; 3]),
    /// The caption.
    pub title: String,
}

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
}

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

fn err<E: std::fmt::Debug>(e: E) -> String {
    format!("drawing failed: {e:?}")
}

fn draw_maze<DB: DrawingBackend>(root: &DrawingArea<DB, Shift>, scene: &MazeScene) -> DrawResult {
    root.fill(&WHITE).map_err(err)?;
    let mut chart = ChartBuilder::on(root)
        .caption(&scene.title, ("sans-serif", 18))
        .margin(12)
        .x_label_area_size(30)
        .y_label_area_size(30)
        .build_cartesian_2d(0f32..maze::SIZE, 0f32..maze::SIZE)
        .map_err(err)?;
    chart
        .configure_mesh()
        .disable_mesh()
        .x_labels(6)
        .y_labels(6)
        .draw()
        .map_err(err)?;
    let px_per_unit = {
        let (w, _) = chart.plotting_area().dim_in_pixel();
        w as f32 / maze::SIZE
    };
    let wall = RGBColor(60, 60, 60).filled();
    chart
        .draw_series(
            maze::RECTS
                .iter()
                .map(|r| Rectangle::new([(r.x0, r.y0), (r.x1, r.y1)], wall)),
        )
        .map_err(err)?;
    let pink = RGBColor(255, 105, 180);
    chart
        .draw_series(scene.skills.iter().map(|s| {
            Circle::new(
                (s.goal[0], s.goal[1]),
                (s.eps * px_per_unit).max(2.0),
                pink.mix(0.45).filled(),
            )
        }))
        .map_err(err)?
        .label("skill goals (success disks)")
        .legend(move |(x, y)| Circle::new((x + 8, y), 5, pink.mix(0.45).filled()));
    if !scene.demo.is_empty() {
        chart
            .draw_series(LineSeries::new(
                scene.demo.iter().map(|s| (s[0], s[1])),
                RGBColor(150, 150, 150).stroke_width(2),
            ))
            .map_err(err)?
            .label("demonstration")
            .legend(|(x, y)| {
                PathElement::new(
                    [(x, y), (x + 16, y)],
                    RGBColor(150, 150, 150).stroke_width(2),
                )
            });
    }
    let purple = RGBColor(128, 0, 160);
    let arrow = 0.25;
    chart
        .draw_series(scene.skills.iter().map(|s| s.start).map(|s| {
            let tip = (s[0] + arrow * s[2].cos(), s[1] + arrow * s[2].sin());
            PathElement::new([(s[0], s[1]), tip], purple.stroke_width(2))
        }))
        .map_err(err)?;
    chart
        .draw_series(
            scene
                .skills
                .iter()
                .map(|s| Circle::new((s.start[0], s.start[1]), 3, purple.filled())),
        )
        .map_err(err)?
        .label("skill starts (heading)")
        .legend(move |(x, y)| PathElement::new([(x, y), (x + 16, y)], purple.stroke_width(2)));
    let blue = RGBColor(31, 119, 180);
    chart
        .draw_series(LineSeries::new(
            scene.trajectory.iter().map(|s| (s[0], s[1])),
            blue.stroke_width(2),
        ))
        .map_err(err)?
        .label("chained policy")
        .legend(move |(x, y)| PathElement::new([(x, y), (x + 16, y)], blue.stroke_width(2)));
    legend(&mut chart, SeriesLabelPosition::LowerRight, 12)
}

#[cfg(feature = "fetch")]
/// Each skill alone from its start with the final policy: how far it ended from its goal.
#[derive(Debug, Clone, Default)]
pub struct SkillsScene {
    /// The continuous goal coordinates' distance to the goal at the end (m).
    pub distance: Vec<f32>,
    /// Reached within the budget.
    pub reached: Vec<bool>,
    /// The flags matched at the end.
    pub flags_match: Vec<bool>,
    /// The success radius.
    pub radius: f32,
    /// The caption.
    pub title: String,
}

#[cfg(feature = "fetch")]
fn draw_skills<DB: DrawingBackend>(root: &DrawingArea<DB, Shift>, sc: &SkillsScene) -> DrawResult {
    root.fill(&WHITE).map_err(err)?;
    let n = sc.distance.len();
    let cap = 0.5f32;
    let mut chart = ChartBuilder::on(root)
        .caption(&sc.title, ("sans-serif", 18))
        .margin(12)
        .x_label_area_size(40)
        .y_label_area_size(50)
        .build_cartesian_2d(-0.5f32..n as f32 - 0.5, 0f32..cap)
        .map_err(err)?;
    chart
        .configure_mesh()
        .disable_x_mesh()
        .x_desc("skill (alone, from its demonstrated start)")
        .y_desc("distance to its goal at the end (m)")
        .x_labels(n.max(1))
        .x_label_formatter(&|x| format!("{}", x.round()))
        .label_style(("sans-serif", 12))
        .draw()
        .map_err(err)?;
    let (green, red, grey) = (color(2), color(3), RGBColor(150, 150, 150));
    chart
        .draw_series(sc.distance.iter().enumerate().map(|(i, d)| {
            let col = if sc.reached[i] {
                green
            } else if sc.flags_match[i] {
                red
            } else {
                grey
            };
            let x = i as f32;
            Rectangle::new([(x - 0.35, 0.0), (x + 0.35, d.min(cap))], col.filled())
        }))
        .map_err(err)?;
    for (label, col) in [
        ("reached", green),
        ("not reached", red),
        ("not reached, grasp flag wrong", grey),
    ] {
        chart
            .draw_series(std::iter::empty::<Rectangle<(f32, f32)>>())
            .map_err(err)?
            .label(label)
            .legend(move |(x, y)| Rectangle::new([(x, y - 5), (x + 12, y + 5)], col.filled()));
    }
    chart
        .draw_series(LineSeries::new(
            [(-0.5, sc.radius), (n as f32 - 0.5, sc.radius)],
            BLACK.stroke_width(1),
        ))
        .map_err(err)?
        .label(format!("success radius {} m", sc.radius))
        .legend(|(x, y)| PathElement::new([(x, y), (x + 16, y)], BLACK.stroke_width(1)));
    legend(&mut chart, SeriesLabelPosition::UpperRight, 12)
}

#[cfg(feature = "fetch")]
/// One view of the Fetch scene: coordinates `u`, `v` of every point.
fn draw_fetch_view<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    scene: &FetchScene,
    (u, v): (usize, usize),
    names: (&str, &str),
    caption: &str,
) -> DrawResult {
    let all = || {
        scene
            .demo_gripper
            .iter()
            .chain(&scene.demo_box)
            .chain(&scene.run_gripper)
            .chain(&scene.run_box)
    };
    let (c, h) = scene.compartment;
    let lo = |k: usize| all().map(|p| p[k]).fold(c[k] - h[k], f32::min) - 0.05;
    let hi = |k: usize| all().map(|p| p[k]).fold(c[k] + h[k], f32::max) + 0.05;
    let mut chart = ChartBuilder::on(area)
        .caption(caption, ("sans-serif", 16))
        .margin(10)
        .x_label_area_size(36)
        .y_label_area_size(44)
        .build_cartesian_2d(lo(u)..hi(u), lo(v)..hi(v))
        .map_err(err)?;
    chart
        .configure_mesh()
        .disable_mesh()
        .x_desc(names.0)
        .y_desc(names.1)
        .label_style(("sans-serif", 12))
        .draw()
        .map_err(err)?;
    let green = RGBColor(44, 160, 44);
    chart
        .draw_series(std::iter::once(Rectangle::new(
            [(c[u] - h[u], c[v] - h[v]), (c[u] + h[u], c[v] + h[v])],
            green.mix(0.12).filled(),
        )))
        .map_err(err)?
        .label("target compartment")
        .legend(move |(x, y)| {
            Rectangle::new([(x, y - 5), (x + 16, y + 5)], green.mix(0.3).filled())
        });
    let grey = RGBColor(150, 150, 150);
    let light_red = RGBColor(240, 160, 160);
    let (blue, red) = (color(0), color(3));
    let lines: [(&Vec<[f32; 3]>, RGBColor, &str); 4] = [
        (&scene.demo_gripper, grey, "gripper, demonstration"),
        (&scene.demo_box, light_red, "box, demonstration"),
        (&scene.run_gripper, blue, "gripper, chained policy"),
        (&scene.run_box, red, "box, chained policy"),
    ];
    for (points, col, label) in lines {
        if points.is_empty() {
            continue;
        }
        chart
            .draw_series(LineSeries::new(
                points.iter().map(|p| (p[u], p[v])),
                col.stroke_width(2),
            ))
            .map_err(err)?
            .label(label)
            .legend(move |(x, y)| PathElement::new([(x, y), (x + 16, y)], col.stroke_width(2)));
    }
    let pink = RGBColor(255, 105, 180);
    chart
        .draw_series(scene.goals.iter().map(|g| {
            let style = if g[3] >= 0.5 {
                pink.filled()
            } else {
                pink.stroke_width(2)
            };
            Circle::new((g[u], g[v]), 4, style)
        }))
        .map_err(err)?
        .label("skill goals (filled: grasped)")
        .legend(move |(x, y)| Circle::new((x + 8, y), 4, pink.filled()));
    legend(&mut chart, SeriesLabelPosition::UpperLeft, 11)
}

#[cfg(feature = "fetch")]
fn draw_fetch<DB: DrawingBackend>(root: &DrawingArea<DB, Shift>, scene: &FetchScene) -> DrawResult {
    root.fill(&WHITE).map_err(err)?;
    let root = root.titled(&scene.title, ("sans-serif", 18)).map_err(err)?;
    let (top, side) = root.split_horizontally(root.dim_in_pixel().0 / 2);
    draw_fetch_view(&top, scene, (0, 1), ("x (m)", "y (m)"), "top view")?;
    draw_fetch_view(
        &side,
        scene,
        (1, 2),
        ("y (m)", "z (m)"),
        "side view (from +x)",
    )
}

fn draw_curves<DB: DrawingBackend>(root: &DrawingArea<DB, Shift>, c: &Curves) -> DrawResult {
    root.fill(&WHITE).map_err(err)?;
    // On a log axis every x is drawn as its decade exponent.
    let fx = |x: f64| match c.log_x_from {
        Some(lo) => x.max(lo).log10(),
        None => x,
    };
    let (x0, x1) = match c.log_x_from {
        Some(lo) => (lo.log10(), c.x_max.max(lo * 10.0).log10()),
        None => (0.0, c.x_max.max(1.0)),
    };
    let mut chart = ChartBuilder::on(root)
        .caption(&c.title, ("sans-serif", 18))
        .margin(12)
        .x_label_area_size(40)
        .y_label_area_size(50)
        .build_cartesian_2d(x0..x1, 0f64..c.y_max.max(1e-9))
        .map_err(err)?;
    let decades = (x1 - x0).round() as usize + 1;
    let log_label = |x: &f64| format!("1e{}", x.round());
    let linear_label = |x: &f64| format!("{x:.0}");
    let mut mesh = chart.configure_mesh();
    mesh.x_desc(&c.x_label)
        .y_desc(&c.y_label)
        .label_style(("sans-serif", 12));
    if c.log_x_from.is_some() {
        mesh.x_labels(decades).x_label_formatter(&log_label);
    } else {
        mesh.x_label_formatter(&linear_label);
    }
    mesh.draw().map_err(err)?;
    for s in &c.series {
        let col = color(s.color);
        if let Some(band) = &s.band {
            let upper = s
                .points
                .iter()
                .zip(band)
                .map(|(p, b)| (fx(p.0), (p.1 + b).min(c.y_max)));
            let lower = s
                .points
                .iter()
                .zip(band)
                .rev()
                .map(|(p, b)| (fx(p.0), (p.1 - b).max(0.0)));
            chart
                .draw_series(std::iter::once(Polygon::new(
                    upper.chain(lower).collect::<Vec<_>>(),
                    col.mix(0.15).filled(),
                )))
                .map_err(err)?;
        }
        chart
            .draw_series(LineSeries::new(
                s.points.iter().map(|&(x, y)| (fx(x), y)),
                col.stroke_width(2),
            ))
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

/// Writes the maze figure as `stem.png` and `stem.svg`.
pub fn maze_figure(stem: &Path, scene: &MazeScene) -> Result<Vec<PathBuf>, String> {
    png_and_svg!(stem, (720, 720), draw_maze, scene)
}

#[cfg(feature = "fetch")]
/// Writes the Fetch figure (top and side views) as `stem.png` and `stem.svg`.
pub fn fetch_figure(stem: &Path, scene: &FetchScene) -> Result<Vec<PathBuf>, String> {
    png_and_svg!(stem, (1200, 560), draw_fetch, scene)
}

/// Writes the per-skill figure as `stem.png` and `stem.svg`.
#[cfg(feature = "fetch")]
pub fn skills_figure(stem: &Path, scene: &SkillsScene) -> Result<Vec<PathBuf>, String> {
    png_and_svg!(stem, (800, 450), draw_skills, scene)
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

/// The learning-curve figure of one run.
pub fn learning_curves(points: &[CurvePoint], skills_total: usize, title: String) -> Curves {
    let x_max = points.last().map_or(1.0, |p| p.env_steps);
    Curves {
        title,
        x_label: "env steps".into(),
        y_label: "count".into(),
        y_max: 24.0,
        x_max,
        log_x_from: None,
        series: vec![
            Series {
                label: format!("skills chained (of {skills_total})"),
                points: points.iter().map(|p| (p.env_steps, p.skills)).collect(),
                band: None,
                color: 0,
            },
            Series {
                label: "max zone (of 23)".into(),
                points: points.iter().map(|p| (p.env_steps, p.zone)).collect(),
                band: None,
                color: 1,
            },
        ],
        stars: Vec::new(),
    }
}
