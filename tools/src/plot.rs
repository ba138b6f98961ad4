//! Pictures, with plotters, as PNG and SVG: the maze with the demonstration, the skills and
//! the chained trajectory (the paper's training-run figure), the learning curves of a run, and
//! the sweep's figures (share of runs chained and max zone against env steps, per variant).
//!
//! Text is drawn with DejaVu Sans compiled into the tool, so a PNG has its labels on a machine
//! without any system font.

use std::path::{Path, PathBuf};

use dcil_core::maze;
use dcil_train::demo::Demo;
use plotters::coord::Shift;
use plotters::prelude::*;

use crate::job::Outcome;

/// One skill as drawn: its start (an arrow, when the demonstration is known) and its goal disk.
#[derive(Debug, Clone)]
pub struct SkillMark {
    /// The demonstrated start state.
    pub start: Option<[f32; 3]>,
    /// The goal.
    pub goal: [f32; 2],
    /// The success radius.
    pub eps: f32,
}

/// Everything on the maze figure.
#[derive(Debug, Clone, Default)]
pub struct MazeScene {
    /// The demonstration, if known.
    pub demo: Vec<[f32; 3]>,
    /// The skills.
    pub skills: Vec<SkillMark>,
    /// The chained run of the policy.
    pub trajectory: Vec<[f32; 3]>,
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
        .draw_series(scene.skills.iter().filter_map(|s| s.start).map(|s| {
            let tip = (s[0] + arrow * s[2].cos(), s[1] + arrow * s[2].sin());
            PathElement::new([(s[0], s[1]), tip], purple.stroke_width(2))
        }))
        .map_err(err)?;
    chart
        .draw_series(
            scene
                .skills
                .iter()
                .filter_map(|s| s.start)
                .map(|s| Circle::new((s[0], s[1]), 3, purple.filled())),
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
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::LowerRight)
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .label_font(("sans-serif", 12))
        .draw()
        .map_err(err)
}

fn draw_curves<DB: DrawingBackend>(root: &DrawingArea<DB, Shift>, c: &Curves) -> DrawResult {
    root.fill(&WHITE).map_err(err)?;
    let mut chart = ChartBuilder::on(root)
        .caption(&c.title, ("sans-serif", 18))
        .margin(12)
        .x_label_area_size(40)
        .y_label_area_size(50)
        .build_cartesian_2d(0f64..c.x_max.max(1.0), 0f64..c.y_max.max(1e-9))
        .map_err(err)?;
    chart
        .configure_mesh()
        .x_desc(&c.x_label)
        .y_desc(&c.y_label)
        .x_label_formatter(&|x| format!("{x:.0}"))
        .label_style(("sans-serif", 12))
        .draw()
        .map_err(err)?;
    for s in &c.series {
        let col = color(s.color);
        if let Some(band) = &s.band {
            let upper = s
                .points
                .iter()
                .zip(band)
                .map(|(p, b)| (p.0, (p.1 + b).min(c.y_max)));
            let lower = s
                .points
                .iter()
                .zip(band)
                .rev()
                .map(|(p, b)| (p.0, (p.1 - b).max(0.0)));
            chart
                .draw_series(std::iter::once(Polygon::new(
                    upper.chain(lower).collect::<Vec<_>>(),
                    col.mix(0.15).filled(),
                )))
                .map_err(err)?;
        }
        chart
            .draw_series(LineSeries::new(
                s.points.iter().copied(),
                col.stroke_width(2),
            ))
            .map_err(err)?
            .label(s.label.clone())
            .legend(move |(x, y)| PathElement::new([(x, y), (x + 16, y)], col.stroke_width(2)));
    }
    chart
        .draw_series(c.stars.iter().map(|&(x, y, k)| {
            Text::new("*", (x, y), ("sans-serif", 16).into_font().color(&color(k)))
        }))
        .map_err(err)?;
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::UpperLeft)
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .label_font(("sans-serif", 12))
        .draw()
        .map_err(err)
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

/// Writes a curve figure as `stem.png` and `stem.svg`.
pub fn curve_figure(stem: &Path, c: &Curves) -> Result<Vec<PathBuf>, String> {
    png_and_svg!(stem, (800, 500), draw_curves, c)
}

/// The demonstrated start of every skill, whatever cut made them: skill 0 starts at the
/// demonstration's first state, skill i at the state whose position is goal i − 1 (the cut
/// takes both from the same state). `None` when the goals are not on this demonstration.
fn skill_starts(demo: &Demo<3>, goals: &[([f32; 2], f32)]) -> Option<Vec<[f32; 3]>> {
    let mut starts = vec![*demo.states.first()?];
    let mut from = 0;
    for (goal, _) in goals.iter().take(goals.len().saturating_sub(1)) {
        from += demo.states[from..]
            .iter()
            .position(|s| s[..2] == goal[..])?;
        starts.push(demo.states[from]);
    }
    Some(starts)
}

/// The maze scene of a blob: its skills, its chained run and, when known, the demonstration
/// (which also gives the skill starts). The title is `name` and what the chain reached.
pub fn scene(blob: &[u8], demo: Option<&Demo<3>>, name: &str) -> Result<MazeScene, String> {
    let (run, goals) = crate::inspect::maze_chain(blob)?;
    let title = format!(
        "{name}: {} of {} skills chained, zone {}",
        run.skills_reached,
        goals.len(),
        run.max_zone
    );
    let starts = demo.and_then(|d| skill_starts(d, &goals));
    Ok(MazeScene {
        demo: demo.map(|d| d.states.clone()).unwrap_or_default(),
        skills: goals
            .iter()
            .enumerate()
            .map(|(i, &(goal, eps))| SkillMark {
                start: starts.as_ref().map(|st| st[i]),
                goal,
                eps,
            })
            .collect(),
        trajectory: run.states,
        title,
    })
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

/// The plots of a finished `dcil train`, into its (temporary) run directory.
pub fn run_plots(dir: &Path, o: &Outcome) -> Result<(), String> {
    let s = &o.summary;
    let name = format!("{} seed {}", s.demo, s.seed);
    maze_figure(&dir.join("maze"), &scene(&o.blob, Some(&o.demo), &name)?)?;
    let pts: Vec<CurvePoint> = o
        .evals
        .iter()
        .map(|e| CurvePoint {
            env_steps: e.env_steps as f64,
            skills: e.skills_reached as f64,
            zone: f64::from(e.max_zone),
        })
        .collect();
    curve_figure(
        &dir.join("learning"),
        &learning_curves(&pts, s.skills_total, format!("{} seed {}", s.demo, s.seed)),
    )?;
    Ok(())
}

/// Arguments of `dcil plot`.
#[derive(Debug, Clone, clap::Args)]
pub struct PlotArgs {
    /// A run directory of `dcil train` (policy.dcil, demo.csv, metrics.csv) or a policy blob.
    path: PathBuf,
    /// The demonstration to draw (CSV, JSON or .npy) [default: the run directory's demo.csv].
    #[arg(long)]
    demo: Option<PathBuf>,
    /// Where the figures go [default: the run directory, or `plots` for a blob].
    #[arg(long)]
    out: Option<PathBuf>,
}

/// Reads the learning curve of a run directory's metrics.csv.
fn read_metrics(path: &Path) -> Result<(Vec<CurvePoint>, usize), String> {
    let text = std::fs::read_to_string(path).map_err(|e| format!("{}: {e}", path.display()))?;
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap_or_default().split(',').collect();
    let col = |name: &str| {
        header
            .iter()
            .position(|h| *h == name)
            .ok_or_else(|| format!("{}: no `{name}` column", path.display()))
    };
    let (cs, ck, ct, cz) = (
        col("env_steps")?,
        col("skills_reached")?,
        col("skills_total")?,
        col("max_zone")?,
    );
    let mut pts = Vec::new();
    let mut total = 0;
    for (i, line) in lines.enumerate() {
        let f: Vec<&str> = line.split(',').collect();
        let num = |c: usize| -> Result<f64, String> {
            f.get(c)
                .and_then(|v| v.trim().parse::<f64>().ok())
                .filter(|v| v.is_finite())
                .ok_or_else(|| {
                    format!(
                        "{}:{}: not a number in column {}",
                        path.display(),
                        i + 2,
                        c + 1
                    )
                })
        };
        pts.push(CurvePoint {
            env_steps: num(cs)?,
            skills: num(ck)?,
            zone: num(cz)?,
        });
        total = num(ct)? as usize;
    }
    Ok((pts, total))
}

/// `dcil plot`.
pub fn run(args: &PlotArgs) -> Result<(), String> {
    let is_dir = args.path.is_dir();
    let blob_path = if is_dir {
        args.path.join("policy.dcil")
    } else {
        args.path.clone()
    };
    let blob = std::fs::read(&blob_path).map_err(|e| format!("{}: {e}", blob_path.display()))?;
    let demo_path = args.demo.clone().or_else(|| {
        is_dir
            .then(|| args.path.join("demo.csv"))
            .filter(|p| p.is_file())
    });
    let demo = demo_path
        .as_deref()
        .map(dcil_train::demo::load::<3>)
        .transpose()
        .map_err(|e| e.to_string())?;
    let out = args.out.clone().unwrap_or_else(|| {
        if is_dir {
            args.path.clone()
        } else {
            PathBuf::from("plots")
        }
    });
    std::fs::create_dir_all(&out).map_err(|e| format!("{}: {e}", out.display()))?;
    let name = args.path.display().to_string();
    let sc =
        scene(&blob, demo.as_ref(), &name).map_err(|e| format!("{}: {e}", blob_path.display()))?;
    let mut written = maze_figure(&out.join("maze"), &sc)?;
    let metrics = args.path.join("metrics.csv");
    if is_dir && metrics.is_file() {
        let (pts, total) = read_metrics(&metrics)?;
        written.extend(curve_figure(
            &out.join("learning"),
            &learning_curves(&pts, total, name),
        )?);
    }
    for p in written {
        println!("{}", p.display());
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn metrics_rows_parse_and_bad_rows_name_the_line() {
        let d = std::env::temp_dir().join(format!("dcil-plot-{}", std::process::id()));
        std::fs::create_dir_all(&d).unwrap();
        let p = d.join("metrics.csv");
        std::fs::write(
            &p,
            "env_steps,skills_reached,skills_total,max_zone\n100,2,20,3\n200,4,20,6\n",
        )
        .unwrap();
        let (pts, total) = read_metrics(&p).unwrap();
        assert_eq!(total, 20);
        assert_eq!(
            pts[1],
            CurvePoint {
                env_steps: 200.0,
                skills: 4.0,
                zone: 6.0
            }
        );
        std::fs::write(
            &p,
            "env_steps,skills_reached,skills_total,max_zone\n100,x,20,3\n",
        )
        .unwrap();
        assert!(read_metrics(&p).unwrap_err().contains("metrics.csv:2:"));
        std::fs::write(&p, "steps\n1\n").unwrap();
        assert!(read_metrics(&p).unwrap_err().contains("env_steps"));
        let _ = std::fs::remove_dir_all(&d);
    }
}
