//! The `dcil` command line tool.

mod inspect;
mod job;
mod sweep;

use std::path::PathBuf;
use std::process::ExitCode;

use clap::{Parser, Subcommand};
use dcil_train::dcil::{Bonus, DcilConfig, Selection};
use dcil_train::skills::SkillCut;
use indicatif::{ProgressBar, ProgressStyle};

use job::{DemoSource, Job, Variant};

/// Divide & Conquer Imitation Learning: from one state-only demonstration to a policy blob
/// for a microcontroller.
#[derive(Debug, Parser)]
#[command(name = "dcil", version, about)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Debug, Clone, Copy, clap::ValueEnum)]
enum BonusArg {
    /// The paper: 1 + V'(s', g_{i+1}).
    Paper,
    /// The reference code (HEAD): r + 1 + tanh(V'(s') − V'(s_demo)).
    Bounded,
}

#[derive(Debug, Clone, Copy, clap::ValueEnum)]
enum EncodingArg {
    /// The goal as it is (the paper).
    Absolute,
    /// goal − p_G(state) (the default).
    Relative,
}

#[derive(Debug, Clone, Copy, clap::ValueEnum)]
enum SelectionArg {
    /// The paper: fitness-proportionate on the inverse success ratio.
    Inverse,
    /// The reference code in the maze: uniform.
    Uniform,
}

/// Settings shared by `train` and `sweep`.
#[derive(Debug, Clone, clap::Args)]
struct TrainArgs {
    /// Env steps at most.
    #[arg(long, default_value_t = 100_000)]
    max_steps: u64,
    /// Chaining bonus form.
    #[arg(long, value_enum, default_value_t = BonusArg::Paper)]
    bonus: BonusArg,
    /// Training skill selection.
    #[arg(long, value_enum, default_value_t = SelectionArg::Inverse)]
    selection: SelectionArg,
    /// Store skill timeouts as terminal (the reference's HEAD) instead of bootstrapping.
    #[arg(long)]
    terminal_timeouts: bool,
    /// Evaluate the chain every N env steps.
    #[arg(long, default_value_t = 100)]
    eval_every: u64,
    /// Keep training after the first full chain.
    #[arg(long)]
    no_early_stop: bool,
    /// Skill arc length ε_dist.
    #[arg(long, default_value_t = 1.0)]
    eps_dist: f32,
    /// Critic hidden widths, comma-separated.
    #[arg(long, value_delimiter = ',', default_value = "64,64")]
    critic_hidden: Vec<usize>,
    /// Fixed entropy coefficient α.
    #[arg(long, default_value_t = 0.01)]
    alpha: f32,
    /// Discount γ.
    #[arg(long, default_value_t = 0.99)]
    gamma: f32,
    /// How the goal enters the policy input.
    #[arg(long, value_enum, default_value_t = EncodingArg::Relative)]
    goal_encoding: EncodingArg,
    /// Learning rate of the actor and the critics.
    #[arg(long, default_value_t = 1e-3)]
    lr: f32,
    /// Fraction of each batch relabelled by HER.
    #[arg(long, default_value_t = 0.5)]
    her_fraction: f32,
}

#[derive(Debug, Subcommand)]
enum Command {
    /// Train on the Dubins maze, evaluate the chain, export the policy blob.
    Train {
        /// Training seed.
        #[arg(long, default_value_t = 1)]
        seed: u64,
        /// Seed of the RRT demonstration.
        #[arg(long, default_value_t = 1, conflicts_with = "demo")]
        demo_seed: u64,
        /// Read the demonstration from a CSV or JSON file (one (x, y, θ) state per row).
        #[arg(long)]
        demo: Option<PathBuf>,
        /// Run directory (policy.dcil, metrics.csv, summary.json, demo.csv, config.txt).
        #[arg(long, default_value = "runs/latest")]
        out: PathBuf,
        /// Replace a non-empty run directory.
        #[arg(long)]
        force: bool,
        /// Ablation.
        #[arg(long, value_enum, default_value_t = Variant::Full)]
        variant: Variant,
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
        /// Check this CSV or JSON file instead of generating one.
        #[arg(long)]
        check: Option<PathBuf>,
        /// Write the demonstration here (CSV); stdout when absent.
        #[arg(long)]
        out: Option<PathBuf>,
    },
    /// Print the default training configuration (every setting `train` uses).
    Config,
    /// Print the tool version and the policy blob format version.
    Version,
}

fn config(t: &TrainArgs, seed: u64, variant: Variant) -> (DcilConfig, SkillCut) {
    let mut cfg = DcilConfig {
        seed,
        max_steps: t.max_steps,
        eval_every: t.eval_every,
        stop_at_first_chain: !t.no_early_stop,
        selection: match t.selection {
            SelectionArg::Inverse => Selection::InverseSuccess { window: 20 },
            SelectionArg::Uniform => Selection::Uniform,
        },
        ..DcilConfig::default()
    };
    cfg.her.terminal_timeouts = t.terminal_timeouts;
    cfg.her.relabel_fraction = t.her_fraction;
    cfg.sac.critic_hidden.clone_from(&t.critic_hidden);
    cfg.sac.entropy = dcil_train::sac::EntropyCoef::Fixed(t.alpha);
    cfg.sac.gamma = t.gamma;
    cfg.goal_encoding = match t.goal_encoding {
        EncodingArg::Absolute => dcil_core::GoalEncoding::Absolute,
        EncodingArg::Relative => dcil_core::GoalEncoding::Relative,
    };
    cfg.sac.actor_lr = t.lr;
    cfg.sac.critic_lr = t.lr;
    let bonus = match t.bonus {
        BonusArg::Paper => Bonus::Paper,
        BonusArg::Bounded => Bonus::Bounded,
    };
    job::apply_variant(&mut cfg, variant, bonus);
    (
        cfg,
        SkillCut {
            eps_dist: t.eps_dist,
            ..SkillCut::default()
        },
    )
}

fn progress_bar(total: u64, quiet: bool) -> ProgressBar {
    if quiet {
        return ProgressBar::hidden();
    }
    let bar = ProgressBar::new(total);
    bar.set_style(
        ProgressStyle::with_template("{elapsed_precise} [{bar:30}] {pos}/{len} env steps  {msg}")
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
    let skills = dcil_train::skills::extract(
        &d,
        &dcil_core::GoalSpace::<3, 2>::prefix(),
        &SkillCut::default(),
    )
    .map_err(|e| e.to_string())?;
    eprintln!(
        "{}: {} states, arc length {:.2}, {} skills at eps_dist 1.0",
        check
            .as_ref()
            .map_or(format!("rrt seed {seed}"), |p| p.display().to_string()),
        d.states.len(),
        d.arc_length_xy(),
        skills.len()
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
            let (dcil, cut) = config(&train, seed, variant);
            let job = Job {
                demo: demo.map_or(DemoSource::Rrt(demo_seed), DemoSource::File),
                cut,
                dcil,
            };
            let bar = progress_bar(train.max_steps, quiet || json);
            let outcome = job::run(&job, variant, |p, n| {
                bar.set_position(p.env_steps);
                bar.set_message(format!(
                    "chain {}/{n} zone {} train success {:.2}",
                    p.skills_reached, p.max_zone, p.train_success_rate
                ));
            });
            bar.finish_and_clear();
            outcome.and_then(|o| {
                job::write_run_dir(&out, &job, &o, force)?;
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
        Command::Sweep(args) => sweep::run(&args),
        Command::Config => {
            let job = Job {
                demo: DemoSource::Rrt(1),
                cut: SkillCut::default(),
                dcil: DcilConfig {
                    seed: 1,
                    ..DcilConfig::default()
                },
            };
            println!("{job:#?}");
            Ok(())
        }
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
