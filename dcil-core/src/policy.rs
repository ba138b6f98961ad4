//! The goal-conditioned policy: SAC's deterministic action, exactly as trained.
//!
//! `action = squash(MLP(normalise([state, goal])))` where `squash(u) = mid + half·tanh(u)`,
//! clamped to the action bounds.

use crate::goal::{GoalEncoding, GoalSpace};
use crate::nn::{Actor, MlpScratch, ObsNormalizer, QScratch, activation};

/// Action bounds `[low, high]`; the policy's tanh output is mapped onto them.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ActionBounds<const A: usize> {
    low: [f32; A],
    high: [f32; A],
    mid: [f32; A],
    half: [f32; A],
}

/// Action bounds that are not finite or not ordered (`low < high`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct BoundsError {
    /// The first offending action coordinate.
    pub index: usize,
}

impl<const A: usize> ActionBounds<A> {
    /// `[−1, 1]` on every coordinate (mid 0, half 1: the scale is exact).
    pub const UNIT: Self = Self {
        low: [-1.0; A],
        high: [1.0; A],
        mid: [0.0; A],
        half: [1.0; A],
    };

    /// Bounds `low[i] < high[i]`, all finite, with `high − low` finite.
    pub fn new(low: [f32; A], high: [f32; A]) -> Result<Self, BoundsError> {
        let mut mid = [0.0; A];
        let mut half = [0.0; A];
        for (i, (((l, h), m), hf)) in low
            .iter()
            .zip(&high)
            .zip(&mut mid)
            .zip(&mut half)
            .enumerate()
        {
            let span = h - l;
            if !(l.is_finite() && h.is_finite() && span.is_finite() && l < h) {
                return Err(BoundsError { index: i });
            }
            // mid + half·t is exact for symmetric bounds such as [-1, 1] (mid 0, half 1).
            *m = 0.5 * l + 0.5 * h;
            *hf = 0.5 * span;
        }
        Ok(Self {
            low,
            high,
            mid,
            half,
        })
    }

    /// The lower bounds.
    pub fn low(&self) -> &[f32; A] {
        &self.low
    }
    /// The upper bounds.
    pub fn high(&self) -> &[f32; A] {
        &self.high
    }

    /// The middle of the bounds (the action a NaN maps to).
    pub fn mid(&self) -> &[f32; A] {
        &self.mid
    }

    /// Maps an action already in tanh space `[−1, 1]` onto the bounds:
    /// `clamp(mid + half·t, low, high)`, NaN giving `mid` (the trainer's stochastic actions).
    pub fn scale(&self, t: &[f32; A]) -> [f32; A] {
        let mut out = [0.0; A];
        for (((((o, t), l), h), m), hf) in out
            .iter_mut()
            .zip(t)
            .zip(&self.low)
            .zip(&self.high)
            .zip(&self.mid)
            .zip(&self.half)
        {
            *o = clamp_or_mid(m + hf * t, *l, *h, *m);
        }
        out
    }

    /// Maps pre-activations `u` onto the bounds: `clamp(mid + half·tanh(u), low, high)`.
    /// A NaN pre-activation gives `mid`; the result is always finite and within bounds.
    pub fn squash(&self, u: &[f32; A], out: &mut [f32; A]) {
        squash_slices(&self.low, &self.high, &self.mid, &self.half, u, out);
    }
}

/// The slice form of [`ActionBounds::squash`], shared with the trainer.
pub fn squash_slices(
    low: &[f32],
    high: &[f32],
    mid: &[f32],
    half: &[f32],
    u: &[f32],
    out: &mut [f32],
) {
    for (((((o, u), l), h), m), hf) in out.iter_mut().zip(u).zip(low).zip(high).zip(mid).zip(half) {
        *o = clamp_or_mid(m + hf * activation::tanh(*u), *l, *h, *m);
    }
}

/// `a` clamped to `[l, h]`, or `m` when `a` is NaN (written out: `f32::clamp` can panic).
fn clamp_or_mid(a: f32, l: f32, h: f32, m: f32) -> f32 {
    if a.is_nan() {
        m
    } else if a < l {
        l
    } else if a > h {
        h
    } else {
        a
    }
}

/// Caller-owned buffers of one policy evaluation.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PolicyScratch<const IN: usize, const H1: usize, const H2: usize, const A: usize> {
    /// The raw input `[state, goal]`.
    pub input: [f32; IN],
    /// The normalised input.
    pub normalized: [f32; IN],
    /// The MLP's hidden activations.
    pub mlp: MlpScratch<H1, H2>,
    /// Their quantised forms (an int8 actor only).
    pub quant: QScratch<IN, H1, H2>,
    /// The MLP's output before tanh (the Gaussian mean).
    pub pre_tanh: [f32; A],
}

impl<const IN: usize, const H1: usize, const H2: usize, const A: usize>
    PolicyScratch<IN, H1, H2, A>
{
    /// Zeroed buffers.
    pub const ZERO: Self = Self {
        input: [0.0; IN],
        normalized: [0.0; IN],
        mlp: MlpScratch::ZERO,
        quant: QScratch::ZERO,
        pre_tanh: [0.0; A],
    };
}

/// A goal-conditioned policy over `S`-dimensional states and `G`-dimensional goals
/// (`IN = S + G`, checked at compile time), with hidden sizes `H1`, `H2` and `A` actions.
#[derive(Debug, Clone, Copy)]
pub struct GoalPolicy<
    'w,
    const S: usize,
    const G: usize,
    const IN: usize,
    const H1: usize,
    const H2: usize,
    const A: usize,
> {
    normalizer: ObsNormalizer<IN>,
    actor: Actor<'w, IN, H1, H2, A>,
    bounds: ActionBounds<A>,
    /// The goal space, when the goal is encoded relative to p_G(state).
    relative: Option<GoalSpace<S, G>>,
}

/// A normaliser that is not [valid](ObsNormalizer::is_valid).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct InvalidNormalizer;

impl<
    'w,
    const S: usize,
    const G: usize,
    const IN: usize,
    const H1: usize,
    const H2: usize,
    const A: usize,
> GoalPolicy<'w, S, G, IN, H1, H2, A>
{
    /// A policy from its parts (an f32 [`Mlp`](crate::Mlp) or an int8
    /// [`QMlp`](crate::QMlp)); the normaliser must be valid.
    pub fn new(
        normalizer: ObsNormalizer<IN>,
        actor: impl Into<Actor<'w, IN, H1, H2, A>>,
        bounds: ActionBounds<A>,
    ) -> Result<Self, InvalidNormalizer> {
        const { assert!(IN == S + G, "policy input must be state followed by goal") };
        if !normalizer.is_valid() {
            return Err(InvalidNormalizer);
        }
        Ok(Self {
            normalizer,
            actor: actor.into(),
            bounds,
            relative: None,
        })
    }

    /// The same policy with its goal input encoded as `encoding` in `space`.
    pub fn with_goal_encoding(mut self, space: GoalSpace<S, G>, encoding: GoalEncoding) -> Self {
        self.relative = (encoding == GoalEncoding::Relative).then_some(space);
        self
    }

    /// How the goal enters the input.
    pub fn goal_encoding(&self) -> GoalEncoding {
        if self.relative.is_some() {
            GoalEncoding::Relative
        } else {
            GoalEncoding::Absolute
        }
    }

    /// The normaliser.
    pub fn normalizer(&self) -> &ObsNormalizer<IN> {
        &self.normalizer
    }
    /// The network.
    pub fn actor(&self) -> &Actor<'w, IN, H1, H2, A> {
        &self.actor
    }
    /// The action bounds.
    pub fn bounds(&self) -> &ActionBounds<A> {
        &self.bounds
    }

    /// The deterministic action for `state` conditioned on `goal`, written into `out`.
    ///
    /// Never fails: non-finite inputs are sanitised by the normaliser, and the action is always
    /// finite and within the bounds.
    pub fn act_into(
        &self,
        state: &[f32; S],
        goal: &[f32; G],
        scratch: &mut PolicyScratch<IN, H1, H2, A>,
        out: &mut [f32; A],
    ) {
        let (s_part, g_part) = scratch.input.split_at_mut(S.min(IN));
        for (d, v) in s_part.iter_mut().zip(state) {
            *d = *v;
        }
        for (d, v) in g_part.iter_mut().zip(goal) {
            *d = *v;
        }
        self.act_on_input(scratch, out);
    }

    /// The same as [`Self::act_into`] on a raw input `[state, goal]` already placed in
    /// `scratch.input` (it is encoded in place).
    pub fn act_on_input(&self, scratch: &mut PolicyScratch<IN, H1, H2, A>, out: &mut [f32; A]) {
        if let Some(space) = &self.relative {
            space.encode_input(GoalEncoding::Relative, &mut scratch.input);
        }
        self.normalizer
            .normalize_into(&scratch.input, &mut scratch.normalized);
        self.actor.forward_into(
            &scratch.normalized,
            &mut scratch.mlp,
            &mut scratch.quant,
            &mut scratch.pre_tanh,
        );
        self.bounds.squash(&scratch.pre_tanh, out);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::nn::MlpParams;

    #[test]
    fn symmetric_bounds_are_exact_tanh() {
        let b = ActionBounds::new([-1.0], [1.0]).unwrap();
        let mut out = [0.0];
        for u in [-3.0f32, -0.3, 0.0, 0.7, 20.0] {
            b.squash(&[u], &mut out);
            assert_eq!(out[0].to_bits(), libm::tanhf(u).to_bits());
        }
    }

    #[test]
    fn asymmetric_bounds_and_nan() {
        let b = ActionBounds::new([0.0, -2.0], [4.0, 6.0]).unwrap();
        let mut out = [0.0; 2];
        b.squash(&[0.0, f32::INFINITY], &mut out);
        assert_eq!(out, [2.0, 6.0]);
        b.squash(&[f32::NAN, f32::NEG_INFINITY], &mut out);
        assert_eq!(out, [2.0, -2.0]);
    }

    #[test]
    fn invalid_bounds_are_refused() {
        assert_eq!(
            ActionBounds::new([1.0], [1.0]).unwrap_err(),
            BoundsError { index: 0 }
        );
        assert!(ActionBounds::new([0.0, f32::NAN], [1.0, 1.0]).is_err());
        assert!(ActionBounds::new([-f32::MAX], [f32::MAX]).is_err());
    }

    #[test]
    fn policy_output_is_finite_for_any_input() {
        let mut p = MlpParams::<3, 4, 4, 1>::ZERO;
        for (i, v) in p.iter_mut().enumerate() {
            *v = if i % 3 == 0 { 1.0e30 } else { -0.5 };
        }
        let pol = GoalPolicy::<2, 1, 3, 4, 4, 1>::new(
            ObsNormalizer::identity(5.0),
            p.view(),
            ActionBounds::new([-1.0], [1.0]).unwrap(),
        )
        .unwrap();
        let mut s = PolicyScratch::ZERO;
        let mut out = [0.0];
        for x in [f32::NAN, f32::INFINITY, -f32::MAX, 0.0, 1e-40] {
            pol.act_into(&[x, -x], &[x], &mut s, &mut out);
            assert!(
                out[0].is_finite() && out[0].abs() <= 1.0,
                "{x} -> {}",
                out[0]
            );
        }
    }

    #[test]
    fn invalid_normalizer_is_refused() {
        let p = MlpParams::<3, 2, 2, 1>::ZERO;
        let r = GoalPolicy::<2, 1, 3, 2, 2, 1>::new(
            ObsNormalizer::identity(0.0),
            p.view(),
            ActionBounds::new([-1.0], [1.0]).unwrap(),
        );
        assert_eq!(r.unwrap_err(), InvalidNormalizer);
    }
}
