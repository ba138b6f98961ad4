//! `dcil sweep`: demonstrations × seeds × variants, one run after the other (each run uses
//! both cores) or `--jobs N` at a time (sharing them), with a summary table (mean ± std,
//! Welch's t-test of each variant against full DCIL) and the paper's two sweep figures: the
//! share of runs that chained the whole demonstration against env steps (the ablation figure,
//! stars where Welch's test finds a difference from full DCIL at α = 0.05) and the max zone
//! against env steps.
//!
//! Here: the flags, a run's record and a task, and the loop that runs them; [`plan`] the grid,
//! [`records`] the records, [`exec`] one task and the Slurm script, [`stats`] the statistics,
//! [`report`] the tables and figures.

use std::path::PathBuf;

use dcil_train::baselines::Method;
use dcil_train::config::Variant;

use crate::args::TrainArgs;
use crate::job;

mod exec;
mod plan;
mod records;
mod report;
mod stats;

use exec::*;
use plan::*;
use records::*;
use report::*;
use stats::*;

/// Arguments of `dcil sweep`.
#[derive(Debug, Clone, clap::Args)]
pub struct SweepArgs {
    /// RRT demonstration seeds: a range `A..B` (inclusive) or a list `1,4,7`.
    #[arg(long, default_value = "1..10")]
    demos: String,
    /// Training seeds, same syntax.
    #[arg(long, default_value = "1..3")]
    seeds: String,
    /// Variants, comma-separated: full, no-overshoot, no-bonus, neither.
    #[arg(
        long,
        value_delimiter = ',',
        default_value = "full,no-overshoot,no-bonus,neither"
    )]
    variants: Vec<Variant>,
    /// Methods, comma-separated: dcil (each of --variants) and the baselines of the paper's
    /// Figure 6, bc, backplay, pwil (one run per demonstration and seed each; the maze). With a
    /// baseline the sweep also writes fig6_baselines.png and the Figure-6 table.
    #[arg(long, value_delimiter = ',', default_value = "dcil")]
    methods: Vec<Method>,
    /// Output directory: runs.csv (one row per run), curves.csv, summary.md and the figures.
    #[arg(long, default_value = "runs/sweep")]
    out: PathBuf,
    /// Runs at a time, each on its share of the cores (`RAYON_NUM_THREADS` threads each, if
    /// set). Every run is deterministic, so the env-step figures do not depend on this; wall
    /// times do (runs share the cores).
    #[arg(long, default_value_t = 1, value_parser = clap::value_parser!(u64).range(1..=64))]
    jobs: u64,
    /// No progress bar.
    #[arg(long)]
    quiet: bool,
    /// Print the summary as one JSON array (one object per variant) instead of the table.
    #[arg(long)]
    json: bool,
    /// Keep the runs already recorded in OUT/runs.jsonl with the same settings and run only
    /// the others: a stopped sweep goes on where it stopped, and the runs.jsonl files of
    /// sweeps run elsewhere combine by concatenation. A last line cut short (a sweep killed or
    /// a disk full while writing) is set aside and its run done again.
    #[arg(long, conflicts_with = "fresh")]
    resume: bool,
    /// Start a new record: an existing OUT/runs.jsonl is kept as runs.jsonl.old (without this
    /// or --resume, an existing record is an error, never emptied).
    #[arg(long)]
    fresh: bool,
    /// Save each unfinished run's checkpoint into OUT/checkpoints/ every N env steps (0: only
    /// when stopped). A stopped sweep (Ctrl-C, SIGTERM, a Slurm time limit) checkpoints its
    /// runs at their next evaluation; `--resume` (and `--task`) go on from there bit for bit.
    #[arg(long, value_name = "N", default_value_t = 50_000)]
    checkpoint_every: u64,
    /// Run only task I of the sweep (0-based, in the order of runs.csv) and write its record
    /// into OUT/records/ (what each array task of --slurm runs); a task already recorded is
    /// not run again.
    #[arg(long, value_name = "I", conflicts_with_all = ["collect", "slurm", "fresh"])]
    task: Option<usize>,
    /// Run nothing: build runs.csv, summary.md and the figures from the records so far
    /// (OUT/runs.jsonl and OUT/records/), naming the tasks still missing.
    #[arg(long, conflicts_with_all = ["slurm", "fresh"])]
    collect: bool,
    #[command(flatten)]
    slurm: Box<crate::slurm::SlurmArgs>,
    #[command(flatten)]
    train: TrainArgs,
}

/// One finished run, as recorded (one JSON line of runs.jsonl) and summarised.
#[derive(Debug, Clone, serde::Serialize, serde::Deserialize)]
struct Run {
    /// The RRT demonstration's seed (the summary names the demonstration as text).
    demo: u64,
    /// The run's resolved settings (TOML; seeds and variant included), which a resumed sweep
    /// must match to reuse the run.
    settings: String,
    #[serde(deserialize_with = "crate::record::any_version")]
    summary: job::Summary,
    /// (env steps, chained so far, max zone) at each evaluation.
    evals: Vec<(u64, bool, u8)>,
}

impl Run {
    fn new(demo: u64, settings: String, o: job::Outcome) -> Self {
        Self {
            demo,
            settings,
            evals: o
                .evals
                .iter()
                .map(|e| (e.env_steps, e.chain_success, e.max_zone))
                .collect(),
            summary: o.summary,
        }
    }

    /// (chained by `x`, max zone at the last evaluation at or before `x`); a run that stopped
    /// at its first chain stays chained with its last zone.
    fn at(&self, x: u64) -> (f64, f64) {
        let chained = self
            .summary
            .env_steps_to_first_chain
            .is_some_and(|c| c <= x);
        let zone = self
            .evals
            .iter()
            .take_while(|e| e.0 <= x)
            .last()
            .map_or(0.0, |e| f64::from(e.2));
        (f64::from(u8::from(chained)), zone)
    }

    /// The run's line on stderr.
    fn line(&self, reused: bool) -> String {
        let m = &self.summary;
        format!(
            "{} demo {} seed {}: {} ({}/{} skills, zone {}), first chain {}, {:.1} s{}",
            if m.method == Method::Dcil {
                m.variant.name()
            } else {
                m.method.name()
            },
            self.demo,
            m.seed,
            if m.chain_success {
                "chained"
            } else {
                "not chained"
            },
            m.skills_reached,
            m.skills_total,
            m.max_zone,
            m.env_steps_to_first_chain
                .map_or("none".into(), |x| format!("at {x} steps")),
            m.wall_seconds,
            if reused { " (recorded earlier)" } else { "" }
        )
    }

    /// The run's runs.csv row.
    fn row(&self) -> String {
        let m = &self.summary;
        let opt = |x: Option<String>| x.unwrap_or_default();
        format!(
            "{},{},{},{},{},{},{},{:.3},{:.1},{},{},{},{},{},{},{},{},{},{},{},{}\n",
            // A baseline's row names its method where DCIL's names its variant.
            if m.method == Method::Dcil {
                m.variant.name()
            } else {
                m.method.name()
            },
            self.demo,
            m.seed,
            u8::from(m.chain_success),
            opt(m.env_steps_to_first_chain.map(|x| x.to_string())),
            opt(m.wall_seconds_to_first_chain.map(|x| format!("{x:.3}"))),
            m.env_steps,
            m.wall_seconds,
            m.env_steps_per_second,
            m.skills_reached,
            m.skills_total,
            m.max_zone,
            // Empty: none; "?": a record older than the measure.
            match m.env_steps_to_first_strict_chain {
                Some(x) => x.to_string(),
                None if m.strict_known() => String::new(),
                None => "?".into(),
            },
            // The int8 policy's final chain; empty for a baseline or an older record.
            opt(m
                .int8
                .as_ref()
                .map(|q| u8::from(q.chain_success).to_string())),
            opt(m
                .int8
                .as_ref()
                .map(|q| u8::from(q.chain_strict).to_string())),
            opt(m.int8.as_ref().map(|q| q.skills_reached.to_string())),
            opt(m.int8.as_ref().map(|q| q.bytes.to_string())),
            // Fetch's box at rest in the compartment; empty where the task places nothing.
            opt(m.box_placed.map(|b| u8::from(b).to_string())),
            m.divergences,
            u8::from(m.diverged),
            // The exported policies under the environment's train-end noise: runs, strict
            // chains f32 / int8, runs that did the task f32 / int8; empty where not measured.
            m.robustness.as_ref().map_or_else(
                || ",,,,".to_string(),
                |r| {
                    let n = |x: Option<u64>| x.map(|x| x.to_string()).unwrap_or_default();
                    format!(
                        "{},{},{},{},{}",
                        r.runs,
                        r.f32_strict,
                        n(r.int8_strict),
                        n(r.f32_task),
                        n(r.int8_task)
                    )
                }
            ),
        )
    }
}

/// One run of the sweep: what is trained, its settings, and its settings text (the key under
/// which its record is found again).
struct Task {
    method: Method,
    variant: Variant,
    demo: u64,
    seed: u64,
    config: dcil_train::config::TrainConfig,
    settings: String,
}

impl Task {
    /// The variant for DCIL, the method for a baseline.
    fn name(&self) -> &'static str {
        if self.method == Method::Dcil {
            self.variant.name()
        } else {
            self.method.name()
        }
    }

    /// The file of its record in `OUT/records/` (the settings hash tells apart the runs of
    /// sweeps with other settings written into the same folder).
    fn record_file(&self) -> String {
        format!("{}.json", self.stem())
    }

    /// Its checkpoint while it is under way: `OUT/checkpoints/<stem>.dcilck`.
    fn checkpoint_path(&self, out: &std::path::Path) -> PathBuf {
        out.join(CHECKPOINTS)
            .join(format!("{}.dcilck", self.stem()))
    }

    fn stem(&self) -> String {
        format!(
            "{}-demo-{}-seed-{}-{:016x}",
            self.name(),
            self.demo,
            self.seed,
            self.config.hash()
        )
    }
}

/// The sweep's settings and its tasks, in the order of its tables.
struct Plan {
    base: dcil_train::config::TrainConfig,
    baselines: bool,
    tasks: Vec<Task>,
}

/// Runs the sweep, prints the table, writes the files; or, with `--task`, `--slurm` or
/// `--collect`, one task of it, its job-array script, or its tables from the records so far.
pub fn run(args: &SweepArgs) -> Result<(), String> {
    let plan = plan(args)?;
    std::fs::create_dir_all(&args.out).map_err(|e| format!("{}: {e}", args.out.display()))?;
    // The tables are written at the end: a link under their names is refused now, not after
    // the runs.
    let figures = FIGURES
        .into_iter()
        .flat_map(|f| [format!("{f}.png"), format!("{f}.svg")]);
    for name in TABLES
        .into_iter()
        .chain(["runs.jsonl"])
        .map(String::from)
        .chain(figures)
    {
        crate::files::refuse_link(&args.out.join(name))?;
    }
    if let Some(i) = args.task {
        return run_task(args, &plan, i);
    }
    if args.slurm.slurm {
        return write_slurm(args, &plan);
    }
    if args.collect {
        let earlier = recorded(&args.out)?;
        let found: Vec<Run> = plan
            .tasks
            .iter()
            .filter_map(|t| find(&earlier, t).cloned())
            .collect();
        let missing: Vec<String> = plan
            .tasks
            .iter()
            .filter(|t| find(&earlier, t).is_none())
            .map(|t| format!("{} demo {} seed {}", t.name(), t.demo, t.seed))
            .collect();
        if found.is_empty() {
            return Err(format!(
                "{}: no task of this sweep has a record yet ({} tasks)",
                args.out.display(),
                plan.tasks.len()
            ));
        }
        eprintln!(
            "dcil: {} of {} tasks recorded{}",
            found.len(),
            plan.tasks.len(),
            if missing.is_empty() {
                String::new()
            } else {
                format!("; missing: {}", missing.join(", "))
            }
        );
        return finish(args, &plan, found);
    }
    let tasks = &plan.tasks;
    let total = tasks.len();
    let bar = crate::progress::bar(total as u64, "runs", args.quiet);
    let records = args.out.join("runs.jsonl");
    let earlier = if args.resume {
        recorded(&args.out)?
    } else {
        Vec::new()
    };
    let has_records = std::fs::metadata(&records).is_ok_and(|m| m.len() > 0);
    let checkpoints = args.out.join(CHECKPOINTS);
    let has_checkpoints = std::fs::read_dir(&checkpoints).is_ok_and(|mut d| d.next().is_some());
    if (has_records || has_checkpoints) && !args.resume && !args.fresh {
        return Err(format!(
            "{} holds the runs of an earlier sweep: --resume reuses them (and goes on from the checkpoints of unfinished runs), --fresh keeps the records as runs.jsonl.old and starts over",
            args.out.display()
        ));
    }
    if has_records && args.fresh {
        set_aside(&records)?;
    }
    crate::stop_on_signal();
    if !args.quiet {
        let again = tasks.iter().filter(|t| find(&earlier, t).is_some()).count();
        eprintln!(
            "dcil sweep: {total} runs into {} ({} to train, {again} recorded earlier), {} at a time",
            args.out.display(),
            total - again,
            args.jobs
        );
    }
    let log = std::fs::OpenOptions::new()
        .create(true)
        .append(true)
        .open(&records)
        .map_err(|e| format!("{}: {e}", records.display()))?;
    let log = std::sync::Mutex::new(log);
    // Workers take the next task in order; results are kept in task order, so runs.csv and
    // the summary are the same whatever `--jobs` is.
    let next = std::sync::atomic::AtomicUsize::new(0);
    let failed = std::sync::atomic::AtomicBool::new(false);
    // Per task: not taken yet, or its record (None: stopped, checkpointed) or its error.
    type Slot = Option<Result<Option<Run>, String>>;
    let done: std::sync::Mutex<Vec<Slot>> =
        std::sync::Mutex::new((0..tasks.len()).map(|_| None).collect());
    let report = |line: String| {
        // Each run's line is a result: printed with or without the bar.
        if bar.is_hidden() {
            eprintln!("{line}");
        } else {
            bar.println(line);
        }
        bar.inc(1);
    };
    let threads = threads_per_job(args.jobs);
    let worker = || {
        use std::sync::atomic::Ordering::SeqCst;
        // Each job's thread trains in a pool of its own; one that cannot start leaves the
        // joins to rayon's global pool, with the same numbers.
        let _ = dcil_train::sac::adopt_thread(threads);
        while !failed.load(SeqCst) && !crate::STOP.load(SeqCst) {
            let i = next.fetch_add(1, SeqCst);
            let Some(task) = tasks.get(i) else {
                break;
            };
            let r = if let Some(r) = find(&earlier, task) {
                report(r.line(true));
                Ok(Some(r.clone()))
            } else {
                if args.jobs == 1 {
                    bar.set_message(format!(
                        "{} demo {} seed {}",
                        task.name(),
                        task.demo,
                        task.seed
                    ));
                }
                train(task, args, args.resume).and_then(|run| {
                    let Some(run) = run else {
                        // Stopped on request, its checkpoint saved.
                        return Ok(None);
                    };
                    let mut json = serde_json::to_string(&run).map_err(|e| e.to_string())?;
                    json.push('\n');
                    // Recorded as soon as it finishes, in one write, so a stopped sweep loses
                    // no finished run and leaves no half line.
                    let mut f = log
                        .lock()
                        .map_err(|_| "a sweep worker panicked".to_string())?;
                    std::io::Write::write_all(&mut *f, json.as_bytes())
                        .and_then(|()| f.sync_data())
                        .map_err(|e| format!("{}: {e}", records.display()))?;
                    drop(f);
                    remove_checkpoint(&args.out, task);
                    report(run.line(false));
                    Ok(Some(run))
                })
            };
            failed.fetch_or(r.is_err(), SeqCst);
            if let Ok(mut slots) = done.lock() {
                slots[i] = Some(r);
            }
        }
    };
    std::thread::scope(|sc| {
        for _ in 1..args.jobs {
            sc.spawn(worker);
        }
        worker();
    });
    // Workers stop early only after a failed run, whose error is returned here.
    let mut runs: Vec<Run> = Vec::new();
    let slots = done
        .into_inner()
        .map_err(|_| "a sweep worker panicked".to_string())?;
    for slot in slots.into_iter().flatten() {
        runs.extend(slot?);
    }
    bar.finish_and_clear();
    if runs.len() < total {
        eprintln!(
            "dcil: stopped with {} of {total} runs recorded in {}; the runs under way are saved in {} (the same command with --resume goes on)",
            runs.len(),
            records.display(),
            checkpoints.display()
        );
        std::process::exit(130);
    }
    // Every run recorded: the sweep's own checkpoint folder goes if it is empty.
    let _ = std::fs::remove_dir(&checkpoints);
    finish(args, &plan, runs)
}

/// The folder of the checkpoints of unfinished runs, in a sweep's OUT.
const CHECKPOINTS: &str = "checkpoints";

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sets_parse() {
        assert_eq!(parse_set("1..3").unwrap(), vec![1, 2, 3]);
        assert_eq!(parse_set("4, 7").unwrap(), vec![4, 7]);
        assert!(parse_set("3..1").is_err());
        assert!(parse_set("x").is_err());
        assert_eq!(median(vec![3.0, 1.0, 2.0]), 2.0);
        assert_eq!(median(vec![1.0, f64::INFINITY]), f64::INFINITY);
    }

    #[test]
    fn welch_matches_scipy() {
        // scipy.stats.ttest_ind(a, b, equal_var=False), scipy 1.x.
        let w = welch(&[1.0, 2.0, 3.0, 4.0, 5.0], &[2.0, 4.0, 6.0, 8.0, 10.0]).unwrap();
        assert!((w.t + 1.8973665961010275).abs() < 1e-12, "{w:?}");
        assert!((w.dof - 5.882352941176471).abs() < 1e-12, "{w:?}");
        assert!((w.p - 0.10753119493062728).abs() < 1e-9, "{w:?}");
        let w = welch(&[0.2, 0.5, 0.9, 0.4], &[0.1, 0.15, 0.3, 0.2, 0.05, 0.12]).unwrap();
        assert!((w.t - 2.28861801030544).abs() < 1e-12, "{w:?}");
        assert!((w.dof - 3.3572741694845867).abs() < 1e-9, "{w:?}");
        assert!((w.p - 0.09669107804164263).abs() < 1e-9, "{w:?}");
    }

    #[test]
    fn welch_edge_cases() {
        assert_eq!(welch(&[1.0], &[1.0, 2.0]), None);
        assert_eq!(welch(&[1.0, 1.0], &[1.0, 1.0]).unwrap().p, 1.0);
        assert_eq!(welch(&[1.0, 1.0], &[0.0, 0.0]).unwrap().p, 0.0);
    }
}
