//! From trained networks to dcil-core's fixed-size policy.
//!
//! The actor's two hidden layers are copied as they are; of its output layer only the mean
//! head (the first `A` rows) is kept, since the deployed policy is SAC's deterministic action
//! `tanh(mean)`.

use dcil_core::MlpParams;

use crate::nn::Mlp;
use crate::quant::Int8Actor;

/// The trained actor does not have the shape of the fixed-size policy type.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ExportShapeError {
    /// The trained actor's layer sizes.
    pub trained: Vec<usize>,
    /// The sizes the policy type needs (`[IN, H1, H2, 2·A]`).
    pub wanted: [usize; 4],
}

impl std::fmt::Display for ExportShapeError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "actor has layers {:?}, the policy type needs {:?}",
            self.trained, self.wanted
        )
    }
}

impl std::error::Error for ExportShapeError {}

/// The actor's weights in dcil-core's flat order, mean head only: all of layers 1 and 2, then
/// the first `a` rows of the output layer (row-major) and their biases.
fn mean_head(actor: &Mlp, a: usize) -> Vec<f32> {
    let mut weights = Vec::with_capacity(actor.params().len());
    for l in 0..2 {
        let (w, b) = actor.layer(l);
        weights.extend_from_slice(w);
        weights.extend_from_slice(b);
    }
    let (w3, b3) = actor.layer(2);
    let h2 = actor.sizes()[2];
    weights.extend_from_slice(&w3[..a * h2]);
    weights.extend_from_slice(&b3[..a]);
    weights
}

/// Copies the actor's weights into dcil-core's parameters (mean head only).
pub fn actor_params<const IN: usize, const H1: usize, const H2: usize, const A: usize>(
    actor: &Mlp,
) -> Result<MlpParams<IN, H1, H2, A>, ExportShapeError> {
    let wanted = [IN, H1, H2, 2 * A];
    if actor.sizes() != wanted {
        return Err(ExportShapeError {
            trained: actor.sizes().to_vec(),
            wanted,
        });
    }
    let mut p = MlpParams::ZERO;
    for (d, v) in p.iter_mut().zip(mean_head(actor, A)) {
        *d = v;
    }
    Ok(p)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::norm::RunningNorm;
    use crate::sac::{Sac, SacConfig};
    use dcil_core::{ActionBounds, GoalPolicy, PolicyScratch};
    use rand_core::SeedableRng;
    use rand_xoshiro::Xoshiro256PlusPlus;

    #[test]
    fn trainer_and_core_deterministic_actions_are_bit_identical() {
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(3);
        let cfg = SacConfig {
            batch_size: 4,
            critic_hidden: vec![16],
            ..SacConfig::sb3()
        };
        let mut sac = Sac::new(cfg, 5, 2, [32, 24], &mut rng);
        let mut norm = RunningNorm::new(5, 10.0);
        for k in 0..50 {
            norm.update(&[k as f32 * 0.1, 2.0, (k as f32).sin(), 1.0, -(k as f32)]);
        }
        let params = actor_params::<5, 32, 24, 2>(sac.actor()).unwrap();
        let bounds = ActionBounds::new([-1.0; 2], [1.0; 2]).unwrap();
        let policy: GoalPolicy<'_, 3, 2, 5, 32, 24, 2> =
            GoalPolicy::new(norm.snapshot().unwrap(), params.view(), bounds).unwrap();
        let mut scratch = PolicyScratch::ZERO;
        let mut obs = [0.0; 5];
        for k in 0..200 {
            let x: [f32; 5] = std::array::from_fn(|i| ((k * 5 + i) as f32 * 0.37).sin() * 4.0);
            norm.normalize(&x, &mut obs);
            let mut trainer = [0.0; 2];
            sac.act_deterministic(&obs, &mut trainer);
            let mut device = [0.0; 2];
            scratch.input = x;
            policy.act_on_input(&mut scratch, &mut device);
            assert_eq!(
                trainer.map(f32::to_bits),
                device.map(f32::to_bits),
                "input {x:?}"
            );
        }
    }

    #[test]
    fn wrong_shapes_are_refused() {
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(3);
        let sac = Sac::new(
            SacConfig {
                batch_size: 4,
                ..SacConfig::sb3()
            },
            5,
            1,
            [8, 8],
            &mut rng,
        );
        let e = actor_params::<5, 8, 16, 1>(sac.actor()).unwrap_err();
        assert_eq!(e.wanted, [5, 8, 16, 2]);
        assert_eq!(e.trained, vec![5, 8, 8, 2]);
    }
}

/// Why a blob could not be made.
#[derive(Debug, Clone, PartialEq)]
pub enum ExportError {
    /// The actor is not a two-hidden-layer network of the task's sizes.
    Shape(String),
    /// More goal, state or action dimensions than the format holds.
    Capacity(&'static str),
    /// dcil-core refused to write the blob.
    Encode(dcil_core::format::EncodeError),
}

impl std::fmt::Display for ExportError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Self::Shape(s) => write!(f, "cannot export: {s}"),
            Self::Capacity(what) => write!(f, "cannot export: too many {what} for the blob format"),
            Self::Encode(e) => write!(f, "cannot export: {e}"),
        }
    }
}

impl std::error::Error for ExportError {}

pub use crate::config::fnv1a;

/// The code revision compiled in (git commit, or "unknown").
pub const CODE_REV: &str = env!("DCIL_CODE_REV");

fn vec<const C: usize>(
    v: &[f32],
    what: &'static str,
) -> Result<heapless::Vec<f32, C>, ExportError> {
    heapless::Vec::from_slice(v).map_err(|_| ExportError::Capacity(what))
}

/// What a policy blob is made of: the trained agent, its frozen normaliser, the skills, the
/// task's goal space and action bounds, the goal encoding and the provenance.
#[derive(Debug, Clone, Copy)]
pub struct BlobSource<'a, const S: usize, const G: usize, const A: usize, const N: usize> {
    /// The trained agent (its actor is exported).
    pub sac: &'a crate::sac::Sac,
    /// The observation statistics, frozen.
    pub norm: &'a crate::norm::RunningNorm,
    /// The skills, in chain order.
    pub table: &'a dcil_core::SkillTable<S, G, N>,
    /// The goal projection.
    pub space: &'a dcil_core::GoalSpace<S, G>,
    /// The action bounds.
    pub bounds: &'a dcil_core::ActionBounds<A>,
    /// How the goal enters the policy input.
    pub encoding: dcil_core::GoalEncoding,
    /// The training seed.
    pub seed: u64,
    /// The hash of the training configuration.
    pub config_hash: u64,
}

/// Writes the trained actor, the frozen normaliser, the skills and the provenance as a policy
/// blob. The golden vector is the deterministic action at the chain's first input
/// `[initial state, g_0]`, computed with dcil-core's kernels (so the typed loader reproduces it
/// bit for bit).
pub fn policy_blob<const S: usize, const G: usize, const A: usize, const N: usize>(
    src: &BlobSource<'_, S, G, A, N>,
) -> Result<Vec<u8>, ExportError> {
    actor_sizes::<S, G, A>(src.sac)?;
    let weights = mean_head(src.sac.actor(), A);
    let meta = blob_meta(src, |obs| {
        let mut raw = vec![0.0f32; 2 * A];
        let mut scratch = [Vec::new(), Vec::new()];
        src.sac.actor().forward_one(obs, &mut raw, &mut scratch);
        raw.truncate(A);
        raw
    })?;
    let mut buf = vec![0u8; dcil_core::format::max_encoded_len(weights.len())];
    let n =
        dcil_core::format::encode_into(&meta, &weights, &mut buf).map_err(ExportError::Encode)?;
    buf.truncate(n);
    Ok(buf)
}

/// The trained actor quantised to int8 ([`Int8Actor`]), its activations calibrated on
/// `calibration`: raw `[state, goal]` rows (`S + G` values each) the policy saw, such as
/// [`DcilRun::calibration`](crate::dcil::DcilRun::calibration), encoded and normalised as the
/// policy's input.
pub fn quantize<const S: usize, const G: usize, const A: usize>(
    sac: &crate::sac::Sac,
    norm: &crate::norm::RunningNorm,
    codec: &crate::codec::InputCodec<S, G>,
    calibration: &[f32],
) -> Result<Int8Actor, ExportError> {
    let [i, h1, h2, _] = actor_sizes::<S, G, A>(sac)?;
    let mut inputs = Vec::with_capacity(calibration.len());
    let (mut x, mut obs) = (vec![0.0f32; S + G], vec![0.0f32; S + G]);
    for row in calibration.chunks_exact(S + G) {
        let (s, g) = row.split_at(S);
        let (Ok(s), Ok(g)) = (<&[f32; S]>::try_from(s), <&[f32; G]>::try_from(g)) else {
            continue;
        };
        codec.write(s, g, &mut x);
        norm.normalize(&x, &mut obs);
        inputs.extend_from_slice(&obs);
    }
    Ok(Int8Actor::calibrate(
        &mean_head(sac.actor(), A),
        [i, h1, h2, A],
        &inputs,
    ))
}

/// The policy of [`policy_blob`] with the int8 network `q` (from [`quantize`]) in place of the
/// f32 one; the golden vector is `q`'s.
pub fn int8_policy_blob<const S: usize, const G: usize, const A: usize, const N: usize>(
    src: &BlobSource<'_, S, G, A, N>,
    q: &Int8Actor,
) -> Result<Vec<u8>, ExportError> {
    let meta = blob_meta(src, |obs| {
        let mut pre = vec![0.0f32; A];
        q.forward(obs, &mut pre);
        pre
    })?;
    let words = dcil_core::format::int8_section_words(&meta.arch);
    let mut buf = vec![0u8; dcil_core::format::max_encoded_len(words)];
    let n = dcil_core::format::encode_int8_into(&meta, &q.blob_layers(), &mut buf)
        .map_err(ExportError::Encode)?;
    buf.truncate(n);
    Ok(buf)
}

/// The actor's layer sizes `[S + G, h1, h2, 2·A]`, or why it cannot be exported.
fn actor_sizes<const S: usize, const G: usize, const A: usize>(
    sac: &crate::sac::Sac,
) -> Result<[usize; 4], ExportError> {
    let sizes = sac.actor().sizes();
    match sizes[..] {
        [i, h1, h2, o] if i == S + G && o == 2 * A => Ok([i, h1, h2, o]),
        _ => Err(ExportError::Shape(format!(
            "actor layers {sizes:?}, need [{}, h1, h2, {}]",
            S + G,
            2 * A
        ))),
    }
}

/// Everything but the weights; `pre_tanh(obs)` is the network's output for the golden input,
/// normalised.
fn blob_meta<const S: usize, const G: usize, const A: usize, const N: usize>(
    src: &BlobSource<'_, S, G, A, N>,
    pre_tanh: impl FnOnce(&[f32]) -> Vec<f32>,
) -> Result<dcil_core::format::Meta, ExportError> {
    use dcil_core::format::{Arch, Meta, Provenance, SkillSpec};
    let BlobSource {
        sac,
        norm,
        table,
        space,
        bounds,
        encoding,
        seed,
        config_hash,
    } = *src;
    let sizes = actor_sizes::<S, G, A>(sac)?;
    let hidden = [sizes[1], sizes[2]];
    let to16 = |v: usize, what| u16::try_from(v).map_err(|_| ExportError::Capacity(what));

    let mut golden_input = vec![0.0f32; S + G];
    let first_goal = table.skills().first().map(|s| s.goal).unwrap_or([0.0; G]);
    crate::codec::policy_input(table.initial_state(), &first_goal, &mut golden_input);
    let codec = crate::codec::InputCodec {
        space: *space,
        encoding,
    };
    let mut encoded = vec![0.0f32; S + G];
    codec.write(table.initial_state(), &first_goal, &mut encoded);
    let mut obs = vec![0.0f32; S + G];
    norm.normalize(&encoded, &mut obs);
    let raw = pre_tanh(&obs);
    let mut pre = [0.0f32; A];
    for (p, r) in pre.iter_mut().zip(&raw) {
        *p = *r;
    }
    let mut golden_output = [0.0f32; A];
    bounds.squash(&pre, &mut golden_output);

    let mut skills = heapless::Vec::new();
    for s in table.skills() {
        let spec = SkillSpec {
            start: vec(&s.start, "state dimensions")?,
            goal: vec(&s.goal, "goal dimensions")?,
            eps: s.eps,
            budget: s.budget,
        };
        skills
            .push(spec)
            .map_err(|_| ExportError::Capacity("skills"))?;
    }
    Ok(Meta {
        arch: Arch {
            state: to16(S, "state dimensions")?,
            goal: to16(G, "goal dimensions")?,
            hidden: [
                to16(hidden[0], "hidden units")?,
                to16(hidden[1], "hidden units")?,
            ],
            action: to16(A, "action dimensions")?,
        },
        goal_space: heapless::Vec::from_slice(space.dims())
            .map_err(|_| ExportError::Capacity("goal dimensions"))?,
        goal_encoding: encoding,
        norm_mean: vec(norm.mean(), "inputs")?,
        norm_inv_std: vec(norm.inv_std(), "inputs")?,
        norm_clip: norm.clip(),
        action_low: vec(bounds.low(), "action dimensions")?,
        action_high: vec(bounds.high(), "action dimensions")?,
        skills,
        golden_input: vec(&golden_input, "inputs")?,
        golden_output: vec(&golden_output, "action dimensions")?,
        provenance: Provenance {
            seed,
            config_hash,
            code_rev: heapless::String::try_from(&CODE_REV[..CODE_REV.len().min(40)])
                .unwrap_or_default(),
        },
    })
}
