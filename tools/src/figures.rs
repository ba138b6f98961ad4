//! The figures of a run: the data for [`plot`](crate::plot) from a blob (its skills and its
//! chained run in the maze), a demonstration and a learning curve; `dcil plot` redraws them
//! from a run directory or a blob.

use std::path::{Path, PathBuf};

use dcil_maze::policy::{STATE, STATE_NAMES};
use dcil_train::demo::Demo;

use crate::plot::{self, CurvePoint, MazeScene};

/// The maze scene of a blob: its skills (starts and goals), its chained run and, when known,
/// the demonstration. The title is `name` and what the chain reached.
pub fn scene(blob: &[u8], demo: Option<&Demo<STATE>>, name: &str) -> Result<MazeScene, String> {
    let (run, skills) = crate::blob::maze_chain(blob)?;
    let title = format!(
        "{name}: {} of {} skills chained, zone {}",
        run.skills_reached,
        skills.len(),
        run.max_zone
    );
    Ok(MazeScene {
        demo: demo.map_or_else(Vec::new, |d| plot::thin(&d.states, plot::MAX_PATH_POINTS)),
        skills,
        trajectory: run.states,
        title,
        cursor: None,
    })
}

/// The maze figure and the learning curves of a run, into `dir`.
pub fn write_run_figures(
    dir: &Path,
    blob: &[u8],
    demo: &Demo<STATE>,
    curve: &[CurvePoint],
    skills_total: usize,
    name: &str,
    stop: &std::sync::atomic::AtomicBool,
) -> Result<Vec<PathBuf>, String> {
    let sc = scene(blob, Some(demo), name)?;
    let mut written = plot::maze_figure(&dir.join("maze"), &sc)?;
    written.push(plot::maze_animation(
        &dir.join("chain.gif"),
        &sc,
        2,
        60,
        stop,
    )?);
    written.extend(plot::panels_figure(
        &dir.join("learning"),
        &plot::learning_curves(
            curve,
            skills_total,
            Some(dcil_maze::dynamics::LAST_ZONE),
            name.to_owned(),
        ),
    )?);
    Ok(written)
}

/// The learning curve of a baseline run (its progress measure against env steps), into `dir`;
/// none for BC, which takes no env step.
pub fn write_baseline_figures(
    dir: &Path,
    curve: &[CurvePoint],
    method: dcil_train::baselines::Method,
    name: &str,
) -> Result<Vec<PathBuf>, String> {
    // BC takes no env step: its one rollout is its summary, there is no curve to draw.
    if method == dcil_train::baselines::Method::Bc {
        return Ok(Vec::new());
    }
    let zones = dcil_maze::dynamics::LAST_ZONE;
    let mut panels = plot::learning_curves(curve, 1, Some(zones), String::new());
    // The progress panel alone: a baseline has no chain of skills.
    let Some(mut p) = panels.pop() else {
        return Ok(Vec::new());
    };
    p.title = format!("{}: {name}", method.name());
    if method == dcil_train::baselines::Method::Backplay {
        p.y_label = format!("zones gained from its start (of {zones})");
        if let Some(s) = p.series.first_mut() {
            s.label = s.label.replace(
                "highest zone of the chained evaluation",
                "zones gained from the start it trains from",
            );
        }
    } else if let Some(s) = p.series.first_mut() {
        s.label = s
            .label
            .replace("of the chained evaluation", "of a rollout from the start");
    }
    plot::panels_figure(&dir.join("learning"), &[p])
}

/// Arguments of `dcil plot`.
#[derive(Debug, Clone, clap::Args)]
pub struct PlotArgs {
    /// A run directory of `dcil train` (policy.dcil, demo.csv, metrics.csv) or a policy blob;
    /// or several finished run directories, whose figure is the paper's Figure 7 over them
    /// (fig7_fetch: the share of the runs that have chained the whole task against env steps,
    /// mean ± std, with Backplay's budget), into --out.
    #[arg(required = true, num_args = 1..)]
    path: Vec<PathBuf>,
    /// The demonstration to draw (CSV, JSON or .npy) [default: the run directory's demo.csv].
    #[arg(long)]
    demo: Option<PathBuf>,
    /// Where the figures go [default: the run directory, or the blob's directory]. A figure
    /// there is replaced only in a dcil run directory, or with --force.
    #[arg(long)]
    out: Option<PathBuf>,
    /// Replace figures of these names (maze, chain.gif, learning) where the folder is not a
    /// dcil run directory (never a link, never anything else).
    #[arg(long)]
    force: bool,
}

/// One row of a run directory's metrics.csv, as far as the curves need it.
#[derive(Debug, serde::Deserialize)]
struct MetricsRow {
    env_steps: f64,
    skills_reached: f64,
    skills_total: usize,
    max_zone: f64,
}

/// Reads the learning curve of a run directory's metrics.csv (columns by name).
pub fn read_metrics(path: &Path) -> Result<(Vec<CurvePoint>, usize), String> {
    let mut r = csv::Reader::from_path(path).map_err(|e| format!("{}: {e}", path.display()))?;
    let mut pts = Vec::new();
    let mut total = 0;
    for row in r.deserialize::<MetricsRow>() {
        let row = row.map_err(|e| {
            let line = e
                .position()
                .map_or(String::new(), |p| format!(":{}", p.line()));
            format!("{}{line}: {e}", path.display())
        })?;
        if ![row.env_steps, row.skills_reached, row.max_zone]
            .iter()
            .all(|v| v.is_finite())
        {
            return Err(format!("{}: a value is not finite", path.display()));
        }
        pts.push(CurvePoint {
            env_steps: row.env_steps,
            skills: row.skills_reached,
            zone: row.max_zone,
        });
        total = row.skills_total;
    }
    Ok((pts, total))
}

/// `dcil plot`.
pub fn run(args: &PlotArgs) -> Result<(), String> {
    let [path] = args.path.as_slice() else {
        return runs_figure(args);
    };
    let is_dir = path.is_dir();
    let blob_path = if is_dir {
        path.join("policy.dcil")
    } else {
        path.clone()
    };
    let blob = std::fs::read(&blob_path).map_err(|e| format!("{}: {e}", blob_path.display()))?;
    crate::blob::maze_only(&blob).map_err(|e| format!("{}: {e}", blob_path.display()))?;
    let demo_path = args.demo.clone().or_else(|| {
        is_dir
            .then(|| path.join("demo.csv"))
            .filter(|p| p.is_file())
    });
    let demo = demo_path
        .as_deref()
        .map(|p| dcil_train::demo::load(p, &STATE_NAMES))
        .transpose()
        .map_err(|e| e.to_string())?;
    let out = args.out.clone().unwrap_or_else(|| {
        if is_dir {
            path.clone()
        } else {
            path.parent()
                .filter(|p| !p.as_os_str().is_empty())
                .map_or_else(|| PathBuf::from("."), std::path::Path::to_path_buf)
        }
    });
    std::fs::create_dir_all(&out).map_err(|e| format!("{}: {e}", out.display()))?;
    let name = path.display().to_string();
    let sc =
        scene(&blob, demo.as_ref(), &name).map_err(|e| format!("{}: {e}", blob_path.display()))?;
    // Drawn in a private folder, then moved in: no file is written through a link, and one
    // that is there is replaced only in a dcil run directory, where it is dcil's.
    let scratch = crate::files::Scratch::new(&out)?;
    let at = scratch.path();
    plot::maze_figure(&at.join("maze"), &sc)?;
    crate::stop_on_signal();
    plot::maze_animation(&at.join("chain.gif"), &sc, 2, 60, &crate::STOP)?;
    let metrics = path.join("metrics.csv");
    if is_dir && metrics.is_file() {
        let (pts, total) = read_metrics(&metrics)?;
        plot::panels_figure(
            &at.join("learning"),
            &plot::learning_curves(&pts, total, Some(dcil_maze::dynamics::LAST_ZONE), name),
        )?;
    }
    let ours = args.force || crate::files::is_dcil_dir(&out);
    let written = scratch.publish(&out, &|n| ours && crate::rundir::is_ours(n))?;
    for p in written {
        println!("{}", p.display());
    }
    Ok(())
}

/// `dcil plot RUN RUN…`: the paper's Figure 7 over finished runs of `dcil train`, into `--out`
/// (replacing a figure of its name only where `dcil plot` may: a dcil run directory, or with
/// --force).
fn runs_figure(args: &PlotArgs) -> Result<(), String> {
    let out = args
        .out
        .clone()
        .ok_or("several runs: --out names the folder their figure goes to")?;
    let mut first = Vec::with_capacity(args.path.len());
    let mut max_steps = 0;
    for dir in &args.path {
        let path = dir.join("summary.json");
        let text = std::fs::read_to_string(&path)
            .map_err(|e| format!("{}: {e} (not a finished run of dcil train)", path.display()))?;
        let mut de = serde_json::Deserializer::from_str(&text);
        let s = crate::record::any_version(&mut de)
            .map_err(|e| format!("{}: not a run record: {e}", path.display()))?;
        let config = crate::config_file::read(&dir.join("config.toml"))?;
        max_steps = max_steps.max(config.dcil.max_steps);
        first.push(s.env_steps_to_first_chain);
    }
    std::fs::create_dir_all(&out).map_err(|e| format!("{}: {e}", out.display()))?;
    let scratch = crate::files::Scratch::new(&out)?;
    plot::figure_7(
        &scratch.path().join("fig7_fetch"),
        &first,
        max_steps,
        "DCIL (dcil)",
    )?;
    let ours = args.force || crate::files::is_dcil_dir(&out);
    let written = scratch.publish(&out, &|n| ours && n.starts_with("fig7_fetch."))?;
    for p in written {
        println!("{}", p.display());
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn metrics_rows_parse_by_name_and_bad_rows_name_the_line() {
        let d = std::env::temp_dir().join(format!("dcil-plot-{}", std::process::id()));
        std::fs::create_dir_all(&d).unwrap();
        let p = d.join("metrics.csv");
        std::fs::write(
            &p,
            "max_zone,env_steps,skills_reached,skills_total\n3,100,2,20\n6,200,4,20\n",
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
