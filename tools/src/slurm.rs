//! `dcil sweep --slurm`: a sweep as a Slurm job array. The script runs one sweep task per
//! array task (`dcil sweep … --task I`, its threads from `$SLURM_CPUS_PER_TASK`), each writing
//! its own record into `OUT/records/` atomically; `dcil sweep … --collect` builds the tables and
//! figures from whatever has finished, and the same `--slurm` again writes an array of only the
//! tasks still without a record.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// The `#SBATCH` options of `--slurm`.
#[derive(Debug, Clone, clap::Args)]
pub struct SlurmArgs {
    /// Write a Slurm job-array script (OUT/slurm/sweep.sbatch, one array task per sweep task
    /// without a record) instead of running the sweep here.
    #[arg(long)]
    pub slurm: bool,
    /// With --slurm: also submit the script (`sbatch`) and print the job id.
    #[arg(long, requires = "slurm")]
    pub submit: bool,
    /// With --slurm: the partition (`#SBATCH --partition`; default: the cluster's).
    #[arg(long, requires = "slurm")]
    pub partition: Option<String>,
    /// With --slurm: the time limit of one task (`#SBATCH --time`).
    #[arg(long = "time", default_value = "04:00:00", requires = "slurm")]
    pub time_limit: String,
    /// With --slurm: the memory of one task (`#SBATCH --mem`).
    #[arg(long, default_value = "4G", requires = "slurm")]
    pub mem: String,
    /// With --slurm: the CPUs of one task (`#SBATCH --cpus-per-task`; the task's threads).
    #[arg(long, default_value_t = 1, value_parser = clap::value_parser!(u32).range(1..=1024), requires = "slurm")]
    pub cpus_per_task: u32,
    /// With --slurm: at most this many array tasks at once (`%N`; default: no limit).
    #[arg(long, value_parser = clap::value_parser!(u32).range(1..), requires = "slurm")]
    pub array_throttle: Option<u32>,
}

/// A sorted list of task indices as Slurm's `--array` spec: `0-3,7,9-10`.
pub fn array_spec(indices: &[usize]) -> String {
    let mut out = String::new();
    let mut i = 0;
    while i < indices.len() {
        let start = indices[i];
        let mut end = start;
        while i + 1 < indices.len() && indices[i + 1] == end + 1 {
            i += 1;
            end = indices[i];
        }
        if !out.is_empty() {
            out.push(',');
        }
        if end == start {
            let _ = write!(out, "{start}");
        } else {
            let _ = write!(out, "{start}-{end}");
        }
        i += 1;
    }
    out
}

/// A word for a POSIX shell: quoted unless it is plain.
fn sh(word: &str) -> String {
    let plain = !word.is_empty()
        && word
            .bytes()
            .all(|b| b.is_ascii_alphanumeric() || b"-_./,:=%+@".contains(&b));
    if plain {
        word.to_string()
    } else {
        format!("'{}'", word.replace('\'', r"'\''"))
    }
}

/// What one array task runs: `dcil sweep` with the task's selection of the grid.
pub struct TaskCommand<'a> {
    /// The sweep's settings, resolved into one config file.
    pub config: &'a Path,
    /// `--demos`, `--seeds`, `--variants`, `--methods` as the sweep was given them.
    pub grid: [(&'static str, String); 4],
    /// The sweep's output folder (shared by every task).
    pub out: &'a Path,
    /// `--checkpoint-every`: a task stopped (its time limit, `scancel`) and run again goes on
    /// from its checkpoint.
    pub checkpoint_every: u64,
}

/// The job-array script for the tasks `missing` (indices into the sweep's task list).
pub fn script(
    args: &SlurmArgs,
    dcil: &Path,
    workdir: &Path,
    cmd: &TaskCommand<'_>,
    missing: &[usize],
) -> String {
    let logs = cmd.out.join("slurm").join("logs");
    let mut s = String::from("#!/bin/bash\n");
    let _ = writeln!(
        s,
        "# Written by `dcil sweep --slurm`: one array task per sweep task."
    );
    let _ = writeln!(
        s,
        "# Each task writes OUT/records/<run>.json when it finishes (temporary file + rename)."
    );
    let _ = writeln!(s, "#SBATCH --job-name=dcil-sweep");
    let throttle = args
        .array_throttle
        .map_or(String::new(), |n| format!("%{n}"));
    let _ = writeln!(s, "#SBATCH --array={}{throttle}", array_spec(missing));
    let _ = writeln!(s, "#SBATCH --cpus-per-task={}", args.cpus_per_task);
    let _ = writeln!(s, "#SBATCH --mem={}", args.mem);
    let _ = writeln!(s, "#SBATCH --time={}", args.time_limit);
    if let Some(p) = &args.partition {
        let _ = writeln!(s, "#SBATCH --partition={p}");
    }
    let _ = writeln!(s, "#SBATCH --chdir={}", workdir.display());
    let _ = writeln!(s, "#SBATCH --output={}/task-%A-%a.out", logs.display());
    let _ = writeln!(s, "set -eu");
    let _ = writeln!(
        s,
        "export RAYON_NUM_THREADS=\"${{SLURM_CPUS_PER_TASK:-1}}\""
    );
    let mut line = format!(
        "exec {} sweep --config {}",
        sh(&dcil.display().to_string()),
        sh(&cmd.config.display().to_string())
    );
    for (flag, value) in &cmd.grid {
        let _ = write!(line, " {flag} {}", sh(value));
    }
    let _ = write!(
        line,
        " --out {} --checkpoint-every {} --quiet --task \"$SLURM_ARRAY_TASK_ID\"",
        sh(&cmd.out.display().to_string()),
        cmd.checkpoint_every
    );
    s.push_str(&line);
    s.push('\n');
    s
}

/// Writes `text` to `path` through a temporary file in the same folder and a rename, so that
/// `path` is either absent or whole (a killed task leaves no half record).
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<(), String> {
    let dir = path.parent().unwrap_or(Path::new("."));
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    let tmp = dir.join(format!(".{name}.tmp-{}", std::process::id()));
    let e = |p: &Path, e: std::io::Error| format!("{}: {e}", p.display());
    {
        use std::io::Write as _;
        let mut f = std::fs::File::create(&tmp).map_err(|x| e(&tmp, x))?;
        f.write_all(bytes)
            .and_then(|()| f.sync_all())
            .map_err(|x| e(&tmp, x))?;
    }
    std::fs::rename(&tmp, path).map_err(|x| e(path, x))?;
    // The rename is durable once the folder is synced.
    if let Ok(d) = std::fs::File::open(dir) {
        let _ = d.sync_all();
    }
    Ok(())
}

/// Submits `script` with `sbatch --parsable`; the job id.
pub fn submit(script: &Path) -> Result<String, String> {
    let out = std::process::Command::new("sbatch")
        .arg("--parsable")
        .arg(script)
        .output()
        .map_err(|e| {
            format!(
                "sbatch: {e} (is Slurm installed here? without --submit the script is only written)"
            )
        })?;
    if !out.status.success() {
        return Err(format!(
            "sbatch {}: {}",
            script.display(),
            String::from_utf8_lossy(&out.stderr).trim()
        ));
    }
    Ok(String::from_utf8_lossy(&out.stdout).trim().to_string())
}

/// An absolute path (for a script that runs in another working directory).
pub fn absolute(p: &Path) -> Result<PathBuf, String> {
    std::path::absolute(p).map_err(|e| format!("{}: {e}", p.display()))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn array_specs_compress_runs() {
        assert_eq!(array_spec(&[]), "");
        assert_eq!(array_spec(&[4]), "4");
        assert_eq!(array_spec(&[0, 1, 2, 3, 7, 9, 10]), "0-3,7,9-10");
        assert_eq!(array_spec(&[1, 3, 5]), "1,3,5");
    }

    #[test]
    fn shell_words_are_quoted_when_needed() {
        assert_eq!(sh("/a/b-c_1.toml"), "/a/b-c_1.toml");
        assert_eq!(sh("a b"), "'a b'");
        assert_eq!(sh("it's"), r"'it'\''s'");
        assert_eq!(sh("$HOME"), "'$HOME'");
        assert_eq!(sh(""), "''");
    }
}
