//! The run directory of `dcil train`: a finished job's [`Outcome`] as files.

use std::fmt::Write as _;
use std::path::Path;

use dcil_maze::policy::STATE_NAMES;
use dcil_train::config::TrainConfig;

use crate::config_file;
use crate::job::Outcome;
use crate::plot::CurvePoint;

/// Refuses an existing non-empty run directory unless `force` (checked before a run starts, so
/// a long run does not end in this error).
pub fn check_out_dir(out: &Path, force: bool) -> Result<(), String> {
    if out.exists() {
        let empty = out
            .read_dir()
            .map(|mut d| d.next().is_none())
            .unwrap_or(false);
        if !empty && !force {
            return Err(format!(
                "{} exists and is not empty (use --force to replace it)",
                out.display()
            ));
        }
    }
    Ok(())
}

/// metrics.csv: one row per evaluation.
fn metrics_csv(o: &Outcome) -> String {
    let mut csv = String::from(
        "env_steps,wall_seconds,skills_reached,skills_total,max_zone,chain_success,train_success_rate,critic_loss,mean_q,alpha\n",
    );
    for e in &o.evals {
        let u = &e.last_update;
        let _ = writeln!(
            csv,
            "{},{:.3},{},{},{},{},{:.4},{:.5},{:.4},{:.4}",
            e.env_steps,
            e.wall_seconds,
            e.skills_reached,
            o.summary.skills_total,
            e.max_zone,
            u8::from(e.chain_success),
            e.train_success_rate,
            u.critic_loss,
            u.mean_q,
            u.alpha
        );
    }
    csv
}

/// Writes a run directory atomically: everything goes to a sibling temporary directory that is
/// renamed into place at the end, so a directory named `out` is always complete.
pub fn write(out: &Path, config: &TrainConfig, o: &Outcome, force: bool) -> Result<(), String> {
    check_out_dir(out, force)?;
    let name = out.file_name().and_then(|n| n.to_str()).unwrap_or("run");
    let tmp = out.with_file_name(format!(".{name}.partial-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&tmp);
    std::fs::create_dir_all(&tmp).map_err(|e| format!("{}: {e}", tmp.display()))?;
    let w = |file: &str, bytes: &[u8]| {
        std::fs::write(tmp.join(file), bytes)
            .map_err(|e| format!("{}: {e}", tmp.join(file).display()))
    };
    w("policy.dcil", &o.blob)?;
    w("demo.csv", o.demo.to_csv(&STATE_NAMES).as_bytes())?;
    w("metrics.csv", metrics_csv(o).as_bytes())?;
    w("config.toml", config_file::to_toml(config).as_bytes())?;
    let curve: Vec<CurvePoint> = o
        .evals
        .iter()
        .map(|e| CurvePoint {
            env_steps: e.env_steps as f64,
            skills: e.skills_reached as f64,
            zone: f64::from(e.max_zone),
        })
        .collect();
    let s = &o.summary;
    let title = format!("{} seed {}", s.demo, s.seed);
    crate::figures::write_run_figures(&tmp, &o.blob, &o.demo, &curve, s.skills_total, &title)?;
    let mut s = o.summary.clone();
    s.out = Some(out.display().to_string());
    w(
        "summary.json",
        serde_json::to_string_pretty(&s)
            .unwrap_or_default()
            .as_bytes(),
    )?;
    if out.exists() {
        std::fs::remove_dir_all(out).map_err(|e| format!("{}: {e}", out.display()))?;
    }
    if let Some(parent) = out.parent().filter(|p| !p.as_os_str().is_empty()) {
        std::fs::create_dir_all(parent).map_err(|e| format!("{}: {e}", parent.display()))?;
    }
    std::fs::rename(&tmp, out).map_err(|e| format!("{}: {e}", out.display()))?;
    tracing::info!(dir = %out.display(), "run directory written");
    Ok(())
}
