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
    /// An animation frame: the run drawn to this state, with the car there and the goal of
    /// the skill it is on ringed (`None`: the whole run, the still figure).
    pub cursor: Option<usize>,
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
    /// Moving-average window, in points: each line is drawn faint as measured and, over it,
    /// averaged over this many points (≤ 1: as measured only).
    pub smooth: usize,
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

fn err<E: std::fmt::Display>(e: E) -> String {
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

fn draw_maze<DB: DrawingBackend>(root: &DrawingArea<DB, Shift>, scene: &MazeScene) -> DrawResult {
    root.fill(&WHITE).map_err(err)?;
    let (w, h) = root.dim_in_pixel();
    let (plot, key) = root.split_vertically(h.saturating_sub(70).min(w + 40));
    let mut chart = ChartBuilder::on(&plot)
        .caption(&scene.title, ("sans-serif", 18))
        .margin(12)
        .x_label_area_size(40)
        .y_label_area_size(44)
        .build_cartesian_2d(0f32..maze::SIZE, 0f32..maze::SIZE)
        .map_err(err)?;
    chart
        .configure_mesh()
        .disable_mesh()
        .x_labels(6)
        .y_labels(6)
        .x_desc("x")
        .y_desc("y")
        .label_style(("sans-serif", 12))
        .draw()
        .map_err(err)?;
    let px_per_unit = {
        let (w, _) = chart.plotting_area().dim_in_pixel();
        w as f32 / maze::SIZE
    };
    // The 23 zones of the title and of the progress measure: unit cells along the corridor,
    // numbered near their upper-left corner.
    let cell = RGBColor(225, 225, 225);
    let n = maze::SIZE as usize;
    chart
        .draw_series((1..n).flat_map(|i| {
            let c = i as f32;
            [
                PathElement::new([(c, 0.0), (c, maze::SIZE)], cell.stroke_width(1)),
                PathElement::new([(0.0, c), (maze::SIZE, c)], cell.stroke_width(1)),
            ]
        }))
        .map_err(err)?;
    let wall = RGBColor(60, 60, 60).filled();
    chart
        .draw_series(
            maze::RECTS
                .iter()
                .map(|r| Rectangle::new([(r.x0, r.y0), (r.x1, r.y1)], wall)),
        )
        .map_err(err)?;
    let zone_font = ("sans-serif", 12)
        .into_font()
        .color(&RGBColor(110, 110, 110));
    chart
        .draw_series((0..n * n).map(|k| {
            let (x, y) = ((k % n) as f32, (k / n) as f32);
            let z = maze::zone(x + 0.5, y + 0.5);
            Text::new(format!("{z}"), (x + 0.16, y + 0.84), zone_font.clone())
        }))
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
        .map_err(err)?;
    let grey = RGBColor(150, 150, 150);
    if !scene.demo.is_empty() {
        chart
            .draw_series(LineSeries::new(
                scene.demo.iter().map(|s| (s[0], s[1])),
                grey.stroke_width(2),
            ))
            .map_err(err)?;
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
        .map_err(err)?;
    let blue = RGBColor(31, 119, 180);
    let shown = scene.cursor.map_or(scene.trajectory.len(), |k| {
        (k + 1).min(scene.trajectory.len())
    });
    let run = &scene.trajectory[..shown];
    chart
        .draw_series(LineSeries::new(
            run.iter().map(|s| (s[0], s[1])),
            blue.stroke_width(2),
        ))
        .map_err(err)?;
    if let (Some(_), Some(car)) = (scene.cursor, run.last()) {
        // The goal the chain is on: dcil-core's chain replayed over the run's states, with
        // the rule the blob's run used.
        let space = dcil_core::GoalSpace::<STATE, GOAL>::prefix();
        let on =
            dcil_core::SkillTable::<STATE, GOAL, { dcil_maze::policy::SKILLS }>::new(&scene.skills)
                .ok()
                .and_then(|table| {
                    let mut chain = dcil_core::SkillChain::new(
                        &table,
                        &space,
                        dcil_core::TimeoutRule::Continue,
                    );
                    chain.start();
                    run.iter()
                        .map(|s| chain.step(&space.project(s)).active.map(|(i, _)| i))
                        .last()
                        .flatten()
                });
        if let Some(k) = on.and_then(|i| scene.skills.get(i)) {
            chart
                .draw_series(std::iter::once(Circle::new(
                    (k.goal[0], k.goal[1]),
                    (k.eps * px_per_unit).max(2.0) + 3.0,
                    RGBColor(200, 0, 90).stroke_width(3),
                )))
                .map_err(err)?;
        }
        let tip = (car[0] + 0.22 * car[2].cos(), car[1] + 0.22 * car[2].sin());
        chart
            .draw_series([PathElement::new(
                [(car[0], car[1]), tip],
                BLACK.stroke_width(3),
            )])
            .map_err(err)?;
        chart
            .draw_series(std::iter::once(Circle::new(
                (car[0], car[1]),
                6,
                blue.filled(),
            )))
            .map_err(err)?;
    }
    let mut entries = vec![(Key::Disk(pink.mix(0.45)), "skill goals (success disks)")];
    if !scene.demo.is_empty() {
        entries.push((Key::Line(grey), "demonstration"));
    }
    entries.push((Key::Arrow(purple), "skill starts (heading)"));
    entries.push((Key::Line(blue), "chained policy"));
    draw_key(&key, &entries)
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

/// Writes `path`, an animated GIF of the chained run: the car driving the maze skill by skill,
/// every `every`-th state a frame (`delay_ms` each), the last frame held for a second.
pub fn maze_animation(
    path: &Path,
    scene: &MazeScene,
    every: usize,
    delay_ms: u32,
    stop: &std::sync::atomic::AtomicBool,
) -> Result<PathBuf, String> {
    use rayon::prelude::*;
    const DIM: (u32, u32) = (540, 600);
    register_font();
    let at = |e: String| format!("{}: {e}", path.display());
    let n = scene.trajectory.len();
    let every = every.max(1).max(n.div_ceil(MAX_FRAMES));
    let mut frames: Vec<usize> = (0..n).step_by(every).collect();
    if let Some(last) = n.checked_sub(1) {
        frames.extend(std::iter::repeat_n(
            last,
            (1000 / delay_ms.max(1)) as usize + 1,
        ));
    }
    // Drawing and quantising a frame (NeuQuant, the slow part) needs no other frame: they run
    // on all cores, and the encoder writes them in order, as plotters' GIF backend would.
    let draw = |k: usize| -> Result<gif::Frame<'static>, String> {
        if stop.load(std::sync::atomic::Ordering::Relaxed) {
            return Err(SKIPPED.to_owned());
        }
        let mut rgb = vec![0u8; (DIM.0 * DIM.1 * 3) as usize];
        {
            let root = BitMapBackend::with_buffer(&mut rgb, DIM).into_drawing_area();
            let mut frame = scene.clone();
            frame.cursor = Some(k);
            draw_maze(&root, &frame)?;
            root.present().map_err(err)?;
        }
        let mut frame = gif::Frame::from_rgb_speed(DIM.0 as u16, DIM.1 as u16, &rgb, 10);
        frame.delay = ((delay_ms + 5) / 10) as u16;
        Ok(frame)
    };
    let frames: Vec<gif::Frame<'static>> = frames
        .into_par_iter()
        .map(draw)
        .collect::<Result<_, _>>()
        .map_err(at)?;
    let file = std::fs::File::options()
        .write(true)
        .create_new(true)
        .open(path)
        .map_err(|e| at(e.to_string()))?;
    let mut gif = gif::Encoder::new(
        std::io::BufWriter::new(file),
        DIM.0 as u16,
        DIM.1 as u16,
        &[],
    )
    .map_err(|e| at(e.to_string()))?;
    gif.set_repeat(gif::Repeat::Infinite)
        .map_err(|e| at(e.to_string()))?;
    for frame in &frames {
        gif.write_frame(frame).map_err(|e| at(e.to_string()))?;
    }
    // The buffer's flush, whose error a drop would swallow.
    gif.into_inner()
        .map_err(|e| at(e.to_string()))?
        .into_inner()
        .map_err(|e| at(e.to_string()))?;
    Ok(path.to_path_buf())
}

/// Writes the maze figure as `stem.png` and `stem.svg`.
pub fn maze_figure(stem: &Path, scene: &MazeScene) -> Result<Vec<PathBuf>, String> {
    png_and_svg!(stem, (720, 790), draw_maze, scene)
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
