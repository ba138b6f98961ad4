//! The typed loaders: a blob, checked by the one metadata decoder ([`MetaView`]), read into
//! the compiled policy type.

use super::blob::{Frame, check_weights, frame};
use super::{F32s, LoadError, MetaView, Provenance, WeightKind, int8};
use crate::goal::GoalSpace;
use crate::nn::{Actor, Mlp, MlpParams, ObsNormalizer};
use crate::policy::{ActionBounds, GoalPolicy, PolicyScratch};
use crate::skill::{Skill, SkillError, SkillTable};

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
    /// The skills (a chained run starts at skill 0's start).
    pub skills: SkillTable<S, G, N>,
    /// Where the blob came from.
    pub provenance: Provenance,
    /// The blob's CRC-32, a short identity for logs.
    pub crc: u32,
}

/// Loads a blob whose f32 weights are decoded into the caller's `params` (RAM); an int8 blob's
/// network borrows the blob instead (`params` is not used). On error `params` holds
/// unspecified values and no policy exists.
#[inline(always)]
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
    blob: &'w [u8],
    params: &'w mut MlpParams<IN, H1, H2, A>,
) -> Result<LoadedPolicy<'w, S, G, IN, H1, H2, A, N>, LoadError> {
    let (f, meta) = checked::<S, G, IN, H1, H2, A>(blob)?;
    if f.kind == WeightKind::Int8 {
        return finish(&meta, f.crc, int8_actor(&f)?);
    }
    params
        .fill_from_le_bytes(f.weights)
        .map_err(|e| LoadError::ShapeMismatch {
            what: "weight bytes",
            expected: e.expected,
            found: e.found,
        })?;
    let params: &'w MlpParams<IN, H1, H2, A> = params;
    finish(&meta, f.crc, params.view().into())
}

/// The int8 network over a checked frame's section.
fn int8_actor<'w, const IN: usize, const H1: usize, const H2: usize, const A: usize>(
    f: &Frame<'w>,
) -> Result<Actor<'w, IN, H1, H2, A>, LoadError> {
    int8::qmlp(f.weights)
        .map(Actor::Int8)
        .ok_or(LoadError::WeightViewMismatch {
            index: f.weight_count,
        })
}

/// Loads a blob whose weights the caller already holds as `f32` (for example the blob's own
/// weight section in flash, viewed as `[f32]` at [`weights_section`](super::weights_section)).
/// Every word of `weights` must equal the blob's weight section, bit for bit; an int8 blob's
/// network reads its section in place from `blob`.
#[inline(always)]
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
    blob: &'w [u8],
    weights: &'w [f32],
) -> Result<LoadedPolicy<'w, S, G, IN, H1, H2, A, N>, LoadError> {
    let (f, meta) = checked::<S, G, IN, H1, H2, A>(blob)?;
    if weights.len() != f.weight_count {
        return Err(LoadError::WeightViewMismatch {
            index: f.weight_count,
        });
    }
    let (words, _) = f.weights.as_chunks::<4>();
    if let Some(index) = weights
        .iter()
        .zip(words)
        .position(|(a, b)| a.to_bits() != u32::from_le_bytes(*b))
    {
        return Err(LoadError::WeightViewMismatch { index });
    }
    let actor = match f.kind {
        WeightKind::Int8 => int8_actor(&f)?,
        WeightKind::F32 => Mlp::from_flat(weights)
            .map_err(|_| LoadError::WeightViewMismatch {
                index: f.weight_count,
            })?
            .into(),
    };
    finish(&meta, f.crc, actor)
}

/// The frame, the metadata with its sizes compared with the compiled ones, and the weight
/// section's length and values.
#[inline(always)]
fn checked<
    const S: usize,
    const G: usize,
    const IN: usize,
    const H1: usize,
    const H2: usize,
    const A: usize,
>(
    blob: &[u8],
) -> Result<(Frame<'_>, MetaView<'_>), LoadError> {
    let f = frame(blob)?;
    let meta = MetaView::parse(f.meta)?;
    let a = meta.arch;
    for (what, expected, found) in [
        ("state dimension", S, usize::from(a.state)),
        ("goal dimension", G, usize::from(a.goal)),
        ("hidden width 1", H1, usize::from(a.hidden[0])),
        ("hidden width 2", H2, usize::from(a.hidden[1])),
        ("action dimension", A, usize::from(a.action)),
        ("policy input", IN, a.input()),
    ] {
        if expected != found {
            return Err(LoadError::ShapeMismatch {
                what,
                expected,
                found,
            });
        }
    }
    check_weights(&f, &meta)?;
    Ok((f, meta))
}

/// `run` as `[f32; K]`; the sizes were compared with the compiled ones, so this only fails if
/// a caller's `IN` is not `S + G`.
fn array<const K: usize>(what: &'static str, run: F32s<'_>) -> Result<[f32; K], LoadError> {
    run.to_array().ok_or(LoadError::ShapeMismatch {
        what,
        expected: K,
        found: run.len(),
    })
}

#[inline(always)]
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
    meta: &MetaView<'_>,
    crc: u32,
    actor: Actor<'w, IN, H1, H2, A>,
) -> Result<LoadedPolicy<'w, S, G, IN, H1, H2, A, N>, LoadError> {
    let normalizer = ObsNormalizer {
        mean: array("normaliser mean", meta.norm_mean)?,
        inv_std: array("normaliser inv_std", meta.norm_inv_std)?,
        clip: meta.norm_clip,
    };
    let bounds = ActionBounds::new(
        array("action low", meta.action_low)?,
        array("action high", meta.action_high)?,
    )
    .map_err(|e| LoadError::InvalidValue {
        what: "action bounds (low < high)",
        index: e.index,
    })?;
    if meta.goal_space.len() != G {
        return Err(LoadError::ShapeMismatch {
            what: "goal space",
            expected: G,
            found: meta.goal_space.len(),
        });
    }
    let mut dims = [crate::goal::GoalDim::position(0); G];
    for (d, m) in dims.iter_mut().zip(&meta.goal_space) {
        *d = *m;
    }
    let goal_space = GoalSpace::new(dims).map_err(|e| LoadError::InvalidValue {
        what: "goal space index",
        index: e.goal_dim,
    })?;
    // Sizes were compared with the compiled ones, so every skill converts; `map_while` and the
    // count check keep that an error rather than an assumption.
    let skills = SkillTable::from_skills(meta.skills().map_while(|s| {
        Some(Skill {
            start: s.start.to_array()?,
            goal: s.goal.to_array()?,
            eps: s.eps,
            budget: s.budget,
        })
    }))
    .map_err(|e| match e {
        SkillError::TooMany { capacity } => LoadError::ShapeMismatch {
            what: "skill capacity",
            expected: capacity,
            found: meta.skill_count(),
        },
        SkillError::BudgetTooLong { skill } => LoadError::InvalidValue {
            what: "skill budget (over MAX_BUDGET)",
            index: skill,
        },
        _ => LoadError::InvalidValue {
            what: "skill table",
            index: 0,
        },
    })?;
    if skills.len() != meta.skill_count() {
        return Err(LoadError::ShapeMismatch {
            what: "skills",
            expected: meta.skill_count(),
            found: skills.len(),
        });
    }
    let policy = GoalPolicy::new(normalizer, actor, bounds)
        .map_err(|_| LoadError::InvalidValue {
            what: "normaliser",
            index: 0,
        })?
        .with_goal_encoding(goal_space, meta.goal_encoding);

    let mut scratch = PolicyScratch::ZERO;
    scratch.input = array("golden input", meta.golden_input)?;
    let mut out = [0.0; A];
    policy.act_on_input(&mut scratch, &mut out);
    for (index, (got, want)) in out.iter().zip(meta.golden_output.iter()).enumerate() {
        if got.to_bits() != want.to_bits() {
            return Err(LoadError::GoldenMismatch {
                index,
                expected_bits: want.to_bits(),
                found_bits: got.to_bits(),
            });
        }
    }
    let code_rev = heapless::String::try_from(meta.code_rev).map_err(|_| LoadError::Decode)?;
    Ok(LoadedPolicy {
        policy,
        goal_space,
        skills,
        provenance: Provenance {
            seed: meta.seed,
            config_hash: meta.config_hash,
            code_rev,
        },
        crc,
    })
}
