//! DCIL's section of the settings (`[dcil]`): how long a run is, how skills are chosen and
//! explored, the chaining bonus's form, evaluation.

use dcil_core::{GoalEncoding, TimeoutRule};
use serde::{Deserialize, Serialize};

use super::{ConfigError, check, positive};

/// The form of the chaining reward of a real success of a non-final skill (when the ablation
/// keeps the bonus on).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum BonusForm {
    /// The paper: `1 + V'(s', g_{i+1})`, with V' the min of the target critics at the
    /// deterministic action.
    Paper,
    /// The reference code at HEAD: `r + 1 + tanh(V'(s', g_{i+1}) − V'(s_{i+1}, g_{i+1}))`, with
    /// s_{i+1} the next skill's demonstrated start.
    Bounded,
    /// The next skill's value at its demonstrated start, less [`DcilConfig::bonus_deficit`]
    /// times what the arrival's value falls short of it, at least 0:
    /// `max(0, 1 + V'(s_{i+1}, g_{i+1}) − c·max(0, V'(s_{i+1}, g_{i+1}) − V'(s', g_{i+1})))`.
    /// An arrival worth as much to the next skill as the demonstration's start is paid the
    /// paper's bonus at that start; one worth less loses c times the shortfall. A deviation
    /// from the paper, for a skill whose successes keep arriving where the next one cannot
    /// go on.
    Deficit,
    /// DCIL-II's bootstrap across the handoff (Chenu et al. 2022, "Leveraging Sequentiality in
    /// Reinforcement Learning from a Single Demonstration"): `1 + γ·V'(s', g_{i+1})` at every
    /// success of a non-final skill, relabelled ones too (a relabelled goal reached hands over
    /// to the transition's own next skill, as the authors' sampler does).
    Dcil2,
}

/// How the next training skill is chosen.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Selection {
    /// The paper: fitness-proportionate on the inverse success ratio over the last
    /// [`DcilConfig::selection_window`] tries (weight 10 when the ratio is ≤ 0.1), uniform until
    /// every skill has been tried.
    Inverse,
    /// Uniform over the skills (the reference code in the maze).
    Uniform,
    /// The inverse success ratio, where a skill weighs as much as the worse of its own ratio
    /// and its link's (how often the next skill succeeds when entered by overshoot from this
    /// one's success): a skill whose successes do not lead on is trained more, and so is the
    /// next skill from where this one really ends. A deviation from the paper; the same as
    /// `inverse` while every link works.
    InverseLinks,
}

/// What an int8 export calibrates its activations on (the largest input of each layer).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Int8Calibration {
    /// [`CALIBRATION_STATES`](crate::dcil::CALIBRATION_STATES) replay transitions spread over
    /// the buffer: every state training saw, early exploration's too.
    #[default]
    Replay,
    /// The states of the policy's own exact chained run, each with its tick's goal (a skill
    /// that runs out of its budget hands over to the next): the states the exported chain
    /// visits, as `dcil quantize` calibrates.
    Chain,
}

/// DCIL's loop: how long, how skills are chosen and explored, the bonus's form, evaluation.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct DcilConfig {
    /// Env steps at most.
    pub max_steps: u64,
    /// Evaluate the chain every this many env steps.
    pub eval_every: u64,
    /// Stop at the first evaluation that chains every skill.
    pub early_stop: bool,
    /// With `early_stop`, go on past a full chain that reached a goal after a timeout
    /// ([`TimeoutRule::Continue`]) to the first strict one, recording both.
    #[serde(skip_serializing_if = "is_false")]
    pub strict_stop: bool,
    /// Each round of updates runs on a thread of its own beside the env step after it, which
    /// acts with the actor as it was before that round: the simulator and the update take
    /// one core each. A round learns from the transitions before its env step (one fewer than
    /// in turn) and draws from a random stream of its own per env step, so a run is a
    /// different run from the one in turn, but as deterministic (off: in turn, one thread).
    #[serde(default, skip_serializing_if = "is_false")]
    pub overlap_updates: bool,
    /// The chaining bonus's form.
    pub bonus: BonusForm,
    /// The weight c of an arrival's shortfall in [`BonusForm::Deficit`] (ignored by the other
    /// forms).
    #[serde(skip_serializing_if = "is_default_deficit")]
    pub bonus_deficit: f32,
    /// Skill selection.
    pub selection: Selection,
    /// Window of the per-skill success ratios (selection and exploration; 1 with uniform
    /// selection).
    pub selection_window: usize,
    /// Clip of the normalised observations.
    pub norm_clip: f32,
    /// The floor of the observation normaliser's standard deviation, in the inputs' own units
    /// (metres, radians): an input that never moved in training reads sensor noise as
    /// noise/floor standard deviations, not noise/1e-4 (0: no floor, SB3's normaliser).
    #[serde(default, skip_serializing_if = "super::is_zero_f32")]
    pub norm_std_floor: f32,
    /// What evaluation does when a skill times out.
    pub eval_timeout: TimeoutRule,
    /// How the goal enters the policy input. Relative goals (`goal − p_G(state)`) are a
    /// deviation from the paper's absolute goals: one manoeuvre then serves every skill.
    pub goal_encoding: GoalEncoding,
    /// Polyak rate of an exponential moving average of the actor's parameters, updated after
    /// every gradient step; when above 0, evaluations, checkpoints and the returned policy use
    /// the average instead of the latest parameters.
    pub actor_ema: f32,
    /// Training rollouts of a skill whose windowed success ratio is at most 0.1 (the skills the
    /// inverse-success selection weighs most) draw actions with the policy's std multiplied by
    /// this (1: the policy's own noise).
    pub explore_unsolved: f32,
    /// A skill still unsolved after this many attempts in a row explores with twice
    /// `explore_unsolved` (0: never).
    pub explore_double_after: u32,
    /// Also explore (as an unsolved skill) a solved skill whose successes do not lead on: the
    /// next skill, entered by overshoot from where this one ends, succeeded in at most 10 % of
    /// the last window of such entries while it is itself solved. This is the chain's own
    /// failure mode: a goal reached with a heading from which the next goal is out of reach.
    pub explore_links: bool,
    /// A training rollout of a skill starts, with this probability, where the chain really
    /// entered it: a simulator snapshot taken when a training rollout of the previous skill
    /// succeeded and overshot into it (0: always the demonstrated start, the paper). A
    /// deviation from the paper for a goal space that leaves part of the next skill's start
    /// free (Fetch's goals hold neither the gripper's orientation nor its fingers).
    #[serde(skip_serializing_if = "super::is_zero_f32")]
    pub arrival_resets: f32,
    /// Snapshots of real entries kept per skill, the latest (ignored when `arrival_resets` is 0).
    #[serde(skip_serializing_if = "is_default_pool")]
    pub arrival_pool: usize,
    /// A training rollout of a skill whose link is broken (as for `explore_links`) starts, with
    /// this probability, at a demonstration state inside the skill's piece, uniformly chosen,
    /// with the policy's own noise: practice at arriving as the demonstration does, which the
    /// chaining bonus pays for when the next skill can go on from there (0: never). Such
    /// rollouts, and the entries into the next skill they lead to, are left out of the
    /// statistics, which measure the chain from the skills' starts. A deviation from the
    /// paper; it needs the pieces' states ([`Skills::practice`](crate::skills::Skills::practice)).
    #[serde(default, skip_serializing_if = "super::is_zero_f32")]
    pub practice_resets: f32,
    /// `practice_resets` also for a skill still unsolved after `explore_double_after` attempts
    /// in a row (one that exploration from its start has not solved), not only for a broken
    /// link's.
    #[serde(default, skip_serializing_if = "is_false")]
    pub practice_unsolved: bool,
    /// A training rollout of any skill starts, with this probability, at a demonstration state
    /// inside its piece, uniformly chosen and perturbed as a start is (`start_noise`,
    /// `start_noise_rest`, `start_perturb`): a policy that acts from off the path anywhere
    /// along it, not only near the skills' starts (what a pushed car needs). Such rollouts
    /// stay out of the statistics, as practice rollouts do (0: none).
    #[serde(default, skip_serializing_if = "super::is_zero_f32")]
    pub inside_resets: f32,
    /// Training rollouts: uniform actuator error in ±this on every action the environment
    /// executes (env units, clamped to the bounds); the buffer keeps the policy's action (0:
    /// none). The noise model's actuator part ([`Noise::amp`](crate::noise::Noise::amp)).
    #[serde(default, skip_serializing_if = "super::is_zero_f32")]
    pub train_action_noise: f32,
    /// Training rollouts: the policy acts on a reading with Gaussian noise of this std on each
    /// state coordinate the goal space reads; the buffer keeps the true states (0: none).
    #[serde(default, skip_serializing_if = "super::is_zero_f32")]
    pub train_goal_noise: f32,
    /// As `train_goal_noise`, on every other state coordinate (the maze's heading).
    #[serde(default, skip_serializing_if = "super::is_zero_f32")]
    pub train_state_noise: f32,
    /// A training rollout reset to its skill's demonstrated start begins instead at that start
    /// with Gaussian noise of this std on each goal coordinate, drawn again (up to 8 times)
    /// where the environment refuses it ([`GoalEnv::start_allowed`]), else the start itself
    /// (0: the start, the paper).
    ///
    /// [`GoalEnv::start_allowed`]: crate::env::GoalEnv::start_allowed
    #[serde(default, skip_serializing_if = "super::is_zero_f32")]
    pub start_noise: f32,
    /// As `start_noise`, on every other state coordinate (the maze's heading).
    #[serde(default, skip_serializing_if = "super::is_zero_f32")]
    pub start_noise_rest: f32,
    /// A training rollout reset to its skill's demonstrated start is then moved by the
    /// environment's own start perturbation at this scale ([`GoalEnv::perturb_start`]; Fetch:
    /// the box and the arm's joints), where it has one (0: none).
    ///
    /// [`GoalEnv::perturb_start`]: crate::env::GoalEnv::perturb_start
    #[serde(default, skip_serializing_if = "super::is_zero_f32")]
    pub start_perturb: f32,
    /// Training rollouts and their relabelled rewards count a goal reached within this share of
    /// its radius (1: the radius; the chain and its evaluation always use the whole radius):
    /// a policy trained to the centre keeps a margin that noise eats into before a goal is
    /// missed.
    #[serde(default = "default_one", skip_serializing_if = "is_one")]
    pub train_eps_scale: f32,
    /// The actor's smoothness (CAPS' spatial term, Mysore et al. 2021): its loss adds this
    /// weight times the mean squared difference of its deterministic actions (tanh of the
    /// mean) at each batch input and at that input moved by Gaussian noise of std
    /// `smooth_sigma`, in normalised units: a policy that a small sensor error cannot swing
    /// (0: off, SAC's loss). A DCIL setting: the baselines' SAC is SAC's.
    #[serde(default, skip_serializing_if = "super::is_zero_f32")]
    pub smooth_weight: f32,
    /// The std of that noise, in the normaliser's units (standard deviations of each input).
    #[serde(
        default = "default_smooth_sigma",
        skip_serializing_if = "is_default_smooth_sigma"
    )]
    pub smooth_sigma: f32,
    /// The robust stop rule: at an evaluation whose exact chain is strict, the policy (and,
    /// with `robust_int8`, its int8 form) is also chained this many times under
    /// [`Noise::ROBUSTNESS`](crate::noise::Noise::ROBUSTNESS)'s noise on the training noise
    /// seeds ([`ROBUST_SEED`]); the policy kept and exported is the best so measured, and
    /// with `early_stop` the run goes on past its first chain until one keeps `robust_target`
    /// of them or the budget is spent (0: off, the first chain ends the run).
    #[serde(default, skip_serializing_if = "super::is_zero_u32")]
    pub robust_runs: u32,
    /// The share of the robust runs a policy must chain strictly in (f32 and int8 both) to end
    /// the run.
    #[serde(
        default = "default_robust_target",
        skip_serializing_if = "is_default_target"
    )]
    pub robust_target: f32,
    /// Env steps at least between two robust measurements.
    #[serde(
        default = "default_robust_every",
        skip_serializing_if = "is_default_every"
    )]
    pub robust_every: u64,
    /// The robust measurement also quantises the policy to int8 and chains that form; a
    /// policy's score is the worse of the two.
    #[serde(default = "default_true", skip_serializing_if = "is_true")]
    pub robust_int8: bool,
    /// What the int8 forms (the exported one and the robust rule's) are calibrated on.
    #[serde(default, skip_serializing_if = "is_replay")]
    pub int8_calibration: Int8Calibration,
}

/// The first noise seed of the robust stop rule's runs: seeds no report uses (`dcil train`'s
/// report is at 3,000,001, results' tables at 2,000,001 and 1,000,001).
pub const ROBUST_SEED: u64 = 5_000_001;

/// [`DcilConfig::smooth_sigma`] by default.
pub const DEFAULT_SMOOTH_SIGMA: f32 = 0.05;

fn default_smooth_sigma() -> f32 {
    DEFAULT_SMOOTH_SIGMA
}

#[allow(
    clippy::trivially_copy_pass_by_ref,
    reason = "serde's skip_serializing_if signature"
)]
fn is_default_smooth_sigma(v: &f32) -> bool {
    crate::config::quiet() && *v == DEFAULT_SMOOTH_SIGMA
}

/// [`DcilConfig::robust_target`] by default.
pub const DEFAULT_ROBUST_TARGET: f32 = 0.95;

/// [`DcilConfig::robust_every`] by default.
pub const DEFAULT_ROBUST_EVERY: u64 = 1_000;

fn default_robust_target() -> f32 {
    DEFAULT_ROBUST_TARGET
}

fn default_robust_every() -> u64 {
    DEFAULT_ROBUST_EVERY
}

fn default_one() -> f32 {
    1.0
}

#[allow(
    clippy::trivially_copy_pass_by_ref,
    reason = "serde's skip_serializing_if signature"
)]
fn is_one(v: &f32) -> bool {
    crate::config::quiet() && *v == 1.0
}

fn default_true() -> bool {
    true
}

#[allow(
    clippy::trivially_copy_pass_by_ref,
    reason = "serde's skip_serializing_if signature"
)]
fn is_true(b: &bool) -> bool {
    crate::config::quiet() && *b
}

#[allow(
    clippy::trivially_copy_pass_by_ref,
    reason = "serde's skip_serializing_if signature"
)]
fn is_default_target(t: &f32) -> bool {
    crate::config::quiet() && *t == DEFAULT_ROBUST_TARGET
}

#[allow(
    clippy::trivially_copy_pass_by_ref,
    reason = "serde's skip_serializing_if signature"
)]
fn is_default_every(n: &u64) -> bool {
    crate::config::quiet() && *n == DEFAULT_ROBUST_EVERY
}

/// The weight of an arrival's shortfall in [`BonusForm::Deficit`] by default.
pub const DEFAULT_BONUS_DEFICIT: f32 = 2.0;

/// Snapshots of real entries kept per skill by default.
pub const DEFAULT_ARRIVAL_POOL: usize = 64;

// The arrival settings are left out of the TOML (and the settings hash) at their defaults, so
// that settings written before they existed read the same (a sweep reuses a recorded run by its
// settings text, a checkpoint by its hash). The practice settings are left out when off, and a
// `[dcil]` section without them reads as off (not as the maze's default, on): every settings
// text written with them off, and every one written before they existed, omits them, so that
// is what it means. A file given to `--config` is read over the defaults' own text, which names
// them, so a file silent on them keeps the default. `--practice-resets 0 --practice-unsolved
// false` gives the settings text, and so the records, of runs from before they existed.
#[allow(
    clippy::trivially_copy_pass_by_ref,
    reason = "serde's skip_serializing_if signature"
)]
fn is_false(b: &bool) -> bool {
    crate::config::quiet() && !*b
}

/// The calibration before it was a setting is left out, as [`is_false`] leaves out the keys
/// that are off.
fn is_replay(c: &Int8Calibration) -> bool {
    crate::config::quiet() && *c == Int8Calibration::Replay
}

#[allow(
    clippy::trivially_copy_pass_by_ref,
    reason = "serde's skip_serializing_if signature"
)]
fn is_default_pool(n: &usize) -> bool {
    crate::config::quiet() && *n == DEFAULT_ARRIVAL_POOL
}

#[allow(
    clippy::trivially_copy_pass_by_ref,
    reason = "serde's skip_serializing_if signature"
)]
fn is_default_deficit(c: &f32) -> bool {
    crate::config::quiet() && *c == DEFAULT_BONUS_DEFICIT
}

impl Default for DcilConfig {
    /// What `docs/maze.md` lists, with the paper's or the reference code's value where they
    /// have one and the measured choice (`docs/results.md`) where dcil deviates.
    fn default() -> Self {
        Self {
            max_steps: 100_000,
            eval_every: 100,
            early_stop: true,
            strict_stop: false,
            overlap_updates: false,
            bonus: BonusForm::Deficit,
            bonus_deficit: DEFAULT_BONUS_DEFICIT,
            selection: Selection::Inverse,
            selection_window: 20,
            norm_clip: 10.0,
            norm_std_floor: 0.0,
            eval_timeout: TimeoutRule::Continue,
            goal_encoding: GoalEncoding::Relative,
            actor_ema: 0.0,
            explore_unsolved: 3.0,
            explore_double_after: 200,
            explore_links: true,
            arrival_resets: 0.0,
            arrival_pool: DEFAULT_ARRIVAL_POOL,
            practice_resets: 0.5,
            inside_resets: 0.0,
            practice_unsolved: true,
            train_action_noise: 0.0,
            train_goal_noise: 0.0,
            train_state_noise: 0.0,
            start_noise: 0.1,
            start_noise_rest: 0.3,
            start_perturb: 0.0,
            train_eps_scale: 1.0,
            smooth_weight: 1.0,
            smooth_sigma: DEFAULT_SMOOTH_SIGMA,
            robust_runs: 50,
            robust_target: DEFAULT_ROBUST_TARGET,
            robust_every: DEFAULT_ROBUST_EVERY,
            robust_int8: true,
            int8_calibration: Int8Calibration::Replay,
        }
    }
}

impl DcilConfig {
    /// Refuses a DCIL section no run can use, naming the key.
    pub fn validate(&self) -> Result<(), ConfigError> {
        let d = self;
        check(
            "dcil.max_steps",
            d.max_steps,
            |&m| m >= 1,
            "must be at least 1",
        )?;
        check(
            "dcil.eval_every",
            d.eval_every,
            |&e| e >= 1,
            "must be at least 1",
        )?;
        check(
            "dcil.selection_window",
            d.selection_window,
            |&w| (1..=100_000).contains(&w),
            "must be in 1..=100000",
        )?;
        check("dcil.norm_clip", d.norm_clip, positive, "must be positive")?;
        check(
            "dcil.norm_std_floor",
            d.norm_std_floor,
            |v| v.is_finite() && *v >= 0.0,
            "must be a number at least 0",
        )?;
        check(
            "dcil.bonus_deficit",
            d.bonus_deficit,
            |c| c.is_finite() && *c >= 0.0,
            "must be a number at least 0",
        )?;
        check(
            "dcil.actor_ema",
            d.actor_ema,
            |e| (0.0..=1.0).contains(e),
            "must be in [0, 1]",
        )?;
        check(
            "dcil.explore_unsolved",
            d.explore_unsolved,
            positive,
            "must be a positive number",
        )?;
        check(
            "dcil.arrival_resets",
            d.arrival_resets,
            |p| (0.0..=1.0).contains(p),
            "must be in [0, 1]",
        )?;
        check(
            "dcil.practice_resets",
            d.practice_resets,
            |p| (0.0..=1.0).contains(p),
            "must be in [0, 1]",
        )?;
        check(
            "dcil.inside_resets",
            d.inside_resets,
            |p| (0.0..=1.0).contains(p),
            "must be in [0, 1]",
        )?;
        for (key, v) in [
            ("dcil.train_action_noise", d.train_action_noise),
            ("dcil.train_goal_noise", d.train_goal_noise),
            ("dcil.train_state_noise", d.train_state_noise),
            ("dcil.start_noise", d.start_noise),
            ("dcil.start_noise_rest", d.start_noise_rest),
            ("dcil.start_perturb", d.start_perturb),
        ] {
            check(
                key,
                v,
                |v| v.is_finite() && *v >= 0.0,
                "must be a number at least 0",
            )?;
        }
        check(
            "dcil.train_eps_scale",
            d.train_eps_scale,
            |v| *v > 0.0 && *v <= 1.0,
            "must be in (0, 1]",
        )?;
        check(
            "dcil.smooth_weight",
            d.smooth_weight,
            |v| v.is_finite() && *v >= 0.0,
            "must be a number at least 0",
        )?;
        check(
            "dcil.smooth_sigma",
            d.smooth_sigma,
            positive,
            "must be positive",
        )?;
        check(
            "dcil.robust_runs",
            d.robust_runs,
            |&n| n <= 10_000,
            "must be at most 10000",
        )?;
        check(
            "dcil.robust_target",
            d.robust_target,
            |t| (0.0..=1.0).contains(t),
            "must be in [0, 1]",
        )?;
        check(
            "dcil.robust_every",
            d.robust_every,
            |&n| n >= 1,
            "must be at least 1",
        )?;
        check(
            "dcil.arrival_pool",
            d.arrival_pool,
            |&n| (1..=100_000).contains(&n),
            "must be in 1..=100000",
        )?;
        Ok(())
    }
}
