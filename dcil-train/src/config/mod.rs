//! The one training configuration: every setting of a DCIL run, in sections (environment,
//! skills, SAC, HER, DCIL, ablation). It is what a TOML file holds (every section and key
//! optional: what is left out keeps its default), what the command line's flags override, what
//! a run directory's `config.toml` repeats, and what the blob's config hash is computed from
//! (its canonical postcard encoding).
//!
//! Each section's `Default` is the one place its defaults are written, and each section's
//! `validate` sits beside it (`dcil`, `sac`, `her`, `skills`, `baselines`). This module is a
//! leaf: it uses nothing of the trainer, and the trainer's parts take their sections from it.

use std::path::PathBuf;

use serde::{Deserialize, Serialize};

pub mod baselines;
pub mod dcil;
pub mod her;
pub mod sac;
pub mod skills;

pub use baselines::{BaselineConfig, Method};
pub use dcil::DcilConfig;
pub use her::HerConfig;
pub use sac::{EntropyCoef, SacConfig};
pub use skills::SkillCut;

/// Every setting of a training run.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct TrainConfig {
    /// Seed of every random draw of training.
    pub seed: u64,
    /// What is trained: DCIL, or one of the paper's baselines.
    #[serde(skip_serializing_if = "is_dcil")]
    pub method: Method,
    /// The environment and its demonstration.
    pub env: EnvConfig,
    /// The "divide" step.
    pub skills: SkillCut,
    /// SAC and its replay.
    pub sac: SacConfig,
    /// Hindsight relabelling and rewards.
    pub her: HerConfig,
    /// DCIL's loop: skill selection, exploration, the chaining bonus's form, evaluation.
    pub dcil: DcilConfig,
    /// The paper's ablation switches.
    pub ablation: Ablation,
    /// The baselines' settings.
    #[serde(skip_serializing_if = "is_default_baselines")]
    pub baselines: BaselineConfig,
    /// Not a setting: the digest of the demonstration the run trains on, set by whoever loads
    /// it (the tool: FNV-1a of its states' bits; 0 when unknown). A checkpoint is sealed to it,
    /// so a run cannot resume on another demonstration. Never in the TOML nor in
    /// [`Self::hash`], so blobs and settings texts do not depend on it.
    #[serde(skip)]
    pub input_digest: u64,
}

// The method and the baselines' settings are left out of the TOML (and the settings hash) for
// DCIL at the defaults, so that settings written before they existed read the same (a sweep
// reuses a recorded run by its settings text, a checkpoint by its hash).
#[allow(
    clippy::trivially_copy_pass_by_ref,
    reason = "serde's skip_serializing_if signature"
)]
fn is_dcil(m: &Method) -> bool {
    crate::config::quiet() && *m == Method::Dcil
}

fn is_default_baselines(b: &BaselineConfig) -> bool {
    crate::config::quiet() && *b == BaselineConfig::default()
}

impl Default for TrainConfig {
    fn default() -> Self {
        Self {
            seed: 1,
            env: EnvConfig::default(),
            skills: SkillCut::default(),
            sac: SacConfig::default(),
            her: HerConfig::default(),
            dcil: DcilConfig::default(),
            ablation: Ablation::default(),
            method: Method::Dcil,
            baselines: BaselineConfig::default(),
            input_digest: 0,
        }
    }
}

impl TrainConfig {
    /// The same settings without the maze's training for robustness (issue 32: the actor's
    /// smoothness, perturbed starts, the robust stop rule): what an environment whose defaults
    /// were measured without them keeps (Fetch), so its settings text, and its runs, stay as
    /// they were.
    #[must_use]
    pub fn without_robust_training(mut self) -> Self {
        self.dcil.smooth_weight = 0.0;
        (self.dcil.start_noise, self.dcil.start_noise_rest) = (0.0, 0.0);
        self.dcil.robust_runs = 0;
        self
    }
}

/// An environment's name (`env.name`, `--env`): 1 to 32 lower-case ASCII letters, digits and
/// `-`, starting with a letter. Which names exist is the tool's list of environments; an
/// environment crate names itself with [`EnvName::named`].
///
/// Text formats (TOML, JSON) write the name as a string. Compact ones (postcard: the settings'
/// hash, checkpoints) write the enum the names were before any environment could name itself,
/// `maze` and `fetch` by their old indices, so the hashes and checkpoints of earlier runs
/// stay the same.
#[derive(Debug, Clone, PartialEq, Eq, Hash)]
pub struct EnvName(std::borrow::Cow<'static, str>);

/// [`EnvName`]'s compact form.
#[derive(Serialize, Deserialize)]
enum CompactName<'a> {
    Maze,
    Fetch,
    Named(std::borrow::Cow<'a, str>),
}

impl Serialize for EnvName {
    fn serialize<Se: serde::Serializer>(&self, s: Se) -> Result<Se::Ok, Se::Error> {
        if s.is_human_readable() {
            return s.serialize_str(&self.0);
        }
        match &*self.0 {
            "maze" => CompactName::Maze,
            "fetch" => CompactName::Fetch,
            n => CompactName::Named(std::borrow::Cow::Borrowed(n)),
        }
        .serialize(s)
    }
}

impl EnvName {
    /// The Dubins maze of the paper (`dcil-maze`), the default.
    pub const MAZE: Self = Self::named("maze");

    /// The name `name`, as an environment crate spells its own (a valid name: the tool's test
    /// of its list of environments checks each).
    pub const fn named(name: &'static str) -> Self {
        Self(std::borrow::Cow::Borrowed(name))
    }

    /// The name as text.
    pub fn as_str(&self) -> &str {
        &self.0
    }

    /// Whether `s` is a valid name.
    pub fn is_valid(s: &str) -> bool {
        (1..=32).contains(&s.len())
            && s.starts_with(|c: char| c.is_ascii_lowercase())
            && s.bytes()
                .all(|b| b.is_ascii_lowercase() || b.is_ascii_digit() || b == b'-')
    }
}

impl Default for EnvName {
    fn default() -> Self {
        Self::MAZE
    }
}

impl std::fmt::Display for EnvName {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.0)
    }
}

impl std::str::FromStr for EnvName {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        if Self::is_valid(s) {
            Ok(Self(std::borrow::Cow::Owned(s.to_owned())))
        } else {
            Err(format!(
                "{s:?} is not an environment name (1 to 32 of a-z, 0-9 and -, starting with a letter)"
            ))
        }
    }
}

impl<'de> Deserialize<'de> for EnvName {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        let name = if d.is_human_readable() {
            String::deserialize(d)?
        } else {
            match CompactName::deserialize(d)? {
                CompactName::Maze => "maze".to_owned(),
                CompactName::Fetch => "fetch".to_owned(),
                CompactName::Named(n) => n.into_owned(),
            }
        };
        name.parse().map_err(serde::de::Error::custom)
    }
}

/// The environment and where its demonstration comes from.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct EnvConfig {
    /// Which environment.
    pub name: EnvName,
    /// Seed of the environment's own demonstration (the maze's RRT); unused with `demo`.
    pub demo_seed: u64,
    /// A demonstration file (CSV, JSON or `.npy`) instead.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub demo: Option<PathBuf>,
    /// The maze's RRT keeps every state this far from every wall.
    #[serde(skip_serializing_if = "is_default_clearance")]
    pub demo_clearance: f32,
    /// The maze: the std of Gaussian noise added to every demonstration position (seeded by
    /// `demo_seed`; 0: none). Headings are kept.
    #[serde(skip_serializing_if = "is_zero_f32")]
    pub demo_jitter: f32,
    /// The maze: every demonstration state averaged with this many neighbours on each side
    /// (positions and headings; 0: none; the ends are kept).
    #[serde(skip_serializing_if = "is_zero_u32")]
    pub demo_smooth: u32,
    /// The environment's goal space by name, where it offers more than one (Fetch: `gripper`,
    /// the paper's, or `fingers`); none: its default. The environment refuses a name it lacks.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub goal: Option<String>,
}

/// The RRT's clearance from the walls by default.
pub const DEFAULT_CLEARANCE: f32 = 0.2;

// The demonstration's variations are left out of the TOML (and the hash) at their defaults, so
// that settings written before they existed read the same.
#[allow(
    clippy::trivially_copy_pass_by_ref,
    reason = "serde's skip_serializing_if signature"
)]
fn is_default_clearance(c: &f32) -> bool {
    crate::config::quiet() && *c == DEFAULT_CLEARANCE
}

#[allow(
    clippy::trivially_copy_pass_by_ref,
    reason = "serde's skip_serializing_if signature"
)]
pub(crate) fn is_zero_f32(v: &f32) -> bool {
    crate::config::quiet() && *v == 0.0
}

#[allow(
    clippy::trivially_copy_pass_by_ref,
    reason = "serde's skip_serializing_if signature"
)]
pub(crate) fn is_zero_u32(v: &u32) -> bool {
    crate::config::quiet() && *v == 0
}

impl Default for EnvConfig {
    fn default() -> Self {
        Self {
            name: EnvName::MAZE,
            demo_seed: 1,
            demo: None,
            demo_clearance: DEFAULT_CLEARANCE,
            demo_jitter: 0.0,
            demo_smooth: 0,
            goal: None,
        }
    }
}

/// The paper's two contributions, each of which an ablation turns off.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Ablation {
    /// On success, go straight on to the next skill from where the robot is.
    pub overshoot: bool,
    /// Real successes of non-final skills earn the chaining bonus
    /// ([`DcilConfig::bonus`] says which form).
    pub chaining_bonus: bool,
}

impl Default for Ablation {
    fn default() -> Self {
        Variant::Full.ablation()
    }
}

impl Ablation {
    /// The variant these switches are.
    pub fn variant(&self) -> Variant {
        match (self.overshoot, self.chaining_bonus) {
            (true, true) => Variant::Full,
            (false, true) => Variant::NoOvershoot,
            (true, false) => Variant::NoBonus,
            (false, false) => Variant::Neither,
        }
    }
}

/// The paper's ablations by name (Figure 3).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Variant {
    /// Overshoot and chaining bonus.
    Full,
    /// Chaining bonus only.
    NoOvershoot,
    /// Overshoot only.
    NoBonus,
    /// Neither.
    Neither,
}

impl Variant {
    /// Every variant, in the paper's order.
    pub const ALL: [Self; 4] = [Self::Full, Self::NoOvershoot, Self::NoBonus, Self::Neither];

    /// The variant's name as in settings and on the command line.
    pub fn name(self) -> &'static str {
        match self {
            Self::Full => "full",
            Self::NoOvershoot => "no-overshoot",
            Self::NoBonus => "no-bonus",
            Self::Neither => "neither",
        }
    }

    /// Its switches.
    pub fn ablation(self) -> Ablation {
        Ablation {
            overshoot: matches!(self, Self::Full | Self::NoBonus),
            chaining_bonus: matches!(self, Self::Full | Self::NoOvershoot),
        }
    }
}

/// `FromStr` for the settings' enums by their serde names (`"no-bonus"`), so a flag parses a
/// value as the TOML file spells it.
macro_rules! from_serde_name {
    ($($t:ty),*) => {$(
        impl std::str::FromStr for $t {
            type Err = String;
            fn from_str(s: &str) -> Result<Self, String> {
                use serde::de::IntoDeserializer;
                let d: serde::de::value::StrDeserializer<'_, serde::de::value::Error> =
                    s.into_deserializer();
                Self::deserialize(d).map_err(|e| e.to_string())
            }
        }
    )*};
}

from_serde_name!(
    Variant,
    dcil::BonusForm,
    dcil::Selection,
    dcil::Int8Calibration,
    skills::ArcEnd
);

/// A 64-bit FNV-1a hash (the settings' hash, and the blob's provenance of it).
pub fn fnv1a(bytes: &[u8]) -> u64 {
    bytes.iter().fold(0xcbf2_9ce4_8422_2325, |h, b| {
        (h ^ u64::from(*b)).wrapping_mul(0x100_0000_01b3)
    })
}

/// A setting no run can use: the key (`section.name`), the value and why.
#[derive(Debug, Clone, PartialEq)]
pub struct ConfigError {
    /// The key, as in the TOML file.
    pub key: &'static str,
    /// The value given.
    pub value: String,
    /// The rule it breaks.
    pub why: &'static str,
}

impl std::fmt::Display for ConfigError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "`{}` = {}: {}", self.key, self.value, self.why)
    }
}

impl std::error::Error for ConfigError {}

thread_local! {
    /// Set while [`TrainConfig::to_toml_full`] writes: no key is left out.
    static SHOW_ALL: std::cell::Cell<bool> = const { std::cell::Cell::new(false) };
}

/// Whether a key at its default is left out of the TOML (always, but inside
/// [`with_every_key`]).
pub(crate) fn quiet() -> bool {
    !SHOW_ALL.with(std::cell::Cell::get)
}

/// `f` with no key left out, those at their defaults too: what `dcil config` prints, and what
/// an encoding that reads every field back needs (a checkpoint's postcard holds the SAC
/// settings).
pub(crate) fn with_every_key<R>(f: impl FnOnce() -> R) -> R {
    SHOW_ALL.with(|s| s.set(true));
    let r = f();
    SHOW_ALL.with(|s| s.set(false));
    r
}

/// A check of one value.
pub(crate) fn check<T: std::fmt::Debug>(
    key: &'static str,
    value: T,
    ok: impl FnOnce(&T) -> bool,
    why: &'static str,
) -> Result<(), ConfigError> {
    if ok(&value) {
        Ok(())
    } else {
        Err(ConfigError {
            key,
            value: format!("{value:?}"),
            why,
        })
    }
}

pub(crate) fn positive(v: &f32) -> bool {
    v.is_finite() && *v > 0.0
}

pub(crate) fn unit_open(v: &f32) -> bool {
    *v > 0.0 && *v < 1.0
}

impl TrainConfig {
    /// Refuses values no run can use, naming the key.
    pub fn validate(&self) -> Result<(), ConfigError> {
        self.env.validate()?;
        self.skills.validate()?;
        self.sac.validate()?;
        self.her.validate()?;
        self.dcil.validate()?;
        self.baselines.validate()?;
        Ok(())
    }

    /// Parses TOML over the defaults and validates it (a `[dcil]` section silent on the
    /// practice settings reads them as off, as every text written without them meant:
    /// [`DcilConfig`]'s practice fields). An error is one line; a syntax or type
    /// error starts with `:LINE: ` (the caller prefixes the file name).
    pub fn from_toml(text: &str) -> Result<Self, String> {
        let c: Self = toml::from_str(text).map_err(|e| {
            let line = e
                .span()
                .map(|r| text.get(..r.start).unwrap_or(text).matches('\n').count() + 1);
            let msg = e.message().trim().replace('\n', " ");
            match line {
                Some(l) => format!(":{l}: {msg}"),
                None => format!(": {msg}"),
            }
        })?;
        c.validate().map_err(|e| format!(": {e}"))?;
        Ok(c)
    }

    /// A TOML document over `base` instead of the defaults: the keys it sets replace `base`'s
    /// (an environment's own settings are the base of a file naming that environment).
    pub fn from_toml_over(text: &str, base: &Self) -> Result<Self, String> {
        // Checked alone first, for the errors with line numbers.
        Self::from_toml(text)?;
        let over: toml::Table = toml::from_str(text).map_err(|e| format!(": {e}"))?;
        let mut merged: toml::Table =
            toml::from_str(&base.to_toml()).map_err(|e| format!(": {e}"))?;
        // Sections merge key by key; a key's value (an enum such as `sac.entropy` too) is
        // replaced whole.
        for (k, v) in over {
            match (merged.get_mut(&k), v) {
                (Some(toml::Value::Table(section)), toml::Value::Table(keys)) => {
                    section.extend(keys);
                }
                (_, v) => {
                    merged.insert(k, v);
                }
            }
        }
        let c: Self = merged
            .try_into()
            .map_err(|e: toml::de::Error| format!(": {e}"))?;
        c.validate().map_err(|e| format!(": {e}"))?;
        Ok(c)
    }

    /// About how many bytes a run with these settings holds at its peak, for states of
    /// `state` values, goals of `goal` and actions of `action`: the replay buffer (allocated
    /// whole at the start), the twin critics with their gradients, Adam moments, targets and
    /// the rollback copy, the batch's activations, and a checkpoint's serialised copy of it
    /// all. An upper estimate, for refusing settings that cannot fit before any allocation.
    pub fn memory_estimate(&self, state: usize, goal: usize, action: usize) -> u64 {
        let s = &self.sac;
        let f = 4u64;
        // One transition: state, next state, action, goal, reward; flags and tag; the
        // episode-end index beside it.
        let transition = (2 * state + action + goal + 1) as u64 * f + 8 + 8;
        let replay = (s.buffer_size as u64).saturating_mul(transition);
        let mut widths = vec![(state + goal + action) as u64];
        widths.extend(s.critic_hidden.iter().map(|&w| w as u64));
        widths.push(1);
        let params: u64 = widths
            .windows(2)
            .map(|w| w[0].saturating_mul(w[1]).saturating_add(w[1]))
            .fold(0u64, u64::saturating_add);
        // Two critics × (weights, gradients, two Adam moments, target, rollback copy).
        let critics = params.saturating_mul(2 * 6 * f);
        let hidden: u64 = s.critic_hidden.iter().map(|&w| w as u64).sum();
        // Per critic: pre-activations, activations and their gradients, for the batch and
        // for the target pass.
        let activations = (s.batch_size as u64)
            .saturating_mul(hidden)
            .saturating_mul(2 * 3 * 2 * f);
        replay
            .saturating_add(critics)
            .saturating_mul(2)
            .saturating_add(activations)
    }

    /// The configuration as a TOML document: every key, but those a newer version added
    /// are left out at their defaults, so that settings written before them read the same
    /// (a sweep finds its records by this text; [`Self::hash`] is of the same encoding).
    pub fn to_toml(&self) -> String {
        toml::to_string(self).unwrap_or_else(|e| format!("# not representable in TOML: {e}\n"))
    }

    /// The configuration as a TOML document with every key, those at their defaults too
    /// (`dcil config`: a file to read and edit). It reads back as the same configuration.
    pub fn to_toml_full(&self) -> String {
        with_every_key(|| self.to_toml())
    }

    /// A 64-bit FNV-1a hash of the canonical (postcard) encoding: equal settings, equal hash.
    pub fn hash(&self) -> u64 {
        // Every field serialises (a demo path is checked to be UTF-8 by `validate`).
        let bytes = postcard::to_allocvec(self).unwrap_or_default();
        fnv1a(&bytes)
    }
}

impl EnvConfig {
    /// Refuses an environment section no run can use, naming the key.
    pub fn validate(&self) -> Result<(), ConfigError> {
        if let Some(d) = &self.demo {
            check("env.demo", d, |d| d.to_str().is_some(), "must be UTF-8")?;
        }
        let e = self;
        check(
            "env.demo_clearance",
            e.demo_clearance,
            |c| (0.0..0.5).contains(c),
            "must be in [0, 0.5)",
        )?;
        check(
            "env.demo_jitter",
            e.demo_jitter,
            |j| (0.0..=0.1).contains(j),
            "must be in [0, 0.1]",
        )?;
        check(
            "env.demo_smooth",
            e.demo_smooth,
            |&k| k <= 50,
            "must be at most 50",
        )?;
        Ok(())
    }
}

#[cfg(test)]
mod tests_over {
    use super::*;

    #[test]
    fn the_full_toml_has_every_key_and_reads_back_the_same() {
        let c = TrainConfig::default();
        let full = c.to_toml_full();
        for key in [
            "eps_turn",
            "arc_end",
            "strict_stop",
            "bonus_deficit",
            "arrival_resets",
            "arrival_pool",
            "flag_hold",
            "method",
            "[baselines",
        ] {
            assert!(full.contains(key), "{key} missing:\n{full}");
        }
        assert_eq!(TrainConfig::from_toml(&full).unwrap(), c);
        // The plain text, and so the hash, are what they were.
        assert!(!c.to_toml().contains("arrival_pool"));
        assert_eq!(c.to_toml(), toml::to_string(&c).unwrap());
    }

    #[test]
    fn the_memory_estimate_sees_the_big_parts() {
        let c = TrainConfig::default();
        let small = c.memory_estimate(3, 2, 1);
        assert!(small > 1 << 20 && small < 4 << 30, "{small}");
        let mut wide = c.clone();
        wide.sac.critic_hidden = vec![4096; 200];
        // 200 layers of 4,096: 3.4e9 weights a critic, 13.4 GB each copy.
        assert!(wide.memory_estimate(3, 2, 1) > 100 << 30);
        let mut buffer = c;
        buffer.sac.buffer_size = 100_000_000;
        assert!(buffer.memory_estimate(3, 2, 1) > buffer.sac.buffer_size as u64 * 40);
    }

    #[test]
    fn a_file_over_a_base_keeps_the_base_where_it_is_silent() {
        let mut base = TrainConfig::default();
        base.sac.batch_size = 77;
        base.skills.eps_dist = 0.3;
        let c = TrainConfig::from_toml_over(
            "[skills]\nbeta = 3.0\n[sac]\nentropy = { fixed = 0.2 }\n",
            &base,
        )
        .unwrap();
        assert_eq!(
            (c.sac.batch_size, c.skills.eps_dist, c.skills.beta),
            (77, 0.3, 3.0)
        );
        assert_eq!(c.sac.entropy, crate::sac::EntropyCoef::Fixed(0.2));
        let e = TrainConfig::from_toml_over("[sac]\ngama = 1\n", &base).unwrap_err();
        assert!(e.starts_with(":2:"), "{e}");
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn environment_names_read_back_in_both_forms_and_keep_the_old_compact_bytes() {
        for n in ["maze", "fetch", "quad"] {
            let name: EnvName = n.parse().unwrap();
            let bytes = postcard::to_allocvec(&name).unwrap();
            assert_eq!(postcard::from_bytes::<EnvName>(&bytes).unwrap(), name);
            let mut c = TrainConfig::default();
            c.env.name = name.clone();
            let back = TrainConfig::from_toml(&c.to_toml()).unwrap();
            assert_eq!(back.env.name, name);
        }
        // The indices of the enum these names were.
        assert_eq!(postcard::to_allocvec(&EnvName::MAZE).unwrap(), [0]);
        assert_eq!(
            postcard::to_allocvec(&EnvName::named("fetch")).unwrap(),
            [1]
        );
        for bad in ["", "Maze", "1d", "a b", &"x".repeat(33)] {
            assert!(bad.parse::<EnvName>().is_err(), "{bad:?}");
        }
    }

    #[test]
    fn enums_parse_by_their_settings_names() {
        assert_eq!("no-bonus".parse::<Variant>(), Ok(Variant::NoBonus));
        let e = "fast".parse::<Variant>().unwrap_err();
        assert!(e.contains("full") && e.contains("neither"), "{e}");
        assert_eq!(
            "uniform".parse::<crate::dcil::Selection>(),
            Ok(crate::dcil::Selection::Uniform)
        );
        assert_eq!(
            "inverse-links".parse::<crate::dcil::Selection>(),
            Ok(crate::dcil::Selection::InverseLinks)
        );
    }

    #[test]
    fn variants_and_switches_are_one_to_one() {
        for v in Variant::ALL {
            assert_eq!(v.ablation().variant(), v);
        }
        assert_eq!(Ablation::default().variant(), Variant::Full);
    }

    #[test]
    fn the_defaults_are_valid_and_the_hash_follows_every_field() {
        let d = TrainConfig::default();
        d.validate().unwrap();
        assert_eq!(d.hash(), TrainConfig::default().hash());
        let mut e = d.clone();
        e.sac.tau = 0.01;
        assert_ne!(e.hash(), d.hash());
        let mut e = d.clone();
        e.env.demo = Some("a.csv".into());
        assert_ne!(e.hash(), d.hash());
    }

    #[test]
    fn bad_values_name_their_key() {
        let mut c = TrainConfig::default();
        c.sac.gamma = 1.5;
        let e = c.validate().unwrap_err();
        assert_eq!(e.key, "sac.gamma");
        assert_eq!(e.to_string(), "`sac.gamma` = 1.5: must be in (0, 1)");
        let mut c = TrainConfig::default();
        c.dcil.eval_every = 0;
        assert_eq!(c.validate().unwrap_err().key, "dcil.eval_every");
        let mut c = TrainConfig::default();
        c.sac.buffer_size = 10;
        assert_eq!(c.validate().unwrap_err().key, "sac.buffer_size");
        let mut c = TrainConfig::default();
        c.sac.entropy = EntropyCoef::Fixed(f32::NAN);
        assert_eq!(c.validate().unwrap_err().key, "sac.entropy.fixed");
    }

    #[test]
    fn the_defaults_round_trip_and_an_empty_file_is_the_defaults() {
        let d = TrainConfig::default();
        assert_eq!(TrainConfig::from_toml(&d.to_toml()).unwrap(), d);
        assert_eq!(TrainConfig::from_toml("").unwrap(), d);
    }

    #[test]
    fn settings_written_without_the_practice_keys_read_as_off_and_every_text_round_trips() {
        let d = TrainConfig::default();
        assert!(d.dcil.practice_resets > 0.0 && d.dcil.practice_unsolved);
        let mut off = d.clone();
        (off.dcil.practice_resets, off.dcil.practice_unsolved) = (0.0, false);
        let text = off.to_toml();
        assert!(!text.contains("practice"));
        assert_eq!(TrainConfig::from_toml(&text).unwrap(), off);
        // A file over the defaults that does not name them keeps the defaults' practice.
        let over = TrainConfig::from_toml_over("[dcil]\nmax_steps = 5000\n", &d).unwrap();
        assert_eq!(over.dcil.practice_resets, d.dcil.practice_resets);
        assert!(over.dcil.practice_unsolved);
    }

    #[test]
    fn a_file_sets_only_the_keys_it_names() {
        let c = TrainConfig::from_toml(
            "seed = 7\n[ablation]\nchaining_bonus = false\n[sac]\ngamma = 0.95\n",
        )
        .unwrap();
        assert_eq!((c.seed, c.sac.gamma), (7, 0.95));
        assert_eq!(c.ablation.variant(), Variant::NoBonus);
        // Every other key of a section it opens keeps the section's default.
        let d = TrainConfig::default();
        assert_eq!(c.sac.critic_hidden, d.sac.critic_hidden);
        assert_eq!(c.sac.entropy, d.sac.entropy);
        assert_eq!(c.dcil, d.dcil);
    }

    #[test]
    fn unknown_keys_and_bad_values_name_the_key_and_line() {
        let e = TrainConfig::from_toml("seed = 1\n[sac]\ngama = 0.9\n").unwrap_err();
        assert!(e.starts_with(":3:") && e.contains("gama"), "{e}");
        let e = TrainConfig::from_toml("[sac]\ngamma = 1.5\n").unwrap_err();
        assert!(e.contains("`sac.gamma`") && e.contains("1.5"), "{e}");
        let e = TrainConfig::from_toml("[her]\nrelabel_fraction = -0.1\n").unwrap_err();
        assert!(e.contains("`her.relabel_fraction`"), "{e}");
        let e = TrainConfig::from_toml("[dcil]\nbonus = \"fast\"\n").unwrap_err();
        assert!(e.starts_with(":2:") && e.contains("fast"), "{e}");
        let e = TrainConfig::from_toml("[dcil]\nmax_steps = \"many\"\n").unwrap_err();
        assert!(e.starts_with(":2:"), "{e}");
        let e = TrainConfig::from_toml("[sac]\ncritic_hidden = []\n").unwrap_err();
        assert!(e.contains("`sac.critic_hidden`"), "{e}");
        assert!(!e.contains('\n'));
    }
}
