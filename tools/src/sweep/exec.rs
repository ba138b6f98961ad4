//! Running a sweep's tasks: one task's training with its checkpoint, an array task of
//! `--slurm`, and the job-array script.

use crate::job;

use super::*;

/// The threads of each job's pool: `RAYON_NUM_THREADS` if set (0 lets rayon read it), else
/// the cores shared out between the jobs.
pub(super) fn threads_per_job(jobs: u64) -> usize {
    if std::env::var_os("RAYON_NUM_THREADS").is_some() {
        return 0;
    }
    let cores = std::thread::available_parallelism().map_or(1, usize::from);
    (cores / usize::try_from(jobs).unwrap_or(usize::MAX)).max(1)
}

/// Trains one task, saving its checkpoint into OUT/checkpoints/ (every `--checkpoint-every`
/// env steps and when stopped) and, with `reuse`, going on from the one there; None when it
/// was stopped on request, its checkpoint saved.
pub(super) fn train(task: &Task, args: &SweepArgs, reuse: bool) -> Result<Option<Run>, String> {
    let path = task.checkpoint_path(&args.out);
    let dir = args.out.join(CHECKPOINTS);
    let resume = match reuse.then(|| std::fs::read(&path)) {
        Some(Ok(bytes)) => Some(bytes),
        Some(Err(e)) if e.kind() != std::io::ErrorKind::NotFound => {
            return Err(format!("{}: {e}", path.display()));
        }
        _ => None,
    };
    let resumed = resume.is_some();
    let mut on_eval = |_: &dcil_train::dcil::EvalPoint, _: usize| Ok(());
    let mut save = |bytes: &[u8]| {
        std::fs::create_dir_all(&dir).map_err(|e| format!("{}: {e}", dir.display()))?;
        crate::files::replace_durably(&path, bytes)
    };
    let ended = job::run_with(
        &task.config,
        job::prepare(&task.config)?,
        job::Control {
            checkpoint_every: args.checkpoint_every,
            resume,
            stop: &crate::STOP,
            on_eval: &mut on_eval,
            save: &mut save,
        },
    )
    .map_err(|e| {
        if resumed {
            format!(
                "{e} ({}: remove it to run {} demo {} seed {} from the start)",
                path.display(),
                task.name(),
                task.demo,
                task.seed
            )
        } else {
            e
        }
    })?;
    let o = match ended {
        job::Ended::Done(o) => *o,
        job::Ended::Stopped(at) => {
            tracing::info!(
                variant = task.name(),
                demo = task.demo,
                seed = task.seed,
                env_steps = at,
                "run stopped, checkpoint saved"
            );
            return Ok(None);
        }
    };
    let run = Run::new(task.demo, task.settings.clone(), o);
    tracing::info!(
        variant = task.name(),
        demo = task.demo,
        seed = task.seed,
        chained = run.summary.chain_success,
        skills = run.summary.skills_reached,
        zone = run.summary.max_zone,
        "run finished"
    );
    Ok(Some(run))
}

/// Removes a recorded task's checkpoint (the sweep wrote it; a missing one is fine).
pub(super) fn remove_checkpoint(out: &std::path::Path, task: &Task) {
    let path = task.checkpoint_path(out);
    match std::fs::remove_file(&path) {
        Ok(()) => {}
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => {}
        Err(e) => tracing::warn!("{}: {e}", path.display()),
    }
}

/// `--task I`: the sweep's task I alone (an array task's job), its record written into
/// `OUT/records/` in one rename; a task already recorded is not run again.
pub(super) fn run_task(args: &SweepArgs, plan: &Plan, i: usize) -> Result<(), String> {
    let task = plan.tasks.get(i).ok_or_else(|| {
        format!(
            "--task {i}: the sweep has {} tasks (0..{})",
            plan.tasks.len(),
            plan.tasks.len().saturating_sub(1)
        )
    })?;
    if let Some(r) = find(&recorded(&args.out)?, task) {
        eprintln!("{}", r.line(true));
        return Ok(());
    }
    crate::stop_on_signal();
    let Some(run) = train(task, args, true)? else {
        eprintln!(
            "dcil: task {i} stopped; its checkpoint is in {} (the same command goes on)",
            args.out.join(CHECKPOINTS).display()
        );
        std::process::exit(130);
    };
    let dir = args.out.join("records");
    std::fs::create_dir_all(&dir).map_err(|e| format!("{}: {e}", dir.display()))?;
    let mut json = serde_json::to_string(&run).map_err(|e| e.to_string())?;
    json.push('\n');
    crate::files::replace_durably(&dir.join(task.record_file()), json.as_bytes())?;
    remove_checkpoint(&args.out, task);
    eprintln!("{}", run.line(false));
    Ok(())
}

/// `--slurm`: the job-array script of the tasks without a record (and `--submit`s it).
pub(super) fn write_slurm(args: &SweepArgs, plan: &Plan) -> Result<(), String> {
    use crate::slurm;
    let earlier = recorded(&args.out)?;
    let missing: Vec<usize> = (0..plan.tasks.len())
        .filter(|&i| find(&earlier, &plan.tasks[i]).is_none())
        .collect();
    if missing.is_empty() {
        println!(
            "every one of the {} tasks has a record: `dcil sweep … --collect` builds the tables",
            plan.tasks.len()
        );
        return Ok(());
    }
    let out = slurm::absolute(&args.out)?;
    let dir = out.join("slurm");
    std::fs::create_dir_all(dir.join("logs")).map_err(|e| format!("{}: {e}", dir.display()))?;
    // The settings the sweep resolved (file and flags), so every task reads the same.
    let config = dir.join("config.toml");
    crate::files::replace_durably(&config, plan.base.to_toml().as_bytes())?;
    let names = |v: Vec<&str>| v.join(",");
    let cmd = slurm::TaskCommand {
        config: &config,
        grid: [
            ("--demos", args.demos.clone()),
            ("--seeds", args.seeds.clone()),
            (
                "--variants",
                names(args.variants.iter().map(|v| v.name()).collect()),
            ),
            (
                "--methods",
                names(args.methods.iter().map(|m| m.name()).collect()),
            ),
        ],
        out: &out,
        checkpoint_every: args.checkpoint_every,
    };
    let exe = std::env::current_exe().map_err(|e| format!("the dcil binary's path: {e}"))?;
    let workdir = std::env::current_dir().map_err(|e| format!("the working directory: {e}"))?;
    let text = slurm::script(&args.slurm, &exe, &workdir, &cmd, &missing)?;
    let path = dir.join("sweep.sbatch");
    crate::files::replace_durably(&path, text.as_bytes())?;
    println!(
        "wrote {} ({} of {} tasks: --array={})",
        path.display(),
        missing.len(),
        plan.tasks.len(),
        slurm::array_spec(&missing)
    );
    if args.slurm.submit {
        let id = slurm::submit(&path)?;
        println!("submitted job {id}; when it is done: the same `dcil sweep` with --collect");
    }
    Ok(())
}
