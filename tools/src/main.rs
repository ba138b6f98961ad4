//! The `dcil` command line tool.

mod inspect;
mod job;
mod plot;
mod settings;
mod sweep;

use std::path::PathBuf;
use std::process::ExitCode;

use clap::{Parser, Subcommand};
use dcil_train::skills::SkillCut;
use indicatif::{ProgressBar, ProgressStyle};

use job::{DemoSource, Variant};
use settings::{Settings, TrainArgs};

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
        .with_writer(std::io::stderr)
        .with_target(false)
        .try_init();
}

#[derive(Debug, Subcommand)]
enum Command {
    /// Train on the Dubins maze, evaluate the chain, export the policy blob.
    Train {
        /// Training seed [default: 1].
        #[arg(long)]
        seed: Option<u64>,
        /// Seed of the RRT demonstration [default: 1].
        #[arg(long, conflicts_with = "demo")]
        demo_seed: Option<u64>,
        /// Read the demonstration from a CSV, JSON or NumPy .npy file (one (x, y, θ) state per
        /// row).
        #[arg(long)]
        demo: Option<PathBuf>,
        /// Run directory (policy.dcil, config.toml, metrics.csv, summary.json, demo.csv,
        /// maze and learning plots).
        /// [default: runs/latest, replaced by every run]
        #[arg(long)]
        out: Option<PathBuf>,
        /// Replace a non-empty run directory.
        #[arg(long)]
        force: bool,
        /// Ablation [default: full].
        #[arg(long, value_enum)]
        variant: Option<Variant>,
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
    /// Chain a blob's skills in the maze simulator and report.
    Eval {
        /// The blob.
        policy: PathBuf,
        /// Print JSON.
        #[arg(long)]
        json: bool,
    },
    /// Make an RRT demonstration, or check a demonstration file, and write it as CSV.
    Demo {
        /// RRT seed.
        #[arg(long, default_value_t = 1, conflicts_with = "check")]
        seed: u64,
        /// Check (and with --out, convert to CSV) this CSV, JSON or NumPy .npy file instead of
        /// generating one.
        #[arg(long)]
        check: Option<PathBuf>,
        /// Write the demonstration here (CSV); stdout when absent.
        #[arg(long)]
        out: Option<PathBuf>,
    },
    /// Print the training configuration as TOML: the defaults, or a config file resolved over
    /// them (a file to edit and pass to `train --config`).
    Config {
        /// Resolve this file over the defaults (and check it).
        #[arg(long, value_name = "FILE")]
        config: Option<PathBuf>,
    },
    /// Draw a run: the maze with the demonstration, the skill goals and the chained
    /// trajectory, and the learning curves (PNG and SVG).
    Plot(plot::PlotArgs),
    /// Print the tool version and the policy blob format version.
    Version,
}

/// A bar counting `unit`s (hidden when `quiet`).
fn progress_bar(total: u64, unit: &str, quiet: bool) -> ProgressBar {
    if quiet {
        return ProgressBar::hidden();
    }
    let bar = ProgressBar::new(total);
    bar.set_style(
        ProgressStyle::with_template(&format!(
            "{{elapsed_precise}} [{{bar:30}}] {{pos}}/{{len}} {unit}  {{msg}}"
        ))
        .unwrap_or_else(|_| ProgressStyle::default_bar())
        .progress_chars("=> "),
    );
    bar
}

fn demo(seed: u64, check: Option<PathBuf>, out: Option<PathBuf>) -> Result<(), String> {
    let src = check
        .clone()
        .map_or(DemoSource::Rrt(seed), DemoSource::File);
    let d = job::load_demo(&src)?;
    let cut = SkillCut {
        eps_dist: settings::DEFAULT_EPS_DIST,
        ..SkillCut::default()
    };
    let skills = dcil_train::skills::extract(&d, &dcil_core::GoalSpace::<3, 2>::prefix(), &cut)
        .map_err(|e| e.to_string())?;
    eprintln!(
        "{}: {} states, arc length {:.2}, {} skills at eps_dist {}",
        check
            .as_ref()
            .map_or(format!("rrt seed {seed}"), |p| p.display().to_string()),
        d.states.len(),
        d.arc_length_xy(),
        skills.len(),
        cut.eps_dist
    );
    match out {
        Some(p) => std::fs::write(&p, d.to_csv()).map_err(|e| format!("{}: {e}", p.display())),
        None if check.is_none() => {
            print!("{}", d.to_csv());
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
            seed,
            demo_seed,
            demo,
            out,
            force,
            variant,
            json,
            quiet,
            train,
        } => {
            let settings = train.resolve().map(|mut s| {
                if let Some(v) = seed {
                    s.seed = v;
                }
                if let Some(v) = demo_seed {
                    s.demo_seed = v;
                    s.demo = None;
                }
                if demo.is_some() {
                    s.demo = demo;
                }
                if let Some(v) = variant {
                    s.variant = v;
                }
                s
            });
            match settings.and_then(Settings::with_absolute_demo) {
                // `runs/latest` is the latest run by name: each run replaces it. An explicit
                // directory is only replaced with --force.
                Ok(s) => match out {
                    Some(out) => train_job(&s, &out, force, json, quiet),
                    None => train_job(&s, std::path::Path::new("runs/latest"), true, json, quiet),
                },
                Err(e) => Err(e),
            }
        }
        Command::Sweep(args) => sweep::run(&args),
        Command::Config { config } => {
            let s = match config {
                Some(p) => Settings::from_file(&p),
                None => Ok(Settings::default()),
            };
            s.map(|s| {
                print!(
                    "# dcil train settings (dcil {}); pass a copy with `dcil train --config FILE`\n{}",
                    env!("CARGO_PKG_VERSION"),
                    s.to_toml()
                );
            })
        }
        Command::Plot(args) => plot::run(&args),
        Command::Inspect { policy, json } => inspect::inspect(&policy, json),
        Command::Eval { policy, json } => inspect::eval(&policy, json),
        Command::Demo { seed, check, out } => demo(seed, check, out),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("dcil: {e}");
            ExitCode::FAILURE
        }
    }
}

/// `dcil train`: one job, its run directory, its report.
fn train_job(
    settings: &Settings,
    out: &std::path::Path,
    force: bool,
    json: bool,
    quiet: bool,
) -> Result<(), String> {
    job::check_out_dir(out, force)?;
    let job = settings.job();
    let variant = settings.variant;
    {
        let bar = progress_bar(settings.max_steps, "env steps", quiet || json);
        let outcome = job::run(&job, variant, |p, n| {
            bar.set_position(p.env_steps);
            bar.set_message(format!(
                "chain {}/{n} zone {} train success {:.2}",
                p.skills_reached, p.max_zone, p.train_success_rate
            ));
        });
        bar.finish_and_clear();
        outcome.and_then(|o| {
                job::write_run_dir(out, settings, &job, &o, force)?;
                let mut s = o.summary;
                s.out = Some(out.display().to_string());
                if !quiet || json {
                    eprintln!(
                        "{}: {} of {} skills chained, zone {}, {} env steps in {:.1} s ({:.0}/s), first chain at {}; wrote {}",
                        if s.chain_success { "chained" } else { "not chained" },
                        s.skills_reached,
                        s.skills_total,
                        s.max_zone,
                        s.env_steps,
                        s.wall_seconds,
                        s.env_steps_per_second,
                        s.env_steps_to_first_chain.map_or("none".into(), |v| format!("{v} env steps")),
                        out.join("policy.dcil").display()
                    );
                }
                if json {
                    println!("{}", serde_json::to_string(&s).map_err(|e| e.to_string())?);
                }
                Ok(())
            })
    }
}
