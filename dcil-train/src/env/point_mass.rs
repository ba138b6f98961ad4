use dcil_core::{ActionBounds, GoalSpace};
use rand_core::Rng;

use super::{GoalEnv, GoalTask};
use crate::rng::uniform_f32;

/// A point mass in the square [−1, 1]²: the action moves it by `0.1·a` (clamped to the
/// square). Goals are positions. The smallest goal-reaching task, used to test SAC + HER.
#[derive(Debug, Clone)]
pub struct PointMass {
    state: [f32; 2],
    space: GoalSpace<2, 2>,
    bounds: ActionBounds<2>,
}

impl Default for PointMass {
    fn default() -> Self {
        Self::new()
    }
}

impl PointMass {
    /// Step size per unit action.
    pub const STEP: f32 = 0.1;

    /// A point mass at the origin.
    pub fn new() -> Self {
        Self {
            state: [0.0; 2],
            space: GoalSpace::prefix(),
            bounds: ActionBounds::UNIT,
        }
    }
}

impl GoalEnv<2, 2, 2> for PointMass {
    const POLICY_HIDDEN: [usize; 2] = [64, 64];

    fn goal_space(&self) -> &GoalSpace<2, 2> {
        &self.space
    }
    fn action_bounds(&self) -> &ActionBounds<2> {
        &self.bounds
    }
    fn reset_to(&mut self, state: &[f32; 2]) {
        self.state = *state;
    }
    fn step(&mut self, action: &[f32; 2]) {
        for (s, a) in self.state.iter_mut().zip(action) {
            *s = (*s + Self::STEP * a.clamp(-1.0, 1.0)).clamp(-1.0, 1.0);
        }
    }
    fn state(&self) -> &[f32; 2] {
        &self.state
    }
}

impl GoalTask<2, 2, 2> for PointMass {
    fn sample_start(&self, rng: &mut impl Rng) -> [f32; 2] {
        [2.0 * uniform_f32(rng) - 1.0, 2.0 * uniform_f32(rng) - 1.0]
    }
    fn sample_goal(&self, rng: &mut impl Rng) -> [f32; 2] {
        [2.0 * uniform_f32(rng) - 1.0, 2.0 * uniform_f32(rng) - 1.0]
    }
    fn success_radius(&self) -> f32 {
        0.05
    }
    fn episode_len(&self) -> u32 {
        30
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn moves_and_stays_in_the_square() {
        let mut e = PointMass::new();
        e.reset_to(&[0.95, 0.0]);
        e.step(&[1.0, -0.5]);
        assert_eq!(e.state(), &[1.0, -0.05]);
        e.step(&[3.0, f32::NAN]);
        assert_eq!(e.state()[0], 1.0);
    }
}
