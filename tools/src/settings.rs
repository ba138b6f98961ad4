//! The settings of a training job: one flat table that is the TOML config file, the flags'
//! target, and the `config.toml` a run directory keeps (so a run can be repeated with
//! `dcil train --config runs/x/config.toml`).
//!
//! Precedence: the defaults, then the file, then the flags. Unknown keys and invalid values are
//! refused with a message that names the key.

use std::path::{Path, PathBuf};

use dcil_train::dcil::{Bonus, DcilConfig, Selection};
use dcil_train::skills::SkillCut;
use serde::{Deserialize, Serialize};

use crate::job::{self, DemoSource, Job, Variant};

/// The chaining bonus form.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum BonusArg {
    /// The paper: 1 + V'(s', g_{i+1}).
    Paper,
    /// The reference code (HEAD): r + 1 + tanh(V'(s') − V'(s_demo)).
    Bounded,
}

/// How the goal enters the policy input.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum EncodingArg {
    /// The goal as it is (the paper).
    Absolute,
    /// goal − p_G(state) (the default).
    Relative,
}

/// Training skill selection.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum SelectionArg {
    /// The paper: fitness-proportionate on the inverse success ratio.
    Inverse,
    /// The reference code in the maze: uniform.
    Uniform,
}

/// Every setting of `dcil train` (and of each run of `dcil sweep`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Settings {
    /// Training seed.
    pub seed: u64,
    /// Seed of the RRT demonstration (unused when `demo` is set).
    pub demo_seed: u64,
    /// A demonstration file (CSV, JSON or .npy) instead of the RRT.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub demo: Option<PathBuf>,
    /// The ablation.
    pub variant: Variant,
    /// Env steps at most.
    pub max_steps: u64,
    /// Evaluate the chain every this many env steps (0: only at the end).
    pub eval_every: u64,
    /// Stop at the first full chain.
    pub early_stop: bool,
    /// Skill arc length ε_dist.
    pub eps_dist: f32,
    /// Chaining bonus form.
    pub bonus: BonusArg,
    /// Training skill selection.
    pub selection: SelectionArg,
    /// Store skill timeouts as terminal (the reference's HEAD) instead of bootstrapping.
    pub terminal_timeouts: bool,
    /// How the goal enters the policy input.
    pub goal_encoding: EncodingArg,
    /// Critic hidden widths.
    pub critic_hidden: Vec<usize>,
    /// Fixed entropy coefficient α.
    pub alpha: f32,
    /// Discount γ.
    pub gamma: f32,
    /// Learning rate of the actor and the critics.
    pub lr: f32,
    /// Fraction of each batch relabelled by HER.
    pub her_fraction: f32,
    /// A HER goal within the success radius of the transition's real goal becomes the real
    /// goal (so the chaining bonus is not contradicted next to a skill goal).
    pub her_snap: bool,
    /// Clip critic targets and the chaining bonus's value at 0, the least possible return.
    pub value_floor: bool,
    /// Polyak rate of the averaged actor that is evaluated and exported (0: the latest actor).
    pub actor_ema: f32,
    /// Std multiplier of training rollouts for skills that succeed at most 10 % of the time.
    pub explore_unsolved: f32,
    /// A skill unsolved after this many attempts in a row explores with twice that (0: never).
    pub explore_double_after: u32,
    /// Explore a solved skill whose successes do not lead on (the next skill, solved from its
    /// own start, fails from where this one ends).
    pub explore_links: bool,
}

impl Default for Settings {
    fn default() -> Self {
        let d = DcilConfig::default();
        Self {
            seed: 1,
            demo_seed: 1,
            demo: None,
            variant: Variant::Full,
            max_steps: d.max_steps,
            eval_every: d.eval_every,
            early_stop: d.stop_at_first_chain,
            eps_dist: DEFAULT_EPS_DIST,
            bonus: BonusArg::Paper,
            selection: SelectionArg::Inverse,
            terminal_timeouts: d.her.terminal_timeouts,
            goal_encoding: EncodingArg::Relative,
            critic_hidden: d.sac.critic_hidden.clone(),
            alpha: 0.01,
            gamma: d.sac.gamma,
            lr: d.sac.actor_lr,
            her_fraction: d.her.relabel_fraction,
            her_snap: d.her.snap_to_real_goal,
            value_floor: d.sac.value_floor.is_some(),
            actor_ema: d.actor_ema.unwrap_or(0.0),
            explore_unsolved: d.explore_unsolved,
            explore_double_after: d.explore_double_after,
            explore_links: d.explore_links,
        }
    }
}

/// The skill length of a job. The paper (and `SkillCut::default()`) cut the maze every 1.0 of
/// arc; pieces of 2.0 leave a skill room to turn the heading the previous skill arrived with
/// (the car turns on a 0.5 radius, and the chains broke where an arrival heading made the next
/// 1.0 piece infeasible). RRT demonstrations 1–10, seed 1, 100k env steps: 0 of 10 runs
/// chained at 1.0, 7 at 1.5, 8 at 2.0, 3 at 2.5 (docs/results.md).
pub const DEFAULT_EPS_DIST: f32 = 2.0;

/// A setting that is out of its range.
fn bad(key: &str, why: &str, value: impl std::fmt::Display) -> String {
    format!("config key `{key}`: {why}, got {value}")
}

impl Settings {
    /// Reads a TOML file over the defaults. Errors are one line: the file, the line, the key.
    /// A relative `demo` path is relative to the file's directory.
    pub fn from_file(path: &Path) -> Result<Self, String> {
        let text = std::fs::read_to_string(path).map_err(|e| format!("{}: {e}", path.display()))?;
        let mut s = Self::from_toml(&text).map_err(|e| format!("{}{e}", path.display()))?;
        if let Some(d) = s.demo.as_mut().filter(|d| d.is_relative()) {
            *d = path.parent().unwrap_or(Path::new("")).join(&*d);
        }
        Ok(s)
    }

    /// Makes the demonstration path absolute, so a run directory's `config.toml` names the
    /// same file from anywhere; a missing file is refused here, before any training.
    pub fn with_absolute_demo(mut self) -> Result<Self, String> {
        if let Some(d) = &self.demo {
            self.demo = Some(
                std::fs::canonicalize(d)
                    .map_err(|e| format!("config key `demo`: {}: {e}", d.display()))?,
            );
        }
        Ok(self)
    }

    /// Parses TOML over the defaults; an error starts with `:LINE: `.
    pub fn from_toml(text: &str) -> Result<Self, String> {
        let s: Self = toml::from_str(text).map_err(|e| {
            let line = e
                .span()
                .map(|r| text[..r.start.min(text.len())].matches('\n').count() + 1);
            let msg = e.message().trim().replace('\n', " ");
            match line {
                Some(l) => format!(":{l}: {msg}"),
                None => format!(": {msg}"),
            }
        })?;
        s.validate().map_err(|e| format!(": {e}"))?;
        Ok(s)
    }

    /// The settings as a TOML document.
    pub fn to_toml(&self) -> String {
        toml::to_string(self).unwrap_or_else(|e| format!("# not representable in TOML: {e}\n"))
    }

    /// Refuses values no run can use, naming the key.
    pub fn validate(&self) -> Result<(), String> {
        if self.max_steps == 0 {
            return Err(bad("max_steps", "must be at least 1", self.max_steps));
        }
        if !(self.eps_dist.is_finite() && self.eps_dist > 0.0) {
            return Err(bad("eps_dist", "must be a positive length", self.eps_dist));
        }
        if self.critic_hidden.is_empty()
            || self.critic_hidden.iter().any(|&w| !(1..=4096).contains(&w))
        {
            return Err(bad(
                "critic_hidden",
                "must be one or more widths in 1..=4096",
                format!("{:?}", self.critic_hidden),
            ));
        }
        if !(self.alpha.is_finite() && self.alpha >= 0.0) {
            return Err(bad("alpha", "must be ≥ 0", self.alpha));
        }
        if !(self.gamma > 0.0 && self.gamma < 1.0) {
            return Err(bad("gamma", "must be in (0, 1)", self.gamma));
        }
        if !(self.lr.is_finite() && self.lr > 0.0 && self.lr < 1.0) {
            return Err(bad("lr", "must be in (0, 1)", self.lr));
        }
        if !(self.explore_unsolved.is_finite() && self.explore_unsolved > 0.0) {
            return Err(bad(
                "explore_unsolved",
                "must be a positive number",
                self.explore_unsolved,
            ));
        }
        if !(0.0..=1.0).contains(&self.actor_ema) {
            return Err(bad("actor_ema", "must be in [0, 1]", self.actor_ema));
        }
        if !(0.0..=1.0).contains(&self.her_fraction) {
            return Err(bad("her_fraction", "must be in [0, 1]", self.her_fraction));
        }
        Ok(())
    }

    /// The job these settings describe.
    pub fn job(&self) -> Job {
        let mut cfg = DcilConfig {
            seed: self.seed,
            max_steps: self.max_steps,
            eval_every: self.eval_every,
            stop_at_first_chain: self.early_stop,
            selection: match self.selection {
                SelectionArg::Inverse => Selection::InverseSuccess { window: 20 },
                SelectionArg::Uniform => Selection::Uniform,
            },
            goal_encoding: match self.goal_encoding {
                EncodingArg::Absolute => dcil_core::GoalEncoding::Absolute,
                EncodingArg::Relative => dcil_core::GoalEncoding::Relative,
            },
            ..DcilConfig::default()
        };
        cfg.her.terminal_timeouts = self.terminal_timeouts;
        cfg.her.relabel_fraction = self.her_fraction;
        cfg.her.snap_to_real_goal = self.her_snap;
        cfg.sac.value_floor = self.value_floor.then_some(0.0);
        cfg.actor_ema = (self.actor_ema > 0.0).then_some(self.actor_ema);
        cfg.explore_unsolved = self.explore_unsolved;
        cfg.explore_double_after = self.explore_double_after;
        cfg.explore_links = self.explore_links;
        cfg.sac.critic_hidden.clone_from(&self.critic_hidden);
        cfg.sac.entropy = dcil_train::sac::EntropyCoef::Fixed(self.alpha);
        cfg.sac.gamma = self.gamma;
        cfg.sac.actor_lr = self.lr;
        cfg.sac.critic_lr = self.lr;
        let bonus = match self.bonus {
            BonusArg::Paper => Bonus::Paper,
            BonusArg::Bounded => Bonus::Bounded,
        };
        job::apply_variant(&mut cfg, self.variant, bonus);
        Job {
            demo: self
                .demo
                .clone()
                .map_or(DemoSource::Rrt(self.demo_seed), DemoSource::File),
            cut: SkillCut {
                eps_dist: self.eps_dist,
                ..SkillCut::default()
            },
            dcil: cfg,
        }
    }
}

/// Flags that override the config file (absent flags leave it alone).
#[derive(Debug, Clone, Default, clap::Args)]
pub struct TrainArgs {
    /// A TOML config file (`dcil config` prints every key with its default).
    #[arg(long, value_name = "FILE")]
    pub config: Option<PathBuf>,
    /// Env steps at most [default: 100000].
    #[arg(long)]
    pub max_steps: Option<u64>,
    /// Chaining bonus form [default: paper].
    #[arg(long, value_enum)]
    pub bonus: Option<BonusArg>,
    /// Training skill selection [default: inverse].
    #[arg(long, value_enum)]
    pub selection: Option<SelectionArg>,
    /// Store skill timeouts as terminal (the reference's HEAD) instead of bootstrapping.
    #[arg(long)]
    pub terminal_timeouts: bool,
    /// Evaluate the chain every N env steps [default: 100].
    #[arg(long)]
    pub eval_every: Option<u64>,
    /// Keep training after the first full chain.
    #[arg(long)]
    pub no_early_stop: bool,
    /// Skill arc length ε_dist [default: 2.0; the paper: 1.0].
    #[arg(long)]
    pub eps_dist: Option<f32>,
    /// Critic hidden widths, comma-separated [default: 64,64].
    #[arg(long, value_delimiter = ',')]
    pub critic_hidden: Option<Vec<usize>>,
    /// Fixed entropy coefficient α [default: 0.01].
    #[arg(long)]
    pub alpha: Option<f32>,
    /// Discount γ [default: 0.99].
    #[arg(long)]
    pub gamma: Option<f32>,
    /// How the goal enters the policy input [default: relative].
    #[arg(long, value_enum)]
    pub goal_encoding: Option<EncodingArg>,
    /// Learning rate of the actor and the critics [default: 0.001].
    #[arg(long)]
    pub lr: Option<f32>,
    /// Fraction of each batch relabelled by HER [default: 0.5].
    #[arg(long)]
    pub her_fraction: Option<f32>,
    /// Snap HER goals within the success radius of the real goal to it [default: true].
    #[arg(long, value_name = "BOOL")]
    pub her_snap: Option<bool>,
    /// Clip critic targets and the bonus's value at 0 [default: true].
    #[arg(long, value_name = "BOOL")]
    pub value_floor: Option<bool>,
    /// Polyak rate of the averaged actor that is evaluated and exported; 0: the latest actor
    /// [default: 0].
    #[arg(long, value_name = "RATE")]
    pub actor_ema: Option<f32>,
    /// Std multiplier of training rollouts for skills that succeed at most 10 % of the time
    /// [default: 3].
    #[arg(long, value_name = "FACTOR")]
    pub explore_unsolved: Option<f32>,
    /// A skill unsolved after this many attempts in a row explores with twice
    /// `--explore-unsolved`; 0: never [default: 200].
    #[arg(long, value_name = "ATTEMPTS")]
    pub explore_double_after: Option<u32>,
    /// Explore a solved skill whose successes do not lead on: the next skill, solved from its
    /// own start, fails from where this one ends [default: true].
    #[arg(long, value_name = "BOOL")]
    pub explore_links: Option<bool>,
}

impl TrainArgs {
    /// The defaults, then the config file, then these flags; validated.
    pub fn resolve(&self) -> Result<Settings, String> {
        let mut s = match &self.config {
            Some(p) => Settings::from_file(p)?,
            None => Settings::default(),
        };
        macro_rules! set {
            ($($f:ident),*) => { $( if let Some(v) = &self.$f { s.$f = v.clone(); } )* };
        }
        set!(
            max_steps,
            bonus,
            selection,
            eval_every,
            eps_dist,
            critic_hidden,
            alpha,
            gamma,
            goal_encoding,
            lr,
            her_fraction,
            her_snap,
            value_floor,
            actor_ema,
            explore_unsolved,
            explore_double_after,
            explore_links
        );
        s.terminal_timeouts |= self.terminal_timeouts;
        if self.no_early_stop {
            s.early_stop = false;
        }
        s.validate()?;
        Ok(s)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_round_trip_through_toml() {
        let d = Settings::default();
        assert_eq!(Settings::from_toml(&d.to_toml()).unwrap(), d);
        assert_eq!(Settings::from_toml("").unwrap(), d);
        // The defaults are the trainer's.
        let job = d.job();
        assert_eq!(
            job.dcil,
            DcilConfig {
                seed: 1,
                ..DcilConfig::default()
            }
        );
        assert_eq!(
            job.cut,
            SkillCut {
                eps_dist: DEFAULT_EPS_DIST,
                ..SkillCut::default()
            }
        );
    }

    #[test]
    fn a_file_sets_keys_and_flags_win() {
        let s = Settings::from_toml("seed = 7\nvariant = \"no-bonus\"\ngamma = 0.95\n").unwrap();
        assert_eq!((s.seed, s.variant, s.gamma), (7, Variant::NoBonus, 0.95));
        let job = s.job();
        assert!(job.dcil.overshoot);
        assert_eq!(job.dcil.bonus, Bonus::Off);
        let args = TrainArgs {
            gamma: Some(0.9),
            no_early_stop: true,
            ..TrainArgs::default()
        };
        let r = args.resolve().unwrap();
        assert_eq!((r.gamma, r.early_stop), (0.9, false));
        // The training switches reach the trainer's config.
        let s = Settings::from_toml("her_snap = false\nvalue_floor = false\nactor_ema = 0.01\n")
            .unwrap();
        let cfg = s.job().dcil;
        assert!(!cfg.her.snap_to_real_goal);
        assert_eq!((cfg.sac.value_floor, cfg.actor_ema), (None, Some(0.01)));
        let d = Settings::default().job().dcil;
        assert_eq!(d.explore_double_after, 200);
        assert!(d.her.snap_to_real_goal);
        assert_eq!((d.sac.value_floor, d.actor_ema), (Some(0.0), None));
    }

    #[test]
    fn unknown_keys_and_bad_values_name_the_key_and_line() {
        let e = Settings::from_toml("seed = 1\ngama = 0.9\n").unwrap_err();
        assert!(e.starts_with(":2:") && e.contains("gama"), "{e}");
        let e = Settings::from_toml("gamma = 1.5\n").unwrap_err();
        assert!(e.contains("`gamma`") && e.contains("1.5"), "{e}");
        let e = Settings::from_toml("her_fraction = -0.1\n").unwrap_err();
        assert!(e.contains("`her_fraction`"), "{e}");
        let e = Settings::from_toml("variant = \"fast\"\n").unwrap_err();
        assert!(e.starts_with(":1:") && e.contains("fast"), "{e}");
        let e = Settings::from_toml("max_steps = \"many\"\n").unwrap_err();
        assert!(e.starts_with(":1:"), "{e}");
        let e = Settings::from_toml("actor_ema = 1.5\n").unwrap_err();
        assert!(e.contains("`actor_ema`") && e.contains("1.5"), "{e}");
        let e = Settings::from_toml("critic_hidden = []\n").unwrap_err();
        assert!(e.contains("`critic_hidden`"), "{e}");
        assert!(!e.contains('\n'));
    }
}
