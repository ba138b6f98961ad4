//! The planar quadrotor in the tool: the scripted pilot's demonstrations (or a CSV, JSON or
//! `.npy` file), DCIL, `demo.csv`, the slalom figure and the learning curves.

use std::path::{Path, PathBuf};
use std::sync::atomic::AtomicBool;

use dcil_quad::dynamics::{self, GATES};
use dcil_quad::env::Quad;
use dcil_quad::policy::{self, GOAL, SKILLS, STATE, STATE_NAMES};
use dcil_train::config::{EnvName, TrainConfig};
use dcil_train::demo::Demo;
use dcil_train::skills::{self, Skills};
use plotters::coord::Shift;
use plotters::prelude::*;

use super::{Environment, Prepared, RunData};
use crate::job::{self, Control, Ended, Int8Summary, Outcome, Summary, TrainEnd, demo_name};
use crate::plot::{self, CurvePoint, err};

/// The quadrotor's slalom.
#[derive(Debug, Clone, Copy)]
pub struct QuadEnv;

impl Environment for QuadEnv {
    fn name(&self) -> EnvName {
        dcil_quad::NAME
    }

    fn figure_files(&self) -> &'static [&'static str] {
        &["slalom.png", "slalom.svg", "learning.png", "learning.svg"]
    }

    fn defaults(&self) -> TrainConfig {
        dcil_quad::env::train_config()
    }

    fn default_out(&self) -> &'static str {
        "runs/latest-quad"
    }

    fn dims(&self) -> (usize, usize, usize) {
        (STATE, GOAL, policy::ACTION)
    }

    fn zones(&self) -> bool {
        false
    }

    fn runs_baselines(&self) -> bool {
        false
    }

    fn generated_name(&self, c: &TrainConfig) -> String {
        format!("pilot:{}", c.env.demo_seed)
    }

    fn policy_shape(&self) -> (usize, usize, [usize; 2], usize) {
        (STATE, GOAL, policy::HIDDEN, policy::ACTION)
    }

    simulated_blob_methods!(policy, Quad::new, Some(dynamics::LAST_ZONE));

    fn prepare(&self, c: &TrainConfig) -> Result<Box<dyn Prepared>, String> {
        let demo = match &c.env.demo {
            Some(p) => {
                let d = dcil_train::demo::load(p, &STATE_NAMES).map_err(|e| e.to_string())?;
                dcil_quad::env::check_demo(&d).map_err(|e| format!("{}: {e}", p.display()))?;
                d
            }
            None => dcil_quad::expert::demo(c.env.demo_seed).map_err(|e| e.to_string())?,
        };
        let cut = skills::extract(&demo, &policy::goal_space(), &c.skills)
            .map_err(|e| format!("{}: {e}", demo_name(c)))?;
        let skills = cut
            .skills(&demo.states)
            .map_err(|e| format!("{}: skill table: {e}", demo_name(c)))?;
        Ok(Box::new(QuadJob { demo, skills }))
    }
}

/// A quadrotor job's demonstration and skills.
#[derive(Debug)]
struct QuadJob {
    demo: Demo<STATE>,
    /// Its skills, with the demonstration's states inside each piece.
    skills: Skills<STATE, GOAL, SKILLS>,
}

impl Prepared for QuadJob {
    fn digest(&self) -> u64 {
        job::states_digest(&self.demo.states)
    }

    fn demo_file(&self, c: &TrainConfig, name: &str) -> (String, String) {
        let line = format!(
            "{name}: {} states ({:.1} s), arc length {:.2} m, {} skills at eps_dist {}",
            self.demo.states.len(),
            self.demo.states.len() as f64 * policy::PERIOD_US as f64 * 1e-6,
            self.demo.arc_length(&policy::goal_space()),
            self.skills.table.len(),
            c.skills.eps_dist
        );
        (self.demo.to_csv(&STATE_NAMES), line)
    }

    fn run(self: Box<Self>, c: &TrainConfig, ctl: Control<'_>) -> Result<Ended, String> {
        let QuadJob { demo, skills } = *self;
        let mut env = Quad::new();
        let t = match job::train_in(c, &mut env, &skills, demo.states.len(), ctl)? {
            TrainEnd::Trained(t) => t,
            TrainEnd::Stopped(at) => return Ok(Ended::Stopped(at)),
        };
        let mut summary = job::summarize(c, &t.run, skills.table.len(), None);
        summary.int8 = Some(Int8Summary::of(&t));
        let goals = skills.table.skills().iter().map(|s| s.goal).collect();
        Ok(Ended::Done(Box::new(Outcome {
            summary,
            evals: t.run.evals,
            blob: t.blob,
            int8_blob: t.int8_blob,
            data: Box::new(QuadRun {
                demo,
                goals,
                chain: t.run.final_run.states,
            }),
        })))
    }
}

/// A finished quadrotor run: the demonstration, the skills' goals, the final chained flight.
#[derive(Debug)]
struct QuadRun {
    demo: Demo<STATE>,
    goals: Vec<[f32; GOAL]>,
    chain: Vec<[f32; STATE]>,
}

impl RunData for QuadRun {
    fn demo_file(&self) -> (&'static str, String) {
        ("demo.csv", self.demo.to_csv(&STATE_NAMES))
    }

    fn figures(
        &self,
        dir: &Path,
        _blob: &[u8],
        curve: &[CurvePoint],
        summary: &Summary,
        title: &str,
        _stop: &AtomicBool,
    ) -> Result<Vec<PathBuf>, String> {
        let slalom = Slalom {
            run: self,
            title: title.to_owned(),
        };
        let mut written = plot::figure_of(&dir.join("slalom"), (900, 560), &slalom)?;
        let curves = plot::learning_curves(curve, summary.skills_total, None, title.to_owned());
        written.extend(plot::panels_figure(&dir.join("learning"), &curves)?);
        Ok(written)
    }
}

/// The slalom figure: the gates, the demonstration, the skills' goals and the chained flight.
struct Slalom<'r> {
    run: &'r QuadRun,
    title: String,
}

impl plot::Drawing for Slalom<'_> {
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), String> {
        root.fill(&WHITE).map_err(err)?;
        let mut chart = ChartBuilder::on(root)
            .caption(&self.title, ("sans-serif", 18))
            .margin(12)
            .x_label_area_size(36)
            .y_label_area_size(40)
            .build_cartesian_2d(0f32..dynamics::WIDTH, 0f32..dynamics::HEIGHT)
            .map_err(err)?;
        chart
            .configure_mesh()
            .disable_mesh()
            .x_desc("x (m)")
            .y_desc("z (m)")
            .label_style(("sans-serif", 12))
            .draw()
            .map_err(err)?;
        let wall = RGBColor(90, 90, 90).filled();
        let (w, h) = (dynamics::GATE_HALF, dynamics::HEIGHT);
        chart
            .draw_series(GATES.iter().flat_map(|g| {
                [
                    Rectangle::new([(g.x - w, 0.0), (g.x + w, g.low)], wall),
                    Rectangle::new([(g.x - w, g.high), (g.x + w, h)], wall),
                ]
            }))
            .map_err(err)?;
        let xz = |s: &[f32; STATE]| (s[0], s[1]);
        let path = |states: &[[f32; STATE]]| {
            plot::thin(states, plot::MAX_PATH_POINTS)
                .iter()
                .map(xz)
                .collect::<Vec<_>>()
        };
        let demo = RGBColor(31, 119, 180);
        chart
            .draw_series(LineSeries::new(
                path(&self.run.demo.states),
                demo.stroke_width(2),
            ))
            .map_err(err)?
            .label("demonstration")
            .legend(move |(x, y)| PathElement::new([(x, y), (x + 20, y)], demo.stroke_width(2)));
        let goal = RGBColor(44, 160, 44);
        chart
            .draw_series(
                self.run
                    .goals
                    .iter()
                    .map(|g| Circle::new((g[0], g[1]), 5, goal.filled())),
            )
            .map_err(err)?
            .label("skill goals")
            .legend(move |(x, y)| Circle::new((x + 10, y), 5, goal.filled()));
        let flight = RGBColor(214, 39, 40);
        chart
            .draw_series(LineSeries::new(
                path(&self.run.chain),
                flight.stroke_width(2),
            ))
            .map_err(err)?
            .label("chained policy")
            .legend(move |(x, y)| PathElement::new([(x, y), (x + 20, y)], flight.stroke_width(2)));
        chart
            .configure_series_labels()
            .position(SeriesLabelPosition::UpperRight)
            .background_style(WHITE.mix(0.85))
            .border_style(BLACK)
            .label_font(("sans-serif", 13))
            .draw()
            .map_err(err)
    }
}
