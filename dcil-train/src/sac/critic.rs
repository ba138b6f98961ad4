//! One critic and its target, optimiser and work buffers.

use crate::nn::{Adam, Mlp, MlpWork};

/// One critic with everything it owns: the two run on the two cores with no shared state.
#[derive(Debug, Clone, serde::Serialize, serde::Deserialize)]
pub(super) struct CriticSlot {
    pub(super) net: Mlp,
    pub(super) target: Mlp,
    pub(super) opt: Adam,
    pub(super) work: MlpWork,
    pub(super) target_work: MlpWork,
    pub(super) grads: Vec<f32>,
    pub(super) dq: Vec<f32>,
    pub(super) d_act: Vec<f32>,
}

impl CriticSlot {
    pub(super) fn new(net: Mlp, lr: f32, n: usize, act_dim: usize) -> Self {
        Self {
            opt: Adam::new(net.params().len(), lr),
            work: net.work(n),
            target_work: net.work(n),
            grads: vec![0.0; net.params().len()],
            dq: vec![0.0; n],
            d_act: vec![0.0; n * act_dim],
            target: net.clone(),
            net,
        }
    }

    /// ½ mean (Q(s, a) − y)² and its gradient into `grads`.
    pub(super) fn loss_grad(
        &mut self,
        q_in: &[f32],
        y: &[f32],
        n: usize,
        grads: &mut [f32],
    ) -> f32 {
        self.net.forward(q_in, n, &mut self.work);
        let mut loss = 0.0f64;
        for b in 0..n {
            let e = self.work.output()[b] - y[b];
            loss += f64::from(e * e);
            self.dq[b] = e / n as f32;
        }
        self.net
            .backward(q_in, n, &mut self.work, &self.dq, Some(grads), None);
        (0.5 * loss / n as f64) as f32
    }

    /// One Adam step on the critic loss; returns the loss.
    pub(super) fn update(&mut self, q_in: &[f32], y: &[f32], n: usize) -> f32 {
        let mut grads = std::mem::take(&mut self.grads);
        let loss = self.loss_grad(q_in, y, n, &mut grads);
        self.opt.step(self.net.params_mut(), &grads);
        self.grads = grads;
        loss
    }

    /// d(scale·Q)/d(action) for the rows where `mine[b]`, zero elsewhere, into `d_act`.
    pub(super) fn action_grad(
        &mut self,
        q_in: &[f32],
        n: usize,
        mine: &[bool],
        scale: f32,
        obs_dim: usize,
    ) {
        for b in 0..n {
            self.dq[b] = if mine[b] { scale } else { 0.0 };
        }
        let d = Some((&mut self.d_act[..], obs_dim));
        self.net
            .backward(q_in, n, &mut self.work, &self.dq, None, d);
    }
}
