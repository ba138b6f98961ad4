//! The run directory of `dcil train`, written so that nothing is lost and nothing half-written
//! stands where a finished run is expected.
//!
//! - Before training: the output path must have a final name (`.`, `..`, `x/..` and `/` are
//!   refused), must not be a file, and an existing directory is replaced only with `--force`
//!   and only if every entry in it is a file this tool writes (so no user file is ever
//!   removed). The run is written into a sibling `.NAME.partial-PID` (made at once, so an
//!   unwritable place fails before the first env step), with its `config.toml` and a
//!   `.dcil-run` marker; `metrics.csv` grows with every evaluation and `checkpoint.dcilck` is
//!   rewritten (atomically) every `--checkpoint-every` env steps and on Ctrl-C.
//! - At the end: every file is written and fsynced, then the partial directory takes the
//!   final name in one atomic step (on Linux an exchange with the old run, which is then
//!   removed), and the parent directory is fsynced. A kill at any point leaves the old run or
//!   the new one under the final name, never neither, never a mix.
//! - A stopped run's partial directory is found again by `--resume`, or removed by a new run
//!   with `--force` (or into the default `runs/latest`).

use std::fs::{self, File};
use std::io::Write as _;
use std::path::{Path, PathBuf};

use dcil_maze::policy::STATE_NAMES;
use dcil_train::config::TrainConfig;
use dcil_train::dcil::EvalPoint;

use crate::config_file;
use crate::job::{DemoData, Outcome};
use crate::plot::CurvePoint;

/// The files a run directory holds: the only names this tool removes.
const OURS: [&str; 19] = [
    ".dcil-run",
    "policy.dcil",
    "policy-int8.dcil",
    "config.toml",
    "config.txt",
    "metrics.csv",
    "summary.json",
    "demo.csv",
    "demo.json",
    "fetch.png",
    "fetch.svg",
    "skills.png",
    "skills.svg",
    "maze.png",
    "maze.svg",
    "chain.gif",
    "learning.png",
    "learning.svg",
    "checkpoint.dcilck",
];

/// The checkpoint's name in a run directory.
pub const CHECKPOINT: &str = "checkpoint.dcilck";

const METRICS_HEADER: &str = "env_steps,wall_seconds,skills_reached,skills_total,max_zone,chain_success,train_success_rate,critic_loss,mean_q,alpha\n";

/// A run directory being written.
#[derive(Debug)]
pub struct RunDir {
    out: PathBuf,
    tmp: PathBuf,
    metrics: File,
}

fn io(p: &Path, e: std::io::Error) -> String {
    format!("{}: {e}", p.display())
}

/// `out`'s final name, or why it has none.
fn final_name(out: &Path) -> Result<String, String> {
    match out.file_name().and_then(|n| n.to_str()) {
        Some(n) if !n.is_empty() => Ok(n.to_owned()),
        _ => Err(format!(
            "--out {}: needs a final directory name (for example runs/first)",
            out.display()
        )),
    }
}

/// Whether every entry of `dir` is a file this tool writes.
fn only_ours(dir: &Path) -> Result<bool, String> {
    for e in fs::read_dir(dir).map_err(|e| io(dir, e))? {
        let e = e.map_err(|e| io(dir, e))?;
        let name = e.file_name();
        let is_file = e.file_type().map(|t| t.is_file()).unwrap_or(false);
        if !is_file || !name.to_str().is_some_and(is_ours) {
            return Ok(false);
        }
    }
    Ok(true)
}

/// One of the names a run directory holds, or the temporary file one of them is written
/// through (`write_durably`'s `NAME.tmp`, left by a kill during the write).
fn is_ours(name: &str) -> bool {
    let stem = |n: &str| Path::new(n).file_stem().map(std::ffi::OsStr::to_owned);
    OURS.contains(&name) || (name.ends_with(".tmp") && OURS.iter().any(|o| stem(o) == stem(name)))
}

/// Whether process `pid` is running (Linux: `/proc/PID`; elsewhere every other pid counts as
/// stopped).
fn alive(pid: u32) -> bool {
    pid == std::process::id() || Path::new(&format!("/proc/{pid}")).exists()
}

/// The partial directories of stopped runs into `out`, newest first.
fn stopped_runs(out: &Path, name: &str) -> Vec<PathBuf> {
    let parent = parent_of(out);
    let prefix = format!(".{name}.partial-");
    let mut found: Vec<(std::time::SystemTime, PathBuf)> = fs::read_dir(&parent)
        .into_iter()
        .flatten()
        .flatten()
        .filter_map(|e| {
            let n = e.file_name().into_string().ok()?;
            let pid: u32 = n.strip_prefix(&prefix)?.parse().ok()?;
            let p = e.path();
            (!alive(pid) && p.is_dir() && only_ours(&p).unwrap_or(false)).then(|| {
                let t = e
                    .metadata()
                    .and_then(|m| m.modified())
                    .unwrap_or(std::time::UNIX_EPOCH);
                (t, p)
            })
        })
        .collect();
    found.sort_by_key(|f| std::cmp::Reverse(f.0));
    found.into_iter().map(|(_, p)| p).collect()
}

fn parent_of(out: &Path) -> PathBuf {
    out.parent()
        .filter(|p| !p.as_os_str().is_empty())
        .map_or_else(|| PathBuf::from("."), Path::to_path_buf)
}

/// Writes `bytes` to `path` durably: a temporary sibling, fsync, rename.
fn write_durably(path: &Path, bytes: &[u8]) -> Result<(), String> {
    let tmp = path.with_extension("tmp");
    let mut f = File::create(&tmp).map_err(|e| io(&tmp, e))?;
    f.write_all(bytes).map_err(|e| io(&tmp, e))?;
    f.sync_all().map_err(|e| io(&tmp, e))?;
    fs::rename(&tmp, path).map_err(|e| io(path, e))
}

fn sync_dir(dir: &Path) -> Result<(), String> {
    File::open(dir)
        .and_then(|d| d.sync_all())
        .map_err(|e| io(dir, e))
}

/// Replaces the checkpoint in the partial directory `partial`, atomically.
pub fn save_checkpoint(partial: &Path, bytes: &[u8]) -> Result<(), String> {
    write_durably(&partial.join(CHECKPOINT), bytes)
}

/// Checks what can be checked about `out` before a run starts.
pub fn check_out(out: &Path, force: bool) -> Result<String, String> {
    let name = final_name(out)?;
    if out.is_file() {
        return Err(format!("--out {}: is a file", out.display()));
    }
    if out.is_dir() && fs::read_dir(out).map_err(|e| io(out, e))?.next().is_some() {
        if !force {
            return Err(format!(
                "{} exists and is not empty (use --force to replace it)",
                out.display()
            ));
        }
        if !only_ours(out)? {
            return Err(format!(
                "{} holds files dcil did not write: --force replaces only a dcil run directory",
                out.display()
            ));
        }
    }
    if let Some(p) = stopped_runs(out, &name).first()
        && !force
    {
        return Err(format!(
            "{} has a stopped run ({}): --resume continues it, --force starts over",
            out.display(),
            p.display()
        ));
    }
    Ok(name)
}

impl RunDir {
    /// Makes the partial directory of a new run into `out` (after [`check_out`]), with the
    /// marker and `config.toml`; removes the partial directories of stopped runs into `out`.
    pub fn create(out: &Path, force: bool, config: &TrainConfig) -> Result<Self, String> {
        let name = check_out(out, force)?;
        for p in stopped_runs(out, &name) {
            tracing::info!(dir = %p.display(), "removing a stopped run");
            fs::remove_dir_all(&p).map_err(|e| io(&p, e))?;
        }
        let parent = parent_of(out);
        fs::create_dir_all(&parent).map_err(|e| {
            format!(
                "--out {}: cannot make {}: {e}",
                out.display(),
                parent.display()
            )
        })?;
        let tmp = parent.join(format!(".{name}.partial-{}", std::process::id()));
        let _ = fs::remove_dir_all(&tmp);
        fs::create_dir(&tmp).map_err(|e| {
            format!(
                "--out {}: cannot write beside it ({}): {e}",
                out.display(),
                tmp.display()
            )
        })?;
        let dir = Self::open(out, tmp)?;
        write_durably(&dir.tmp.join(".dcil-run"), b"dcil run directory\n")?;
        write_durably(&dir.tmp.join("config.toml"), config.to_toml().as_bytes())?;
        Ok(dir)
    }

    /// The newest stopped run into `out`: its directory (now this process's), its settings and
    /// its checkpoint.
    pub fn resume(out: &Path) -> Result<(Self, TrainConfig, Vec<u8>), String> {
        let name = final_name(out)?;
        let Some(stopped) = stopped_runs(out, &name).into_iter().next() else {
            return Err(format!("--resume: no stopped run into {}", out.display()));
        };
        let checkpoint = stopped.join(CHECKPOINT);
        let bytes = fs::read(&checkpoint).map_err(|e| {
            format!(
                "--resume: {} has no checkpoint yet ({e}); start over with --force",
                stopped.display()
            )
        })?;
        let config = config_file::read(&stopped.join("config.toml"))?;
        let tmp = parent_of(out).join(format!(".{name}.partial-{}", std::process::id()));
        fs::rename(&stopped, &tmp).map_err(|e| io(&stopped, e))?;
        let dir = Self::open(out, tmp)?;
        Ok((dir, config, bytes))
    }

    fn open(out: &Path, tmp: PathBuf) -> Result<Self, String> {
        let path = tmp.join("metrics.csv");
        let metrics = File::create(&path).map_err(|e| io(&path, e))?;
        let mut d = Self {
            out: out.to_path_buf(),
            tmp,
            metrics,
        };
        d.metrics
            .write_all(METRICS_HEADER.as_bytes())
            .map_err(|e| io(&path, e))?;
        Ok(d)
    }

    /// The partial directory.
    pub fn partial(&self) -> &Path {
        &self.tmp
    }

    /// Appends an evaluation of a run of `skills_total` skills to `metrics.csv`, flushed at
    /// once.
    pub fn append_eval(&mut self, e: &EvalPoint, skills_total: usize) -> Result<(), String> {
        let u = &e.last_update;
        let row = format!(
            "{},{:.3},{},{},{},{},{:.4},{:.5},{:.4},{:.4}\n",
            e.env_steps,
            e.wall_seconds,
            e.skills_reached,
            skills_total,
            e.max_zone,
            u8::from(e.chain_success),
            e.train_success_rate,
            u.critic_loss,
            u.mean_q,
            u.alpha
        );
        self.metrics
            .write_all(row.as_bytes())
            .and_then(|()| self.metrics.flush())
            .map_err(|e| io(&self.tmp.join("metrics.csv"), e))
    }

    /// Writes the finished run's files and puts the directory in place. A figure that cannot
    /// be drawn is a warning: the policy is kept.
    pub fn commit(self, o: &Outcome) -> Result<PathBuf, String> {
        self.metrics
            .sync_all()
            .map_err(|e| io(&self.tmp.join("metrics.csv"), e))?;
        // A baseline exports no blob (its policy is not a chain of skills).
        if !o.blob.is_empty() {
            write_durably(&self.tmp.join("policy.dcil"), &o.blob)?;
        }
        if !o.int8_blob.is_empty() {
            write_durably(&self.tmp.join("policy-int8.dcil"), &o.int8_blob)?;
        }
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
        let drawn = match &o.demo {
            DemoData::Maze(demo) => {
                write_durably(
                    &self.tmp.join("demo.csv"),
                    demo.to_csv(&STATE_NAMES).as_bytes(),
                )?;
                if o.blob.is_empty() {
                    crate::figures::write_baseline_figures(&self.tmp, &curve, s.method, &title)
                } else {
                    crate::figures::write_run_figures(
                        &self.tmp,
                        &o.blob,
                        demo,
                        &curve,
                        s.skills_total,
                        &title,
                    )
                }
            }
            #[cfg(feature = "fetch")]
            DemoData::Fetch(run) => {
                write_durably(&self.tmp.join("demo.json"), run.demo.to_json().as_bytes())?;
                crate::figures::write_fetch_figures(&self.tmp, run, &curve, s.skills_total, &title)
            }
        };
        if let Err(e) = drawn {
            eprintln!("dcil: warning: figures not drawn ({e}); the run is kept");
        }
        let mut s = o.summary.clone();
        s.out = Some(self.out.display().to_string());
        let json = serde_json::to_string_pretty(&s).map_err(|e| e.to_string())?;
        write_durably(&self.tmp.join("summary.json"), json.as_bytes())?;
        sync_dir(&self.tmp)?;
        if std::env::var_os("DCIL_FAULT").is_some_and(|v| v == "before-rename") {
            // Fault injection (tests): die where a kill would hurt most.
            std::process::abort();
        }
        self.put_in_place()?;
        // Kept until the run is in place: a kill before that can still resume it.
        let _ = fs::remove_file(self.out.join(CHECKPOINT));
        let _ = fs::remove_file(self.out.join(CHECKPOINT).with_extension("tmp"));
        tracing::info!(dir = %self.out.display(), "run directory written");
        Ok(self.out)
    }

    /// The partial directory takes the final name; an old run there is swapped out and
    /// removed.
    fn put_in_place(&self) -> Result<(), String> {
        let parent = parent_of(&self.out);
        if !self.out.exists() {
            fs::rename(&self.tmp, &self.out).map_err(|e| io(&self.out, e))?;
            return sync_dir(&parent);
        }
        // Checked before the run; checked again, since time has passed.
        if !only_ours(&self.out)? {
            return Err(format!(
                "{} now holds files dcil did not write; the new run is in {}",
                self.out.display(),
                self.tmp.display()
            ));
        }
        swap(&self.tmp, &self.out)?;
        sync_dir(&parent)?;
        // `tmp` now holds the old run.
        fs::remove_dir_all(&self.tmp).map_err(|e| io(&self.tmp, e))
    }
}

/// Exchanges two directories atomically.
#[cfg(target_os = "linux")]
fn swap(a: &Path, b: &Path) -> Result<(), String> {
    use rustix::fs::{CWD, RenameFlags, renameat_with};
    renameat_with(CWD, a, CWD, b, RenameFlags::EXCHANGE)
        .map_err(|e| format!("{} ⇄ {}: {e}", a.display(), b.display()))
}

/// Exchanges two directories (elsewhere: two renames; a kill between them leaves the old
/// run under `.NAME.old-PID`).
#[cfg(not(target_os = "linux"))]
fn swap(a: &Path, b: &Path) -> Result<(), String> {
    let old = b.with_file_name(format!(
        ".{}.old-{}",
        b.file_name().and_then(|n| n.to_str()).unwrap_or("run"),
        std::process::id()
    ));
    fs::rename(b, &old).map_err(|e| io(b, e))?;
    fs::rename(a, b).map_err(|e| io(b, e))?;
    fs::rename(&old, a).map_err(|e| io(a, e))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn output_paths_without_a_final_name_are_refused() {
        for p in [".", "..", "x/..", "/"] {
            let e = check_out(Path::new(p), true).unwrap_err();
            assert!(e.contains("needs a final directory name"), "{p}: {e}");
        }
    }

    #[test]
    fn force_replaces_only_what_dcil_wrote() {
        let d = std::env::temp_dir().join(format!("dcil-rundir-{}", std::process::id()));
        let _ = fs::remove_dir_all(&d);
        let run = d.join("run");
        fs::create_dir_all(&run).unwrap();
        fs::write(run.join("policy.dcil"), b"x").unwrap();
        fs::write(run.join("summary.json"), b"{}").unwrap();
        assert!(check_out(&run, false).unwrap_err().contains("--force"));
        assert_eq!(check_out(&run, true).unwrap(), "run");
        // A kill while a file was being written leaves its temporary file: still dcil's.
        fs::write(run.join("checkpoint.tmp"), b"half").unwrap();
        assert_eq!(check_out(&run, true).unwrap(), "run");
        fs::write(run.join("notes.tmp"), b"mine").unwrap();
        assert!(check_out(&run, true).unwrap_err().contains("did not write"));
        fs::remove_file(run.join("notes.tmp")).unwrap();
        fs::write(run.join("notes.txt"), b"mine").unwrap();
        assert!(check_out(&run, true).unwrap_err().contains("did not write"));
        fs::write(d.join("file"), b"x").unwrap();
        assert!(
            check_out(&d.join("file"), true)
                .unwrap_err()
                .contains("is a file")
        );
        let _ = fs::remove_dir_all(&d);
    }
}
