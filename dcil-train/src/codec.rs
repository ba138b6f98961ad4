//! How `(state, goal)` becomes the networks' input: `[state, goal]` with the goal encoded as
//! dcil-core's [`GoalSpace::encode_input`] does it (what the exported policy computes), then
//! normalised.

use dcil_core::{GoalEncoding, GoalSpace};

use crate::norm::RunningNorm;
use crate::replay::RawBatch;
use crate::sac::Batch;

/// Writes the raw policy input `[state, goal]` into `out` (`S + G` values).
pub fn policy_input<const S: usize, const G: usize>(
    state: &[f32; S],
    goal: &[f32; G],
    out: &mut [f32],
) {
    out[..S].copy_from_slice(state);
    out[S..S + G].copy_from_slice(goal);
}

/// A goal space with the encoding of its goals in the policy input.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct InputCodec<const S: usize, const G: usize> {
    /// The goal space.
    pub space: GoalSpace<S, G>,
    /// The goal encoding.
    pub encoding: GoalEncoding,
}

impl<const S: usize, const G: usize> InputCodec<S, G> {
    /// Writes the encoded input of `(state, goal)` into `out` (`S + G` values).
    pub fn write(&self, state: &[f32; S], goal: &[f32; G], out: &mut [f32]) {
        policy_input(state, goal, out);
        self.space.encode_input(self.encoding, out);
    }
}

/// Normalises a raw batch into `batch` (observation: the encoded `[state, goal]`).
pub fn fill_batch<const S: usize, const G: usize, const A: usize>(
    raw: &RawBatch<S, G, A>,
    codec: &InputCodec<S, G>,
    norm: &RunningNorm,
    batch: &mut Batch,
) {
    let od = S + G;
    let mut x = vec![0.0f32; od];
    batch.n = raw.len();
    for i in 0..raw.len() {
        codec.write(&raw.state[i], &raw.goal[i], &mut x);
        norm.normalize(&x, &mut batch.obs[i * od..(i + 1) * od]);
        codec.write(&raw.next_state[i], &raw.goal[i], &mut x);
        norm.normalize(&x, &mut batch.next_obs[i * od..(i + 1) * od]);
        batch.act[i * A..(i + 1) * A].copy_from_slice(&raw.action[i]);
        batch.rew[i] = raw.reward[i];
        batch.done[i] = if raw.done[i] { 1.0 } else { 0.0 };
    }
}
