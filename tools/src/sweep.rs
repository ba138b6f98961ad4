//! `dcil sweep`: demonstrations × seeds × variants, one run after the other (each run uses
//! both cores) or `--jobs N` at a time (sharing them), with a summary table (mean ± std, Welch's t-test of each variant against full
//! DCIL) and the paper's two sweep figures: the share of runs that chained the whole
//! demonstration against env steps (the ablation figure, stars where Welch's test finds a
//! difference from full DCIL at α = 0.05) and the max zone against env steps.

use std::fmt::Write as _;
use std::path::PathBuf;

use dcil_train::baselines::Method;
use dcil_train::config::Variant;
use statrs::distribution::{ContinuousCDF, StudentsT};
use statrs::statistics::{Data, Median, Statistics};

use crate::args::TrainArgs;
use crate::job;
use crate::plot::{self, Curves, Series};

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

/// Most demonstrations or seeds one sweep names (a grid of 10,000 × 10,000 is already far
/// beyond any cluster's budget).
const MAX_SET: u64 = 10_000;

fn parse_set(s: &str) -> Result<Vec<u64>, String> {
    let bad = || format!("'{s}' is not a range A..B or a list like 1,2,3");
    if let Some((a, b)) = s.split_once("..") {
        let (a, b): (u64, u64) = (
            a.trim().parse().map_err(|_| bad())?,
            b.trim().parse().map_err(|_| bad())?,
        );
        if a > b {
            return Err(bad());
        }
        if b - a >= MAX_SET {
            return Err(format!(
                "'{s}': {} values, at most {MAX_SET}",
                (b - a).saturating_add(1)
            ));
        }
        return Ok((a..=b).collect());
    }
    let values: Vec<u64> = s
        .split(',')
        .map(|v| v.trim().parse().map_err(|_| bad()))
        .collect::<Result<_, _>>()?;
    if values.len() as u64 > MAX_SET {
        return Err(format!("'{s}': {} values, at most {MAX_SET}", values.len()));
    }
    let mut seen = std::collections::BTreeSet::new();
    if let Some(v) = values.iter().find(|v| !seen.insert(**v)) {
        return Err(format!(
            "'{s}': {v} is given twice (each run is one record)"
        ));
    }
    Ok(values)
}

/// At most this many runs in one sweep: each planned run holds its settings (about 2 KB),
/// and a grid beyond this is many machines' work (split it with --demos and --seeds).
const MAX_TASKS: u64 = 100_000;

/// The median (statrs); +inf counts as a value, so runs "beyond the cap" still count.
fn median(v: Vec<f64>) -> f64 {
    if v.is_empty() {
        return f64::NAN;
    }
    Data::new(v).median()
}

/// Mean and sample standard deviation (statrs; 0 for one value).
fn mean_std(v: &[f64]) -> (f64, f64) {
    let std = if v.len() > 1 { v.std_dev() } else { 0.0 };
    (v.mean(), std)
}

/// Welch's unequal-variance t-test.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Welch {
    /// t statistic (a − b).
    pub t: f64,
    /// Welch–Satterthwaite degrees of freedom.
    pub dof: f64,
    /// Two-sided p-value.
    pub p: f64,
}

/// Welch's t-test of `a` against `b`; `None` with fewer than two samples on a side. Two
/// constant samples give p = 1 when they are equal and p = 0 when they differ.
pub fn welch(a: &[f64], b: &[f64]) -> Option<Welch> {
    if a.len() < 2 || b.len() < 2 {
        return None;
    }
    let (ma, sa) = mean_std(a);
    let (mb, sb) = mean_std(b);
    let (va, vb) = (sa * sa / a.len() as f64, sb * sb / b.len() as f64);
    let se2 = va + vb;
    if se2 == 0.0 {
        let dof = (a.len() + b.len() - 2) as f64;
        return Some(if ma == mb {
            Welch {
                t: 0.0,
                dof,
                p: 1.0,
            }
        } else {
            Welch {
                t: (ma - mb).signum() * f64::INFINITY,
                dof,
                p: 0.0,
            }
        });
    }
    let t = (ma - mb) / se2.sqrt();
    let dof = se2 * se2 / (va * va / (a.len() - 1) as f64 + vb * vb / (b.len() - 1) as f64);
    let p = StudentsT::new(0.0, 1.0, dof)
        .map(|d| 2.0 * (1.0 - d.cdf(t.abs())))
        .unwrap_or(f64::NAN);
    Some(Welch { t, dof, p })
}

/// One finished run, as recorded (one JSON line of runs.jsonl) and summarised.
#[derive(Debug, Clone, serde::Serialize, serde::Deserialize)]
struct Run {
    /// The RRT demonstration's seed (the summary names the demonstration as text).
    demo: u64,
    /// The run's resolved settings (TOML; seeds and variant included), which a resumed sweep
    /// must match to reuse the run.
    settings: String,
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
            "{},{},{},{},{},{},{},{:.3},{:.1},{},{},{},{},{},{},{},{}\n",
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
                Some(Some(x)) => x.to_string(),
                Some(None) => String::new(),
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
        )
    }
}

/// The runs recorded in `path` (empty when it does not exist). A last line without its
/// newline is a record cut short: it is left out (its run is done again) and the file is cut
/// back to the records before it. Any other line that is not a record is an error naming the
/// file and the line.
fn load_records(path: &std::path::Path) -> Result<Vec<Run>, String> {
    let text = match std::fs::read_to_string(path) {
        Ok(t) => t,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(Vec::new()),
        Err(e) => return Err(format!("{}: {e}", path.display())),
    };
    let complete = text.rfind('\n').map_or(0, |i| i + 1);
    let (whole, torn) = text.split_at(complete);
    let runs = whole
        .lines()
        .enumerate()
        .filter(|(_, l)| !l.trim().is_empty())
        .map(|(i, l)| {
            serde_json::from_str(l)
                .map_err(|e| format!("{}, line {}: not a run record: {e}", path.display(), i + 1))
        })
        .collect::<Result<Vec<Run>, String>>()?;
    if !torn.trim().is_empty() {
        let line = whole.lines().count() + 1;
        eprintln!(
            "dcil: {}, line {line}: a record cut short ({} bytes) is set aside; its run is done again",
            path.display(),
            torn.len()
        );
        let f = std::fs::OpenOptions::new()
            .write(true)
            .open(path)
            .map_err(|e| format!("{}: {e}", path.display()))?;
        f.set_len(complete as u64)
            .and_then(|()| f.sync_all())
            .map_err(|e| format!("{}: {e}", path.display()))?;
    }
    Ok(runs)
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

/// Checks the flags and lists the tasks.
fn plan(args: &SweepArgs) -> Result<Plan, String> {
    let demos = parse_set(&args.demos)?;
    let seeds = parse_set(&args.seeds)?;
    let t = &args.train;
    for (set, flag, instead) in [
        (t.seed.is_some(), "--seed", "--seeds"),
        (t.demo_seed.is_some(), "--demo-seed", "--demos"),
        (t.demo.is_some(), "--demo", "--demos"),
        (t.variant.is_some(), "--variant", "--variants"),
    ] {
        if set {
            return Err(format!(
                "{flag} is not a sweep flag (a sweep sets it per run: use {instead})"
            ));
        }
    }
    if t.method.is_some() {
        return Err("--method is not a sweep flag (a sweep sets it per run: use --methods)".into());
    }
    let base = args.train.resolve()?;
    if args.variants.is_empty() {
        return Err("no variants".into());
    }
    if args.methods.is_empty() {
        return Err("no methods".into());
    }
    let baselines = args.methods.iter().any(|m| *m != Method::Dcil);
    if baselines && !crate::envs::of(base.env.name)?.runs_baselines() {
        return Err("--methods: the baselines run on the maze (the paper's Figure 6)".into());
    }
    // DCIL runs each variant; a baseline is one run per demonstration and seed.
    let mut kinds: Vec<(Method, Variant)> = Vec::new();
    for &m in &args.methods {
        if m == Method::Dcil {
            kinds.extend(args.variants.iter().map(|&v| (m, v)));
        } else if !kinds.contains(&(m, Variant::Full)) {
            kinds.push((m, Variant::Full));
        }
    }
    let n = (kinds.len() as u64)
        .saturating_mul(demos.len() as u64)
        .saturating_mul(seeds.len() as u64);
    if n > MAX_TASKS {
        return Err(format!(
            "{n} runs ({} demonstrations × {} seeds × {} variants and methods), at most {MAX_TASKS} in one sweep (about {:.1} GB just to plan them): split the grid with --demos and --seeds",
            demos.len(),
            seeds.len(),
            kinds.len(),
            n as f64 * 2048.0 / 1e9
        ));
    }
    // One job's memory, times the jobs that run at once, must fit.
    crate::job::check_memory(
        &base,
        crate::job::memory_available().map(|m| m / args.jobs.max(1)),
    )
    .map_err(|e| {
        if args.jobs > 1 {
            format!("{e} for each of the --jobs {} runs at once", args.jobs)
        } else {
            e
        }
    })?;
    let mut tasks = Vec::with_capacity(n as usize);
    for &(method, variant) in &kinds {
        for &demo in &demos {
            for &seed in &seeds {
                let mut st = base.clone();
                (st.ablation, st.env.demo_seed, st.seed, st.env.demo) =
                    (variant.ablation(), demo, seed, None);
                st.method = method;
                tasks.push(Task {
                    method,
                    variant,
                    demo,
                    seed,
                    settings: st.to_toml(),
                    config: st,
                });
            }
        }
    }
    Ok(Plan {
        base,
        baselines,
        tasks,
    })
}

/// The records of `OUT/records/` (one finished run per file; temporary files, which start with
/// a dot, are a task still writing or one that was killed, and are not records).
fn load_record_files(dir: &std::path::Path) -> Result<Vec<Run>, String> {
    let entries = match std::fs::read_dir(dir) {
        Ok(e) => e,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(Vec::new()),
        Err(e) => return Err(format!("{}: {e}", dir.display())),
    };
    let mut paths: Vec<PathBuf> = entries
        .filter_map(Result::ok)
        .map(|e| e.path())
        .filter(|p| {
            p.extension().is_some_and(|x| x == "json")
                && !p
                    .file_name()
                    .is_some_and(|n| n.to_string_lossy().starts_with('.'))
        })
        .collect();
    paths.sort();
    paths
        .iter()
        .map(|p| {
            let text = std::fs::read_to_string(p).map_err(|e| format!("{}: {e}", p.display()))?;
            serde_json::from_str(text.trim())
                .map_err(|e| format!("{}: not a run record: {e}", p.display()))
        })
        .collect()
}

/// Every record of the sweep's folder: `runs.jsonl` (local sweeps) and `records/` (array
/// tasks).
fn recorded(out: &std::path::Path) -> Result<Vec<Run>, String> {
    let mut runs = load_records(&out.join("runs.jsonl"))?;
    runs.extend(load_record_files(&out.join("records"))?);
    Ok(runs)
}

/// The latest record with the task's settings (seeds and variant included).
fn find<'a>(earlier: &'a [Run], task: &Task) -> Option<&'a Run> {
    earlier.iter().rev().find(|r| r.settings == task.settings)
}

/// Runs the sweep, prints the table, writes the files; or, with `--task`, `--slurm` or
/// `--collect`, one task of it, its job-array script, or its tables from the records so far.
pub fn run(args: &SweepArgs) -> Result<(), String> {
    let plan = plan(args)?;
    std::fs::create_dir_all(&args.out).map_err(|e| format!("{}: {e}", args.out.display()))?;
    // The tables are written at the end: a link under their names is refused now, not after
    // the runs.
    let figures = ["fig_ablation", "fig_zones", "fig6_baselines", "fig7_fetch"]
        .into_iter()
        .flat_map(|f| [format!("{f}.png"), format!("{f}.svg")]);
    for name in ["runs.csv", "summary.md", "curves.csv", "runs.jsonl"]
        .map(String::from)
        .into_iter()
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

/// The threads of each job's pool: `RAYON_NUM_THREADS` if set (0 lets rayon read it), else
/// the cores shared out between the jobs.
fn threads_per_job(jobs: u64) -> usize {
    if std::env::var_os("RAYON_NUM_THREADS").is_some() {
        return 0;
    }
    let cores = std::thread::available_parallelism().map_or(1, usize::from);
    (cores / usize::try_from(jobs).unwrap_or(usize::MAX)).max(1)
}

/// The folder of the checkpoints of unfinished runs, in a sweep's OUT.
const CHECKPOINTS: &str = "checkpoints";

/// Trains one task, saving its checkpoint into OUT/checkpoints/ (every `--checkpoint-every`
/// env steps and when stopped) and, with `reuse`, going on from the one there; None when it
/// was stopped on request, its checkpoint saved.
fn train(task: &Task, args: &SweepArgs, reuse: bool) -> Result<Option<Run>, String> {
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
        crate::slurm::write_atomic(&path, bytes)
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
fn remove_checkpoint(out: &std::path::Path, task: &Task) {
    let path = task.checkpoint_path(out);
    match std::fs::remove_file(&path) {
        Ok(()) => {}
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => {}
        Err(e) => tracing::warn!("{}: {e}", path.display()),
    }
}

/// `--task I`: the sweep's task I alone (an array task's job), its record written into
/// `OUT/records/` in one rename; a task already recorded is not run again.
fn run_task(args: &SweepArgs, plan: &Plan, i: usize) -> Result<(), String> {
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
    crate::slurm::write_atomic(&dir.join(task.record_file()), json.as_bytes())?;
    remove_checkpoint(&args.out, task);
    eprintln!("{}", run.line(false));
    Ok(())
}

/// `--slurm`: the job-array script of the tasks without a record (and `--submit`s it).
fn write_slurm(args: &SweepArgs, plan: &Plan) -> Result<(), String> {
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
    slurm::write_atomic(&config, plan.base.to_toml().as_bytes())?;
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
    slurm::write_atomic(&path, text.as_bytes())?;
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

/// Moves a record aside as `runs.jsonl.old`, or `runs.jsonl.old.N` with the first free N: an
/// earlier record kept so is never replaced. The name it now has.
fn set_aside(records: &std::path::Path) -> Result<std::path::PathBuf, String> {
    let base = records.with_extension("jsonl.old");
    for n in 0..10_000u32 {
        let to = if n == 0 {
            base.clone()
        } else {
            base.with_extension(format!("old.{n}"))
        };
        match crate::files::rename_new(records, &to) {
            Ok(()) => return Ok(to),
            Err(_) if std::fs::symlink_metadata(&to).is_ok() => {}
            Err(e) => return Err(e),
        }
    }
    Err(format!(
        "{}: 10,000 earlier records are kept beside it; move some away",
        records.display()
    ))
}

/// runs.csv, summary.md, curves.csv and the figures of `runs` (in task order).
fn finish(args: &SweepArgs, plan: &Plan, runs: Vec<Run>) -> Result<(), String> {
    let base = &plan.base;
    let baselines = plan.baselines;
    let mut csv = String::from(
        "variant,demo,seed,chain_success,env_steps_to_first_chain,wall_seconds_to_first_chain,env_steps,wall_seconds,env_steps_per_second,skills_reached,skills_total,max_zone,env_steps_to_first_strict_chain,int8_chain_success,int8_chain_strict,int8_skills_reached,int8_bytes\n",
    );
    for r in &runs {
        csv.push_str(&r.row());
    }
    // Never through a link: a link under one of these names is refused, not followed.
    let write =
        |name: &str, text: &str| crate::files::replace(&args.out.join(name), text.as_bytes());
    write("runs.csv", &csv)?;
    let dcil_runs: Vec<Run> = runs
        .iter()
        .filter(|r| r.summary.method == Method::Dcil)
        .cloned()
        .collect();
    let with_dcil = args.methods.contains(&Method::Dcil);
    let (mut table, mut json) = if with_dcil {
        summary_table(&args.variants, &dcil_runs, base.dcil.max_steps)
    } else {
        (String::new(), Vec::new())
    };
    if with_dcil {
        table.push_str(&int8_table(&args.variants, &dcil_runs));
    }
    let zones = crate::envs::of(base.env.name)?.zones();
    // Runs that place an object (Fetch's box) get the paper's Figure 7.
    let placing = dcil_runs.iter().any(|r| r.summary.box_placed.is_some());
    let mut curves = String::new();
    // Drawn in a private folder, then moved in: never through a link under a figure's name.
    let scratch = crate::files::Scratch::new(&args.out)?;
    let at = scratch.path();
    if with_dcil {
        // Fetch has no zones: its figures are the ablation's share and Figure 7.
        curves = figures(args, at, &dcil_runs, base.dcil.max_steps, zones)?;
        if placing {
            figure_7(at, &dcil_runs, base.dcil.max_steps)?;
        }
    }
    if baselines {
        let (t6, j6, c6) = figure_6(args, at, &runs, base.dcil.max_steps)?;
        if !table.is_empty() {
            table.push('\n');
        }
        table.push_str(&t6);
        json.extend(j6);
        curves.push_str(&c6);
    }
    write("summary.md", &table)?;
    write("curves.csv", &curves)?;
    // The sweep's folder is its own: its figures are replaced, a link under their names is not.
    scratch.publish(&args.out, &|_| true)?;
    if args.json {
        println!("{}", serde_json::Value::Array(json));
    } else {
        print!("{table}");
        println!(
            "(per-run rows: {}; figures: {})",
            args.out.join("runs.csv").display(),
            args.out
                .join(if baselines {
                    "fig6_baselines.png"
                } else if placing {
                    "fig7_fetch.png"
                } else {
                    "fig_ablation.png"
                })
                .display()
        );
    }
    Ok(())
}

fn of(runs: &[Run], v: Variant) -> Vec<&Run> {
    runs.iter().filter(|r| r.summary.variant == v).collect()
}

/// Full DCIL's runs (as "dcil" in Figure 6), or a baseline's.
fn of_method(runs: &[Run], m: Method) -> Vec<&Run> {
    runs.iter()
        .filter(|r| {
            r.summary.method == m && (m != Method::Dcil || r.summary.variant == Variant::Full)
        })
        .collect()
}

/// The env steps of Figure 6's table.
const FIG6_AT: [u64; 3] = [100_000, 500_000, 1_000_000];

/// The paper's Figure 6: every method's progress through the maze against env steps (mean ±
/// std over runs; DCIL, BC and PWIL: the highest zone from the start; Backplay: the zones
/// gained from the start it trains from), its table (progress at 1e5, 5e5, 1e6 env steps and
/// the runs that went from the demonstration's start to its end) and the curves as CSV.
fn figure_6(
    args: &SweepArgs,
    dir: &std::path::Path,
    runs: &[Run],
    max_steps: u64,
) -> Result<(String, Vec<serde_json::Value>, String), String> {
    const POINTS: u32 = 120;
    let (lo, hi) = (1e3f64, (max_steps as f64).max(1e4));
    let grid: Vec<u64> = (0..=POINTS)
        .map(|k| (lo * (hi / lo).powf(f64::from(k) / f64::from(POINTS))) as u64)
        .collect();
    let mut csv = String::from("method,env_steps,progress_mean,progress_std\n");
    let mut t = String::from(
        "| method | runs | progress at 1e5 | at 5e5 | at 1e6 (mean ± std) | runs from the start to the end (zone 23) | median env steps to it |\n|---|---|---|---|---|---|---|\n",
    );
    let mut json = Vec::new();
    let mut series = Vec::new();
    for (k, &m) in args.methods.iter().enumerate() {
        let r = of_method(runs, m);
        let at = |x: u64| mean_std(&r.iter().map(|run| run.at(x).1).collect::<Vec<_>>());
        let cells: Vec<String> = FIG6_AT
            .iter()
            .map(|&x| {
                if x > max_steps {
                    "—".to_string()
                } else {
                    let (zm, zs) = at(x);
                    format!("{zm:.1} ± {zs:.1}")
                }
            })
            .collect();
        let ends: Vec<String> = r
            .iter()
            .filter(|x| x.summary.env_steps_to_first_chain.is_some())
            .map(|x| format!("demo {} seed {}", x.demo, x.summary.seed))
            .collect();
        let steps = median(
            r.iter()
                .map(|x| {
                    x.summary
                        .env_steps_to_first_chain
                        .map_or(f64::INFINITY, |v| v as f64)
                })
                .collect(),
        );
        let _ = writeln!(
            t,
            "| {} | {} | {} | {} | {} | {} of {}{} | {} |",
            m.name(),
            r.len(),
            cells[0],
            cells[1],
            cells[2],
            ends.len(),
            r.len(),
            if ends.is_empty() || ends.len() == r.len() {
                String::new()
            } else {
                format!(" ({})", ends.join(", "))
            },
            if steps.is_finite() {
                format!("{steps:.0}")
            } else {
                format!("> {max_steps}")
            }
        );
        json.push(serde_json::json!({
            "method": m.name(),
            "runs": r.len(),
            "progress_at": FIG6_AT.iter().filter(|&&x| x <= max_steps).map(|&x| {
                let (zm, zs) = at(x);
                serde_json::json!({"env_steps": x, "mean": zm, "std": zs})
            }).collect::<Vec<_>>(),
            "reached_the_end": ends.len(),
        }));
        let (mut pts, mut band) = (Vec::new(), Vec::new());
        for &x in &grid {
            let (zm, zs) = at(x);
            let _ = writeln!(csv, "{},{x},{zm:.3},{zs:.3}", m.name());
            pts.push((x as f64, zm));
            band.push(zs);
        }
        series.push(Series {
            label: format!(
                "{} ({} runs){}",
                m.name(),
                r.len(),
                if m == Method::Backplay {
                    ": zones gained from its start"
                } else {
                    ""
                }
            ),
            points: pts,
            band: Some(band),
            color: k,
        });
    }
    plot::curve_figure(
        &dir.join("fig6_baselines"),
        &Curves {
            title: "Progress through the maze (mean ± std over runs)".into(),
            x_label: "env steps (log)".into(),
            y_label: "highest zone (of 23)".into(),
            y_max: 24.0,
            x_max: hi,
            log_x_from: Some(lo),
            series,
            stars: Vec::new(),
            smooth: 0,
        },
    )?;
    Ok((t, json, csv))
}

fn skills_pct(r: &Run) -> f64 {
    r.summary.skills_reached as f64 / r.summary.skills_total.max(1) as f64 * 100.0
}

/// The summary as a Markdown table and as JSON (one object per variant).
fn summary_table(
    variants: &[Variant],
    runs: &[Run],
    max_steps: u64,
) -> (String, Vec<serde_json::Value>) {
    let mut json = Vec::new();
    // Fetch has no zones: its column is the box in the target compartment at the end.
    let fetch = runs.iter().any(|r| r.summary.box_placed.is_some());
    let mut t = format!(
        "| variant | runs | full chains (strict: every goal, no timeout) | median env steps to first chain | median s to first chain | {} | skills chained (mean ± std) | env steps/s (median) | diverged runs (rolled back / stopped) | Welch vs full: skills chained (t, p) |\n|---|---|---|---|---|---|---|---|---|---|\n",
        if fetch {
            "box in the compartment at the end"
        } else {
            "max zone (mean ± std)"
        }
    );
    let full: Vec<f64> = of(runs, Variant::Full)
        .into_iter()
        .map(skills_pct)
        .collect();
    for &v in variants {
        let r = of(runs, v);
        let chains = r
            .iter()
            .filter(|s| s.summary.env_steps_to_first_chain.is_some())
            .count();
        let strict = r
            .iter()
            .filter(|s| matches!(s.summary.env_steps_to_first_strict_chain, Some(Some(_))))
            .count();
        let unknown = r
            .iter()
            .filter(|s| s.summary.env_steps_to_first_strict_chain.is_none())
            .count();
        let chains_cell = if unknown == 0 {
            format!("{chains} ({strict})")
        } else {
            format!("{chains} ({strict}; {unknown} runs recorded before the strict count)")
        };
        // Runs without a chain count as "more than the cap", so the median is over all runs.
        let steps = median(
            r.iter()
                .map(|s| {
                    s.summary
                        .env_steps_to_first_chain
                        .map_or(f64::INFINITY, |x| x as f64)
                })
                .collect(),
        );
        let secs = median(
            r.iter()
                .map(|s| {
                    s.summary
                        .wall_seconds_to_first_chain
                        .unwrap_or(f64::INFINITY)
                })
                .collect(),
        );
        let (zm, zs) = mean_std(
            &r.iter()
                .map(|s| f64::from(s.summary.max_zone))
                .collect::<Vec<_>>(),
        );
        let placed = r
            .iter()
            .filter(|s| s.summary.box_placed == Some(true))
            .count();
        let progress = if fetch {
            format!("{placed} of {}", r.len())
        } else {
            format!("{zm:.1} ± {zs:.1}")
        };
        let pct: Vec<f64> = r.iter().map(|s| skills_pct(s)).collect();
        let (km, ks) = mean_std(&pct);
        let rate = median(r.iter().map(|s| s.summary.env_steps_per_second).collect());
        let rolled = r.iter().filter(|s| s.summary.divergences > 0).count();
        let stopped = r.iter().filter(|s| s.summary.diverged).count();
        let w = (v != Variant::Full).then(|| welch(&pct, &full)).flatten();
        let welch_cell = match (v, w) {
            (Variant::Full, _) => "—".to_string(),
            (_, Some(w)) => format!("{:.2}, {:.3}", w.t, w.p),
            (_, None) => "needs ≥ 2 runs of each".into(),
        };
        let finite = |x: f64| x.is_finite().then_some(x);
        json.push(serde_json::json!({
            "variant": v.name(),
            "runs": r.len(),
            "full_chains": chains,
            "strict_chains": strict,
            "strict_unknown": unknown,
            "median_env_steps_to_first_chain": finite(steps),
            "median_seconds_to_first_chain": finite(secs),
            "max_zone_mean": zm,
            "max_zone_std": zs,
            "box_placed": fetch.then_some(placed),
            "skills_chained_pct_mean": km,
            "skills_chained_pct_std": ks,
            "env_steps_per_second_median": finite(rate),
            "diverged_runs": rolled,
            "diverged_runs_stopped": stopped,
            "welch_vs_full": w.map(|w| serde_json::json!({"t": finite(w.t), "dof": w.dof, "p": w.p})),
        }));
        let _ = writeln!(
            t,
            "| {} | {} | {} | {} | {} | {progress} | {km:.0}% ± {ks:.0}% | {rate:.0} | {rolled} / {stopped} | {welch_cell} |",
            v.name(),
            r.len(),
            chains_cell,
            if steps.is_finite() {
                format!("{steps:.0}")
            } else {
                format!("> {max_steps}")
            },
            if secs.is_finite() {
                format!("{secs:.1}")
            } else {
                "—".into()
            },
        );
    }
    (t, json)
}

/// The int8 policies beside the f32 ones, over the runs that have one (empty if none does).
fn int8_table(variants: &[Variant], runs: &[Run]) -> String {
    let mut t = String::new();
    for &v in variants {
        let r: Vec<&Run> = of(runs, v)
            .into_iter()
            .filter(|s| s.summary.int8.is_some())
            .collect();
        let q: Vec<&crate::job::Int8Summary> =
            r.iter().filter_map(|s| s.summary.int8.as_ref()).collect();
        if q.is_empty() {
            continue;
        }
        if t.is_empty() {
            t.push_str("\n| variant | runs with an int8 policy | f32 policy: final chain (strict) | int8 policy: final chain (strict) | int8 skills chained (mean) | blob bytes f32 → int8 (median) |\n|---|---|---|---|---|---|\n");
        }
        let f32_chains = r.iter().filter(|s| s.summary.chain_success).count();
        let f32_strict = r.iter().filter(|s| s.summary.chain_strict).count();
        let chains = q.iter().filter(|x| x.chain_success).count();
        let strict = q.iter().filter(|x| x.chain_strict).count();
        let (km, _) = mean_std(
            &r.iter()
                .zip(&q)
                .map(|(s, x)| {
                    100.0 * x.skills_reached as f64 / s.summary.skills_total.max(1) as f64
                })
                .collect::<Vec<_>>(),
        );
        let f32_bytes = median(q.iter().map(|x| x.f32_bytes as f64).collect());
        let bytes = median(q.iter().map(|x| x.bytes as f64).collect());
        let _ = writeln!(
            t,
            "| {} | {} | {f32_chains} ({f32_strict}) | {chains} ({strict}) | {km:.0}% | {f32_bytes:.0} → {bytes:.0} |",
            v.name(),
            q.len(),
        );
    }
    t
}

/// The sweep figures (the zone figure with `zones`) and their data as CSV.
fn figures(
    args: &SweepArgs,
    dir: &std::path::Path,
    runs: &[Run],
    max_steps: u64,
    zones_figure: bool,
) -> Result<String, String> {
    const POINTS: u64 = 100;
    const CHECKS: u64 = 10;
    let grid: Vec<u64> = (0..=POINTS).map(|k| k * max_steps / POINTS).collect();
    let mut csv = String::from("variant,env_steps,share_chained,zone_mean,zone_std\n");
    let (mut share, mut zones) = (Vec::new(), Vec::new());
    let mut stars = Vec::new();
    let full = of(runs, Variant::Full);
    for (k, &v) in args.variants.iter().enumerate() {
        let r = of(runs, v);
        let (mut sp, mut zp, mut zb) = (Vec::new(), Vec::new(), Vec::new());
        for &x in &grid {
            let at: Vec<(f64, f64)> = r.iter().map(|run| run.at(x)).collect();
            let (c, _) = mean_std(&at.iter().map(|a| a.0).collect::<Vec<_>>());
            let (zm, zs) = mean_std(&at.iter().map(|a| a.1).collect::<Vec<_>>());
            let _ = writeln!(csv, "{},{x},{c:.4},{zm:.3},{zs:.3}", v.name());
            sp.push((x as f64, c));
            zp.push((x as f64, zm));
            // The band is the standard error of the mean: four std bands overlap into one.
            zb.push(zs / (at.len().max(1) as f64).sqrt());
        }
        if v != Variant::Full && !full.is_empty() {
            for j in 1..=CHECKS {
                let x = j * max_steps / CHECKS;
                let a: Vec<f64> = r.iter().map(|run| run.at(x).0).collect();
                let b: Vec<f64> = full.iter().map(|run| run.at(x).0).collect();
                if welch(&a, &b).is_some_and(|w| w.p < 0.05) {
                    stars.push((x as f64, 1.02 + 0.03 * k as f64, k));
                }
            }
        }
        let label = format!("{} ({} runs)", v.name(), r.len());
        share.push(Series {
            label: label.clone(),
            points: sp,
            band: None,
            color: k,
        });
        zones.push(Series {
            label,
            points: zp,
            band: Some(zb),
            color: k,
        });
    }
    let n = runs.len();
    plot::curve_figure(
        &dir.join("fig_ablation"),
        &Curves {
            title: format!(
                "Share of runs that chained the whole demonstration ({n} runs; * Welch p < 0.05 vs full)"
            ),
            x_label: "env steps".into(),
            y_label: "share of runs chained".into(),
            y_max: 1.15,
            x_max: max_steps as f64,
            log_x_from: None,
            series: share,
            stars,
            smooth: 0,
        },
    )?;
    if !zones_figure {
        return Ok(csv);
    }
    plot::curve_figure(
        &dir.join("fig_zones"),
        &Curves {
            title: "Max zone reached by the chained policy (mean ± standard error over runs)"
                .into(),
            x_label: "env steps".into(),
            y_label: "max zone (of 23)".into(),
            y_max: 24.0,
            x_max: max_steps as f64,
            log_x_from: None,
            series: zones,
            stars: Vec::new(),
            smooth: 0,
        },
    )?;
    Ok(csv)
}

/// Go-Explore's robustification (Backplay) budget on Fetch, in env steps (frames): the
/// reference the paper's Figure 7 sets DCIL against.
pub const BACKPLAY_FETCH_STEPS: f64 = 7.5e8;

/// The paper's Figure 7: the share of Fetch runs that chained the whole task against env steps
/// on a log axis, with Backplay's budget beside it.
fn figure_7(dir: &std::path::Path, runs: &[Run], max_steps: u64) -> Result<(), String> {
    const POINTS: u32 = 120;
    let (lo, hi) = (1e3f64, 1e9f64);
    let grid: Vec<f64> = (0..=POINTS)
        .map(|k| lo * (hi / lo).powf(f64::from(k) / f64::from(POINTS)))
        .filter(|&x| x <= max_steps as f64)
        .collect();
    let full = of(runs, Variant::Full);
    let share: Vec<(f64, f64)> = grid
        .iter()
        .map(|&x| {
            let at: Vec<f64> = full.iter().map(|r| r.at(x as u64).0).collect();
            (x, mean_std(&at).0)
        })
        .collect();
    plot::curve_figure(
        &dir.join("fig7_fetch"),
        &Curves {
            title: format!(
                "Fetch: share of runs that chained every skill ({} runs)",
                full.len()
            ),
            x_label: "env steps (log)".into(),
            y_label: "share of runs chained".into(),
            y_max: 1.1,
            x_max: hi,
            log_x_from: Some(lo),
            series: vec![
                Series {
                    label: format!("DCIL (dcil, {} runs)", full.len()),
                    points: share,
                    band: None,
                    color: 0,
                },
                Series {
                    label:
                        "Backplay: Go-Explore's robustification budget (7.5e8), the paper's Fig. 7"
                            .into(),
                    points: vec![(BACKPLAY_FETCH_STEPS, 0.0), (BACKPLAY_FETCH_STEPS, 1.0)],
                    band: None,
                    color: 3,
                },
            ],
            stars: Vec::new(),
            smooth: 0,
        },
    )?;
    Ok(())
}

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
