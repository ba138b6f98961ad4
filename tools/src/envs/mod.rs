//! What the tool does for one environment, behind one trait: its settings, its
//! demonstrations, preparing and training a job, and the run's files and figures. [`of`] is
//! the one place that picks an environment, and the one place the `fetch` feature switches.
//! A new robot is one module here, one line in [`of`], and its crate.

use std::path::{Path, PathBuf};
use std::sync::atomic::AtomicBool;

use dcil_core::format::{Arch, MetaView};
use dcil_train::config::{EnvName, TrainConfig};

use crate::job::{Control, Ended, Summary};
use crate::plot::CurvePoint;

/// The blob methods of an `impl Environment` whose device policy module is `$policy` and whose
/// simulator `$make()` builds from nothing: `load_check`, `chain` and `noisy_chains` (zones up
/// to `$last_zone`), `quantize`, calibrated on its own chained run, and the train-end
/// robustness noise [`crate::blob::Noise::ROBUSTNESS`].
macro_rules! simulated_blob_methods {
    ($policy:ident, $make:path, $last_zone:expr) => {
        fn robustness_noise(&self) -> Option<crate::blob::Noise> {
            Some(crate::blob::Noise::ROBUSTNESS)
        }

        fn load_check(&self, bytes: &[u8]) -> Result<(), String> {
            let mut p = Box::new($policy::Params::ZERO);
            $policy::load_into(bytes, &mut p)
                .map(|_| ())
                .map_err(|e| e.to_string())
        }

        fn chain(
            &self,
            bytes: &[u8],
            _at: &crate::blob::BlobAt<'_>,
        ) -> Result<crate::blob::ExactChain, String> {
            let mut p = Box::new($policy::Params::ZERO);
            let l = $policy::load_into(bytes, &mut p).map_err(|e| e.to_string())?;
            Ok(crate::blob::chain_loaded(&mut $make(), &l, $last_zone))
        }

        fn noisy_chains(
            &self,
            blobs: &[&[u8]],
            _at: &crate::blob::BlobAt<'_>,
            noise: crate::blob::Noise,
            norm_floor: f32,
            rule: dcil_core::TimeoutRule,
        ) -> Result<Vec<crate::blob::NoisyChains>, String> {
            let mut p = Box::new($policy::Params::ZERO);
            blobs
                .iter()
                .map(|b| {
                    let l = $policy::load_into(b, &mut p).map_err(|e| e.to_string())?;
                    crate::blob::noisy_loaded(|| Ok($make()), &l, noise, norm_floor, rule)
                })
                .collect()
        }

        fn quantize(
            &self,
            _dir: &std::path::Path,
            bytes: &[u8],
            flat: &[f32],
            meta: &dcil_core::format::MetaView<'_>,
        ) -> Result<(Vec<u8>, crate::quantize::Report), String> {
            let mut p = Box::new($policy::Params::ZERO);
            let l = $policy::load_into(bytes, &mut p).map_err(|e| e.to_string())?;
            crate::quantize::quantize_loaded(&mut $make(), &l, flat, meta, |b| {
                let mut q = Box::new($policy::Params::ZERO);
                let l = $policy::load_into(b, &mut q).map_err(|e| e.to_string())?;
                Ok(dcil_train::chain_eval::run_loaded(&mut $make(), &l))
            })
        }
    };
}

#[cfg(feature = "fetch")]
pub mod fetch;
pub mod maze;
pub mod quad;

/// Why `--env fetch` fails in a build without the feature.
#[cfg(not(feature = "fetch"))]
pub const FETCH_NOT_BUILT: &str = "this dcil was built without the Fetch task: `bash ci.sh mujoco` once, \
     `source target/mujoco/env.sh`, then `cargo build --release -p dcil-tools --features fetch`";

/// An environment the tool trains on.
pub trait Environment: Sync {
    /// Its name: `--env NAME` and the settings' `env.name`.
    fn name(&self) -> EnvName;
    /// The figures its runs draw into a run directory, by file name (besides the tool's own
    /// files): `--force` may replace them.
    fn figure_files(&self) -> &'static [&'static str];
    /// The settings `--env NAME` starts from.
    fn defaults(&self) -> TrainConfig;
    /// The run directory `dcil train` writes when given no `--out`.
    fn default_out(&self) -> &'static str;
    /// State, goal and action sizes (the memory estimate).
    fn dims(&self) -> (usize, usize, usize);
    /// Whether its runs are measured in zones (the maze's 23): a sweep then draws the zones
    /// figure.
    fn zones(&self) -> bool;
    /// Whether the paper's baselines (BC, Backplay, PWIL) run on it.
    fn runs_baselines(&self) -> bool;
    /// The names `env.goal` may take, its default first, where it has more than one goal
    /// space; none: `env.goal` is refused.
    fn goal_spaces(&self) -> &'static [&'static str] {
        &[]
    }
    /// Whether its blob methods take a policy of `shape` ([`shape_of`]): its device policy's
    /// ([`Environment::policy_shape`]), and those of its other goal spaces.
    fn accepts_shape(&self, shape: (usize, usize, [usize; 2], usize)) -> bool {
        self.policy_shape() == shape
    }
    /// How a summary names the demonstration the environment generates for `c` (no file).
    fn generated_name(&self, c: &TrainConfig) -> String;
    /// Loads and cuts the demonstration `c` names, and checks what can be checked before the
    /// first env step.
    fn prepare(&self, c: &TrainConfig) -> Result<Box<dyn Prepared>, String>;
    /// Its device policy's shape: state and goal sizes, hidden widths, actions.
    fn policy_shape(&self) -> (usize, usize, [usize; 2], usize);
    /// Loads `bytes` as its device policy, the golden check included (`dcil inspect`).
    fn load_check(&self, bytes: &[u8]) -> Result<(), String>;
    /// One exact chained run of its device policy `bytes` (from `at`) in its simulator
    /// (`dcil eval`).
    fn chain(
        &self,
        _bytes: &[u8],
        _at: &crate::blob::BlobAt<'_>,
    ) -> Result<crate::blob::ExactChain, String> {
        Err(self.no_eval())
    }
    /// Chained runs of each of its device policies `blobs` (from `at`) under `noise` (`dcil
    /// eval --action-noise …`), each normaliser floored at `norm_floor` input units (0: as it
    /// is), each chain going on after a timeout or ending there as `rule` says
    /// ([`crate::blob::noisy_loaded`]); what the blobs share is loaded once.
    fn noisy_chains(
        &self,
        _blobs: &[&[u8]],
        _at: &crate::blob::BlobAt<'_>,
        _noise: crate::blob::Noise,
        _norm_floor: f32,
        _rule: dcil_core::TimeoutRule,
    ) -> Result<Vec<crate::blob::NoisyChains>, String> {
        Err(self.no_eval())
    }
    /// Its simulator's own perturbation of a start, as a phrase (`dcil eval --start-perturb`),
    /// where it has one.
    fn start_perturbation(&self) -> Option<&'static str> {
        None
    }
    /// The noise every `dcil train` of it measures its exported policies under (f32 and int8,
    /// in `summary.json`), if it has one.
    fn robustness_noise(&self) -> Option<crate::blob::Noise> {
        None
    }
    /// Why `dcil eval` does not chain its policies, where it does not.
    fn no_eval(&self) -> String {
        format!(
            "`dcil eval` does not chain {} policies here (a run's chain is its final evaluation in summary.json; `dcil inspect` checks any blob)",
            self.name()
        )
    }
    /// The int8 form of the f32 policy `bytes` of the run in `dir` (weights `flat`, metadata
    /// `meta`), calibrated on its own chained run, and both chains (`dcil quantize`).
    fn quantize(
        &self,
        dir: &Path,
        bytes: &[u8],
        flat: &[f32],
        meta: &MetaView<'_>,
    ) -> Result<(Vec<u8>, crate::quantize::Report), String>;
}

/// A job's demonstration and skills, checked and ready to train.
pub trait Prepared: std::fmt::Debug {
    /// The digest of the demonstration's states (what a checkpoint is sealed to).
    fn digest(&self) -> u64;
    /// The demonstration as its file's text, and a line that describes it (`dcil demo`;
    /// `name` names it).
    fn demo_file(&self, c: &TrainConfig, name: &str) -> (String, String);
    /// Trains the job (from a checkpoint, when `ctl` has one).
    fn run(self: Box<Self>, c: &TrainConfig, ctl: Control<'_>) -> Result<Ended, String>;
}

/// A finished run's own data, for its run directory: the demonstration's file and the
/// figures.
pub trait RunData: std::fmt::Debug {
    /// The demonstration file's name and text.
    fn demo_file(&self) -> (&'static str, String);
    /// Draws the run's figures into `dir` (`blob` is empty for a baseline).
    fn figures(
        &self,
        dir: &Path,
        blob: &[u8],
        curve: &[CurvePoint],
        summary: &Summary,
        title: &str,
        stop: &AtomicBool,
    ) -> Result<Vec<PathBuf>, String>;
}

/// Every environment of this build: the one place that picks environments (a new robot is
/// one line here).
pub fn all() -> &'static [&'static dyn Environment] {
    &[
        &maze::Maze,
        #[cfg(feature = "fetch")]
        &fetch::Fetch,
        &quad::QuadEnv,
    ]
}

/// The environment `name` names.
pub fn of(name: &EnvName) -> Result<&'static dyn Environment, String> {
    match all().iter().find(|e| e.name() == *name) {
        Some(e) => Ok(*e),
        #[cfg(not(feature = "fetch"))]
        None if name.as_str() == "fetch" => Err(FETCH_NOT_BUILT.to_owned()),
        None => Err(format!(
            "no environment `{name}` in this build (it has: {})",
            all()
                .iter()
                .map(|e| e.name().to_string())
                .collect::<Vec<_>>()
                .join(", ")
        )),
    }
}

/// A blob's policy shape as [`Environment::policy_shape`] gives it.
pub fn shape_of(arch: Arch) -> (usize, usize, [usize; 2], usize) {
    (
        usize::from(arch.state),
        usize::from(arch.goal),
        [usize::from(arch.hidden[0]), usize::from(arch.hidden[1])],
        usize::from(arch.action),
    )
}

/// The environment of this build whose device policy has the blob's shape `arch`.
pub fn for_blob(arch: Arch) -> Result<&'static dyn Environment, String> {
    let shape = shape_of(arch);
    all()
        .iter()
        .copied()
        .find(|e| e.accepts_shape(shape))
        .ok_or_else(|| {
            format!(
                "no environment of this build has a policy of this shape ({} + {} inputs, hidden {:?}, {} actions; the maze's is {:?}{})",
                arch.state,
                arch.goal,
                arch.hidden,
                arch.action,
                maze::Maze.policy_shape(),
                if cfg!(feature = "fetch") {
                    ""
                } else {
                    "; a Fetch policy needs a build with the `fetch` feature"
                }
            )
        })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_environment_has_a_valid_name_of_its_own_and_its_settings_name_it() {
        let names: Vec<_> = all().iter().map(|e| e.name()).collect();
        for (i, n) in names.iter().enumerate() {
            assert!(EnvName::is_valid(n.as_str()), "{n}");
            assert!(!names[..i].contains(n), "{n} twice");
            let e = of(n).unwrap();
            assert_eq!(e.defaults().env.name, *n);
            assert_eq!(e.defaults().validate(), Ok(()));
        }
        let err = of(&"nope".parse().unwrap()).err().unwrap();
        assert!(err.contains("it has: maze"), "{err}");
    }
}
