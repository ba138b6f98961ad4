//! The `dcil` command line tool.
//!
//! Data flows one way: flags ([`args`]) → configuration ([`config_file`], dcil-train's
//! `TrainConfig`) → job ([`job`]) → outcome → run directory ([`rundir`]) and figures
//! ([`figures`] → [`plot`]); [`sweep`] runs many jobs, [`blob`] reads blobs, [`progress`]
//! draws the bars.

mod args;
mod blob;
mod config_file;
mod envs;
mod figures;
mod files;
mod job;
mod plot;
mod progress;
mod pushes;
mod quantize;
mod record;
mod rundir;
mod slurm;
mod sweep;

use std::path::PathBuf;
use std::process::ExitCode;
use std::sync::atomic::{AtomicBool, Ordering};

use clap::{Parser, Subcommand};
use dcil_train::config::TrainConfig;

use args::TrainArgs;

/// Divide & Conquer Imitation Learning: from one state-only demonstration to a policy blob
/// for a microcontroller.
#[derive(Debug, Parser)]
#[command(name = "dcil", version, about)]
struct Cli {
    /// Log more (-v: runs and files, -vv: every evaluation); `RUST_LOG` overrides.
    #[arg(short, long, global = true, action = clap::ArgAction::Count)]
    verbose: u8,
    #[command(subcommand)]
    command: Command,
}

/// Logs go to stderr through tracing: warnings by default, more with -v, or as `RUST_LOG` says.
fn init_logs(verbose: u8) {
    let level = match verbose {
        0 => "warn",
        1 => "info",
        _ => "debug",
    };
    let filter = tracing_subscriber::EnvFilter::try_from_default_env()
        .unwrap_or_else(|_| tracing_subscriber::EnvFilter::new(level));
    let _ = tracing_subscriber::fmt()
        .with_env_filter(filter)
        .with_ansi(std::io::IsTerminal::is_terminal(&std::io::stderr()))
        .with_writer(std::io::stderr)
        .with_target(false)
        .try_init();
}

#[derive(Debug, Subcommand)]
enum Command {
    /// Train on the Dubins maze, evaluate the chain, export the policy blob.
    Train {
        /// Run directory (policy.dcil, config.toml, metrics.csv, summary.json, demo.csv,
        /// maze and learning plots).
        /// [default: runs/latest, replaced by every run]
        #[arg(long)]
        out: Option<PathBuf>,
        /// Replace a run directory (only one that dcil wrote), and start over a stopped run.
        #[arg(long)]
        force: bool,
        /// Go on with the stopped run into --out (killed, or stopped by Ctrl-C) from its last
        /// checkpoint, with its settings; the result is the run that was never stopped.
        #[arg(long, conflicts_with = "force")]
        resume: bool,
        /// Save a checkpoint every N env steps (0: only on Ctrl-C).
        #[arg(long, value_name = "N", default_value_t = 10_000)]
        checkpoint_every: u64,
        /// Print a JSON summary as the last line of stdout.
        #[arg(long)]
        json: bool,
        /// No progress display.
        #[arg(long)]
        quiet: bool,
        #[command(flatten)]
        train: TrainArgs,
    },
    /// Seeds × demonstrations × variants, one run after the other; prints a summary table.
    Sweep(sweep::SweepArgs),
    /// Show a policy blob: header, sizes, normaliser, skills, provenance, CRC and golden
    /// check. Exits non-zero unless the blob is valid.
    Inspect {
        /// The blob.
        policy: PathBuf,
        /// Print JSON.
        #[arg(long)]
        json: bool,
    },
    /// Chain a blob's skills in its environment's simulator and report: once exactly, or
    /// --runs times under a noise model (any of --action-noise, --goal-noise, --state-noise,
    /// --delay, --start-noise; docs/robustness.md), or pushed (the maze).
    Eval {
        /// The blob.
        policy: PathBuf,
        /// Print JSON.
        #[arg(long)]
        json: bool,
        /// Push the car this many times per run (random displacements and heading changes at
        /// random ticks) and compare the forward-only chain with chain recovery on the same
        /// pushes, over --runs runs.
        #[arg(long, value_parser = clap::value_parser!(u32).range(1..=100), allow_negative_numbers = true)]
        pushes: Option<u32>,
        /// The noise model.
        #[command(flatten)]
        noise: args::NoiseArgs,
        /// With --pushes or a noise: runs.
        #[arg(long, default_value_t = 200, value_parser = clap::value_parser!(u64).range(1..=1_000_000), allow_negative_numbers = true)]
        runs: u64,
        /// With --pushes or a noise: seed of the first run (run r uses seed + r).
        #[arg(long, default_value_t = 1, allow_negative_numbers = true)]
        push_seed: u64,
        /// With --pushes: largest displacement of a push.
        #[arg(long, default_value_t = 0.4, allow_negative_numbers = true)]
        push_radius: f32,
        /// With --pushes: largest heading change of a push (radians).
        #[arg(long, default_value_t = 1.0, allow_negative_numbers = true)]
        push_turn: f32,
        /// Recovery: how far from the running skill's path the car may be (goal-space units).
        #[arg(long, default_value_t = dcil_runtime::DEFAULT_RECOVERY.track_radius, allow_negative_numbers = true)]
        track_radius: f32,
        /// Recovery: ticks in a row off the path before a re-entry.
        #[arg(long, default_value_t = dcil_runtime::DEFAULT_RECOVERY.hold, allow_negative_numbers = true)]
        hold: u32,
        /// Recovery: re-entries at most per run.
        #[arg(long, default_value_t = dcil_runtime::DEFAULT_RECOVERY.max_reentries, allow_negative_numbers = true)]
        max_reentries: u16,
        /// Recovery: the farthest the car moves in a tick (the maze: 0.2); above 0, a re-entry
        /// waits until the running goal is out of reach in its budget, so recovery never
        /// changes a run the forward chain takes through every goal; 0: it does not wait.
        #[arg(long, default_value_t = dcil_runtime::DEFAULT_RECOVERY.max_step, allow_negative_numbers = true)]
        max_step: f32,
        /// Recovery: re-enter at the nearest skill's path even where the car is on no skill's
        /// path (the rule until 2026-12-21, which loses unpushed runs on some policies); by
        /// default a re-entry needs the car within --track-radius of the new skill's path.
        #[arg(long)]
        anywhere: bool,
    },
    /// Quantise a run's f32 policy to int8, calibrated on the states of its own chained run
    /// (a finished run already holds policy-int8.dcil, calibrated as its
    /// `dcil.int8_calibration` says: on its replay states, or on its chain as here), and chain
    /// both.
    Quantize {
        /// The run directory (policy.dcil; demo.json for a Fetch run).
        run: PathBuf,
        /// Write the int8 blob here (default RUN/policy-int8-chain.dcil); never replaced.
        #[arg(long)]
        out: Option<PathBuf>,
        /// Print JSON.
        #[arg(long)]
        json: bool,
    },
    /// Make a demonstration (the environment's own generator: the maze's RRT, the scripted
    /// experts of Fetch and the quadrotor), or check a demonstration file; write it as the environment's demonstration file (CSV for the maze
    /// and the quadrotor, dcil-fetch-demo JSON for Fetch).
    Demo {
        /// The environment by name.
        #[arg(long, default_value = "maze")]
        env: dcil_train::config::EnvName,
        /// The generator's seed (the maze's RRT, the experts' variations).
        #[arg(long, default_value_t = 1, conflicts_with = "check")]
        seed: u64,
        /// Check (and with --out, convert to CSV) this CSV, JSON or NumPy .npy file instead of
        /// generating one.
        #[arg(long)]
        check: Option<PathBuf>,
        /// Write the demonstration here (a new file: an existing one is never replaced); stdout
        /// when absent.
        #[arg(long)]
        out: Option<PathBuf>,
    },
    /// Print the training configuration as TOML: an environment's defaults, or a config file
    /// resolved over them (a file to edit and pass to `train --config`).
    Config {
        /// Resolve this file over the defaults (and check it).
        #[arg(long, value_name = "FILE")]
        config: Option<PathBuf>,
        /// Whose defaults: maze or fetch.
        #[arg(long)]
        env: Option<dcil_train::config::EnvName>,
    },
    /// Draw a run: the maze with the demonstration, the skill goals and the chained
    /// trajectory, and the learning curves (PNG and SVG).
    Plot(figures::PlotArgs),
    /// Print the tool version and the policy blob format version.
    Version,
}

/// `dcil eval POLICY --pushes K`: the pushed runs' table.
fn push_eval(
    path: &std::path::Path,
    json: bool,
    plan: &pushes::PushPlan,
    recovery: dcil_core::Recovery,
) -> Result<(), String> {
    if !(plan.radius.is_finite() && plan.radius >= 0.0 && plan.turn.is_finite() && plan.turn >= 0.0)
    {
        return Err("--push-radius and --push-turn must be finite and at least 0".into());
    }
    if !(recovery.track_radius.is_finite() && recovery.track_radius > 0.0) {
        return Err("--track-radius must be finite and above 0".into());
    }
    if !(recovery.max_step.is_finite() && recovery.max_step >= 0.0) {
        return Err("--max-step must be finite and at least 0".into());
    }
    let bytes = std::fs::read(path).map_err(|e| format!("{}: {e}", path.display()))?;
    blob::maze_only(&bytes).map_err(|e| format!("{}: {e}", path.display()))?;
    let (plain, with) =
        pushes::compare(&bytes, plan, recovery).map_err(|e| format!("{}: {e}", path.display()))?;
    let row = |t: &pushes::Tally| {
        serde_json::json!({
            "runs": plan.runs, "chain_done": t.done, "at_end": t.at_end,
            "reentries": t.reentries, "pushes_applied": t.pushes, "stuck": t.stuck,
            "no_escape": t.doomed,
        })
    };
    if json {
        println!(
            "{}",
            serde_json::json!({
                "pushes_per_run": plan.pushes, "push_seed": plan.seed,
                "push_radius": plan.radius, "push_turn": plan.turn,
                "recovery": {"track_radius": recovery.track_radius, "hold": recovery.hold,
                             "max_reentries": recovery.max_reentries, "max_step": recovery.max_step,
                             "anywhere": recovery.anywhere},
                "forward_only": row(&plain), "with_recovery": row(&with),
            })
        );
        return Ok(());
    }
    let pct = |n: u64| 100.0 * n as f64 / plan.runs as f64;
    println!(
        "{} runs, {} pushes each (up to {} away, up to ±{} rad; {} applied), seeds {}..{}",
        plan.runs,
        plan.pushes,
        plan.radius,
        plan.turn,
        plain.pushes,
        plan.seed,
        plan.seed.saturating_add(plan.runs - 1)
    );
    println!(
        "| chain | reached the last goal | car in zone 23 at the end | ended against a wall | a push left no escape | re-entries |"
    );
    println!("|---|---|---|---|---|---|");
    for (name, t) in [
        ("forward only (the paper)".to_string(), plain),
        (
            format!(
                "with recovery (radius {}, hold {}, at most {}, {}{})",
                recovery.track_radius,
                recovery.hold,
                recovery.max_reentries,
                if recovery.anywhere {
                    "anywhere"
                } else {
                    "onto a path"
                },
                if recovery.max_step > 0.0 {
                    format!(
                        ", waiting for the goal out of reach at {} a tick",
                        recovery.max_step
                    )
                } else {
                    String::new()
                }
            ),
            with,
        ),
    ] {
        println!(
            "| {name} | {} ({:.1} %) | {} ({:.1} %) | {} | {} | {} |",
            t.done,
            pct(t.done),
            t.at_end,
            pct(t.at_end),
            t.stuck,
            t.doomed,
            t.reentries
        );
    }
    Ok(())
}

fn demo(
    env: dcil_train::config::EnvName,
    seed: u64,
    check: Option<PathBuf>,
    out: Option<PathBuf>,
) -> Result<(), String> {
    let mut c = args::defaults_for(&env)?;
    (c.env.demo_seed, c.env.demo) = (seed, check.clone());
    let prepared = job::prepare(&c)?;
    let name = check
        .as_ref()
        .map_or(format!("seed {seed}"), |p| p.display().to_string());
    let (text, line) = prepared.demo_file(&c, &name);
    eprintln!("{line}");
    match out {
        Some(p) => files::write_new(&p, text.as_bytes()),
        None if check.is_none() => {
            print!("{text}");
            Ok(())
        }
        None => Ok(()),
    }
}

/// A closed pipe (`dcil eval … | head`) ends the tool quietly, as other Unix tools do; any
/// other panic is a bug and is reported in one line, without a backtrace.
fn install_panic_hook() {
    std::panic::set_hook(Box::new(|info| {
        let msg = info
            .payload()
            .downcast_ref::<String>()
            .map(String::as_str)
            .or_else(|| info.payload().downcast_ref::<&str>().copied())
            .unwrap_or("panic");
        if msg.contains("Broken pipe") {
            std::process::exit(141);
        }
        eprintln!("dcil: internal error: {msg} (please report it)");
        std::process::exit(101);
    }));
}

fn main() -> ExitCode {
    install_panic_hook();
    let cli = Cli::parse();
    init_logs(cli.verbose);
    let result = match cli.command {
        Command::Version => {
            println!(
                "dcil {} (policy blob format {}, code {})",
                env!("CARGO_PKG_VERSION"),
                dcil_core::format::FORMAT_VERSION,
                dcil_train::export::CODE_REV
            );
            Ok(())
        }
        Command::Train {
            out,
            force,
            resume,
            checkpoint_every,
            json,
            quiet,
            train,
        } => {
            // `runs/latest` (`runs/latest-fetch` for Fetch) is the latest run by name: each
            // run replaces it. An explicit directory is only replaced with --force.
            let config = if resume && !train.any_set() {
                None
            } else {
                match train.resolve() {
                    Ok(c) => Some(c),
                    Err(e) => return fail(&e),
                }
            };
            let (out, force) = match out {
                Some(o) => (o, force),
                None => (default_out(config.as_ref()), !resume),
            };
            let how = TrainRun {
                out: &out,
                force,
                checkpoint_every,
                json,
                quiet,
            };
            if resume {
                resume_job(config.as_ref(), &how)
            } else {
                config.map_or_else(|| Err("no settings".into()), |c| train_job(&c, &how))
            }
        }
        Command::Sweep(args) => sweep::run(&args),
        Command::Config { config, env } => {
            let args = TrainArgs {
                config,
                env,
                ..TrainArgs::default()
            };
            args.resolve().map(|c| {
                print!(
                    "# dcil train settings (dcil {}); pass a copy with `dcil train --config FILE`\n{}",
                    env!("CARGO_PKG_VERSION"),
                    c.to_toml_full()
                );
            })
        }
        Command::Plot(args) => figures::run(&args),
        Command::Inspect { policy, json } => blob::inspect(&policy, json),
        Command::Quantize { run, out, json } => quantize::run(&run, out, json),
        Command::Eval {
            policy,
            json,
            noise,
            runs,
            push_seed,
            ..
        } if noise.given() => blob::noisy_eval(
            &policy,
            noise.noise(runs, push_seed),
            noise.norm_floor.unwrap_or(0.0),
            json,
        ),
        Command::Eval {
            policy,
            json,
            pushes: None,
            ..
        } => blob::eval(&policy, json),
        Command::Eval {
            policy,
            json,
            pushes: Some(k),
            runs,
            push_seed,
            push_radius,
            push_turn,
            track_radius,
            hold,
            max_reentries,
            max_step,
            anywhere,
            ..
        } => push_eval(
            &policy,
            json,
            &pushes::PushPlan {
                runs,
                pushes: k,
                seed: push_seed,
                radius: push_radius,
                turn: push_turn,
            },
            dcil_core::Recovery {
                track_radius,
                hold,
                max_reentries,
                max_step,
                anywhere,
            },
        ),
        Command::Demo {
            env,
            seed,
            check,
            out,
        } => demo(env, seed, check, out),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => fail(&e),
    }
}

/// Reports `e` on stderr (one line, a very long one cut) and fails.
fn fail(e: &str) -> ExitCode {
    eprintln!("dcil: {}", short(e));
    ExitCode::FAILURE
}

/// `text` cut to a readable length: an error may quote a user's file (a 10 MB CSV header).
fn short(text: &str) -> std::borrow::Cow<'_, str> {
    const MAX: usize = 2_000;
    if text.len() <= MAX {
        return text.into();
    }
    let mut end = MAX;
    while !text.is_char_boundary(end) {
        end -= 1;
    }
    format!(
        "{}… ({} more bytes not shown)",
        &text[..end],
        text.len() - end
    )
    .into()
}

/// The default run directory: `runs/latest`, or the environment's own (`runs/latest-fetch`, so
/// that one task's latest run does not replace the other's).
fn default_out(config: Option<&TrainConfig>) -> PathBuf {
    let maze = dcil_train::config::EnvName::MAZE;
    let env = config.map_or(&maze, |c| &c.env.name);
    PathBuf::from(envs::of(env).map_or("runs/latest", |e| e.default_out()))
}

/// Where and how `dcil train` runs.
#[derive(Debug)]
struct TrainRun<'a> {
    out: &'a std::path::Path,
    force: bool,
    checkpoint_every: u64,
    json: bool,
    quiet: bool,
}

/// Set by Ctrl-C (SIGINT) or SIGTERM: the run (every run of a sweep) stops at its next
/// evaluation with a checkpoint.
pub(crate) static STOP: AtomicBool = AtomicBool::new(false);

/// Lets Ctrl-C and SIGTERM set [`STOP`] (once per process; a second call changes nothing).
pub(crate) fn stop_on_signal() {
    let _ = ctrlc::set_handler(|| STOP.store(true, Ordering::SeqCst));
}

/// `dcil train`: one job, its run directory, its report.
fn train_job(config: &TrainConfig, how: &TrainRun<'_>) -> Result<(), String> {
    // Everything that can be checked before the first env step is: the output place, the
    // demonstration, the skills, the memory the run needs; the partial directory is made now,
    // so an unwritable place fails here.
    let target = rundir::check_out(how.out, how.force)?;
    let prepared = job::prepare(config)?;
    let dir = rundir::RunDir::create(target, config, prepared.digest())?;
    drive(config, prepared, dir, None, how)
}

/// `dcil train --resume`, bare or with the run's own command line (`given`: its settings,
/// which must be the stopped run's).
fn resume_job(given: Option<&TrainConfig>, how: &TrainRun<'_>) -> Result<(), String> {
    let (dir, config, bytes) = match rundir::RunDir::resume(how.out)? {
        rundir::Resumed::Finished(dir) => {
            let out = dir.finish()?;
            eprintln!(
                "the stopped run had written every file: {} is in place",
                out.display()
            );
            return Ok(());
        }
        rundir::Resumed::Train(dir, config, bytes) => (dir, *config, bytes),
    };
    if let Some(g) = given {
        let differ = config_file::differences(&config, g);
        if !differ.is_empty() {
            return Err(format!(
                "--resume: the stopped run in {} was started with other settings ({}); give its own command line, or none (dcil train --out {} --resume)",
                dir.partial().display(),
                differ.join(", "),
                how.out.display()
            ));
        }
    }
    let prepared = job::prepare(&config)?;
    dir.check_digest(prepared.digest(), &job::demo_name(&config))?;
    if !how.quiet {
        eprintln!("resuming the run in {}", dir.partial().display());
    }
    let partial = dir.partial().to_path_buf();
    drive(&config, prepared, dir, Some(bytes), how).map_err(|e| {
        if e.starts_with("--resume:") {
            format!(
                "{e}; the stopped run is kept in {} (--force starts over, removing it)",
                partial.display()
            )
        } else {
            e
        }
    })
}

/// Trains into `dir` (from a checkpoint, when given) and reports.
fn drive(
    config: &TrainConfig,
    prepared: job::Prepared,
    mut dir: rundir::RunDir,
    resume: Option<Vec<u8>>,
    how: &TrainRun<'_>,
) -> Result<(), String> {
    stop_on_signal();
    let bar = progress::Progress::new(config.dcil.max_steps, "env steps", how.quiet || how.json);
    let partial = dir.partial().to_path_buf();
    let mut metrics_error = None;
    let mut on_eval = |p: &dcil_train::dcil::EvalPoint, n: usize| {
        bar.update(p.env_steps, || {
            format!(
                "chain {}/{n} zone {} train success {:.2}",
                p.skills_reached, p.max_zone, p.train_success_rate
            )
        });
        if metrics_error.is_none()
            && let Err(e) = dir.append_eval(p, n)
        {
            eprintln!("dcil: warning: metrics.csv: {e}");
            metrics_error = Some(e);
        }
        Ok(())
    };
    let mut save = |bytes: &[u8]| {
        rundir::save_checkpoint(&partial, bytes).map_err(|e| {
            format!(
                "--out {}: the checkpoint was not saved ({e}); the run so far is kept in {} (dcil train --out {} --resume goes on from its last checkpoint)",
                how.out.display(),
                partial.display(),
                how.out.display()
            )
        })
    };
    let ended = job::run_with(
        config,
        prepared,
        job::Control {
            checkpoint_every: how.checkpoint_every,
            resume,
            stop: &STOP,
            on_eval: &mut on_eval,
            save: &mut save,
        },
    );
    let o = match ended {
        Err(e) => {
            bar.finish();
            return Err(e);
        }
        Ok(job::Ended::Done(o)) => o,
        Ok(job::Ended::Stopped(at)) => {
            bar.finish();
            eprintln!(
                "dcil: stopped at {at} env steps; the run is saved in {} (dcil train --out {} --resume goes on)",
                partial.display(),
                how.out.display()
            );
            std::process::exit(130);
        }
    };
    bar.phase("writing the run: the blobs, the figures and the animation");
    let committed = dir.commit(&o, &STOP);
    bar.finish();
    let out = committed.map_err(|e| {
        if e.contains("written by another run") {
            format!("--out {}: {e}", how.out.display())
        } else {
            format!(
                "--out {}: {e}; the run is kept in {} (dcil train --out {} --resume puts it in place)",
                how.out.display(),
                partial.display(),
                how.out.display()
            )
        }
    })?;
    if STOP.load(Ordering::SeqCst) {
        eprintln!(
            "dcil: stopped after training; {} is in place without its figures",
            out.display()
        );
        std::process::exit(130);
    }
    let mut s = o.summary;
    s.out = Some(out.display().to_string());
    eprintln!(
        "{}: {} of {} skills chained, zone {}, {} env steps in {:.1} s ({:.0}/s), first chain at {}{}; wrote {}",
        if s.chain_success {
            "chained"
        } else {
            "not chained"
        },
        s.skills_reached,
        s.skills_total,
        s.max_zone,
        s.env_steps,
        s.wall_seconds,
        s.env_steps_per_second,
        s.env_steps_to_first_chain
            .map_or("none".into(), |v| format!("{v} env steps")),
        match (s.divergences, s.diverged) {
            (0, _) => String::new(),
            (d, false) => format!(", {d} diverged updates rolled back"),
            (d, true) => format!(", stopped after {d} diverged updates"),
        } + &match &s.int8 {
            Some(q) if q.skills_reached < s.skills_reached => format!(
                ", its int8 form only {} of {} skills",
                q.skills_reached, s.skills_total
            ),
            _ => String::new(),
        } + &s.robustness.as_ref().map_or(String::new(), |r| {
            let task = |t: Option<u64>| t.map_or(String::new(), |t| format!(", {t} do the task"));
            format!(
                "; under noise ({}) {} of {} runs chain strictly{}{}",
                r.noise,
                r.f32_strict,
                r.runs,
                task(r.f32_task),
                r.int8_strict.map_or(String::new(), |q| format!(
                    " (int8: {q}{})",
                    task(r.int8_task)
                ))
            )
        }),
        if s.method == dcil_train::baselines::Method::Dcil {
            out.join("policy.dcil")
        } else {
            out.clone()
        }
        .display()
    );
    if how.json {
        println!("{}", serde_json::to_string(&s).map_err(|e| e.to_string())?);
    }
    Ok(())
}
