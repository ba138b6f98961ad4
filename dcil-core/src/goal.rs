//! The goal projection p_G, the goal distance and the success test.
//!
//! A goal space picks `G` coordinates out of an `S`-dimensional state. Each picked coordinate is
//! either a continuous position (compared by Euclidean distance) or a flag (a boolean carried
//! as `>= 0.5`, compared by equality). This one form covers the Dubins car (x, y of x, y, θ) and
//! a Fetch-style goal (gripper xyz plus a grasp flag).

use serde::{Deserialize, Serialize};

/// How one goal coordinate is compared.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum GoalKind {
    /// A continuous coordinate, part of the Euclidean distance.
    Position,
    /// A boolean (`state >= 0.5` is true); a mismatch makes the goal unreachable.
    Flag,
}

/// One goal coordinate: which state coordinate it reads and how it is compared.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct GoalDim {
    /// Index into the state vector.
    pub index: u16,
    /// Comparison rule.
    pub kind: GoalKind,
}

impl GoalDim {
    /// A continuous coordinate read from `state[index]`.
    pub const fn position(index: u16) -> Self {
        Self {
            index,
            kind: GoalKind::Position,
        }
    }
    /// A flag read from `state[index]`.
    pub const fn flag(index: u16) -> Self {
        Self {
            index,
            kind: GoalKind::Flag,
        }
    }
}

/// How the goal enters the policy's input `[state, goal]`. (Serde names are for settings
/// files; the blob stores the variant index.)
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum GoalEncoding {
    /// The goal as it is (the paper, the reference code).
    #[default]
    Absolute,
    /// Position coordinates as `goal − p_G(state)` (flags as they are): the same manoeuvre looks
    /// the same wherever it happens.
    Relative,
}

impl core::str::FromStr for GoalEncoding {
    type Err = &'static str;
    /// `absolute` or `relative`, as settings files spell them.
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        match s {
            "absolute" => Ok(Self::Absolute),
            "relative" => Ok(Self::Relative),
            _ => Err("expected `absolute` or `relative`"),
        }
    }
}

/// A goal-space index that points outside the state.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct GoalIndexError {
    /// The goal coordinate.
    pub goal_dim: usize,
    /// The state index it names.
    pub index: u16,
}

/// The projection from `S`-dimensional states to `G`-dimensional goals.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct GoalSpace<const S: usize, const G: usize> {
    dims: [GoalDim; G],
}

impl<const S: usize, const G: usize> GoalSpace<S, G> {
    /// A goal space over `dims`; every index must be `< S`.
    pub fn new(dims: [GoalDim; G]) -> Result<Self, GoalIndexError> {
        match dims
            .iter()
            .enumerate()
            .find(|(_, d)| usize::from(d.index) >= S)
        {
            Some((goal_dim, d)) => Err(GoalIndexError {
                goal_dim,
                index: d.index,
            }),
            None => Ok(Self { dims }),
        }
    }

    /// The first `G` state coordinates, all positions (the Dubins car's (x, y)).
    #[allow(clippy::indexing_slicing, reason = "i < G is the loop bound")]
    pub const fn prefix() -> Self {
        let mut dims = [GoalDim::position(0); G];
        let mut i = 0;
        while i < G {
            dims[i] = GoalDim::position(i as u16);
            i += 1;
        }
        // G <= S is required for the prefix to exist: the assertion fails at compile time.
        const { assert!(G <= S, "goal prefix longer than the state") };
        Self { dims }
    }

    /// The goal coordinates.
    pub const fn dims(&self) -> &[GoalDim; G] {
        &self.dims
    }

    /// p_G(state). Flags are returned as exactly `0.0` or `1.0`.
    pub fn project(&self, state: &[f32; S]) -> [f32; G] {
        let mut g = [0.0; G];
        for (g, d) in g.iter_mut().zip(&self.dims) {
            // The index was checked in `new`; `get` keeps the no-panic promise regardless.
            let v = state.get(d.index as usize).copied().unwrap_or(f32::NAN);
            *g = match d.kind {
                GoalKind::Position => v,
                GoalKind::Flag => flag(v),
            };
        }
        g
    }

    /// Distance between two goals: Euclidean over positions, `+inf` when a flag differs.
    /// NaN anywhere in the positions gives NaN (which never counts as reached).
    pub fn distance(&self, a: &[f32; G], b: &[f32; G]) -> f32 {
        let mut sq = 0.0f32;
        for ((a, b), d) in a.iter().zip(b).zip(&self.dims) {
            match d.kind {
                GoalKind::Position => {
                    let e = a - b;
                    sq += e * e;
                }
                GoalKind::Flag => {
                    if flag(*a) != flag(*b) {
                        return f32::INFINITY;
                    }
                }
            }
        }
        libm::sqrtf(sq)
    }

    /// Distance from `p` to the segment from `a` to `b`: Euclidean over positions to the
    /// nearest point of the segment, `+inf` when a flag of `p` equals neither `a`'s nor `b`'s.
    pub fn distance_to_segment(&self, p: &[f32; G], a: &[f32; G], b: &[f32; G]) -> f32 {
        let (mut ab2, mut dot) = (0.0f32, 0.0f32);
        for (((p, a), b), d) in p.iter().zip(a).zip(b).zip(&self.dims) {
            match d.kind {
                GoalKind::Position => {
                    ab2 += (b - a) * (b - a);
                    dot += (p - a) * (b - a);
                }
                GoalKind::Flag => {
                    if flag(*p) != flag(*a) && flag(*p) != flag(*b) {
                        return f32::INFINITY;
                    }
                }
            }
        }
        // The nearest point's place along the segment, in [0, 1] (a point segment: its start).
        let t = if ab2 > 0.0 {
            (dot / ab2).clamp(0.0, 1.0)
        } else {
            0.0
        };
        let mut sq = 0.0f32;
        for (((p, a), b), d) in p.iter().zip(a).zip(b).zip(&self.dims) {
            if d.kind == GoalKind::Position {
                let e = p - (a + t * (b - a));
                sq += e * e;
            }
        }
        libm::sqrtf(sq)
    }

    /// Rewrites the goal part of a raw policy input `[state (S), goal (G)]` as `enc` says.
    pub fn encode_input(&self, enc: GoalEncoding, input: &mut [f32]) {
        if enc == GoalEncoding::Absolute {
            return;
        }
        let (s_part, g_part) = input.split_at_mut(S.min(input.len()));
        let mut state = [0.0; S];
        for (d, v) in state.iter_mut().zip(s_part.iter()) {
            *d = *v;
        }
        let p = self.project(&state);
        for ((g, pv), d) in g_part.iter_mut().zip(&p).zip(&self.dims) {
            if d.kind == GoalKind::Position {
                *g -= pv;
            }
        }
    }

    /// The success test `‖p_G(s) − g‖ ≤ ε` on an already projected goal.
    pub fn reached(&self, achieved: &[f32; G], goal: &[f32; G], eps: f32) -> bool {
        self.distance(achieved, goal) <= eps
    }
}

fn flag(v: f32) -> f32 {
    if v >= 0.5 { 1.0 } else { 0.0 }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn dubins_projection_and_success() {
        let gs = GoalSpace::<3, 2>::prefix();
        let g = gs.project(&[1.0, 2.0, 3.0]);
        assert_eq!(g, [1.0, 2.0]);
        assert!(gs.reached(&g, &[1.06, 2.08], 0.1));
        assert!(!gs.reached(&g, &[1.07, 2.08], 0.1));
        assert_eq!(gs.distance(&[0.0, 0.0], &[3.0, 4.0]), 5.0);
    }

    #[test]
    fn distance_to_a_segment() {
        let gs = GoalSpace::<3, 2>::prefix();
        let (a, b) = ([0.0, 0.0], [2.0, 0.0]);
        assert_eq!(gs.distance_to_segment(&[1.0, 0.5], &a, &b), 0.5);
        assert_eq!(gs.distance_to_segment(&[3.0, 0.0], &a, &b), 1.0);
        assert_eq!(gs.distance_to_segment(&[-3.0, 4.0], &a, &b), 5.0);
        // A point segment is its point.
        assert_eq!(gs.distance_to_segment(&[3.0, 4.0], &a, &a), 5.0);
        assert!(gs.distance_to_segment(&[f32::NAN, 0.0], &a, &b).is_nan());
        let flagged = GoalSpace::<2, 2>::new([GoalDim::position(0), GoalDim::flag(1)]).unwrap();
        let (a, b) = ([0.0, 0.0], [1.0, 1.0]);
        assert_eq!(flagged.distance_to_segment(&[0.5, 1.0], &a, &b), 0.0);
        assert_eq!(flagged.distance_to_segment(&[0.5, 0.0], &a, &b), 0.0);
        assert_eq!(
            flagged.distance_to_segment(&[0.5, 0.0], &b, &b),
            f32::INFINITY
        );
    }

    #[test]
    fn fetch_style_goal_with_grasp_flag() {
        let gs = GoalSpace::<6, 4>::new([
            GoalDim::position(1),
            GoalDim::position(2),
            GoalDim::position(3),
            GoalDim::flag(5),
        ])
        .unwrap();
        let s = [9.0, 0.1, 0.2, 0.3, 9.0, 0.7];
        let g = gs.project(&s);
        assert_eq!(g, [0.1, 0.2, 0.3, 1.0]);
        assert!(gs.reached(&g, &[0.1, 0.2, 0.3, 1.0], 0.05));
        assert_eq!(gs.distance(&g, &[0.1, 0.2, 0.3, 0.0]), f32::INFINITY);
        assert!(!gs.reached(&g, &[0.1, 0.2, 0.3, 0.0], 1e30));
    }

    #[test]
    fn out_of_range_index_is_refused() {
        let e = GoalSpace::<3, 2>::new([GoalDim::position(0), GoalDim::position(3)]).unwrap_err();
        assert_eq!(
            e,
            GoalIndexError {
                goal_dim: 1,
                index: 3
            }
        );
    }

    #[test]
    fn relative_encoding_subtracts_positions_only() {
        let gs = GoalSpace::<3, 2>::prefix();
        let mut x = [1.0, 2.0, 0.5, 1.5, 1.0];
        gs.encode_input(GoalEncoding::Absolute, &mut x);
        assert_eq!(x, [1.0, 2.0, 0.5, 1.5, 1.0]);
        gs.encode_input(GoalEncoding::Relative, &mut x);
        assert_eq!(x, [1.0, 2.0, 0.5, 0.5, -1.0]);
        let f = GoalSpace::<2, 2>::new([GoalDim::position(0), GoalDim::flag(1)]).unwrap();
        let mut y = [1.0, 1.0, 3.0, 1.0];
        f.encode_input(GoalEncoding::Relative, &mut y);
        assert_eq!(y, [1.0, 1.0, 2.0, 1.0]);
    }

    #[test]
    fn nan_never_reaches() {
        let gs = GoalSpace::<3, 2>::prefix();
        assert!(!gs.reached(&[f32::NAN, 0.0], &[0.0, 0.0], 1.0));
        assert!(!gs.reached(&[f32::INFINITY, 0.0], &[0.0, 0.0], 1.0));
    }
}
