use dcil_core::{ActionBounds, GoalSpace, maze};

use super::GoalEnv;

/// The Dubins maze (dcil-core's [`maze`] module): state (x, y, θ), goal (x, y), one steering
/// action in [−1, 1].
#[derive(Debug, Clone)]
pub struct DubinsMaze {
    state: [f32; 3],
    space: GoalSpace<3, 2>,
    bounds: ActionBounds<1>,
}

impl Default for DubinsMaze {
    fn default() -> Self {
        Self::new()
    }
}

impl DubinsMaze {
    /// A car at the demonstrations' start, heading along +x.
    pub fn new() -> Self {
        Self {
            state: [maze::START_XY[0], maze::START_XY[1], 0.0],
            space: GoalSpace::prefix(),
            bounds: match ActionBounds::new([-maze::MAX_STEER], [maze::MAX_STEER]) {
                Ok(b) => b,
                Err(_) => unreachable!("[-1, 1] is a valid bound"),
            },
        }
    }
}

impl GoalEnv<3, 2, 1> for DubinsMaze {
    fn goal_space(&self) -> &GoalSpace<3, 2> {
        &self.space
    }
    fn action_bounds(&self) -> &ActionBounds<1> {
        &self.bounds
    }
    fn reset_to(&mut self, state: &[f32; 3]) {
        self.state = *state;
    }
    fn step(&mut self, action: &[f32; 1]) {
        maze::step(&mut self.state, action[0]);
    }
    fn state(&self) -> &[f32; 3] {
        &self.state
    }
    fn zone(&self, state: &[f32; 3]) -> Option<u8> {
        Some(maze::zone(state[0], state[1]))
    }
}
