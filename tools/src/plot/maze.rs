//! The maze figure and the animation of a chained run.

use std::path::{Path, PathBuf};

use plotters::coord::Shift;
use plotters::prelude::*;

use super::DrawResult;
use super::*;
use dcil_core::Skill;
use dcil_maze::dynamics as maze;
use dcil_maze::policy::{GOAL, STATE};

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
