//! The training flags: partial overrides of the one training configuration
//! ([`TrainConfig`]), as ripgrep's low-level arguments are of its high-level ones. Every key of
//! the configuration that a user sets often has a flag; each flag is one line below, naming
//! the key it sets. A few high-level flags (`--variant`, `--alpha`, `--lr`, `--demo`) set
//! several keys or a key's variant.
//!
//! An invalid value is reported in the words the user typed: `--gamma 1.5: must be in (0, 1)`
//! for a flag, `my.toml: `sac.gamma` = 1.5: …` for a file.

use std::path::{Path, PathBuf};

use dcil_train::config::{ConfigError, EnvName, TrainConfig, Variant};
use dcil_train::sac::EntropyCoef;

use crate::config_file;

/// Declares the low-level flags: `flag: type => key.path;`, each with its help text.
macro_rules! overrides {
    ($( $(#[$attr:meta])* $flag:ident : $ty:ty => $($key:ident).+ ; )*) => {
        /// Flags that override the config file (absent flags leave it alone).
        #[derive(Debug, Clone, Default, clap::Args)]
        pub struct TrainArgs {
            /// A TOML config file (`dcil config` prints every key with its default).
            #[arg(long, value_name = "FILE")]
            pub config: Option<PathBuf>,
            /// The environment by name (default maze; a name this build lacks is refused, naming
            /// those it has; fetch needs a build with `--features fetch`); its own settings are
            /// the defaults the file and the flags override [key: env.name].
            #[arg(long)]
            pub env: Option<dcil_train::config::EnvName>,
            /// Training seed [key: seed].
            #[arg(long)]
            pub seed: Option<u64>,
            /// Seed of the RRT demonstration [key: env.demo_seed].
            #[arg(long, conflicts_with = "demo")]
            pub demo_seed: Option<u64>,
            /// A demonstration file (CSV, JSON or NumPy .npy, one (x, y, θ) state per row)
            /// [key: env.demo].
            #[arg(long)]
            pub demo: Option<PathBuf>,
            /// The environment's goal space by name, where it has more than one (Fetch: gripper,
            /// the paper's gripper position and grasp flag, or fingers, both fingers' positions
            /// and the grasp flag) [key: env.goal].
            #[arg(long)]
            pub goal: Option<String>,
            /// The ablation: full, no-overshoot, no-bonus or neither [keys: ablation.*].
            #[arg(long)]
            pub variant: Option<Variant>,
            /// Fixed entropy coefficient α [key: sac.entropy = { fixed = α }].
            #[arg(long, allow_hyphen_values = true)]
            pub alpha: Option<f32>,
            /// Learning rate of the actor and the critics [keys: sac.actor_lr, sac.critic_lr].
            #[arg(long, allow_hyphen_values = true)]
            pub lr: Option<f32>,
            $(
                $(#[$attr])*
                #[arg(long, allow_hyphen_values = true)]
                pub $flag: Option<$ty>,
            )*
        }

        impl TrainArgs {
            /// Whether any flag (or a config file) is given.
            pub fn any_set(&self) -> bool {
                self.config.is_some()
                    || self.env.is_some()
                    || self.seed.is_some()
                    || self.demo_seed.is_some()
                    || self.demo.is_some()
                    || self.goal.is_some()
                    || self.variant.is_some()
                    || self.alpha.is_some()
                    || self.lr.is_some()
                    $(|| self.$flag.is_some())*
            }

            /// Sets the keys these flags name; returns `(key, flag)` for each one set.
            fn apply(&self, c: &mut TrainConfig) -> Vec<(&'static str, String)> {
                let mut set = Vec::new();
                $(
                    if let Some(v) = &self.$flag {
                        c.$($key).+ = v.clone();
                        set.push((stringify!($($key).+), flag(stringify!($flag), v)));
                    }
                )*
                set
            }
        }
    };
}

/// `--name VALUE` as the user would write it: a whole float without `.0`, a list with commas.
fn flag(name: &str, value: &impl std::fmt::Debug) -> String {
    let v = format!("{value:?}")
        .replace(['"', '[', ']'], "")
        .replace(", ", ",");
    let v = match v.strip_suffix(".0") {
        Some(whole) if v.parse::<f64>().is_ok() => whole.to_owned(),
        _ => v,
    };
    format!("--{} {v}", name.replace('_', "-"))
}

overrides! {
    /// What is trained: dcil, or a baseline of the paper's Figure 6: bc, backplay, pwil
    /// (the maze) [key: method].
    method: dcil_train::baselines::Method => method;
    /// The maze's RRT: least distance of every demonstration state from the walls
    /// [key: env.demo_clearance].
    demo_clearance: f32 => env.demo_clearance;
    /// The maze: std of the noise added to the demonstration's positions [key: env.demo_jitter].
    demo_jitter: f32 => env.demo_jitter;
    /// The maze: neighbours on each side every demonstration state is averaged with
    /// [key: env.demo_smooth].
    demo_smooth: u32 => env.demo_smooth;
    /// Env steps at most [key: dcil.max_steps].
    max_steps: u64 => dcil.max_steps;
    /// Evaluate the chain every N env steps [key: dcil.eval_every].
    eval_every: u64 => dcil.eval_every;
    /// Stop at the first full chain [key: dcil.early_stop].
    #[arg(value_name = "BOOL")]
    early_stop: bool => dcil.early_stop;
    /// Go on past a full chain that reached a goal after a timeout to the first strict one
    /// (every goal, none after a timeout), recording both [key: dcil.strict_stop].
    #[arg(value_name = "BOOL")]
    strict_stop: bool => dcil.strict_stop;
    /// Run each round of updates on its own thread beside the next env step, which acts with
    /// the actor before that round (two cores; a different, as deterministic run)
    /// [key: dcil.overlap_updates].
    #[arg(value_name = "BOOL")]
    overlap_updates: bool => dcil.overlap_updates;
    /// Skill arc length ε_dist; the paper's is 1.0 [key: skills.eps_dist].
    eps_dist: f32 => skills.eps_dist;
    /// Also end a skill where the demonstration's heading has turned this far (radians),
    /// cutting hairpins finer; off (inf) by default [key: skills.eps_turn].
    eps_turn: f32 => skills.eps_turn;
    /// Where a skill's piece ends along the arc: at-length (at ε_dist, the paper) or one-past
    /// (one state past the first beyond ε_dist, the reference code: 1.1–1.2 of arc at 1.0)
    /// [key: skills.arc_end].
    arc_end: dcil_train::skills::ArcEnd => skills.arc_end;
    /// Budget slack β [key: skills.beta].
    beta: f32 => skills.beta;
    /// Success radius of every skill [key: skills.eps_success].
    eps_success: f32 => skills.eps_success;
    /// Chaining bonus form: paper, bounded, deficit or dcil2 (DCIL-II: 1 + γ·V' at every success, relabelled ones too) [key: dcil.bonus].
    bonus: dcil_train::dcil::BonusForm => dcil.bonus;
    /// The deficit bonus's weight c of an arrival's shortfall [key: dcil.bonus_deficit].
    bonus_deficit: f32 => dcil.bonus_deficit;
    /// What the int8 forms are calibrated on: replay (replay transitions over the buffer) or
    /// chain (the states of the policy's own exact chained run) [key: dcil.int8_calibration].
    int8_calibration: dcil_train::dcil::Int8Calibration => dcil.int8_calibration;
    /// Training skill selection: inverse, inverse-links or uniform [key: dcil.selection].
    selection: dcil_train::dcil::Selection => dcil.selection;
    /// Window of the skills' success ratios [key: dcil.selection_window].
    selection_window: usize => dcil.selection_window;
    /// How the goal enters the policy input: relative or absolute [key: dcil.goal_encoding].
    goal_encoding: dcil_core::GoalEncoding => dcil.goal_encoding;
    /// Store skill timeouts as terminal (the reference's HEAD) [key: her.terminal_timeouts].
    #[arg(value_name = "BOOL")]
    terminal_timeouts: bool => her.terminal_timeouts;
    /// Fraction of each batch relabelled by HER [key: her.relabel_fraction].
    her_fraction: f32 => her.relabel_fraction;
    /// Snap HER goals within the success radius of the real goal to it [key: her.snap_to_real_goal].
    #[arg(value_name = "BOOL")]
    her_snap: bool => her.snap_to_real_goal;
    /// Critic hidden widths, comma-separated [key: sac.critic_hidden].
    #[arg(value_delimiter = ',', num_args = 1)]
    critic_hidden: Vec<usize> => sac.critic_hidden;
    /// Discount γ [key: sac.gamma].
    gamma: f32 => sac.gamma;
    /// Polyak rate τ of the target critics [key: sac.tau].
    tau: f32 => sac.tau;
    /// Actor learning rate [key: sac.actor_lr].
    actor_lr: f32 => sac.actor_lr;
    /// Critic learning rate [key: sac.critic_lr].
    critic_lr: f32 => sac.critic_lr;
    /// Transitions per gradient step [key: sac.batch_size].
    batch_size: usize => sac.batch_size;
    /// Replay capacity [key: sac.buffer_size].
    buffer_size: usize => sac.buffer_size;
    /// Env steps of random actions before learning [key: sac.learning_starts].
    learning_starts: u64 => sac.learning_starts;
    /// Gradient steps per round of updates [key: sac.gradient_steps].
    gradient_steps: usize => sac.gradient_steps;
    /// Env steps per round of updates (4: a quarter of the updates per env step) [key: sac.train_every].
    train_every: u64 => sac.train_every;
    /// Lower bound of critic targets and of the bonus's value; -inf: none [key: sac.value_floor].
    value_floor: f32 => sac.value_floor;
    /// Weight of the DCIL actor's smoothness term (CAPS): its actions at an input and at the
    /// input moved by noise are pulled together; 0: off [key: dcil.smooth_weight].
    smooth_weight: f32 => dcil.smooth_weight;
    /// Std of that noise, in normalised units [key: dcil.smooth_sigma].
    smooth_sigma: f32 => dcil.smooth_sigma;
    /// Polyak rate of the averaged actor that is evaluated and exported; 0: the latest actor
    /// [key: dcil.actor_ema].
    actor_ema: f32 => dcil.actor_ema;
    /// Std multiplier of training rollouts for skills that succeed at most 10 % of the time
    /// [key: dcil.explore_unsolved].
    explore_unsolved: f32 => dcil.explore_unsolved;
    /// A skill unsolved after this many attempts in a row explores with twice
    /// `--explore-unsolved`; 0: never [key: dcil.explore_double_after].
    explore_double_after: u32 => dcil.explore_double_after;
    /// Explore a solved skill whose successes do not lead on [key: dcil.explore_links].
    #[arg(value_name = "BOOL")]
    explore_links: bool => dcil.explore_links;
    /// Probability that a training rollout starts where the chain really entered its skill
    /// (a snapshot of an overshoot); 0: the demonstrated start [key: dcil.arrival_resets].
    arrival_resets: f32 => dcil.arrival_resets;
    /// Real entries kept per skill for `--arrival-resets` [key: dcil.arrival_pool].
    arrival_pool: usize => dcil.arrival_pool;
    /// Probability that a training rollout of a skill whose successes do not lead on starts at
    /// a demonstration state inside its piece; 0: never [key: dcil.practice_resets].
    practice_resets: f32 => dcil.practice_resets;
    /// `--practice-resets` also for a skill unsolved after `--explore-double-after` attempts
    /// in a row [key: dcil.practice_unsolved].
    #[arg(value_name = "BOOL")]
    practice_unsolved: bool => dcil.practice_unsolved;
    /// The observation normaliser's standard-deviation floor, in input units; 0: none
    /// [key: dcil.norm_std_floor].
    norm_std_floor: f32 => dcil.norm_std_floor;
    /// Training rollouts: uniform actuator error in ±A on every executed action (env units);
    /// 0: none [key: dcil.train_action_noise].
    train_action_noise: f32 => dcil.train_action_noise;
    /// Training rollouts: Gaussian sensor noise of this std on the goal coordinates the
    /// policy reads; 0: none [key: dcil.train_goal_noise].
    train_goal_noise: f32 => dcil.train_goal_noise;
    /// Training rollouts: Gaussian sensor noise on the other state coordinates
    /// [key: dcil.train_state_noise].
    train_state_noise: f32 => dcil.train_state_noise;
    /// Training starts: Gaussian of this std around each demonstrated start's goal
    /// coordinates; 0: the start itself [key: dcil.start_noise].
    start_noise: f32 => dcil.start_noise;
    /// Training starts: Gaussian of this std on the other coordinates (the maze's heading)
    /// [key: dcil.start_noise_rest].
    start_noise_rest: f32 => dcil.start_noise_rest;
    /// Training starts: the environment's own start perturbation at this scale after each
    /// reset to a demonstrated start (Fetch: the box ±1 cm and ±0.05 rad, the arm's joints
    /// ±0.01 rad, at 1); 0: none [key: dcil.start_perturb].
    start_perturb: f32 => dcil.start_perturb;
    /// Training starts: with this probability a rollout starts at a perturbed demonstration
    /// state inside its skill's piece (left out of the statistics); 0: none
    /// [key: dcil.inside_resets].
    inside_resets: f32 => dcil.inside_resets;
    /// Training counts a goal reached within this share of its radius; the chain keeps the
    /// whole radius [key: dcil.train_eps_scale].
    train_eps_scale: f32 => dcil.train_eps_scale;
    /// The robust stop rule: noisy chains of the policy (and its int8 form) at each strict
    /// chain; the most robust is exported and the run ends when one keeps --robust-target of
    /// them; 0: off, the first chain ends the run [key: dcil.robust_runs].
    robust_runs: u32 => dcil.robust_runs;
    /// The share of the robust runs that ends the run [key: dcil.robust_target].
    robust_target: f32 => dcil.robust_target;
    /// Env steps at least between two robust measurements [key: dcil.robust_every].
    robust_every: u64 => dcil.robust_every;
    /// The robust measurement also chains the int8 form [key: dcil.robust_int8].
    #[arg(value_name = "BOOL")]
    robust_int8: bool => dcil.robust_int8;
}

impl TrainArgs {
    /// The defaults, then the config file, then these flags; validated, with the demonstration
    /// path made absolute (a missing file is refused here, before any training).
    pub fn resolve(&self) -> Result<TrainConfig, String> {
        // The environment first: its settings are what the file and the flags override.
        let env = match (&self.env, &self.config) {
            (Some(e), _) => e.clone(),
            (None, Some(p)) => config_file::read(p)?.env.name,
            (None, None) => EnvName::MAZE,
        };
        let base = defaults_for(&env)?;
        let mut c = match &self.config {
            Some(p) => config_file::read_over(p, &base)?,
            None => base,
        };
        c.env.name = env;
        let mut set = self.apply(&mut c);
        if let Some(v) = self.seed {
            c.seed = v;
            set.push(("seed", format!("--seed {v}")));
        }
        if let Some(v) = self.demo_seed {
            (c.env.demo_seed, c.env.demo) = (v, None);
            set.push(("env.demo_seed", format!("--demo-seed {v}")));
        }
        if let Some(d) = &self.demo {
            c.env.demo = Some(d.clone());
            set.push(("env.demo", format!("--demo {}", d.display())));
        }
        if let Some(g) = &self.goal {
            c.env.goal = Some(g.clone());
            set.push(("env.goal", format!("--goal {g}")));
        }
        if let Some(v) = self.variant {
            c.ablation = v.ablation();
        }
        if let Some(a) = self.alpha {
            c.sac.entropy = EntropyCoef::Fixed(a);
            set.push(("sac.entropy.fixed", format!("--alpha {a}")));
        }
        if let Some(lr) = self.lr {
            (c.sac.actor_lr, c.sac.critic_lr) = (lr, lr);
            set.push(("sac.actor_lr", format!("--lr {lr}")));
            set.push(("sac.critic_lr", format!("--lr {lr}")));
        }
        c.validate()
            .map_err(|e| in_users_words(&e, &set, self.config.as_deref()))?;
        let from_flag = set.iter().find(|s| s.0 == "env.demo").map(|s| s.1.clone());
        config_file::absolute_demo(c).map_err(|e| match (from_flag, &self.config) {
            (Some(f), _) => format!("{f}: {}", e.split_once(": ").map_or(e.as_str(), |x| x.1)),
            (None, Some(p)) => format!("{}: {e}", p.display()),
            (None, None) => e,
        })
    }
}

/// An environment's own settings (the maze's are [`TrainConfig::default`]).
pub fn defaults_for(env: &EnvName) -> Result<TrainConfig, String> {
    crate::envs::of(env).map(|e| e.defaults())
}

/// A validation error as the flag or the file that set the value.
fn in_users_words(e: &ConfigError, set: &[(&'static str, String)], file: Option<&Path>) -> String {
    match (set.iter().rev().find(|s| s.0 == e.key), file) {
        (Some((_, f)), _) => format!("{f}: {}", e.why),
        (None, Some(p)) => format!("{}: {e}", p.display()),
        (None, None) => e.to_string(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn flags_set_their_keys_and_errors_name_the_flag() {
        let a = TrainArgs {
            gamma: Some(0.9),
            early_stop: Some(false),
            critic_hidden: Some(vec![32, 32]),
            variant: Some(Variant::NoBonus),
            ..TrainArgs::default()
        };
        let c = a.resolve().unwrap();
        assert_eq!((c.sac.gamma, c.dcil.early_stop), (0.9, false));
        assert_eq!(c.sac.critic_hidden, vec![32, 32]);
        assert_eq!(c.ablation.variant(), Variant::NoBonus);
        let e = TrainArgs {
            gamma: Some(-0.1),
            ..TrainArgs::default()
        }
        .resolve()
        .unwrap_err();
        assert_eq!(e, "--gamma -0.1: must be in (0, 1)");
        let e = TrainArgs {
            max_steps: Some(0),
            ..TrainArgs::default()
        }
        .resolve()
        .unwrap_err();
        assert_eq!(e, "--max-steps 0: must be at least 1");
        let e = TrainArgs {
            lr: Some(2.0),
            ..TrainArgs::default()
        }
        .resolve()
        .unwrap_err();
        assert_eq!(e, "--lr 2: must be in (0, 1)");
        let e = TrainArgs {
            critic_hidden: Some(vec![]),
            ..TrainArgs::default()
        }
        .resolve()
        .unwrap_err();
        assert!(e.starts_with("--critic-hidden"), "{e}");
    }
}

/// `dcil eval`'s noise model on the command line (`docs/robustness.md`): a part not given is
/// no part.
#[derive(Debug, Clone, Default, clap::Args)]
pub struct NoiseArgs {
    /// Add uniform noise in [-A, A] to every action (clamped to the bounds) and report how
    /// many of --runs runs still chain: how much action error (an int8 policy's, an
    /// actuator's) the chain tolerates.
    #[arg(
        long,
        value_name = "A",
        conflicts_with = "pushes",
        allow_negative_numbers = true
    )]
    pub action_noise: Option<f32>,
    /// Sensor noise: Gaussian of this std on each state coordinate the goal space reads
    /// (positions), independent every tick.
    #[arg(
        long,
        value_name = "SIGMA",
        conflicts_with = "pushes",
        allow_negative_numbers = true
    )]
    pub goal_noise: Option<f32>,
    /// Sensor noise: Gaussian of this std on every other state coordinate (the maze's
    /// heading, the quadrotor's tilt and rates).
    #[arg(
        long,
        value_name = "SIGMA",
        conflicts_with = "pushes",
        allow_negative_numbers = true
    )]
    pub state_noise: Option<f32>,
    /// Sensor delay: the controller sees the reading of K ticks before.
    #[arg(
        long,
        value_name = "K",
        conflicts_with = "pushes",
        allow_negative_numbers = true
    )]
    pub delay: Option<u32>,
    /// A perturbed start: Gaussian of this std on each goal-space coordinate of the first
    /// skill's start state.
    #[arg(
        long,
        value_name = "SIGMA",
        conflicts_with = "pushes",
        allow_negative_numbers = true
    )]
    pub start_noise: Option<f32>,
    /// A perturbed start: the environment's own perturbation of its first start state at
    /// this scale (1: as the environment defines it; Fetch: the box ±1 cm in x and y and
    /// ±0.05 rad in yaw, each arm joint ±0.01 rad, uniform).
    #[arg(
        long,
        value_name = "SCALE",
        conflicts_with = "pushes",
        allow_negative_numbers = true
    )]
    pub start_perturb: Option<f32>,
    /// Run the blob with its normaliser's standard deviation floored at this many input units
    /// (what `dcil.norm_std_floor` trains with): how far a floor takes a trained policy's
    /// inputs that never moved in training out of noise's reach.
    #[arg(
        long,
        value_name = "UNITS",
        conflicts_with = "pushes",
        allow_negative_numbers = true
    )]
    pub norm_floor: Option<f32>,
    /// With --delay: the controller predicts past the delay, rolling the late reading through
    /// the actions it commanded since with the environment's own model of a tick (the maze's
    /// and the quadrotor's dynamics; `dcil_runtime::Predictor` on the device).
    #[arg(long, requires = "delay", conflicts_with = "pushes")]
    pub predict: bool,
}

impl NoiseArgs {
    /// Whether any part is given (the runs are noisy ones).
    pub fn given(&self) -> bool {
        self.action_noise.is_some()
            || self.goal_noise.is_some()
            || self.state_noise.is_some()
            || self.delay.is_some()
            || self.start_noise.is_some()
            || self.start_perturb.is_some()
            || self.norm_floor.is_some()
    }

    /// The noise of `runs` runs from seed `seed`.
    pub fn noise(&self, runs: u64, seed: u64) -> crate::blob::Noise {
        crate::blob::Noise {
            amp: self.action_noise.unwrap_or(0.0),
            goal_sigma: self.goal_noise.unwrap_or(0.0),
            state_sigma: self.state_noise.unwrap_or(0.0),
            delay: self.delay.unwrap_or(0),
            start_sigma: self.start_noise.unwrap_or(0.0),
            start_perturb: self.start_perturb.unwrap_or(0.0),
            predict: self.predict,
            runs,
            seed,
        }
    }
}
