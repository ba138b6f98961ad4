//! Fault injection: `dcil train` and `dcil sweep` killed at random points and at the rename, a
//! full disk and a read-only output. After each, no user file is lost, nothing half-written
//! stands where a finished run is expected, and resuming finishes the work with the result of
//! a run that was never stopped. (`docs/robustness.md` lists the faults and outcomes.)
#![allow(clippy::unwrap_used, clippy::expect_used, missing_docs)]

mod common;

use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use common::dcil;

/// An empty directory of this test.
fn tmp(name: &str) -> PathBuf {
    let d = common::fresh_path("faults", name);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// A short training run: 2,000 env steps, checkpoints every 400.
const TRAIN: [&str; 9] = [
    "train",
    "--max-steps",
    "2000",
    "--eval-every",
    "100",
    "--early-stop",
    "false",
    "--checkpoint-every",
    "400",
];

fn train(out: &Path, extra: &[&str]) -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_dcil"));
    c.args(TRAIN)
        .args(["--out", out.to_str().unwrap(), "--quiet"])
        .args(extra)
        .stdout(Stdio::null())
        .stderr(Stdio::piped());
    c
}

/// `dcil train --out OUT --resume` (no training flags: the run's own settings).
fn resume(out: &Path) -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_dcil"));
    c.args([
        "train",
        "--resume",
        "--checkpoint-every",
        "400",
        "--quiet",
        "--out",
    ])
    .arg(out)
    .stdout(Stdio::null())
    .stderr(Stdio::piped());
    c
}

/// The stopped run with a checkpoint beside `out` (`.NAME.partial-NONCE`), if any.
fn stopped(out: &Path) -> Option<PathBuf> {
    let name = format!(".{}.partial-", out.file_name()?.to_str()?);
    std::fs::read_dir(out.parent()?)
        .ok()?
        .filter_map(|e| e.ok())
        .map(|e| e.path())
        .find(|p| {
            p.file_name()
                .is_some_and(|n| n.to_string_lossy().starts_with(&name))
                && p.join("checkpoint.dcilck").exists()
        })
}

/// Waits (at most a minute) until the run into `out` has written its first checkpoint.
fn await_checkpoint(out: &Path) {
    let t = Instant::now();
    while stopped(out).is_none() {
        assert!(
            t.elapsed() < Duration::from_secs(60),
            "no checkpoint written"
        );
        std::thread::sleep(Duration::from_millis(2));
    }
}

/// Two run directories hold the same policy blob, byte for byte.
fn assert_same_blob(a: &Path, b: &Path) {
    assert_eq!(
        std::fs::read(a.join("policy.dcil")).unwrap(),
        std::fs::read(b.join("policy.dcil")).unwrap(),
        "{} and {} differ",
        a.display(),
        b.display()
    );
}

/// The partial directory of a run into `out` (`.NAME.partial-…`), if any.
fn partial_of(out: &Path) -> Option<PathBuf> {
    let name = format!(".{}.partial-", out.file_name()?.to_str()?);
    std::fs::read_dir(out.parent()?)
        .ok()?
        .filter_map(|e| e.ok())
        .map(|e| e.path())
        .find(|p| {
            p.file_name()
                .is_some_and(|n| n.to_string_lossy().starts_with(&name))
        })
}

/// A run directory is complete: its blob is valid and its summary parses.
fn complete(dir: &Path) -> bool {
    let ok = dcil(&["inspect", dir.join("policy.dcil").to_str().unwrap()])
        .status
        .success();
    ok && serde_json::from_str::<serde_json::Value>(
        &std::fs::read_to_string(dir.join("summary.json")).unwrap_or_default(),
    )
    .is_ok()
}

/// `dcil sweep GRID --out OUT EXTRA`, its stderr piped.
fn sweep(grid: &[&str], out: &Path, extra: &[&str]) -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_dcil"));
    c.arg("sweep")
        .args(grid)
        .arg("--out")
        .arg(out)
        .args(extra)
        .stdout(Stdio::null())
        .stderr(Stdio::piped());
    c
}

/// A sweep's runs.csv rows without their wall-time columns (env steps, chains, skills, zones).
fn rows(out: &Path) -> Vec<String> {
    std::fs::read_to_string(out.join("runs.csv"))
        .unwrap()
        .lines()
        .map(|l| {
            let f: Vec<&str> = l.split(',').collect();
            [&f[..5], &f[6..7], &f[9..]].concat().join(",")
        })
        .collect()
}

/// Ctrl-C to process `pid`.
fn interrupt(pid: u32) {
    let ok = Command::new("kill")
        .args(["-INT", &pid.to_string()])
        .status()
        .unwrap()
        .success();
    assert!(ok);
}

/// Pseudo-random kill delays (fixed seed: a failure can be repeated).
fn delays(n: usize, max_ms: u64) -> Vec<u64> {
    let mut x = 0x9E37_79B9_7F4A_7C15u64;
    (0..n)
        .map(|_| {
            x ^= x << 13;
            x ^= x >> 7;
            x ^= x << 17;
            x % max_ms
        })
        .collect()
}

#[test]
fn train_killed_at_random_points_resumes_to_the_same_blob() {
    let dir = tmp("kill");
    let sentinel = dir.join("notes.txt");
    std::fs::write(&sentinel, "mine").unwrap();
    let whole = dir.join("whole");
    let o = train(&whole, &[]).output().unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let want = std::fs::read(whole.join("policy.dcil")).unwrap();
    // Time one run to place the kills inside it.
    let t = Instant::now();
    let _ = train(&dir.join("timing"), &[]).output().unwrap();
    let span = t.elapsed().as_millis() as u64;
    let out = dir.join("run");
    let mut kills = 0;
    let mut resumes = 0;
    for d in delays(6, span.max(100)) {
        let mut child = if stopped(&out).is_some() {
            resumes += 1;
            resume(&out).spawn().unwrap()
        } else {
            train(&out, &["--force"]).spawn().unwrap()
        };
        std::thread::sleep(Duration::from_millis(span / 10 + d));
        if child.try_wait().unwrap().is_none() {
            child.kill().unwrap();
            kills += 1;
        }
        let _ = child.wait();
        // After every kill: the user's file is there, and `run` is absent or complete.
        assert_eq!(std::fs::read_to_string(&sentinel).unwrap(), "mine");
        assert!(
            !out.exists() || complete(&out),
            "half-written run after a kill at {d} ms"
        );
        if out.exists() {
            std::fs::remove_dir_all(&out).unwrap();
        }
    }
    assert!(kills >= 2, "only {kills} kills landed");
    // Finish whatever is left: resume the stopped run, or start it when none was saved.
    let o = if stopped(&out).is_some() {
        resume(&out).output().unwrap()
    } else {
        train(&out, &["--force"]).output().unwrap()
    };
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert_eq!(std::fs::read(out.join("policy.dcil")).unwrap(), want);
    eprintln!("{kills} kills, {resumes} resumes");
}

/// A stopped run resumed (not started over) gives the uninterrupted blob: a kill after the
/// first checkpoint, then `--resume`.
#[test]
fn a_resumed_run_is_the_run_never_stopped() {
    let dir = tmp("resume");
    let whole = dir.join("whole");
    assert!(train(&whole, &[]).output().unwrap().status.success());
    let out = dir.join("run");
    let mut child = train(&out, &[]).spawn().unwrap();
    // Wait for the first checkpoint, then kill.
    await_checkpoint(&out);
    child.kill().unwrap();
    let _ = child.wait();
    assert!(!out.exists());
    let o = resume(&out).output().unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert_same_blob(&out, &whole);
    // Its metrics hold every evaluation once.
    let m = std::fs::read_to_string(out.join("metrics.csv")).unwrap();
    assert_eq!(m.lines().count(), 1 + 20, "{m}");
    assert!(!out.join("checkpoint.dcilck").exists());
    // --resume with nothing to resume is a clear error.
    let o = resume(&out).output().unwrap();
    assert!(String::from_utf8_lossy(&o.stderr).contains("no stopped run"));
}

/// Kills `child` with SIGKILL and waits until it is dead but not reaped (a zombie still in
/// /proc, as after a `kill -9` from another shell); the caller reaps it.
fn kill_unreaped(child: &std::process::Child) {
    let pid = child.id();
    assert!(
        Command::new("kill")
            .args(["-KILL", &pid.to_string()])
            .status()
            .unwrap()
            .success()
    );
    let t = Instant::now();
    loop {
        let stat = std::fs::read_to_string(format!("/proc/{pid}/stat")).unwrap_or_default();
        // The state is the field after the parenthesised name. A leader is a zombie as soon as
        // it exits, while its other threads (which share its files, and so the run's lock) may
        // still be exiting on a loaded machine: dead means the leader alone is left.
        let threads = std::fs::read_dir(format!("/proc/{pid}/task")).map_or(0, Iterator::count);
        if threads <= 1
            && stat
                .rsplit_once(") ")
                .is_some_and(|(_, r)| r.starts_with('Z'))
        {
            return;
        }
        assert!(t.elapsed() < Duration::from_secs(10), "{pid} does not die");
        std::thread::sleep(Duration::from_millis(1));
    }
}

/// `--resume` at once after a SIGKILL, the dead process still in /proc, goes on: liveness is
/// the lock the run held, not its PID. The run's own command line resumes it too; other
/// settings are refused by name, and nothing of the stopped run is lost by a refusal.
#[test]
fn resume_at_once_after_a_kill_and_with_the_runs_own_command_line() {
    let dir = tmp("at-once");
    let whole = dir.join("whole");
    assert!(train(&whole, &[]).output().unwrap().status.success());
    let out = dir.join("run");
    let mut child = train(&out, &[]).spawn().unwrap();
    await_checkpoint(&out);
    kill_unreaped(&child);
    assert!(
        Path::new(&format!("/proc/{}", child.id())).exists(),
        "still in /proc"
    );
    let partial = stopped(&out).unwrap();
    let metrics = std::fs::read(partial.join("metrics.csv")).unwrap();
    // Other settings: refused, naming the key; the stopped run's metrics are untouched.
    let o = train(&out, &["--resume", "--gamma", "0.9"])
        .output()
        .unwrap();
    let e = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success() && e.contains("sac.gamma"), "{e}");
    assert_eq!(std::fs::read(partial.join("metrics.csv")).unwrap(), metrics);
    // The original command line with --resume: goes on, to the run never stopped.
    let o = train(&out, &["--resume"]).output().unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let _ = child.wait();
    assert_same_blob(&out, &whole);
}

/// A failed resume (a damaged checkpoint) says what to do and cuts nothing: the stopped
/// run's metrics.csv is whole.
#[test]
fn a_failed_resume_keeps_the_stopped_run_whole() {
    let dir = tmp("bad-resume");
    let out = dir.join("run");
    let mut child = train(&out, &[]).spawn().unwrap();
    await_checkpoint(&out);
    child.kill().unwrap();
    let _ = child.wait();
    let partial = stopped(&out).unwrap();
    let metrics = std::fs::read(partial.join("metrics.csv")).unwrap();
    assert!(metrics.iter().filter(|&&b| b == b'\n').count() > 1);
    let ck = partial.join("checkpoint.dcilck");
    let mut bytes = std::fs::read(&ck).unwrap();
    let mid = bytes.len() / 2;
    bytes[mid] ^= 0xff;
    std::fs::write(&ck, &bytes).unwrap();
    let o = resume(&out).output().unwrap();
    let e = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success(), "{e}");
    assert!(
        e.contains("damaged") && e.contains("--force starts over"),
        "{e}"
    );
    assert_eq!(std::fs::read(partial.join("metrics.csv")).unwrap(), metrics);
}

/// Resuming after the demonstration file changed is refused, naming the file.
#[test]
fn resume_after_the_demonstration_changed_is_refused() {
    let dir = tmp("demo-changed");
    let demo = dir.join("demo.csv");
    let o = dcil(&["demo", "--seed", "3", "--out", demo.to_str().unwrap()]);
    assert!(o.status.success());
    let out = dir.join("run");
    let mut child = train(&out, &["--demo", demo.to_str().unwrap()])
        .spawn()
        .unwrap();
    await_checkpoint(&out);
    child.kill().unwrap();
    let _ = child.wait();
    // Another demonstration under the same name.
    std::fs::remove_file(&demo).unwrap();
    let o = dcil(&["demo", "--seed", "4", "--out", demo.to_str().unwrap()]);
    assert!(o.status.success());
    let o = resume(&out).output().unwrap();
    let e = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success(), "{e}");
    assert!(e.contains("has changed") && e.contains("demo.csv"), "{e}");
    assert!(stopped(&out).is_some(), "the stopped run is kept");
}

/// Two runs into one `--out`: the second is refused while the first runs (with or without
/// `--force`, and from another PID namespace, where `unshare` works), and the first's run is
/// what `--out` holds at the end.
#[test]
fn two_writers_into_one_out_never_replace_each_other() {
    let dir = tmp("two-writers");
    let out = dir.join("same");
    // A longer run than TRAIN's, so that it is surely still running.
    let first = Command::new(env!("CARGO_BIN_EXE_dcil"))
        .args([
            "train",
            "--max-steps",
            "30000",
            "--early-stop",
            "false",
            "--seed",
            "1",
        ])
        .args(["--quiet", "--out", out.to_str().unwrap()])
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let t = Instant::now();
    while !std::fs::read_dir(&dir).unwrap().any(|e| {
        e.unwrap()
            .file_name()
            .to_string_lossy()
            .starts_with(".same.partial-")
    }) {
        assert!(t.elapsed() < Duration::from_secs(30));
        std::thread::sleep(Duration::from_millis(2));
    }
    let refused = |o: std::process::Output| {
        let e = String::from_utf8_lossy(&o.stderr).into_owned();
        assert!(!o.status.success(), "{e}");
        assert!(e.contains("another dcil run is writing"), "{e}");
    };
    for extra in [&["--seed", "2"][..], &["--seed", "2", "--force"]] {
        refused(train(&out, extra).output().unwrap());
    }
    refused(resume(&out).output().unwrap());
    // Another PID namespace (a container): where this PID may be anyone's, the lock still
    // holds. Needs root or user namespaces; skipped, and said so, where unshare cannot run.
    let unshare_works = Command::new("unshare")
        .args(["-fp", "--mount-proc", "true"])
        .status()
        .is_ok_and(|s| s.success());
    if unshare_works {
        let o = Command::new("unshare")
            .args(["-fp", "--mount-proc", env!("CARGO_BIN_EXE_dcil")])
            .args(TRAIN)
            .args(["--out", out.to_str().unwrap(), "--force", "--quiet"])
            .output()
            .unwrap();
        refused(o);
    } else {
        eprintln!("note: unshare -fp cannot run here; the PID-namespace case was not tried");
    }
    let o = first.wait_with_output().unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let s: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    assert_eq!(s["seed"], 1);
    assert!(complete(&out));
}

/// Slurm values that would write shell lines are refused before any file is written; paths
/// with spaces and quotes make a script that bash parses and whose `#SBATCH` values are
/// quoted.
#[test]
fn slurm_values_cannot_inject_shell_lines() {
    let dir = tmp("slurm-values");
    let grid = ["--demos", "1", "--seeds", "1", "--variants", "full"];
    for (flag, value) in [
        ("--partition", "debug\ntouch /tmp/dcil-pwned"),
        ("--mem", "4G\ntouch /tmp/dcil-pwned"),
        ("--time", "04:00:00\ntouch /tmp/dcil-pwned"),
    ] {
        let out = dir.join("bad");
        let o = sweep(&grid, &out, &["--slurm", flag, value])
            .output()
            .unwrap();
        let e = String::from_utf8_lossy(&o.stderr);
        assert!(!o.status.success(), "{flag}: {e}");
        assert!(e.contains(flag), "{flag}: {e}");
        assert!(!out.join("slurm/sweep.sbatch").exists());
    }
    let o = sweep(&grid, &dir.join("new\nline"), &["--slurm"])
        .output()
        .unwrap();
    let e = String::from_utf8_lossy(&o.stderr);
    assert!(
        !o.status.success() && e.contains("control character"),
        "{e}"
    );
    let odd = dir.join("my runs/it's \"odd\" #1");
    let o = sweep(&grid, &odd, &["--slurm"]).output().unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let script = odd.join("slurm/sweep.sbatch");
    let text = std::fs::read_to_string(&script).unwrap();
    assert!(text.contains("#SBATCH --output=\""), "{text}");
    let n = Command::new("bash")
        .arg("-n")
        .arg(&script)
        .status()
        .unwrap();
    assert!(n.success(), "{text}");
}

#[test]
fn a_kill_at_the_rename_keeps_the_old_run_and_the_new_one_resumes() {
    let dir = tmp("rename");
    let out = dir.join("run");
    assert!(train(&out, &[]).output().unwrap().status.success());
    let old = std::fs::read(out.join("policy.dcil")).unwrap();
    // A second run with another seed dies just before it would take the name.
    let o = train(&out, &["--force", "--seed", "7"])
        .env("DCIL_FAULT", "before-rename")
        .output()
        .unwrap();
    assert!(!o.status.success());
    assert_eq!(
        std::fs::read(out.join("policy.dcil")).unwrap(),
        old,
        "the old run is intact"
    );
    assert!(complete(&out));
    // The finished-but-not-placed run resumes from its last checkpoint and takes the name.
    let o = resume(&out).output().unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(complete(&out));
    assert_ne!(std::fs::read(out.join("policy.dcil")).unwrap(), old);
    let s: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    assert_eq!(s["seed"], 7);
}

/// A run that finished before its first checkpoint and was killed at the rename is put in
/// place by `--resume` (its files were all written); nothing is trained again.
#[test]
fn a_run_killed_at_the_rename_before_any_checkpoint_resumes_by_its_rename() {
    let dir = tmp("rename-no-checkpoint");
    let out = dir.join("run");
    let o = Command::new(env!("CARGO_BIN_EXE_dcil"))
        .args(&TRAIN[..7])
        .args(["--checkpoint-every", "0", "--quiet", "--out"])
        .arg(&out)
        .env("DCIL_FAULT", "before-rename")
        .output()
        .unwrap();
    assert!(!o.status.success());
    assert!(!out.exists());
    let partial = partial_of(&out).unwrap();
    assert!(!partial.join("checkpoint.dcilck").exists());
    let o = resume(&out).output().unwrap();
    let e = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success(), "{e}");
    assert!(e.contains("had written every file"), "{e}");
    assert!(complete(&out) && !partial.exists());
}

#[test]
fn sweep_killed_at_random_points_resumes_to_the_same_rows() {
    let dir = tmp("sweep");
    let grid = [
        "--demos",
        "1..2",
        "--seeds",
        "1..2",
        "--variants",
        "full",
        "--max-steps",
        "300",
        "--quiet",
    ];
    let sweep = |out: &Path, extra: &[&str]| sweep(&grid, out, extra);
    let whole = dir.join("whole");
    assert!(sweep(&whole, &[]).output().unwrap().status.success());
    let out = dir.join("cut");
    for d in delays(4, 400) {
        let mut child = sweep(&out, &["--resume"]).spawn().unwrap();
        std::thread::sleep(Duration::from_millis(d + 20));
        let _ = child.kill();
        let _ = child.wait();
    }
    let o = sweep(&out, &["--resume"]).output().unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert_eq!(rows(&out), rows(&whole));
}

/// Mounts a tmpfs at `at` (root only); `None` where this machine does not allow it.
fn tmpfs(at: &Path, opts: &str) -> Option<Mount> {
    let ok = Command::new("mount")
        .args(["-t", "tmpfs", "-o", opts, "tmpfs"])
        .arg(at)
        .stderr(Stdio::null())
        .status()
        .is_ok_and(|s| s.success());
    ok.then(|| Mount(at.to_path_buf()))
}

struct Mount(PathBuf);

impl Drop for Mount {
    fn drop(&mut self) {
        let _ = Command::new("umount").arg(&self.0).status();
    }
}

#[test]
fn a_full_disk_and_a_read_only_output_fail_cleanly() {
    let dir = tmp("disk");
    let small = dir.join("small");
    std::fs::create_dir_all(&small).unwrap();
    let Some(_m) = tmpfs(&small, "size=96k") else {
        eprintln!("SKIPPED: mounting a tmpfs needs root (CI runs as root)");
        return;
    };
    let out = small.join("run");
    let o = dcil(&[
        "train",
        "--max-steps",
        "300",
        "--out",
        out.to_str().unwrap(),
    ]);
    let err = String::from_utf8_lossy(&o.stderr).to_string();
    assert!(!o.status.success(), "a 96 KiB disk held the run?");
    assert!(
        err.contains("No space left") || err.contains("space"),
        "{err}"
    );
    assert!(!out.exists(), "a half-written run took the name");
    let ro = dir.join("ro");
    std::fs::create_dir_all(&ro).unwrap();
    let Some(_r) = tmpfs(&ro, "size=1m,ro") else {
        return;
    };
    let t = Instant::now();
    let o = dcil(&["train", "--out", ro.join("run").to_str().unwrap()]);
    let err = String::from_utf8_lossy(&o.stderr).to_string();
    assert!(!o.status.success() && err.contains("Read-only"), "{err}");
    assert!(
        t.elapsed() < Duration::from_secs(5),
        "found only after training"
    );
}

#[test]
fn ctrl_c_saves_a_checkpoint_and_resume_finishes_the_same_run() {
    let dir = tmp("sigint");
    let whole = dir.join("whole");
    assert!(train(&whole, &[]).output().unwrap().status.success());
    let out = dir.join("run");
    // Checkpoints only on request: the one Ctrl-C writes.
    let child = Command::new(env!("CARGO_BIN_EXE_dcil"))
        .args(&TRAIN[..7])
        .args(["--checkpoint-every", "0", "--quiet", "--out"])
        .arg(&out)
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    // Wait until training is under way (a few evaluations in metrics.csv), then Ctrl-C.
    let t = Instant::now();
    let partial = || partial_of(&out).unwrap_or_default();
    while std::fs::read_to_string(partial().join("metrics.csv")).map_or(0, |m| m.lines().count())
        < 3
    {
        assert!(
            t.elapsed() < Duration::from_secs(60),
            "training did not start"
        );
        std::thread::sleep(Duration::from_millis(5));
    }
    interrupt(child.id());
    let o = child.wait_with_output().unwrap();
    let err = String::from_utf8_lossy(&o.stderr).to_string();
    assert_eq!(o.status.code(), Some(130), "{err}");
    assert!(
        err.contains("stopped at") && err.contains("--resume"),
        "{err}"
    );
    assert!(partial().join("checkpoint.dcilck").exists());
    assert!(!out.exists());
    let o = resume(&out).output().unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert_same_blob(&out, &whole);
}

#[test]
fn a_stopped_sweep_checkpoints_its_baselines_and_resume_finishes_the_same_rows() {
    let dir = tmp("sweep-sigint");
    let grid = [
        "--methods",
        "backplay,pwil",
        "--demos",
        "1",
        "--seeds",
        "1",
        "--max-steps",
        "3000",
        "--jobs",
        "2",
        "--checkpoint-every",
        "300",
        "--quiet",
    ];
    let sweep = |out: &Path, extra: &[&str]| sweep(&grid, out, extra);
    let whole = dir.join("whole");
    let o = sweep(&whole, &[]).output().unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(
        !whole.join("checkpoints").exists(),
        "a finished sweep leaves no checkpoint"
    );
    let out = dir.join("cut");
    let child = sweep(&out, &[]).spawn().unwrap();
    // Both runs under way with a checkpoint each, then Ctrl-C.
    let t = Instant::now();
    let count = || std::fs::read_dir(out.join("checkpoints")).map_or(0, |d| d.count());
    while count() < 2 {
        assert!(t.elapsed() < Duration::from_secs(120), "no checkpoints");
        std::thread::sleep(Duration::from_millis(5));
    }
    interrupt(child.id());
    let o = child.wait_with_output().unwrap();
    let err = String::from_utf8_lossy(&o.stderr).to_string();
    assert_eq!(o.status.code(), Some(130), "{err}");
    assert!(err.contains("--resume goes on"), "{err}");
    assert_eq!(count(), 2, "{err}");
    // Without --resume the sweep refuses rather than start the runs over.
    let o = sweep(&out, &[]).output().unwrap();
    assert!(!o.status.success());
    assert!(String::from_utf8_lossy(&o.stderr).contains("--resume"));
    let o = sweep(&out, &["--resume", "-v"]).output().unwrap();
    let err = String::from_utf8_lossy(&o.stderr).to_string();
    assert!(o.status.success(), "{err}");
    // Both went on from their checkpoints (a run started over would give the same rows).
    assert_eq!(err.matches("resumed=true").count(), 2, "{err}");
    assert_eq!(
        std::fs::read_to_string(out.join("curves.csv")).unwrap(),
        std::fs::read_to_string(whole.join("curves.csv")).unwrap()
    );
    assert_eq!(rows(&out), rows(&whole));
    assert!(!out.join("checkpoints").exists());
}
