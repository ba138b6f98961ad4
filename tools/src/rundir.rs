//! The run directory of `dcil train`, written so that nothing is lost and nothing half-written
//! stands where a finished run is expected.
//!
//! - Before training: `--out` is made plain (`y/.` is `y`; a link to a directory is the
//!   directory; `.`, `..`, `x/..`, `/` and a link to nothing are refused), must not be a file,
//!   and an existing directory is replaced only with `--force` and only if dcil made it (its
//!   `.dcil-run` marker) and every entry in it is a file this tool writes. The run is written
//!   into a sibling `.NAME.partial-NONCE` (made at once, so an unwritable place fails before the
//!   first env step) holding the marker, which the running process keeps locked (`flock`).
//!   The lock is what tells a running run from a stopped one, across PID namespaces and hosts
//!   sharing a file system: a run into an `--out` that another live run is writing is refused,
//!   with or without `--force`.
//! - At the end: every file is written and fsynced, then the partial directory takes the
//!   final name in one atomic step, only if what stands there is still what stood there at the
//!   start (nothing, or the run `--force` said to replace): a run that another run finished
//!   into the same `--out` meanwhile is never replaced. On Linux the replacement is an
//!   exchange, the old run then removed; the parent directory is fsynced. A kill at any point
//!   leaves the old run or the new one under the final name, never neither, never a mix.
//! - A stopped run's partial directory is found again by `--resume` (one whose files were all
//!   written is just put in place), or removed by a new run with `--force` (or into the
//!   default `runs/latest`).

use std::fs::{self, File};
use std::io::Write as _;
use std::path::{Path, PathBuf};

use dcil_train::config::TrainConfig;
use dcil_train::dcil::EvalPoint;

use crate::config_file;
use crate::files::{self, MARKER, MARKER_TEXT, io, parent_of};
use crate::job::Outcome;
use crate::plot::CurvePoint;

/// The files a run directory holds: the only names this tool removes.
pub const OURS: [&str; 20] = [
    MARKER,
    "policy.dcil",
    "policy-int8.dcil",
    "policy-int8-chain.dcil",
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
    CHECKPOINT,
];

/// Whether `name` is a file a run directory holds: one of [`OURS`], or a figure an
/// environment of this build draws ([`crate::envs::Environment::figure_files`]).
pub fn is_ours(name: &str) -> bool {
    OURS.contains(&name)
        || crate::envs::all()
            .iter()
            .any(|e| e.figure_files().contains(&name))
}

/// The checkpoint's name in a run directory.
pub const CHECKPOINT: &str = "checkpoint.dcilck";
/// Written last before a finished run takes its name: a stopped run that holds it has every
/// file, and `--resume` only puts it in place.
const SUMMARY: &str = "summary.json";
/// The marker's line naming the demonstration's digest.
const DIGEST_KEY: &str = "demo_digest = ";

const METRICS_HEADER: &str = "env_steps,wall_seconds,skills_reached,skills_total,max_zone,chain_success,train_success_rate,critic_loss,mean_q,alpha\n";

/// A directory's identity: device and inode.
type Ident = (u64, u64);

fn ident(m: &fs::Metadata) -> Ident {
    use std::os::unix::fs::MetadataExt as _;
    (m.dev(), m.ino())
}

/// What `--out` names, checked: the plain path, its final name, and what stood there.
#[derive(Debug)]
pub struct Target {
    out: PathBuf,
    name: String,
    /// The directory there at the start (empty, or a run `--force` replaces), if any.
    was: Option<Ident>,
}

impl Target {
    /// The plain path of the run directory.
    #[cfg(test)]
    fn out(&self) -> &Path {
        &self.out
    }
}

/// `out` made plain: `.` components gone, a link to a directory replaced by the directory.
fn plain(out: &Path) -> Result<PathBuf, String> {
    let p: PathBuf = out.components().collect();
    match fs::symlink_metadata(&p) {
        Ok(m) if m.file_type().is_symlink() => match fs::metadata(&p) {
            Ok(t) if t.is_dir() => fs::canonicalize(&p).map_err(|e| io(&p, e)),
            _ => Err(format!(
                "--out {}: is a symbolic link to {}, which is not a directory (give a real directory)",
                out.display(),
                fs::read_link(&p).map_or_else(|_| "?".into(), |t| t.display().to_string())
            )),
        },
        _ => Ok(p),
    }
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

/// Why `dir` may not be replaced by a run, if it may not: dcil's marker must be there and
/// every entry must be a regular file of [`is_ours`] (or a write of one cut short).
fn why_not_ours(dir: &Path) -> Result<Option<String>, String> {
    if !files::is_dcil_dir(dir) {
        return Ok(Some(format!(
            "{} was not made by dcil (it has no {MARKER} marker): --force replaces only a dcil run directory",
            dir.display()
        )));
    }
    for e in fs::read_dir(dir).map_err(|e| io(dir, e))? {
        let e = e.map_err(|e| io(dir, e))?;
        let name = e.file_name();
        let is_file = e.file_type().is_ok_and(|t| t.is_file());
        let ours = name
            .to_str()
            .is_some_and(|n| is_ours(n) || files::is_tmp_of(n, is_ours));
        if !is_file || !ours {
            return Ok(Some(format!(
                "{} holds {}, which dcil did not write: --force replaces only a dcil run directory",
                dir.display(),
                name.to_string_lossy()
            )));
        }
    }
    Ok(None)
}

fn is_empty_dir(dir: &Path) -> bool {
    fs::read_dir(dir).is_ok_and(|mut d| d.next().is_none())
}

/// A partial directory into `out` and, for a stopped run, its marker, locked by this process.
struct Partial {
    path: PathBuf,
    /// `None`: a live run holds the lock.
    lock: Option<File>,
    modified: std::time::SystemTime,
}

/// Tries the marker's lock: the file, locked, or `None` if another process holds it.
fn try_lock(marker: &Path) -> Option<File> {
    use rustix::fs::{FlockOperation, flock};
    let f = File::open(marker).ok()?;
    flock(&f, FlockOperation::NonBlockingLockExclusive)
        .ok()
        .map(|()| f)
}

/// The partial directories into `out` (named `.NAME.partial-…`, holding dcil's marker),
/// newest first; the stopped ones come locked.
fn partials(out: &Path, name: &str) -> Vec<Partial> {
    let prefix = format!(".{name}.partial-");
    let mut found: Vec<Partial> = fs::read_dir(parent_of(out))
        .into_iter()
        .flatten()
        .flatten()
        .filter_map(|e| {
            let n = e.file_name().into_string().ok()?;
            n.strip_prefix(&prefix)?;
            let path = e.path();
            if !files::is_dcil_dir(&path) {
                return None;
            }
            let modified = e
                .metadata()
                .and_then(|m| m.modified())
                .unwrap_or(std::time::UNIX_EPOCH);
            let lock = try_lock(&path.join(MARKER));
            Some(Partial {
                path,
                lock,
                modified,
            })
        })
        .collect();
    found.sort_by_key(|p| std::cmp::Reverse(p.modified));
    found
}

fn live_error(out: &Path, p: &Path) -> String {
    format!(
        "another dcil run is writing {} (its partial directory {} is locked by a running process, here or on another host): wait for it, or give another --out",
        out.display(),
        p.display()
    )
}

/// Replaces the checkpoint in the partial directory `partial`, atomically.
pub fn save_checkpoint(partial: &Path, bytes: &[u8]) -> Result<(), String> {
    files::replace(&partial.join(CHECKPOINT), bytes)
}

/// Checks what can be checked about `out` before a run starts.
pub fn check_out(out: &Path, force: bool) -> Result<Target, String> {
    let plain = plain(out)?;
    let name = final_name(&plain)?;
    let was = match fs::symlink_metadata(&plain) {
        Ok(m) if !m.is_dir() => {
            return Err(format!("--out {}: is a file", out.display()));
        }
        Ok(m) => {
            if !is_empty_dir(&plain) {
                if !force {
                    return Err(format!(
                        "{} exists and is not empty (use --force to replace it)",
                        out.display()
                    ));
                }
                if let Some(why) = why_not_ours(&plain)? {
                    return Err(why);
                }
            }
            Some(ident(&m))
        }
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => None,
        Err(e) => return Err(io(&plain, e)),
    };
    let found = partials(&plain, &name);
    if let Some(p) = found.iter().find(|p| p.lock.is_none()) {
        return Err(live_error(out, &p.path));
    }
    if let Some(p) = found.first()
        && !force
    {
        return Err(format!(
            "{} has a stopped run ({}): --resume continues it, --force starts over",
            out.display(),
            p.path.display()
        ));
    }
    Ok(Target {
        out: plain,
        name,
        was,
    })
}

/// A run directory being written.
#[derive(Debug)]
pub struct RunDir {
    out: PathBuf,
    tmp: PathBuf,
    /// `metrics.csv`, opened (and, on a resumed run, cut to its header) at the first
    /// evaluation, so a resume that fails before it leaves the stopped run's file whole.
    metrics: Option<File>,
    /// The marker, locked while this process writes the run.
    _lock: File,
    was: Option<Ident>,
}

/// What `--resume` found.
#[derive(Debug)]
pub enum Resumed {
    /// A run to train on: its directory, its settings and its checkpoint.
    Train(RunDir, Box<TrainConfig>, Vec<u8>),
    /// A run whose files were all written when it stopped: it only needs its name.
    Finished(RunDir),
}

/// The marker's text for a run on a demonstration of digest `digest`.
fn marker_text(digest: u64) -> String {
    format!("{MARKER_TEXT}{DIGEST_KEY}{digest:#018x}\n")
}

/// The demonstration digest a partial directory's marker records, if any.
fn recorded_digest(dir: &Path) -> Option<u64> {
    let text = fs::read_to_string(dir.join(MARKER)).ok()?;
    text.lines()
        .find_map(|l| l.strip_prefix(DIGEST_KEY))
        .and_then(|h| u64::from_str_radix(h.trim().trim_start_matches("0x"), 16).ok())
}

impl RunDir {
    /// Makes the partial directory of a new run into `t` (from [`check_out`]), with the
    /// locked marker (recording the demonstration's `digest`) and `config.toml`; removes the
    /// partial directories of stopped runs into it.
    pub fn create(t: Target, config: &TrainConfig, digest: u64) -> Result<Self, String> {
        let Target { out, name, was } = t;
        for p in partials(&out, &name) {
            if p.lock.is_none() {
                return Err(live_error(&out, &p.path));
            }
            if why_not_ours(&p.path)?.is_none() {
                tracing::info!(dir = %p.path.display(), "removing a stopped run");
                fs::remove_dir_all(&p.path).map_err(|e| io(&p.path, e))?;
            }
        }
        let parent = parent_of(&out);
        fs::create_dir_all(&parent).map_err(|e| {
            format!(
                "--out {}: cannot make {}: {e}",
                out.display(),
                parent.display()
            )
        })?;
        let tmp = parent.join(format!(".{name}.partial-{}", files::nonce()));
        fs::create_dir(&tmp).map_err(|e| {
            format!(
                "--out {}: cannot write beside it ({}): {e}",
                out.display(),
                tmp.display()
            )
        })?;
        let lock = Self::make_marker(&tmp, digest)?;
        files::replace(&tmp.join("config.toml"), config.to_toml().as_bytes())?;
        let path = tmp.join("metrics.csv");
        let mut metrics = File::create_new(&path).map_err(|e| io(&path, e))?;
        metrics
            .write_all(METRICS_HEADER.as_bytes())
            .map_err(|e| io(&path, e))?;
        Ok(Self {
            out,
            tmp,
            metrics: Some(metrics),
            _lock: lock,
            was,
        })
    }

    /// The marker of a new partial directory, created, locked and written.
    fn make_marker(tmp: &Path, digest: u64) -> Result<File, String> {
        use rustix::fs::{FlockOperation, flock};
        let p = tmp.join(MARKER);
        let mut f = File::create_new(&p).map_err(|e| io(&p, e))?;
        flock(&f, FlockOperation::NonBlockingLockExclusive)
            .map_err(|e| format!("{}: cannot lock: {e}", p.display()))?;
        f.write_all(marker_text(digest).as_bytes())
            .and_then(|()| f.sync_all())
            .map_err(|e| io(&p, e))?;
        Ok(f)
    }

    /// The newest stopped run into `out`, now this process's (its lock held).
    pub fn resume(out: &Path) -> Result<Resumed, String> {
        let plain = plain(out)?;
        let name = final_name(&plain)?;
        let mut found = partials(&plain, &name);
        let Some(Partial {
            path: stopped,
            lock: Some(lock),
            ..
        }) = found
            .iter()
            .position(|p| p.lock.is_some())
            .map(|i| found.swap_remove(i))
        else {
            // Every partial directory there (if any) is a live run's.
            return Err(match found.first() {
                Some(p) => live_error(out, &p.path),
                None => format!("--resume: no stopped run into {}", out.display()),
            });
        };
        // What stands at `out` now is what this run replaces: the run it was started to
        // replace, or nothing.
        let was = match fs::symlink_metadata(&plain) {
            Ok(m) if m.is_dir() && is_empty_dir(&plain) => Some(ident(&m)),
            Ok(m) if m.is_dir() => match why_not_ours(&plain)? {
                None => Some(ident(&m)),
                Some(why) => return Err(format!("--resume: {why}")),
            },
            Ok(_) => return Err(format!("--out {}: is a file", out.display())),
            Err(_) => None,
        };
        let dir = Self {
            out: plain,
            tmp: stopped.clone(),
            metrics: None,
            _lock: lock,
            was,
        };
        if stopped.join(SUMMARY).is_file() {
            return Ok(Resumed::Finished(dir));
        }
        let checkpoint = stopped.join(CHECKPOINT);
        let bytes = fs::read(&checkpoint).map_err(|e| {
            format!(
                "--resume: {} stopped before its first checkpoint ({e}): there is nothing to resume; --force starts over (and removes it)",
                stopped.display()
            )
        })?;
        let config = config_file::read(&stopped.join("config.toml"))?;
        Ok(Resumed::Train(dir, Box::new(config), bytes))
    }

    /// Refuses a resumed run whose demonstration is no longer the one it was trained on.
    pub fn check_digest(&self, digest: u64, demo: &str) -> Result<(), String> {
        match recorded_digest(&self.tmp) {
            Some(d) if d != digest => Err(format!(
                "--resume: the demonstration {demo} has changed since the run started (digest {digest:#018x}, the run's {d:#018x}); the stopped run is kept in {} — put the demonstration back, or start over with --force",
                self.tmp.display()
            )),
            _ => Ok(()),
        }
    }

    /// The partial directory.
    pub fn partial(&self) -> &Path {
        &self.tmp
    }

    /// Appends an evaluation of a run of `skills_total` skills to `metrics.csv`, flushed at
    /// once.
    pub fn append_eval(&mut self, e: &EvalPoint, skills_total: usize) -> Result<(), String> {
        let path = self.tmp.join("metrics.csv");
        if self.metrics.is_none() {
            let mut f = File::create(&path).map_err(|e| io(&path, e))?;
            f.write_all(METRICS_HEADER.as_bytes())
                .map_err(|e| io(&path, e))?;
            self.metrics = Some(f);
        }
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
        let Some(m) = self.metrics.as_mut() else {
            return Ok(());
        };
        m.write_all(row.as_bytes())
            .and_then(|()| m.flush())
            .map_err(|e| io(&path, e))
    }

    /// Writes the finished run's files and puts the directory in place. A figure that cannot
    /// be drawn is a warning: the policy is kept. With `stop` set (Ctrl-C, SIGTERM) the
    /// figures are left out (`dcil plot` draws them) and the run is put in place at once.
    pub fn commit(
        mut self,
        o: &Outcome,
        stop: &std::sync::atomic::AtomicBool,
    ) -> Result<PathBuf, String> {
        if let Some(m) = self.metrics.take() {
            m.sync_all()
                .map_err(|e| io(&self.tmp.join("metrics.csv"), e))?;
        }
        // A baseline exports no blob (its policy is not a chain of skills).
        if !o.blob.is_empty() {
            files::replace(&self.tmp.join("policy.dcil"), &o.blob)?;
        }
        if !o.int8_blob.is_empty() {
            files::replace(&self.tmp.join("policy-int8.dcil"), &o.int8_blob)?;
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
        let stopped = || stop.load(std::sync::atomic::Ordering::SeqCst);
        let (demo_name, demo_text) = o.data.demo_file();
        files::replace(&self.tmp.join(demo_name), demo_text.as_bytes())?;
        let drawn = if stopped() {
            Err(crate::plot::SKIPPED.to_owned())
        } else {
            o.data.figures(&self.tmp, &o.blob, &curve, s, &title, stop)
        };
        if let Err(e) = drawn {
            eprintln!(
                "dcil: warning: figures not drawn ({e}); the run is kept (dcil plot {} draws them)",
                self.out.display()
            );
        }
        let mut s = o.summary.clone();
        s.out = Some(self.out.display().to_string());
        let json = serde_json::to_string_pretty(&s).map_err(|e| e.to_string())?;
        files::replace(&self.tmp.join(SUMMARY), json.as_bytes())?;
        files::sync_all_in(&self.tmp)?;
        if std::env::var_os("DCIL_FAULT").is_some_and(|v| v == "before-rename") {
            // Fault injection (tests): die where a kill would hurt most.
            std::process::abort();
        }
        self.finish()
    }

    /// Puts a run whose files are all written in place and drops its checkpoint.
    pub fn finish(self) -> Result<PathBuf, String> {
        self.put_in_place()?;
        // Kept until the run is in place: a kill before that can still resume it.
        let _ = fs::remove_file(self.out.join(CHECKPOINT));
        if let Ok(d) = fs::read_dir(&self.out) {
            for e in d.flatten() {
                if e.file_name()
                    .to_str()
                    .is_some_and(|n| files::is_tmp_of(n, |b| b == CHECKPOINT))
                {
                    let _ = fs::remove_file(e.path());
                }
            }
        }
        tracing::info!(dir = %self.out.display(), "run directory written");
        Ok(self.out)
    }

    /// The partial directory takes the final name if what stands there is still what stood
    /// there at the start; an old run there is swapped out and removed.
    fn put_in_place(&self) -> Result<(), String> {
        let parent = parent_of(&self.out);
        let taken = || {
            format!(
                "{} was written by another run while this one trained, and is left as it is; this run is kept in {} (move it where you want it: mv {} NEW-NAME)",
                self.out.display(),
                self.tmp.display(),
                self.tmp.display()
            )
        };
        let now = match fs::symlink_metadata(&self.out) {
            Ok(m) => m,
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => {
                // Refuses whatever appeared in the meantime, even an empty directory.
                files::rename_new(&self.tmp, &self.out).map_err(|_| taken())?;
                return files::sync_dir(&parent);
            }
            Err(e) => return Err(io(&self.out, e)),
        };
        if !m_is(&now, self.was) {
            return Err(taken());
        }
        let empty = is_empty_dir(&self.out);
        // Checked before the run; checked again, since time has passed.
        if !empty && let Some(why) = why_not_ours(&self.out)? {
            return Err(format!("{why}; the new run is in {}", self.tmp.display()));
        }
        swap(&self.tmp, &self.out)?;
        files::sync_dir(&parent)?;
        // `tmp` now holds the old run (or the empty directory).
        if empty {
            fs::remove_dir(&self.tmp).map_err(|e| io(&self.tmp, e))
        } else {
            fs::remove_dir_all(&self.tmp).map_err(|e| io(&self.tmp, e))
        }
    }
}

/// Whether `m` is the directory `was` names.
fn m_is(m: &fs::Metadata, was: Option<Ident>) -> bool {
    m.is_dir() && was == Some(ident(m))
}

/// Exchanges two directories atomically.
#[cfg(target_os = "linux")]
fn swap(a: &Path, b: &Path) -> Result<(), String> {
    use rustix::fs::{CWD, RenameFlags, renameat_with};
    renameat_with(CWD, a, CWD, b, RenameFlags::EXCHANGE)
        .map_err(|e| format!("{} ⇄ {}: {e}", a.display(), b.display()))
}

/// Exchanges two directories (elsewhere: two renames; a kill between them leaves the old
/// run under `.NAME.old-NONCE`).
#[cfg(not(target_os = "linux"))]
fn swap(a: &Path, b: &Path) -> Result<(), String> {
    let old = b.with_file_name(format!(
        ".{}.old-{}",
        b.file_name().and_then(|n| n.to_str()).unwrap_or("run"),
        files::nonce()
    ));
    fs::rename(b, &old).map_err(|e| io(b, e))?;
    fs::rename(a, b).map_err(|e| io(b, e))?;
    fs::rename(&old, a).map_err(|e| io(a, e))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn dir(name: &str) -> PathBuf {
        let d = std::env::temp_dir().join(format!("dcil-rundir-{name}-{}", std::process::id()));
        let _ = fs::remove_dir_all(&d);
        fs::create_dir_all(&d).unwrap();
        d
    }

    #[test]
    fn output_paths_without_a_final_name_are_refused() {
        for p in [".", "..", "x/..", "/"] {
            let e = check_out(Path::new(p), true).unwrap_err();
            assert!(e.contains("needs a final directory name"), "{p}: {e}");
        }
        // `y/.` is `y`.
        let d = dir("plain");
        let t = check_out(&d.join("y/."), false).unwrap();
        assert_eq!(t.out(), d.join("y"));
        let _ = fs::remove_dir_all(&d);
    }

    #[test]
    fn links_are_resolved_or_refused_up_front() {
        let d = dir("links");
        fs::create_dir(d.join("real")).unwrap();
        std::os::unix::fs::symlink(d.join("real"), d.join("to-real")).unwrap();
        std::os::unix::fs::symlink(d.join("nowhere"), d.join("dangling")).unwrap();
        let t = check_out(&d.join("to-real"), false).unwrap();
        assert_eq!(t.out(), fs::canonicalize(d.join("real")).unwrap());
        let e = check_out(&d.join("dangling"), true).unwrap_err();
        assert!(e.contains("symbolic link"), "{e}");
        let _ = fs::remove_dir_all(&d);
    }

    #[test]
    fn force_replaces_only_what_dcil_wrote() {
        let d = dir("force");
        let run = d.join("run");
        fs::create_dir_all(&run).unwrap();
        fs::write(run.join("config.toml"), b"# the user's own, commented").unwrap();
        fs::write(run.join("demo.csv"), b"x,y,theta").unwrap();
        assert!(check_out(&run, false).unwrap_err().contains("--force"));
        // dcil's names alone do not make a directory dcil's: only its marker does.
        let e = check_out(&run, true).unwrap_err();
        assert!(e.contains("not made by dcil"), "{e}");
        fs::write(run.join(MARKER), MARKER_TEXT).unwrap();
        check_out(&run, true).unwrap();
        // A kill while a file was being written leaves its temporary file: still dcil's.
        fs::write(run.join(".checkpoint.dcilck.dcil-tmp-0a1b"), b"half").unwrap();
        check_out(&run, true).unwrap();
        // A user's `config.tmp` is not.
        fs::write(run.join("config.tmp"), b"mine").unwrap();
        let e = check_out(&run, true).unwrap_err();
        assert!(e.contains("config.tmp"), "{e}");
        fs::remove_file(run.join("config.tmp")).unwrap();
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

    #[test]
    fn a_locked_partial_is_a_live_run_and_an_unlocked_one_is_stopped() {
        let d = dir("lock");
        let out = d.join("run");
        let t = check_out(&out, false).unwrap();
        let live = RunDir::create(t, &TrainConfig::default(), 7).unwrap();
        // The lock is per open file, so this process's second look sees it held too.
        let e = check_out(&out, true).unwrap_err();
        assert!(e.contains("another dcil run is writing"), "{e}");
        let e = RunDir::resume(&out).unwrap_err();
        assert!(e.contains("another dcil run is writing"), "{e}");
        let partial = live.partial().to_path_buf();
        drop(live);
        // Stopped now: refused without --force, resumable.
        assert!(
            check_out(&out, false)
                .unwrap_err()
                .contains("a stopped run")
        );
        let e = RunDir::resume(&out).unwrap_err();
        assert!(e.contains("before its first checkpoint"), "{e}");
        assert!(partial.is_dir(), "a failed resume removes nothing");
        assert_eq!(recorded_digest(&partial), Some(7));
        let _ = fs::remove_dir_all(&d);
    }

    #[test]
    fn a_run_finished_by_another_into_the_same_out_is_never_replaced() {
        let d = dir("two");
        let out = d.join("same");
        let first =
            RunDir::create(check_out(&out, false).unwrap(), &TrainConfig::default(), 1).unwrap();
        // The second starts while `same` is still absent, as the first does.
        let t2 = Target {
            out: out.clone(),
            name: "same".into(),
            was: None,
        };
        let first_tmp = first.partial().to_path_buf();
        first.finish().unwrap();
        assert!(out.join(MARKER).is_file() && !first_tmp.exists());
        fs::write(out.join("summary.json"), b"first").unwrap();
        let second = RunDir {
            out: t2.out.clone(),
            tmp: d.join(".same.partial-x"),
            metrics: None,
            _lock: File::open(&d).unwrap(),
            was: t2.was,
        };
        fs::create_dir(&second.tmp).unwrap();
        let e = second.finish().unwrap_err();
        assert!(e.contains("written by another run"), "{e}");
        assert_eq!(fs::read(out.join("summary.json")).unwrap(), b"first");
        assert!(d.join(".same.partial-x").is_dir(), "the second run is kept");
        let _ = fs::remove_dir_all(&d);
    }
}
