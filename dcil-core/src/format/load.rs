use super::{BlobView, LoadError, Meta, Provenance};
use crate::goal::{GoalDim, GoalSpace};
use crate::nn::{Mlp, MlpParams, ObsNormalizer};
use crate::policy::{ActionBounds, GoalPolicy, PolicyScratch};
use crate::skill::{Skill, SkillTable};

/// A policy loaded from a blob and checked, golden vector included. Nothing in it can fail.
#[derive(Debug, Clone)]
pub struct LoadedPolicy<
    'w,
    const S: usize,
    const G: usize,
    const IN: usize,
    const H1: usize,
    const H2: usize,
    const A: usize,
    const N: usize,
> {
    /// The deterministic policy.
    pub policy: GoalPolicy<'w, S, G, IN, H1, H2, A>,
    /// The goal projection.
    pub goal_space: GoalSpace<S, G>,
    /// The skills and the initial state.
    pub skills: SkillTable<S, G, N>,
    /// Where the blob came from.
    pub provenance: Provenance,
    /// The blob's CRC-32, a short identity for logs.
    pub crc: u32,
}

/// Loads a blob whose weights are decoded into the caller's `params` (RAM). On error `params`
/// holds unspecified values and no policy exists.
pub fn load_into<
    'w,
    const S: usize,
    const G: usize,
    const IN: usize,
    const H1: usize,
    const H2: usize,
    const A: usize,
    const N: usize,
>(
    blob: &[u8],
    params: &'w mut MlpParams<IN, H1, H2, A>,
) -> Result<LoadedPolicy<'w, S, G, IN, H1, H2, A, N>, LoadError> {
    let view = BlobView::parse(blob)?;
    check_shape::<S, G, H1, H2, A, N>(view.meta())?;
    params
        .fill_from_le_bytes(view.weights_le())
        .map_err(|e| LoadError::ShapeMismatch {
            what: "weight bytes",
            expected: e.expected,
            found: e.found,
        })?;
    let params: &'w MlpParams<IN, H1, H2, A> = params;
    finish(&view, params.view())
}

/// Loads a blob whose weights the caller already holds as `f32` (for example the blob's own
/// weight section in flash, viewed as `[f32]` at [`BlobView::weights_offset`]). Every weight of
/// `weights` must equal the blob's, bit for bit.
pub fn load_in_place<
    'w,
    const S: usize,
    const G: usize,
    const IN: usize,
    const H1: usize,
    const H2: usize,
    const A: usize,
    const N: usize,
>(
    blob: &[u8],
    weights: &'w [f32],
) -> Result<LoadedPolicy<'w, S, G, IN, H1, H2, A, N>, LoadError> {
    let view = BlobView::parse(blob)?;
    check_shape::<S, G, H1, H2, A, N>(view.meta())?;
    if weights.len() != view.weight_count() {
        return Err(LoadError::WeightViewMismatch {
            index: view.weight_count(),
        });
    }
    if let Some(index) = weights
        .iter()
        .zip(view.weights())
        .position(|(a, b)| a.to_bits() != b.to_bits())
    {
        return Err(LoadError::WeightViewMismatch { index });
    }
    let mlp = Mlp::from_flat(weights).map_err(|_| LoadError::WeightViewMismatch {
        index: view.weight_count(),
    })?;
    finish(&view, mlp)
}

fn check_shape<
    const S: usize,
    const G: usize,
    const H1: usize,
    const H2: usize,
    const A: usize,
    const N: usize,
>(
    meta: &Meta,
) -> Result<(), LoadError> {
    let a = &meta.arch;
    for (what, expected, found) in [
        ("state dimension", S, usize::from(a.state)),
        ("goal dimension", G, usize::from(a.goal)),
        ("hidden width 1", H1, usize::from(a.hidden[0])),
        ("hidden width 2", H2, usize::from(a.hidden[1])),
        ("action dimension", A, usize::from(a.action)),
    ] {
        if expected != found {
            return Err(LoadError::ShapeMismatch {
                what,
                expected,
                found,
            });
        }
    }
    if meta.skills.len() > N {
        return Err(LoadError::ShapeMismatch {
            what: "skill capacity",
            expected: N,
            found: meta.skills.len(),
        });
    }
    Ok(())
}

fn array<const K: usize>(v: &[f32]) -> [f32; K] {
    let mut a = [0.0; K];
    for (d, s) in a.iter_mut().zip(v) {
        *d = *s;
    }
    a
}

fn finish<
    'w,
    const S: usize,
    const G: usize,
    const IN: usize,
    const H1: usize,
    const H2: usize,
    const A: usize,
    const N: usize,
>(
    view: &BlobView<'_>,
    mlp: Mlp<'w, IN, H1, H2, A>,
) -> Result<LoadedPolicy<'w, S, G, IN, H1, H2, A, N>, LoadError> {
    let meta = view.meta();
    let normalizer = ObsNormalizer {
        mean: array(&meta.norm_mean),
        inv_std: array(&meta.norm_inv_std),
        clip: meta.norm_clip,
    };
    let bounds =
        ActionBounds::new(array(&meta.action_low), array(&meta.action_high)).map_err(|e| {
            LoadError::InvalidValue {
                what: "action bounds (low < high)",
                index: e.index,
            }
        })?;
    let mut dims = [GoalDim::position(0); G];
    for (d, s) in dims.iter_mut().zip(&meta.goal_space) {
        *d = *s;
    }
    let goal_space = GoalSpace::new(dims).map_err(|e| LoadError::InvalidValue {
        what: "goal space index",
        index: e.goal_dim,
    })?;
    let mut skills: heapless::Vec<Skill<G>, N> = heapless::Vec::new();
    for s in &meta.skills {
        let skill = Skill {
            goal: array(&s.goal),
            eps: s.eps,
            budget: s.budget,
        };
        skills.push(skill).map_err(|_| LoadError::ShapeMismatch {
            what: "skill capacity",
            expected: N,
            found: meta.skills.len(),
        })?;
    }
    let skills = SkillTable::new(array(&meta.initial_state), &skills).map_err(|_| {
        LoadError::InvalidValue {
            what: "skill table",
            index: 0,
        }
    })?;
    let policy = GoalPolicy::new(normalizer, mlp, bounds).map_err(|_| LoadError::InvalidValue {
        what: "normaliser",
        index: 0,
    })?;

    let mut scratch = PolicyScratch::ZERO;
    scratch.input = array(&meta.golden_input);
    let mut out = [0.0; A];
    policy.act_on_input(&mut scratch, &mut out);
    for (index, (got, want)) in out.iter().zip(&meta.golden_output).enumerate() {
        if got.to_bits() != want.to_bits() {
            return Err(LoadError::GoldenMismatch {
                index,
                expected_bits: want.to_bits(),
                found_bits: got.to_bits(),
            });
        }
    }
    Ok(LoadedPolicy {
        policy,
        goal_space,
        skills,
        provenance: meta.provenance.clone(),
        crc: view.crc(),
    })
}
