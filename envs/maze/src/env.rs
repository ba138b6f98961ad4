//! The maze as the trainer's environment.

use dcil_core::{ActionBounds, GoalSpace};
use dcil_train::env::GoalEnv;

use crate::dynamics as maze;
use crate::policy::{self, ACTION, GOAL, STATE};

/// The Dubins maze ([`crate::dynamics`]): state (x, y, θ), goal (x, y), one steering action in
/// [−1, 1].
#[derive(Debug, Clone)]
pub struct DubinsMaze {
    state: [f32; STATE],
    space: GoalSpace<STATE, GOAL>,
    bounds: ActionBounds<ACTION>,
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
            space: policy::goal_space(),
            bounds: policy::action_bounds(),
        }
    }
}

impl GoalEnv<STATE, GOAL, ACTION> for DubinsMaze {
    const POLICY_HIDDEN: [usize; 2] = policy::HIDDEN;

    fn goal_space(&self) -> &GoalSpace<STATE, GOAL> {
        &self.space
    }
    fn action_bounds(&self) -> &ActionBounds<ACTION> {
        &self.bounds
    }
    fn reset_to(&mut self, state: &[f32; STATE]) {
        self.state = *state;
    }
    fn step(&mut self, action: &[f32; ACTION]) {
        Self::model_step(&mut self.state, action);
    }
    /// Its dynamics, walls included: the state is the whole simulator state.
    fn model_step(state: &mut [f32; STATE], action: &[f32; ACTION]) -> bool {
        maze::step(state, action[0]);
        true
    }
    fn state(&self) -> &[f32; STATE] {
        &self.state
    }
    fn zone(&self, state: &[f32; STATE]) -> Option<u8> {
        Some(maze::zone(state[0], state[1]))
    }
    /// As a push is (`dcil eval --pushes`): not across a wall, at least 0.05 from one, and a
    /// heading within ±2π.
    fn start_allowed(&self, from: &[f32; STATE], to: &[f32; STATE]) -> bool {
        maze::motion_is_valid([from[0], from[1]], [to[0], to[1]])
            && maze::wall_distance(to[0], to[1]) > 0.05
            && to[2].abs() <= core::f32::consts::TAU
    }
}

/// The steering between consecutive states of a state-only demonstration (one state per
/// substep, as the RRT records them): the heading changes by `a·dt` each substep, so
/// `a = Δθ / dt`, clamped to the bounds. On an RRT demonstration it is the RRT's own steering.
/// BC and PWIL need it (they imitate state-action pairs).
pub fn demo_actions(states: &[[f32; STATE]]) -> Vec<[f32; ACTION]> {
    states
        .windows(2)
        .map(|w| [((w[1][2] - w[0][2]) / maze::DT).clamp(-maze::MAX_STEER, maze::MAX_STEER)])
        .collect()
}

/// A demonstration varied: every position moved by Gaussian noise of std `jitter` (seeded by
/// `seed`; headings kept), then every state averaged with `smooth` neighbours on each side
/// (positions and headings; the first and last states kept). [`check_demo`] says whether the
/// result is still in the maze.
pub fn vary_demo(
    states: &[[f32; STATE]],
    jitter: f32,
    smooth: usize,
    seed: u64,
) -> Vec<[f32; STATE]> {
    use rand_core::SeedableRng;
    let mut out = states.to_vec();
    if jitter > 0.0 {
        let mut rng = rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(seed ^ 0x7177_7E50_0000_0000);
        let mut noise = vec![0.0f32; 2 * out.len()];
        dcil_train::rng::fill_normal(&mut rng, &mut noise);
        for (s, n) in out.iter_mut().zip(noise.chunks_exact(2)) {
            s[0] += jitter * n[0];
            s[1] += jitter * n[1];
        }
    }
    if smooth > 0 && out.len() > 2 {
        let src = out.clone();
        let last = src.len() - 1;
        for (i, o) in out.iter_mut().enumerate().take(last).skip(1) {
            let (lo, hi) = (i.saturating_sub(smooth), (i + smooth).min(last));
            let n = (hi - lo + 1) as f32;
            for (k, v) in o.iter_mut().enumerate() {
                *v = src[lo..=hi].iter().map(|s| s[k]).sum::<f32>() / n;
            }
        }
    }
    out
}

pub use dcil_train::demo::BadDemo;

/// Checks a demonstration against the maze: every state inside the open box, in no wall, with
/// |θ| within the dynamics' bound.
pub fn check_demo(demo: &dcil_train::demo::Demo<STATE>) -> Result<(), BadDemo> {
    for (index, s) in demo.states.iter().enumerate() {
        let [x, y, th] = *s;
        let why = if !(x > 0.0 && x < maze::SIZE && y > 0.0 && y < maze::SIZE) {
            "outside the maze (0, 5)²"
        } else if maze::wall_distance(x, y) <= 0.0 {
            "inside a wall"
        } else if th.abs() > maze::THETA_MAX {
            "heading beyond ±2π"
        } else {
            continue;
        };
        return Err(BadDemo { index, why });
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use dcil_train::demo::Demo;

    #[test]
    fn demonstrations_outside_the_maze_or_in_a_wall_are_refused() {
        let ok = Demo {
            states: vec![[0.6, 0.5, 0.0], [0.7, 0.5, 0.0]],
        };
        assert_eq!(check_demo(&ok), Ok(()));
        let out = Demo {
            states: vec![[0.6, 0.5, 0.0], [6.0, 0.5, 0.0]],
        };
        assert_eq!(check_demo(&out).unwrap_err().index, 1);
        let wall = Demo {
            states: vec![[1.5, 1.0, 0.0], [0.7, 0.5, 0.0]],
        };
        assert_eq!(check_demo(&wall).unwrap_err().why, "inside a wall");
        let spun = Demo {
            states: vec![[0.6, 0.5, 7.0], [0.7, 0.5, 0.0]],
        };
        assert!(check_demo(&spun).unwrap_err().to_string().contains("row 1"));
    }

    #[test]
    fn varied_demonstrations_are_seeded_and_keep_what_they_promise() {
        let d = crate::rrt::demo(3, &Default::default()).unwrap().states;
        assert_eq!(vary_demo(&d, 0.0, 0, 1), d);
        let j = vary_demo(&d, 0.02, 0, 1);
        assert_eq!(j, vary_demo(&d, 0.02, 0, 1));
        assert_ne!(j, vary_demo(&d, 0.02, 0, 2));
        // Headings kept; positions moved by noise of std 0.02 in each coordinate.
        assert!(j.iter().zip(&d).all(|(a, b)| a[2] == b[2]));
        let ms = j
            .iter()
            .zip(&d)
            .map(|(a, b)| (a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2))
            .sum::<f32>()
            / d.len() as f32;
        assert!((ms / (2.0 * 0.02f32.powi(2)) - 1.0).abs() < 0.2, "{ms}");
        // Smoothing keeps the ends and takes the jitter's roughness out.
        let sm = vary_demo(&d, 0.02, 3, 1);
        assert_eq!((sm[0], sm[d.len() - 1]), (j[0], j[d.len() - 1]));
        let rough = |v: &[[f32; 3]]| {
            v.windows(3)
                .map(|w| (w[0][0] - 2.0 * w[1][0] + w[2][0]).abs())
                .sum::<f32>()
        };
        assert!(rough(&sm) < 0.3 * rough(&j), "{} {}", rough(&sm), rough(&j));
    }
}
