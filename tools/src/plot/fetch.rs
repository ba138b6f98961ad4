//! Fetch's figures: the gripper's and the box's paths in top and side views, and each skill
//! alone.

use std::path::{Path, PathBuf};

use plotters::coord::Shift;
use plotters::prelude::*;

use super::DrawResult;
use super::*;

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

/// Writes the Fetch figure (top and side views) as `stem.png` and `stem.svg`.
pub fn fetch_figure(stem: &Path, scene: &FetchScene) -> Result<Vec<PathBuf>, String> {
    png_and_svg!(stem, (1200, 560), draw_fetch, scene)
}

/// Writes the per-skill figure as `stem.png` and `stem.svg`.
pub fn skills_figure(stem: &Path, scene: &SkillsScene) -> Result<Vec<PathBuf>, String> {
    png_and_svg!(stem, (800, 450), draw_skills, scene)
}
