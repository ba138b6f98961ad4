//! What an update consumes and reports.

/// A batch of transitions; observations are already normalised, actions are in [−1, 1].
/// (Serialisable, so a learner that owns one checkpoints whole.)
#[derive(Debug, Clone, serde::Serialize, serde::Deserialize)]
pub struct Batch {
    /// Rows in use.
    pub n: usize,
    /// Observation width.
    pub obs_dim: usize,
    /// Action width.
    pub act_dim: usize,
    /// `n × obs_dim`.
    pub obs: Vec<f32>,
    /// `n × act_dim`, tanh space.
    pub act: Vec<f32>,
    /// Rewards (after any reward transform).
    pub rew: Vec<f32>,
    /// `n × obs_dim`.
    pub next_obs: Vec<f32>,
    /// 1.0 where the transition is terminal (no bootstrap), else 0.0.
    pub done: Vec<f32>,
}

impl Batch {
    /// An empty batch with room for `capacity` rows.
    pub fn new(capacity: usize, obs_dim: usize, act_dim: usize) -> Self {
        Self {
            n: 0,
            obs_dim,
            act_dim,
            obs: vec![0.0; capacity * obs_dim],
            act: vec![0.0; capacity * act_dim],
            rew: vec![0.0; capacity],
            next_obs: vec![0.0; capacity * obs_dim],
            done: vec![0.0; capacity],
        }
    }
}

/// What one update measured.
#[derive(Debug, Clone, Copy, PartialEq, Default, serde::Serialize, serde::Deserialize)]
pub struct UpdateStats {
    /// ½ Σ_j mean (Q_j − y)².
    pub critic_loss: f32,
    /// mean (α·log π − min_j Q_j).
    pub actor_loss: f32,
    /// α used in this update.
    pub alpha: f32,
    /// Mean log π of the sampled actions.
    pub mean_log_prob: f32,
    /// Mean of Q_1 on the batch.
    pub mean_q: f32,
}
