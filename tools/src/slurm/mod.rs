//! `dcil sweep --slurm`: a sweep as a Slurm job array. The script runs one sweep task per
//! array task (`dcil sweep … --task I`, its threads from `$SLURM_CPUS_PER_TASK`), each writing
//! its own record into `OUT/records/` atomically; `dcil sweep … --collect` builds the tables and
//! figures from whatever has finished, and the same `--slurm` again writes an array of only the
//! tasks still without a record.

use std::path::{Path, PathBuf};

mod script;

pub use script::{TaskCommand, array_spec};
use script::{memory, partition, time_limit};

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
    /// With --slurm: the partition, or partitions separated by commas (`#SBATCH
    /// --partition`; default: the cluster's).
    #[arg(long, requires = "slurm", value_parser = partition)]
    pub partition: Option<String>,
    /// With --slurm: the time limit of one task (`#SBATCH --time`, in Slurm's forms: MM,
    /// MM:SS, HH:MM:SS, D-HH, D-HH:MM, D-HH:MM:SS, or UNLIMITED).
    #[arg(long = "time", default_value = "04:00:00", requires = "slurm", value_parser = time_limit)]
    pub time_limit: String,
    /// With --slurm: the memory of one task (`#SBATCH --mem`: a number of megabytes, or with
    /// a unit K, M, G or T).
    #[arg(long, default_value = "4G", requires = "slurm", value_parser = memory)]
    pub mem: String,
    /// With --slurm: the CPUs of one task (`#SBATCH --cpus-per-task`; the task's threads).
    #[arg(long, default_value_t = 1, value_parser = clap::value_parser!(u32).range(1..=1024), requires = "slurm")]
    pub cpus_per_task: u32,
    /// With --slurm: at most this many array tasks at once (`%N`; default: no limit).
    #[arg(long, value_parser = clap::value_parser!(u32).range(1..), requires = "slurm")]
    pub array_throttle: Option<u32>,
}

impl SlurmArgs {
    /// The `#SBATCH` values these flags give.
    fn sbatch(&self) -> script::Sbatch<'_> {
        script::Sbatch {
            partition: self.partition.as_deref(),
            time_limit: &self.time_limit,
            mem: &self.mem,
            cpus_per_task: self.cpus_per_task,
            array_throttle: self.array_throttle,
        }
    }
}

/// The job-array script for the tasks `missing` (indices into the sweep's task list).
pub fn script(
    args: &SlurmArgs,
    dcil: &Path,
    workdir: &Path,
    cmd: &TaskCommand<'_>,
    missing: &[usize],
) -> Result<String, String> {
    script::write(&args.sbatch(), dcil, workdir, cmd, missing)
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
